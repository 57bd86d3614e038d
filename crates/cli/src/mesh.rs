//! `wrmr mesh`: polygonises a model by marching cubes or dual contouring and writes the mesh
//! in a format chosen by the output's extension, with a progress bar on a terminal and a
//! summary (text or JSON).

use std::io::IsTerminal;
use std::path::PathBuf;
use std::process::ExitCode;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

use clap::{Args, ValueEnum};
use indicatif::{ProgressBar, ProgressStyle};
use mesh::field::ModelField;
use mesh::io::Format;
use mesh::mc::{polygonise, McOptions, Method, Progress};
use serde_json::json;

/// The meshing methods by their command-line names.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum MethodArg {
    /// Marching cubes: vertices on the grid's edges, smooth surfaces.
    Mc,
    /// Dual contouring: vertices inside the cells, sharp edges and corners kept.
    Dc,
}

impl MethodArg {
    pub fn method(self) -> Method {
        match self {
            MethodArg::Mc => Method::Mc,
            MethodArg::Dc => Method::Dc,
        }
    }

    pub fn name(self) -> &'static str {
        match self {
            MethodArg::Mc => "mc",
            MethodArg::Dc => "dc",
        }
    }
}

#[derive(Args)]
pub struct MeshArgs {
    file: PathBuf,
    /// Cells along the longest side of the box.
    #[arg(short = 'r', long = "resolution", default_value_t = 64)]
    resolution: usize,
    /// The box: XMIN,YMIN,ZMIN,XMAX,YMAX,ZMAX, or X,Y,Z for -X..X and so on, or V for -V..V
    /// on every axis (default -10..10, HyperFun's box).
    #[arg(short = 'b', long = "bounds", allow_hyphen_values = true)]
    bounds: Option<String>,
    /// The parameters a[1], a[2], ... (default: the `@param` defaults of the model, else 0).
    #[arg(short = 'a', value_name = "A1,A2,...", allow_hyphen_values = true)]
    params: Option<String>,
    /// The object to mesh (default: `my_model`, else the first object).
    #[arg(long)]
    object: Option<String>,
    /// The method: marching cubes or dual contouring.
    #[arg(long, value_enum, default_value = "mc")]
    method: MethodArg,
    /// The iso-value: the surface is f = ISO.
    #[arg(long, default_value_t = 0.0, allow_hyphen_values = true)]
    iso: f32,
    /// The output file: .obj, .x3d, .stl, .ply or .glb.
    #[arg(short = 'o', long = "output")]
    output: PathBuf,
    /// Print one JSON object with vertices, triangles, seconds and bytes.
    #[arg(long)]
    json: bool,
}

/// The box as hfp reads `-b`: one value, three or six.
pub fn parse_bounds(text: &str) -> Result<([f64; 3], [f64; 3]), String> {
    let v = crate::numbers(text, "-b")?;
    let (lo, hi) = match v.as_slice() {
        [r] => ([-r.abs(); 3], [r.abs(); 3]),
        [x, y, z] => ([-x.abs(), -y.abs(), -z.abs()], [x.abs(), y.abs(), z.abs()]),
        [a, b, c, d, e, f] => ([*a, *b, *c], [*d, *e, *f]),
        _ => return Err(format!("-b {text}: give 1, 3 or 6 numbers")),
    };
    if (0..3).any(|i| lo[i].partial_cmp(&hi[i]) != Some(std::cmp::Ordering::Less)) {
        return Err(format!("-b {text}: every minimum must be below its maximum"));
    }
    Ok((lo, hi))
}

pub fn run(args: &MeshArgs) -> Result<ExitCode, String> {
    let extension = args.output.extension().and_then(|e| e.to_str()).unwrap_or("");
    let format = Format::from_extension(extension)
        .ok_or_else(|| format!("{}: the extension must be obj, x3d, stl, ply or glb", args.output.display()))?;
    let (lo, hi) = match &args.bounds {
        Some(text) => parse_bounds(text)?,
        None => (render::DEFAULT_BOUNDS[0], render::DEFAULT_BOUNDS[1]),
    };
    let loaded = crate::load_model(&args.file, args.object.as_deref(), args.params.as_deref())?;
    let Some((model, params)) = loaded else { return Ok(ExitCode::FAILURE) };
    if model.x_dim != 3 {
        return Err(format!(
            "{}: only models of x[3] can be meshed, this one has x[{}]",
            args.file.display(),
            model.x_dim
        ));
    }
    let params: Vec<f32> = params.iter().map(|&v| v as f32).collect();
    let field = ModelField::new(&model, &params);
    let progress = Arc::new(Progress::default());
    let options = McOptions {
        iso: args.iso,
        method: args.method.method(),
        progress: Some(progress.clone()),
        ..McOptions::new(lo, hi, args.resolution)
    };
    let name =
        args.file.file_name().map_or_else(|| args.file.display().to_string(), |n| n.to_string_lossy().into_owned());
    let message = format!("{name}, {} cells, {}", args.resolution, args.method.name());
    let started = Instant::now();
    let result = with_progress_bar(&progress, message, || polygonise(&field, &options, &frep::Cancel::never()));
    let seconds = started.elapsed().as_secs_f64();
    let mesh = result.map_err(|e| format!("{}: {e}", args.file.display()))?;

    let file =
        std::fs::File::create(&args.output).map_err(|e| format!("cannot create {}: {e}", args.output.display()))?;
    let bytes =
        mesh::io::write(&mesh, format, file).map_err(|e| format!("cannot write {}: {e}", args.output.display()))?;
    if args.json {
        let summary = json!({
            "vertices": mesh.vertex_count(),
            "triangles": mesh.triangle_count(),
            "seconds": seconds,
            "bytes": bytes,
            "output": args.output.display().to_string(),
        });
        println!("{summary}");
    } else {
        println!(
            "{} vertices, {} triangles in {seconds:.3} s; {bytes} bytes written to {}",
            mesh.vertex_count(),
            mesh.triangle_count(),
            args.output.display()
        );
    }
    Ok(ExitCode::SUCCESS)
}

/// Runs `work`, showing `progress` as a bar with the fraction, elapsed time and ETA while it
/// runs when stderr is a terminal, and nothing otherwise.
fn with_progress_bar<T>(progress: &Progress, message: String, work: impl FnOnce() -> T) -> T {
    if !std::io::stderr().is_terminal() {
        return work();
    }
    let style = ProgressStyle::with_template("{msg} [{wide_bar}] {percent:>3}% {elapsed}, ETA {eta}")
        .unwrap_or_else(|_| ProgressStyle::default_bar())
        .progress_chars("=> ");
    let bar = ProgressBar::new(1).with_style(style).with_message(message);
    let done = AtomicBool::new(false);
    let result = std::thread::scope(|s| {
        let drawer = s.spawn(|| {
            // The mesher counts; the bar follows, ten times a second.
            while !done.load(Ordering::Acquire) {
                bar.set_length(progress.total().max(1) as u64);
                bar.set_position(progress.done() as u64);
                std::thread::park_timeout(Duration::from_millis(100));
            }
        });
        let result = work();
        done.store(true, Ordering::Release);
        drawer.thread().unpark();
        result
    });
    bar.finish_and_clear();
    result
}
