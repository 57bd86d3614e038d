//! `/api/slice`: the model on a square of a plane, as the binary `WRSL` picture.

use axum::extract::State;
use axum::http::header::CONTENT_TYPE;
use axum::response::{IntoResponse, Response};
use axum::routing::post;
use axum::Router;
use serde::Deserialize;

use crate::analysis::ModelRequest;
use crate::error::ApiError;
use crate::extract::Json;
use crate::plane::{self, Plane};
use crate::state::SharedState;

pub fn router() -> Router<SharedState> {
    Router::new().route("/api/slice", post(slice))
}

#[derive(Deserialize)]
struct SliceRequest {
    #[serde(flatten)]
    model: ModelRequest,
    #[serde(default)]
    point: [f64; 3],
    #[serde(default = "z_axis")]
    normal: [f64; 3],
    #[serde(default = "default_extent")]
    extent: f64,
    resolution: usize,
}

fn z_axis() -> [f64; 3] {
    [0.0, 0.0, 1.0]
}

fn default_extent() -> f64 {
    10.0
}

async fn slice(State(state): State<SharedState>, Json(req): Json<SliceRequest>) -> Result<Response, ApiError> {
    let plane = Plane::new(req.point, req.normal, req.extent, req.resolution)?;
    let limits = state.limits.clone();
    let picture = state.pool.run(move |deadline| plane::render(&req.model.prepare(&limits)?, &plane, deadline)).await?;
    Ok(([(CONTENT_TYPE, "application/octet-stream")], picture).into_response())
}
