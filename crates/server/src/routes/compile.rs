//! `/api/compile`: diagnostics, parameters and objects of a posted source or a saved model,
//! for the editor; they reveal the source, so a saved model's are only for those who may read
//! it. It runs on the blocking threads but not in the evaluation pool, so heavy meshes never
//! delay it; the compiler's own limits bound its work.

use axum::extract::State;
use axum::routing::post;
use axum::Router;
use serde::Deserialize;

use crate::app::SharedState;
use crate::auth::Caller;
use crate::error::ApiError;
use crate::eval::model::{self, Report};
use crate::extract::Json;
use crate::model_choice::ModelChoice;

pub(crate) fn router() -> Router<SharedState> {
    Router::new().route("/api/compile", post(compile))
}

#[derive(Deserialize)]
struct CompileRequest {
    #[serde(flatten)]
    model: ModelChoice,
}

async fn compile(
    State(state): State<SharedState>,
    caller: Caller,
    Json(req): Json<CompileRequest>,
) -> Result<axum::Json<Report>, ApiError> {
    let chosen = req.model.resolve(&state, &caller).await?;
    chosen.may_compile()?;
    let report =
        tokio::task::spawn_blocking(move || model::report(chosen.model.source())).await.map_err(ApiError::internal)?;
    Ok(axum::Json(report))
}
