//! `/api/mesh` (the binary `WRMS` mesh for the viewer) and `/api/export` (a mesh file in any
//! format `mesh::io` writes).

use axum::extract::State;
use axum::http::header::{CONTENT_DISPOSITION, CONTENT_TYPE};
use axum::response::{IntoResponse, Response};
use axum::routing::post;
use axum::Router;
use mesh::io::Format;
use mesh::Mesh;
use serde::Deserialize;
use serde_json::json;

use crate::app::SharedState;
use crate::error::ApiError;
use crate::eval::meshing::MeshBox;
use crate::eval::{job_cancel, EvalError};
use crate::extract::Json;
use crate::model_choice::SourceChoice;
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
    model: SourceChoice,
    resolution: usize,
    /// `[xmin, ymin, zmin, xmax, ymax, zmax]`.
    #[serde(default)]
    bounds: Option<[f64; 6]>,
}

#[derive(Deserialize)]
struct ExportRequest {
    #[serde(flatten)]
    mesh: MeshRequest,
    format: String,
}

async fn mesh(State(state): State<SharedState>, Json(req): Json<MeshRequest>) -> Result<Response, ApiError> {
    let bytes = meshed(&state, req, |mesh| Ok(encode_mesh(&mesh))).await?;
    Ok(([(CONTENT_TYPE, "application/octet-stream")], bytes).into_response())
}

async fn export(State(state): State<SharedState>, Json(req): Json<ExportRequest>) -> Result<Response, ApiError> {
    let format = Format::from_extension(&req.format).ok_or_else(|| {
        ApiError::invalid(format!("unknown format `{}`", req.format)).with_detail(json!({ "formats": FORMATS }))
    })?;
    let bytes = meshed(&state, req.mesh, move |mesh| {
        let mut file = Vec::new();
        mesh::io::write_cancellable(&mesh, format, &mut file, &job_cancel()).map_err(|e| match e {
            mesh::Error::Cancelled => EvalError::Cancelled,
            other => EvalError::internal(other),
        })?;
        Ok(file)
    })
    .await?;
    let disposition = format!("attachment; filename=\"model.{}\"", format.extension());
    Ok(([(CONTENT_TYPE, format.mime_type().to_string()), (CONTENT_DISPOSITION, disposition)], bytes).into_response())
}

/// Meshes the request's model and turns the mesh into bytes on the pool too.
async fn meshed(
    state: &SharedState,
    req: MeshRequest,
    encode: impl FnOnce(Mesh) -> Result<Vec<u8>, EvalError> + Send + 'static,
) -> Result<Vec<u8>, ApiError> {
    let over = MeshBox::new(req.resolution, req.bounds)?;
    let model = req.model.resolve(state).await?;
    Ok(state.eval.mesh(model, over, encode).await?)
}
