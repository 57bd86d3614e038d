//! Meshes of models: the grid a request asks for (a box and the cells along its longest side)
//! and the polygonisation of a prepared model over it by `mesh::mc`, within the deadline.

use std::ops::Range;
use std::sync::atomic::{AtomicBool, Ordering};

use mesh::field::{Field, ModelField, Region};
use mesh::mc::{marching_cubes, McOptions};
use mesh::Mesh;
use serde::Deserialize;

use crate::analysis::{ModelRequest, Prepared};
use crate::error::ApiError;
use crate::pool::Deadline;
use crate::state::Limits;

/// Cells along the box's longest side.
pub const RESOLUTIONS: std::ops::RangeInclusive<usize> = 4..=512;
/// The box of every example model (render's), as `[xmin, ymin, zmin, xmax, ymax, zmax]`.
pub const DEFAULT_BOUNDS: [f64; 6] = {
    let [lo, hi] = render::DEFAULT_BOUNDS;
    [lo[0], lo[1], lo[2], hi[0], hi[1], hi[2]]
};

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

/// The surface `f = 0` of the model over the grid, with normals and, where the model has
/// RGB attributes, colours; 504 once the deadline passes, 422 past the triangle limit.
pub fn polygonise(prepared: &Prepared, grid: &Grid, deadline: &Deadline, limits: &Limits) -> Result<Mesh, ApiError> {
    let field = Cancellable { field: ModelField::new(&prepared.model, &[]), cancel: deadline.flag() };
    let options = McOptions { max_triangles: limits.triangles, ..McOptions::new(grid.lo, grid.hi, grid.resolution) };
    // A pool of its own per mesh: in a shared one, a small mesh would queue behind the long
    // tasks of a big one, and a cancelled mesh wait to be told.
    let threads = std::thread::available_parallelism().map_or(2, |n| n.get());
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .thread_name(|i| format!("wrmr-mesh-{i}"))
        .build()
        .map_err(ApiError::internal)?;
    pool.install(|| marching_cubes(&field, &options, deadline.cancel())).map_err(|e| match e {
        mesh::Error::Cancelled => deadline.check().err().unwrap_or_else(|| ApiError::internal("meshing stopped early")),
        other => ApiError::invalid(other.to_string()),
    })
}

/// A field that stops evaluating once `cancel` is raised, looking at it every [`PIECE`]
/// points: the mesher looks only between slabs, and one slab of a heavy model can take far
/// longer than the time limit. What is left unevaluated reads NaN (outside), and the mesher
/// then reports the cancellation.
struct Cancellable<'a, F> {
    field: F,
    cancel: &'a AtomicBool,
}

/// Points evaluated between two looks at the cancel flag.
const PIECE: usize = 512;

impl<F> Cancellable<'_, F> {
    /// Runs `work` on consecutive ranges of `0..len` until cancelled.
    fn pieces(&self, len: usize, mut work: impl FnMut(Range<usize>)) {
        for start in (0..len).step_by(PIECE) {
            if self.cancel.load(Ordering::Relaxed) {
                return;
            }
            work(start..len.min(start + PIECE));
        }
    }
}

impl<F: Field> Field for Cancellable<'_, F> {
    fn eval_batch(&self, xs: &[f32], ys: &[f32], zs: &[f32], out: &mut [f32]) {
        out.fill(f32::NAN);
        self.pieces(out.len(), |r| self.field.eval_batch(&xs[r.clone()], &ys[r.clone()], &zs[r.clone()], &mut out[r]));
    }

    fn gradient_batch(&self, xs: &[f32], ys: &[f32], zs: &[f32], step: f32, out: &mut [[f32; 3]]) {
        self.pieces(out.len(), |r| {
            self.field.gradient_batch(&xs[r.clone()], &ys[r.clone()], &zs[r.clone()], step, &mut out[r])
        });
    }

    fn classify(&self, lo: [f32; 3], hi: [f32; 3], iso: f32) -> Region {
        // Once cancelled, the remaining blocks are skipped: the mesh is thrown away anyway.
        if self.cancel.load(Ordering::Relaxed) {
            return Region::Outside;
        }
        self.field.classify(lo, hi, iso)
    }

    /// The inner field's specialisation, cancellable alike.
    fn specialise(&self, lo: [f32; 3], hi: [f32; 3]) -> Option<Box<dyn Field + Send + '_>> {
        let field = self.field.specialise(lo, hi)?;
        Some(Box::new(Cancellable { field, cancel: self.cancel }))
    }

    fn has_color(&self) -> bool {
        self.field.has_color()
    }

    fn color_batch(&self, xs: &[f32], ys: &[f32], zs: &[f32], out: &mut [[f32; 3]]) {
        self.pieces(out.len(), |r| self.field.color_batch(&xs[r.clone()], &ys[r.clone()], &zs[r.clone()], &mut out[r]));
    }
}
