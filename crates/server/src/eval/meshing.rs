//! Meshes of models: the box a request asks for (and the cells along its longest side) and the
//! polygonisation of a prepared model over it by `mesh::mc`, until the job's token stops it.

use std::ops::Range;

use frep::Cancel;
use mesh::field::{Field, ModelField, Region};
use mesh::mc::{marching_cubes, McOptions};
use mesh::Mesh;

use crate::eval::error::EvalError;
use crate::eval::model::Prepared;

/// Cells along the box's longest side.
pub(crate) const RESOLUTIONS: std::ops::RangeInclusive<usize> = 4..=512;
/// The box of every example model (render's), as `[xmin, ymin, zmin, xmax, ymax, zmax]`.
pub(crate) const DEFAULT_BOUNDS: [f64; 6] = {
    let [lo, hi] = render::DEFAULT_BOUNDS;
    [lo[0], lo[1], lo[2], hi[0], hi[1], hi[2]]
};

/// A validated box and resolution to mesh over.
#[derive(Clone, Debug)]
pub(crate) struct MeshBox {
    pub(crate) lo: [f64; 3],
    pub(crate) hi: [f64; 3],
    pub(crate) resolution: usize,
}

impl MeshBox {
    /// The box `[xmin, ymin, zmin, xmax, ymax, zmax]` (by default [`DEFAULT_BOUNDS`]) with
    /// `resolution` cells along its longest side; invalid when either is out of range.
    pub(crate) fn new(resolution: usize, bounds: Option<[f64; 6]>) -> Result<MeshBox, EvalError> {
        if !RESOLUTIONS.contains(&resolution) {
            return Err(EvalError::Invalid(format!(
                "the resolution must be {} to {} cells along the longest side, not {}",
                RESOLUTIONS.start(),
                RESOLUTIONS.end(),
                resolution
            )));
        }
        let b = bounds.unwrap_or(DEFAULT_BOUNDS);
        if !b.iter().all(|v| v.is_finite()) || (0..3).any(|k| b[k] >= b[k + 3]) {
            return Err(EvalError::Invalid(
                "the bounds must be finite, [xmin, ymin, zmin, xmax, ymax, zmax] with each min below its max".into(),
            ));
        }
        Ok(MeshBox { lo: [b[0], b[1], b[2]], hi: [b[3], b[4], b[5]], resolution })
    }
}

/// The surface `f = 0` of the model over the box, with normals and, where the model has
/// RGB attributes, colours; cancelled once the token stops, invalid past `max_triangles`.
pub(crate) fn polygonise(
    prepared: &Prepared,
    over: &MeshBox,
    cancel: &Cancel,
    max_triangles: usize,
) -> Result<Mesh, EvalError> {
    let field = PolledField { field: ModelField::new(&prepared.model, &[]), cancel };
    let options = McOptions { max_triangles, ..McOptions::new(over.lo, over.hi, over.resolution) };
    // A pool of its own per mesh: in a shared one, a small mesh would queue behind the long
    // tasks of a big one, and a cancelled mesh wait to be told.
    let threads = std::thread::available_parallelism().map_or(2, |n| n.get());
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .thread_name(|i| format!("wrmr-mesh-{i}"))
        .build()
        .map_err(EvalError::internal)?;
    pool.install(|| marching_cubes(&field, &options, cancel)).map_err(|e| match e {
        mesh::Error::Cancelled => EvalError::Cancelled,
        other => EvalError::Invalid(other.to_string()),
    })
}

/// A field that stops evaluating once `cancel` stops, looking at it every [`PIECE`] points:
/// the mesher looks only between slabs, and one slab of a heavy model can take far longer
/// than the time limit. What is left unevaluated reads NaN (outside), and the mesher then
/// reports the cancellation.
struct PolledField<'a, F> {
    field: F,
    cancel: &'a Cancel,
}

/// Points evaluated between two looks at the token.
const PIECE: usize = 512;

impl<F> PolledField<'_, F> {
    /// Runs `work` on consecutive ranges of `0..len` until cancelled.
    fn pieces(&self, len: usize, mut work: impl FnMut(Range<usize>)) {
        for start in (0..len).step_by(PIECE) {
            if self.cancel.is_cancelled() {
                return;
            }
            work(start..len.min(start + PIECE));
        }
    }
}

impl<F: Field> Field for PolledField<'_, F> {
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
        if self.cancel.is_cancelled() {
            return Region::Outside;
        }
        self.field.classify(lo, hi, iso)
    }

    /// The inner field's specialisation, cancellable alike.
    fn specialise(&self, lo: [f32; 3], hi: [f32; 3]) -> Option<Box<dyn Field + Send + '_>> {
        let field = self.field.specialise(lo, hi)?;
        Some(Box::new(PolledField { field, cancel: self.cancel }))
    }

    fn has_color(&self) -> bool {
        self.field.has_color()
    }

    fn color_batch(&self, xs: &[f32], ys: &[f32], zs: &[f32], out: &mut [[f32; 3]]) {
        self.pieces(out.len(), |r| self.field.color_batch(&xs[r.clone()], &ys[r.clone()], &zs[r.clone()], &mut out[r]));
    }
}
