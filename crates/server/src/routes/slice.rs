//! `/api/slice`: the model on a square of a plane, as the binary `WRSL` picture, of a posted
//! source or a saved model; geometry, so not for viewers of `pictures` and `partial` models.

use axum::extract::State;
use axum::http::header::CONTENT_TYPE;
use axum::response::{IntoResponse, Response};
use axum::routing::post;
use axum::Router;
use serde::Deserialize;

use crate::app::SharedState;
use crate::auth::Caller;
use crate::error::ApiError;
use crate::eval::imaging::z_axis;
use crate::eval::plane::{Plane, DEFAULT_EXTENT};
use crate::extract::Json;
use crate::model_choice::ModelChoice;

pub(crate) fn router() -> Router<SharedState> {
    Router::new().route("/api/slice", post(slice))
}

#[derive(Deserialize)]
struct SliceRequest {
    #[serde(flatten)]
    model: ModelChoice,
    #[serde(default)]
    point: [f64; 3],
    #[serde(default = "z_axis")]
    normal: [f64; 3],
    #[serde(default = "default_extent")]
    extent: f64,
    resolution: usize,
}

fn default_extent() -> f64 {
    DEFAULT_EXTENT
}

async fn slice(
    State(state): State<SharedState>,
    caller: Caller,
    Json(req): Json<SliceRequest>,
) -> Result<Response, ApiError> {
    let plane = Plane::new(req.point, req.normal, req.extent, req.resolution)?;
    let chosen = req.model.resolve(&state, &caller).await?;
    chosen.may_slice()?;
    let picture = chosen.shown(state.eval.slice(chosen.model.clone(), plane).await)?;
    Ok(([(CONTENT_TYPE, "application/octet-stream")], picture).into_response())
}
