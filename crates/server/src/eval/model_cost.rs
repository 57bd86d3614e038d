//! What a model costs to deliver, for the adaptive engine (`adapt::ModelCost`): its tapes,
//! the size of its JavaScript module and GLSL shader (crates/codegen, compact, counted
//! without writing the text), and the mesh the viewer would show, measured by meshing it
//! coarsely here and scaling up, with the time that took as this server's own throughput. It runs on the evaluation pool, until the job's
//! token stops it, like every other evaluation.

use std::time::Instant;

use adapt::ModelCost;
use codegen::{glsl, js, lipschitz, Options};
use frep::shape::Shape;
use frep::Cancel;

use crate::eval::error::EvalError;
use crate::eval::meshing::{polygonise, MeshBox, DEFAULT_BOUNDS};
use crate::eval::model::{ModelRequest, Prepared};
use crate::wire::{encode_mesh, MESH_HEADER_BYTES};

/// The mesh the viewer shows first when it rests.
const SHOWN_RESOLUTION: usize = adapt::cost::SHOWN_MESH_RESOLUTION;
/// The resolution measured here; triangles and time grow with the surface, the square of the
/// resolution (the mesher skips empty and full blocks by interval arithmetic).
const MEASURED_RESOLUTION: usize = 32;
/// Evaluations of f per pixel of a server-rendered picture: the ray's samples up to the
/// surface and its refinement there.
const RENDER_EVALUATIONS_PER_PIXEL: f64 = 48.0;
/// Points timed for the evaluation throughput, in pieces, stopping early past the time.
const TIMED_POINTS: usize = 8192;
const TIMED_PIECE: usize = 512;
const TIMING_MS: f64 = 50.0;

/// The cost of the request's model, `prepared` with its parameters.
pub(crate) fn measure(
    req: &ModelRequest,
    prepared: &Prepared,
    cancel: &Cancel,
    max_triangles: usize,
) -> Result<ModelCost, EvalError> {
    let model = &prepared.model;
    let options = Options { compact: true, ..Options::default() };
    let js_bytes = js::byte_length(model, &options).ok().map(|bytes| bytes as u64);
    cancel.check()?;
    let (specs, _) = hyperfun::params::parse(req.source());
    let shader_bytes = shader_bytes(model, &options, glsl::Scene { bbox: DEFAULT_BOUNDS, params: specs });
    cancel.check()?;

    let [lo, hi] = [
        [DEFAULT_BOUNDS[0], DEFAULT_BOUNDS[1], DEFAULT_BOUNDS[2]],
        [DEFAULT_BOUNDS[3], DEFAULT_BOUNDS[4], DEFAULT_BOUNDS[5]],
    ];
    let over = MeshBox { lo, hi, resolution: MEASURED_RESOLUTION };
    let started = Instant::now();
    let coarse = polygonise(prepared, &over, cancel, max_triangles)?;
    let coarse_ms = started.elapsed().as_secs_f64() * 1e3;
    let area = (SHOWN_RESOLUTION as f64 / MEASURED_RESOLUTION as f64).powi(2);
    let payload = (encode_mesh(&coarse).len() - MESH_HEADER_BYTES) as f64;

    let cores = std::thread::available_parallelism().map_or(2, |n| n.get()) as f64;
    let point_ms = point_ms(prepared, cancel)?;
    Ok(ModelCost {
        tape_ops: prepared.tape.len(),
        shape_ops: model.shape_tape().len(),
        attributes: model.s_dim,
        mesh_resolution: SHOWN_RESOLUTION,
        mesh_triangles: (coarse.triangle_count() as f64 * area).round() as u64,
        mesh_bytes: MESH_HEADER_BYTES as u64 + (payload * area).round() as u64,
        js_bytes,
        shader_bytes,
        server_mesh_ms: coarse_ms * area,
        server_render_ms_per_mpx: point_ms * RENDER_EVALUATIONS_PER_PIXEL * 1e6 / cores,
    })
}

/// A step bound as long as the bundled examples' typical ones once printed.
const TYPICAL_BOUND: f64 = 12.345678;

/// The size of the model's shader. Its table of step bounds is written with a typical bound in
/// every cell: the real ones sample the model's gradient at 36,000 points per parameter setting,
/// which for a heavy model takes longer than a cost measurement may, and without a way to stop
/// it; the size differs by the bounds' digits only, within 4 % on the bundled examples.
fn shader_bytes(model: &frep::model::Model, options: &Options, scene: glsl::Scene) -> Option<u64> {
    let cells = lipschitz::CELLS.pow(3);
    let typical = lipschitz::Estimate {
        cells: vec![TYPICAL_BOUND; cells],
        bound: TYPICAL_BOUND,
        largest_gradient: 0.0,
        largest_difference: 0.0,
        settings: 1,
        samples: 0,
    };
    glsl::shader_byte_length(model, options, &scene, &typical).ok().map(|bytes| bytes as u64)
}

/// Milliseconds per evaluation of f on one core, timed over points spread through the box.
fn point_ms(prepared: &Prepared, cancel: &Cancel) -> Result<f64, EvalError> {
    let shape = Shape::new(prepared.model.shape_tape());
    let coordinate = |axis: usize, i: usize| {
        // A low-discrepancy walk, so the points sample the whole box and not one line of it.
        let t = ((i as f64 + 0.5) * [0.618_034, 0.754_878, 0.569_840][axis]).fract();
        (DEFAULT_BOUNDS[axis] + t * (DEFAULT_BOUNDS[axis + 3] - DEFAULT_BOUNDS[axis])) as f32
    };
    let columns: Vec<Vec<f32>> = (0..3).map(|axis| (0..TIMED_PIECE).map(|i| coordinate(axis, i)).collect()).collect();
    let vars: Vec<&[f32]> = columns.iter().map(Vec::as_slice).collect();
    let mut out = vec![0f32; TIMED_PIECE];
    let started = Instant::now();
    let mut points = 0;
    while points < TIMED_POINTS && (points == 0 || started.elapsed().as_secs_f64() * 1e3 < TIMING_MS) {
        cancel.check()?;
        shape.values(&vars, &mut out);
        points += TIMED_PIECE;
    }
    Ok(started.elapsed().as_secs_f64() * 1e3 / points as f64)
}
