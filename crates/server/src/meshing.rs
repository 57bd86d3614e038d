//! Meshes of models: the grid a request asks for (a box and the cells along its longest side)
//! and the polygonisation of a prepared model over it.

use axum::http::StatusCode;
use mesh::Mesh;
use serde::Deserialize;

use crate::analysis::{ModelRequest, Prepared};
use crate::error::ApiError;
use crate::pool::Deadline;
use crate::state::Limits;

/// Cells along the box's longest side.
pub const RESOLUTIONS: std::ops::RangeInclusive<usize> = 4..=512;
/// The box of every example model.
pub const DEFAULT_BOUNDS: [f64; 6] = [-10.0, -10.0, -10.0, 10.0, 10.0, 10.0];

/// What `/api/mesh` and `/api/export` take.
#[derive(Debug, Deserialize)]
pub struct MeshRequest {
    #[serde(flatten)]
    pub model: ModelRequest,
    pub resolution: usize,
    /// `[xmin, ymin, zmin, xmax, ymax, zmax]`.
    #[serde(default)]
    pub bounds: Option<[f64; 6]>,
}

/// A validated box and resolution.
#[derive(Clone, Debug)]
pub struct Grid {
    pub lo: [f64; 3],
    pub hi: [f64; 3],
    pub resolution: usize,
}

impl MeshRequest {
    /// The grid asked for; 422 when the resolution or the box is out of range.
    pub fn grid(&self) -> Result<Grid, ApiError> {
        if !RESOLUTIONS.contains(&self.resolution) {
            return Err(ApiError::invalid(format!(
                "the resolution must be {} to {} cells along the longest side, not {}",
                RESOLUTIONS.start(),
                RESOLUTIONS.end(),
                self.resolution
            )));
        }
        let b = self.bounds.unwrap_or(DEFAULT_BOUNDS);
        if !b.iter().all(|v| v.is_finite()) || (0..3).any(|k| b[k] >= b[k + 3]) {
            return Err(ApiError::invalid(
                "the bounds must be finite, [xmin, ymin, zmin, xmax, ymax, zmax] with each min below its max",
            ));
        }
        Ok(Grid { lo: [b[0], b[1], b[2]], hi: [b[3], b[4], b[5]], resolution: self.resolution })
    }
}

/// The surface `f = 0` of the model over the grid. The marching cubes of `mesh::mc` are not in
/// this build yet, so every mesh answers 501 once the request has been validated.
pub fn polygonise(prepared: &Prepared, grid: &Grid, deadline: &Deadline, limits: &Limits) -> Result<Mesh, ApiError> {
    let _ = (prepared, grid, deadline, limits);
    Err(ApiError::new(
        StatusCode::NOT_IMPLEMENTED,
        "meshing is not built into this server yet: /api/mesh and /api/export answer 501 until it is",
    )
    .with_detail(serde_json::json!({ "feature": "mesh" })))
}
