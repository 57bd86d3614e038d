//! `/api/adapt`: the display mode for a client's profile and a model (crates/adapt), with the
//! reason and every mode's estimated time to the first frame. The model's cost is measured on
//! the evaluation pool; [`session`](super::session) uses the same pieces over a WebSocket.

use adapt::{decide, ModelCost, Profile};
use axum::extract::State;
use axum::routing::post;
use axum::Router;
use serde::Deserialize;
use serde_json::{json, Value};

use crate::analysis::ModelRequest;
use crate::cost;
use crate::error::ApiError;
use crate::extract::Json;
use crate::state::SharedState;
use crate::store::ModelId;

pub fn router() -> Router<SharedState> {
    Router::new().route("/api/adapt", post(adapt))
}

/// The model of a request: a source, or a saved model's latest version, with parameter
/// values and the object as for `/api/mesh`.
#[derive(Debug, Default, Deserialize)]
pub struct ModelChoice {
    #[serde(default)]
    pub source: Option<String>,
    #[serde(default)]
    pub model: Option<ModelId>,
    #[serde(default)]
    pub params: Option<Vec<f64>>,
    #[serde(default)]
    pub object: Option<String>,
}

async fn adapt(State(state): State<SharedState>, Json(body): Json<Value>) -> Result<axum::Json<Value>, ApiError> {
    let profile = profile(body.get("profile").filter(|p| !p.is_null()).ok_or_else(|| {
        ApiError::bad_request("the request has no `profile`: send {\"profile\": {...}, \"source\": \"...\"}")
    })?)?;
    let choice: ModelChoice =
        serde_json::from_value(body).map_err(|e| ApiError::invalid(format!("the request does not fit: {e}")))?;
    let cost = model_cost(&state, choice).await?;
    let decision = decide(&profile, &cost);
    Ok(axum::Json(json!({
        "mode": decision.mode,
        "reason": decision.reason,
        "estimates": decision.estimates,
        "cost": cost,
    })))
}

/// A profile as JSON, validated: 400 saying which field is wrong.
pub fn profile(value: &Value) -> Result<Profile, ApiError> {
    Profile::deserialize(value).map_err(|e| ApiError::bad_request(format!("the profile is malformed: {e}")))
}

/// The cost of the chosen model, measured on the pool: 400 when neither or both of `source`
/// and `model` are given, 404 for no such saved model, and the errors of `/api/mesh`.
pub async fn model_cost(state: &SharedState, choice: ModelChoice) -> Result<ModelCost, ApiError> {
    let source = match (choice.source, choice.model) {
        (Some(source), None) => source,
        (None, Some(id)) => {
            state
                .db(move |store| {
                    store.latest(id)?.ok_or_else(|| ApiError::not_found(format!("there is no model {id}")))
                })
                .await?
                .source
        }
        (None, None) => {
            return Err(ApiError::bad_request("name the model: give `source` or `model` (a saved model's id)"))
        }
        (Some(_), Some(_)) => return Err(ApiError::bad_request("give either `source` or `model`, not both")),
    };
    state.limits.check_source(&source)?;
    let req = ModelRequest { source, params: choice.params, object: choice.object };
    let limits = state.limits.clone();
    state.pool.run(move |deadline| cost::measure(&req, deadline, &limits)).await
}
