//! `/api/adapt`: the display mode for a client's profile and a model (crates/adapt), with the
//! reason and every mode's estimated time to the first frame. The model's cost is measured by
//! the evaluation layer; [`session`](super::session) uses the same pieces over a WebSocket.

use adapt::{decide, ModelCost, Profile};
use axum::extract::State;
use axum::routing::post;
use axum::Router;
use serde::Deserialize;
use serde_json::{json, Value};

use crate::app::SharedState;
use crate::error::ApiError;
use crate::extract::Json;
use crate::model_choice::ModelChoice;

pub(crate) fn router() -> Router<SharedState> {
    Router::new().route("/api/adapt", post(adapt))
}

async fn adapt(State(state): State<SharedState>, Json(body): Json<Value>) -> Result<axum::Json<Value>, ApiError> {
    let profile = profile(body.get("profile").filter(|p| !p.is_null()).ok_or_else(|| {
        ApiError::bad_request("the request has no `profile`: send {\"profile\": {...}, \"source\": \"...\"}")
    })?)?;
    let choice: ModelChoice =
        serde_json::from_value(body).map_err(|e| ApiError::invalid(format!("the request does not fit: {e}")))?;
    let cost = model_cost(&state, &choice).await?;
    let decision = decide(&profile, &cost);
    Ok(axum::Json(json!({
        "mode": decision.mode,
        "reason": decision.reason,
        "estimates": decision.estimates,
        "cost": cost,
    })))
}

/// A profile as JSON, validated: 400 saying which field is wrong.
pub(crate) fn profile(value: &Value) -> Result<Profile, ApiError> {
    Profile::deserialize(value).map_err(|e| ApiError::bad_request(format!("the profile is malformed: {e}")))
}

/// The cost of the chosen model ([`ModelChoice::resolve`]), measured with the errors of
/// `/api/mesh`.
pub(crate) async fn model_cost(state: &SharedState, choice: &ModelChoice) -> Result<ModelCost, ApiError> {
    let req = choice.resolve(state).await?;
    Ok(state.eval.cost(req).await?)
}
