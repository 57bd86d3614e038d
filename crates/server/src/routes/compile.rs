//! `/api/compile`: diagnostics, parameters and objects of a source, for the editor. It runs on
//! the blocking threads but not in the evaluation pool, so heavy meshes never delay it; the
//! compiler's own limits bound its work.

use axum::extract::State;
use axum::routing::post;
use axum::Router;
use serde::Deserialize;

use crate::app::SharedState;
use crate::error::ApiError;
use crate::eval::model::{self, Report};
use crate::extract::Json;
use crate::limits::check_source;

pub(crate) fn router() -> Router<SharedState> {
    Router::new().route("/api/compile", post(compile))
}

#[derive(Deserialize)]
struct CompileRequest {
    source: String,
}

async fn compile(
    State(state): State<SharedState>,
    Json(req): Json<CompileRequest>,
) -> Result<axum::Json<Report>, ApiError> {
    check_source(&req.source, state.source_bytes)?;
    let report = tokio::task::spawn_blocking(move || model::report(&req.source)).await.map_err(ApiError::internal)?;
    Ok(axum::Json(report))
}
