//! `/api/mesh` (the binary `WRMS` mesh for the viewer, whole or only the part facing a
//! camera) and `/api/export` (a mesh file in any format `mesh::io` writes), of a posted source
//! or a saved model, within what the caller may receive of it ([`crate::model_choice`]).

use axum::extract::State;
use axum::http::header::{CONTENT_DISPOSITION, CONTENT_TYPE};
use axum::response::{IntoResponse, Response};
use axum::routing::post;
use axum::Router;
use mesh::io::Format;
use mesh::visible::{visible_part, View, DEFAULT_MARGIN};
use mesh::Mesh;
use serde::Deserialize;
use serde_json::json;

use crate::activity::Client;
use crate::app::SharedState;
use crate::auth::Caller;
use crate::error::ApiError;
use crate::eval::imaging::CameraRequest;
use crate::eval::meshing::MeshBox;
use crate::eval::{job_cancel, EvalError};
use crate::extract::Json;
use crate::model_choice::ModelChoice;
use crate::wire::encode_mesh;

/// The format names `/api/export` takes (`mesh::io::Format::from_extension`).
const FORMATS: [&str; 6] = ["obj", "x3d", "stl", "stl-ascii", "ply", "glb"];

pub(crate) fn router() -> Router<SharedState> {
    Router::new().route("/api/mesh", post(mesh)).route("/api/export", post(export))
}

/// What `/api/mesh` and `/api/export` take.
#[derive(Deserialize)]
struct MeshRequest {
    #[serde(flatten)]
    model: ModelChoice,
    resolution: usize,
    /// `[xmin, ymin, zmin, xmax, ymax, zmax]`.
    #[serde(default)]
    bounds: Option<[f64; 6]>,
}

/// What `/api/mesh` takes besides: the camera whose facing part is wanted.
#[derive(Deserialize)]
struct MeshOnlyRequest {
    #[serde(flatten)]
    mesh: MeshRequest,
    #[serde(default)]
    view: Option<MeshView>,
}

/// A camera as the render routes take it, and the width over height of what it shows.
#[derive(Clone, Copy, Deserialize)]
struct MeshView {
    #[serde(flatten)]
    camera: CameraRequest,
    #[serde(default = "square")]
    aspect: f64,
}

fn square() -> f64 {
    1.0
}

impl MeshView {
    /// The view for `mesh::visible`: invalid if it cannot be used.
    fn view(self) -> Result<View, ApiError> {
        let c = self.camera;
        let view = View { eye: c.eye, target: c.target, up: c.up, fov_y: c.fov.to_radians(), aspect: self.aspect };
        // An empty mesh has the view checked and nothing else done.
        visible_part(&Mesh::default(), &view, DEFAULT_MARGIN).map_err(|e| ApiError::invalid(e.to_string()))?;
        Ok(view)
    }
}

#[derive(Deserialize)]
struct ExportRequest {
    #[serde(flatten)]
    mesh: MeshRequest,
    format: String,
}

async fn mesh(
    State(state): State<SharedState>,
    caller: Caller,
    client: Client,
    Json(req): Json<MeshOnlyRequest>,
) -> Result<Response, ApiError> {
    let over = MeshBox::new(req.mesh.resolution, req.mesh.bounds)?;
    let view = req.view.map(MeshView::view).transpose()?;
    let chosen = req.mesh.model.resolve(&state, &caller).await?;
    chosen.may_mesh(view.is_some())?;
    let meshed = state
        .eval
        .mesh(chosen.model.clone(), over, move |mesh| {
            let part = match view {
                Some(view) => {
                    visible_part(&mesh, &view, DEFAULT_MARGIN).map_err(|e| EvalError::Invalid(e.to_string()))?
                }
                None => mesh,
            };
            Ok(encode_mesh(&part))
        })
        .await;
    let bytes = chosen.shown(meshed)?;
    chosen.record_view(&state, &caller, &client).await;
    Ok(([(CONTENT_TYPE, "application/octet-stream")], bytes).into_response())
}

async fn export(
    State(state): State<SharedState>,
    caller: Caller,
    client: Client,
    Json(req): Json<ExportRequest>,
) -> Result<Response, ApiError> {
    let format = Format::from_extension(&req.format).ok_or_else(|| {
        ApiError::invalid(format!("unknown format `{}`", req.format)).with_detail(json!({ "formats": FORMATS }))
    })?;
    let over = MeshBox::new(req.mesh.resolution, req.mesh.bounds)?;
    let chosen = req.mesh.model.resolve(&state, &caller).await?;
    let allowed = match chosen.saved {
        Some(saved) if chosen.needs_export_formats() => {
            state.store.run(move |store| store.export_formats(saved.id)).await?
        }
        _ => Vec::new(),
    };
    chosen.may_export(format, &allowed)?;
    let meshed = state
        .eval
        .mesh(chosen.model.clone(), over, move |mesh| {
            let mut file = Vec::new();
            mesh::io::write_cancellable(&mesh, format, &mut file, &job_cancel()).map_err(|e| match e {
                mesh::Error::Cancelled => EvalError::Cancelled,
                other => EvalError::internal(other),
            })?;
            Ok(file)
        })
        .await;
    let bytes = chosen.shown(meshed)?;
    chosen.record_export(&state, &caller, &client, format).await;
    let disposition = format!("attachment; filename=\"model.{}\"", format.extension());
    Ok(([(CONTENT_TYPE, format.mime_type().to_string()), (CONTENT_DISPOSITION, disposition)], bytes).into_response())
}
