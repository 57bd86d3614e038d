//! `/api/render`: one image of a model, PNG or JPEG, from a camera or a view on the orbit.

use axum::extract::State;
use axum::http::header::CONTENT_TYPE;
use axum::response::{IntoResponse, Response};
use axum::routing::post;
use axum::Router;
use render::encode::{encode, Format};
use render::Settings;
use serde::Deserialize;

use super::scene::SceneRequest;
use crate::activity::Client;
use crate::app::SharedState;
use crate::auth::Caller;
use crate::error::ApiError;
use crate::eval::imaging::{self, CameraRequest, ViewRequest, SIDES};
use crate::eval::EvalError;
use crate::extract::Json;

pub(crate) fn router() -> Router<SharedState> {
    Router::new().route("/api/render", post(render_image))
}

#[derive(Deserialize)]
struct RenderRequest {
    #[serde(flatten)]
    scene: SceneRequest,
    width: usize,
    height: usize,
    #[serde(default)]
    camera: Option<CameraRequest>,
    #[serde(default)]
    view: Option<ViewRequest>,
    #[serde(default)]
    format: Option<String>,
}

async fn render_image(
    State(state): State<SharedState>,
    caller: Caller,
    client: Client,
    Json(req): Json<RenderRequest>,
) -> Result<Response, ApiError> {
    imaging::check_size(req.width, req.height, &SIDES)?;
    let format = match req.format.as_deref() {
        None => Format::Png,
        Some(name) => Format::from_extension(name)
            .ok_or_else(|| ApiError::invalid(format!("unknown image format `{name}`; give \"png\" or \"jpeg\"")))?,
    };
    let mut settings = Settings::new(req.width, req.height, imaging::camera(req.camera, req.view)?);
    let scene = req.scene.resolve(&state, &caller).await?;
    settings.cut = scene.cut;
    let rendered = state
        .eval
        .render(scene.chosen.model.clone(), settings, move |frame| encode(&frame, format).map_err(EvalError::internal))
        .await;
    let bytes = scene.chosen.shown(rendered)?;
    scene.chosen.record_view(&state, &caller, &client).await;
    Ok(([(CONTENT_TYPE, format.mime_type())], bytes).into_response())
}
