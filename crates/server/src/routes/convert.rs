//! `/api/convert`: a model as the JavaScript module or the GLSL ray-marching shader of
//! `crates/codegen` ([`crate::eval::convert`]), for the converter page and the viewer's
//! client-side display modes: open (its parameters free) for whoever may read the source, in
//! the protected form (the request's parameter values baked in) for a viewer of a `shapes`
//! model, and not at all for viewers of `pictures` and `partial` models.

use axum::extract::State;
use axum::http::header::CONTENT_TYPE;
use axum::response::{IntoResponse, Response};
use axum::routing::post;
use axum::Router;
use codegen::Target;
use serde::Deserialize;

use crate::app::SharedState;
use crate::auth::Caller;
use crate::error::ApiError;
use crate::extract::Json;
use crate::model_choice::ModelChoice;

pub(crate) fn router() -> Router<SharedState> {
    Router::new().route("/api/convert", post(convert))
}

#[derive(Clone, Copy, Deserialize, PartialEq)]
#[serde(rename_all = "lowercase")]
enum To {
    Js,
    Glsl,
}

/// The model's parameters stay free in open code; `params` are the values the protected form
/// bakes in (by default the model's defaults).
#[derive(Deserialize)]
struct ConvertRequest {
    #[serde(flatten)]
    model: ModelChoice,
    to: To,
    #[serde(default)]
    compact: bool,
}

async fn convert(
    State(state): State<SharedState>,
    caller: Caller,
    Json(req): Json<ConvertRequest>,
) -> Result<Response, ApiError> {
    let chosen = req.model.resolve(&state, &caller).await?;
    let form = chosen.code_form(req.compact)?;
    let (target, content_type) = match req.to {
        To::Js => (Target::JavaScript, "text/javascript; charset=utf-8"),
        To::Glsl => (Target::Glsl, "text/plain; charset=utf-8"),
    };
    let code = chosen.shown(state.eval.convert(chosen.model.clone(), target, form).await)?;
    Ok(([(CONTENT_TYPE, content_type)], code).into_response())
}
