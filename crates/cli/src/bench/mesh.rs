//! `wrmr bench mesh`: meshing times of models by marching cubes and dual contouring at several
//! resolutions and thread counts, each beside a dense pass at the same resolution (every
//! sample evaluated, no interval pruning), as the median of a few runs; as text, JSON lines or
//! a markdown table.

use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Instant;

use frep::ir::UnaryOp;
use frep::model::Model;
use mesh::field::{Field, ModelField};
use mesh::mc::{polygonise, McOptions};
use serde_json::json;

#[derive(clap::Args)]
pub struct MeshArgs {
    /// HyperFun `.hf` models (box -10..10) or 3-D Fidget `.vm` files (box -1..1).
    #[arg(required = true)]
    files: Vec<PathBuf>,
    /// Resolutions: cells along the box's longest side.
    #[arg(long, value_delimiter = ',', default_value = "64,128,256,512")]
    sizes: Vec<usize>,
    /// Thread counts.
    #[arg(long, value_delimiter = ',', default_value = "1,2")]
    threads: Vec<usize>,
    /// Timed runs per figure; the median is reported (and the least, as text or JSON).
    #[arg(long, default_value_t = 3)]
    runs: usize,
    /// Methods: mc (marching cubes), dc (dual contouring).
    #[arg(long, value_enum, value_delimiter = ',', default_value = "mc,dc")]
    methods: Vec<crate::mesh::MethodArg>,
    /// Print one JSON object per measurement, a line each.
    #[arg(long, conflicts_with = "markdown")]
    json: bool,
    /// Print a markdown table: a row per model, resolution and thread count, the methods'
    /// figures side by side.
    #[arg(long)]
    markdown: bool,
}

/// A field with its interval bounds hidden, so marching cubes samples every grid point.
struct Dense<'a>(&'a dyn Field);

impl Field for Dense<'_> {
    fn eval_batch(&self, xs: &[f32], ys: &[f32], zs: &[f32], out: &mut [f32]) {
        self.0.eval_batch(xs, ys, zs, out)
    }

    fn gradient_batch(&self, xs: &[f32], ys: &[f32], zs: &[f32], step: f32, out: &mut [[f32; 3]]) {
        self.0.gradient_batch(xs, ys, zs, step, out)
    }

    fn has_color(&self) -> bool {
        self.0.has_color()
    }

    fn color_batch(&self, xs: &[f32], ys: &[f32], zs: &[f32], out: &mut [[f32; 3]]) {
        self.0.color_batch(xs, ys, zs, out)
    }
}

/// The model of a file with its parameters and box. A `.vm` model is inside where it is
/// negative (Fidget's convention), so it is negated into HyperFun's.
fn load(path: &PathBuf) -> Result<(Model, Vec<f32>, f64), String> {
    if path.extension().is_some_and(|e| e == "vm") {
        let text = std::fs::read_to_string(path).map_err(|e| format!("cannot read {}: {e}", path.display()))?;
        let mut vm = frep::vm::parse(&text).map_err(|e| format!("{}: {e}", path.display()))?;
        let f = vm.ctx.unary(UnaryOp::Neg, vm.root);
        let no_fault = vm.ctx.constant(0.0);
        let model = Model { ctx: vm.ctx, outputs: vec![f, no_fault], x_dim: 3, a_dim: 0, s_dim: 0 };
        return Ok((model, Vec::new(), 1.0));
    }
    let (model, params) =
        crate::load_model(path, None, None)?.ok_or_else(|| format!("{} does not compile", path.display()))?;
    Ok((model, params.iter().map(|&v| v as f32).collect(), 10.0))
}

/// The median and the least time of `runs` calls of `once`, in ms, and its triangles.
fn median_ms(runs: usize, mut once: impl FnMut() -> Result<usize, String>) -> Result<(f64, f64, usize), String> {
    let mut times = Vec::with_capacity(runs);
    let mut triangles = 0;
    for _ in 0..runs.max(1) {
        let started = Instant::now();
        triangles = once()?;
        times.push(started.elapsed().as_secs_f64() * 1000.0);
    }
    times.sort_by(f64::total_cmp);
    Ok((times[times.len() / 2], times[0], triangles))
}

pub fn run(args: &MeshArgs) -> Result<ExitCode, String> {
    if args.markdown {
        let mut header = String::from("| model | cells | threads |");
        let mut rule = String::from("|---|---:|---:|");
        for m in &args.methods {
            let m = m.name();
            header += &format!(" {m} ms | {m} dense ms | {m} triangles |");
            rule += "---:|---:|---:|";
        }
        println!("{header}\n{rule}");
    }
    for path in &args.files {
        let (model, params, half) = load(path)?;
        let field = ModelField::new(&model, &params);
        let name = path.file_name().map_or_else(|| path.display().to_string(), |n| n.to_string_lossy().into_owned());
        for &size in &args.sizes {
            for &threads in &args.threads {
                let pool =
                    rayon::ThreadPoolBuilder::new().num_threads(threads.max(1)).build().map_err(|e| e.to_string())?;
                let mut row = format!("| {name} | {size} | {threads} |");
                for &method in &args.methods {
                    let options = McOptions { method: method.method(), ..McOptions::new([-half; 3], [half; 3], size) };
                    let mesh_with = |f: &dyn Field| {
                        pool.install(|| polygonise(f, &options, &frep::Cancel::never()))
                            .map(|m| m.triangle_count())
                            .map_err(|e| format!("{}: {e}", path.display()))
                    };
                    let (ms, min_ms, triangles) = median_ms(args.runs, || mesh_with(&field))?;
                    let (dense_ms, dense_min_ms, _) = median_ms(args.runs, || mesh_with(&Dense(&field)))?;
                    let method = method.name();
                    if args.markdown {
                        row += &format!(" {ms:.1} | {dense_ms:.1} | {triangles} |");
                    } else if args.json {
                        let line = json!({
                            "file": path.display().to_string(), "size": size, "threads": threads, "method": method,
                            "ms": ms, "dense_ms": dense_ms, "min_ms": min_ms, "dense_min_ms": dense_min_ms,
                            "triangles": triangles,
                        });
                        println!("{line}");
                    } else {
                        println!(
                            "{} at {size}, {threads} thread{}, {method}: {ms:.1} ms (min {min_ms:.1}), {triangles} triangles \
                             (dense {dense_ms:.1} ms, min {dense_min_ms:.1})",
                            path.display(),
                            if threads == 1 { "" } else { "s" }
                        );
                    }
                }
                if args.markdown {
                    println!("{row}");
                }
            }
        }
    }
    Ok(ExitCode::SUCCESS)
}
