//! What a model costs to deliver ([`ModelCost`]): the server measures it from the compiled
//! model (crates/server/src/eval/model_cost.rs) and the estimates turn it into time.

use serde::{Deserialize, Serialize};

/// The mesh the viewer shows once a model rests, in cells along the box's longest side (the
/// page's server mesh, web/js/server-mesh.js, is coarser while the model changes).
pub const SHOWN_MESH_RESOLUTION: usize = 96;

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ModelCost {
    /// Operations of the whole register tape: f, the attributes, the fault flag.
    pub tape_ops: usize,
    /// Operations of the tape of f alone, which the ray marcher runs at every step.
    pub shape_ops: usize,
    /// The size of `s`.
    pub attributes: usize,
    /// The resolution of the first good mesh the viewer shows (cells along the longest side).
    pub mesh_resolution: usize,
    /// The expected mesh at that resolution.
    pub mesh_triangles: u64,
    /// Its size on the wire (the `WRMS` format of docs/API.md).
    pub mesh_bytes: u64,
    /// The model's JavaScript module, `None` when the model cannot be written in JavaScript.
    pub js_bytes: Option<u64>,
    /// The model's GLSL ray-marching shader, `None` when it cannot be written in GLSL.
    pub shader_bytes: Option<u64>,
    /// How long the server takes to make that mesh.
    pub server_mesh_ms: f64,
    /// How long the server takes to render a picture, per million pixels.
    pub server_render_ms_per_mpx: f64,
}

impl ModelCost {
    /// Vertices of the mesh: a closed triangle mesh has about half as many as triangles.
    pub fn mesh_vertices(&self) -> u64 {
        self.mesh_triangles / 2
    }
}
