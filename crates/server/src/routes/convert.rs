//! `/api/convert`: a model as the JavaScript module or the GLSL ray-marching shader of
//! `crates/codegen` ([`crate::eval::convert`]), for the converter page and the viewer's
//! client-side display modes.

use axum::extract::State;
use axum::http::header::CONTENT_TYPE;
use axum::response::{IntoResponse, Response};
use axum::routing::post;
use axum::Router;
use codegen::Target;
use serde::Deserialize;

use crate::app::SharedState;
use crate::error::ApiError;
use crate::extract::Json;
use crate::model_choice::SourceChoice;

pub(crate) fn router() -> Router<SharedState> {
    Router::new().route("/api/convert", post(convert))
}

#[derive(Clone, Copy, Deserialize, PartialEq)]
#[serde(rename_all = "lowercase")]
enum To {
    Js,
    Glsl,
}

/// The model's parameters stay free in the code, so the request names none.
#[derive(Deserialize)]
struct ConvertRequest {
    source: String,
    to: To,
    #[serde(default)]
    compact: bool,
    #[serde(default)]
    object: Option<String>,
}

async fn convert(State(state): State<SharedState>, Json(req): Json<ConvertRequest>) -> Result<Response, ApiError> {
    let model = SourceChoice::new(req.source, None, req.object).resolve(&state).await?;
    let (target, content_type) = match req.to {
        To::Js => (Target::JavaScript, "text/javascript; charset=utf-8"),
        To::Glsl => (Target::Glsl, "text/plain; charset=utf-8"),
    };
    let code = state.eval.convert(model, target, req.compact).await?;
    Ok(([(CONTENT_TYPE, content_type)], code).into_response())
}
