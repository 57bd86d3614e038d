//! `/api/adapt`: the display mode for a client's profile and a model (crates/adapt), with the
//! reason and every mode's estimated time to the first frame, among the modes the caller may
//! have of the model (a viewer of a protected model only those its protection allows, which
//! the reason says). The model's cost is measured by the evaluation layer;
//! [`session`](super::session) uses the same pieces over a WebSocket.

use adapt::{decide_within, ModelCost, Profile};
use axum::extract::State;
use axum::routing::post;
use axum::Router;
use serde::Deserialize;
use serde_json::{json, Value};

use crate::app::SharedState;
use crate::auth::Caller;
use crate::error::ApiError;
use crate::extract::Json;
use crate::model_choice::{Chosen, ModelChoice};

pub(crate) fn router() -> Router<SharedState> {
    Router::new().route("/api/adapt", post(adapt))
}

async fn adapt(
    State(state): State<SharedState>,
    caller: Caller,
    Json(body): Json<Value>,
) -> Result<axum::Json<Value>, ApiError> {
    let profile = profile(body.get("profile").filter(|p| !p.is_null()).ok_or_else(|| {
        ApiError::bad_request("the request has no `profile`: send {\"profile\": {...}, \"source\": \"...\"}")
    })?)?;
    let choice: ModelChoice =
        serde_json::from_value(body).map_err(|e| ApiError::invalid(format!("the request does not fit: {e}")))?;
    let (cost, chosen) = model_cost(&state, &caller, &choice).await?;
    let decision = decide_within(&profile, &cost, &chosen.modes());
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

/// The cost of the model `caller` chose ([`ModelChoice::resolve`]), measured with the errors
/// of `/api/mesh`, and the model.
pub(crate) async fn model_cost(
    state: &SharedState,
    caller: &Caller,
    choice: &ModelChoice,
) -> Result<(ModelCost, Chosen), ApiError> {
    let chosen = choice.resolve(state, caller).await?;
    let cost = chosen.shown(state.eval.cost(chosen.model.clone()).await)?;
    Ok((cost, chosen))
}
