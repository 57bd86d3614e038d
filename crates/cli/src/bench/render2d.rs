//! `wrmr bench render2d`: the Prospero task timed. Renders a model's 2-D sign image over
//! [-1, 1]^2 (interval pruning, or every pixel with `--brute-force`) several times after a
//! warm-up and reports the median and fastest run, the inside pixel count, and what one
//! interval evaluation and one simplification of the whole tape cost per top-level tile.

use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Instant;

use frep::interval::{Interval, IntervalEval};
use frep::render2d::{self, Inside, INSIDE};
use frep::tape::Tape;
use serde_json::json;

#[derive(clap::Args)]
pub struct Render2dArgs {
    /// A Fidget `.vm` file (inside where f < 0); HyperFun `.hf` models (inside where f >= 0)
    /// once the compiler is in.
    file: PathBuf,
    /// Pixels per side.
    #[arg(long, default_value_t = 1024)]
    size: usize,
    /// Threads to render on [default: all cores].
    #[arg(long)]
    threads: Option<usize>,
    /// Timed runs, after one warm-up.
    #[arg(long, default_value_t = 10)]
    runs: usize,
    /// Evaluate every pixel with the whole tape, without pruning.
    #[arg(long)]
    brute_force: bool,
    /// Write the image as a binary PGM (P5), 255 inside and 0 outside.
    #[arg(short, long, value_name = "OUT.pgm")]
    output: Option<PathBuf>,
    /// Print one JSON object.
    #[arg(long)]
    json: bool,
}

/// The tape of a model file and which sign is inside.
fn load(path: &PathBuf) -> Result<(Tape, Inside), String> {
    if path.extension().is_some_and(|e| e == "hf") {
        return Err(format!("{}: HyperFun models cannot be rendered yet (the compiler to tapes is not built); use a .vm file", path.display()));
    }
    let text = std::fs::read_to_string(path).map_err(|e| format!("cannot read {}: {e}", path.display()))?;
    let model = frep::vm::parse(&text).map_err(|e| format!("{}: {e}", path.display()))?;
    if model.is_3d {
        return Err(format!("{}: the model reads z; render2d draws 2-D models (z is taken as 0)", path.display()));
    }
    Ok((Tape::new(&model.ctx, &[model.root]), Inside::Negative))
}

/// The mean time of one interval evaluation and one simplification of the whole tape over a
/// top-level tile, in microseconds.
fn root_costs(tape: &Tape, size: usize) -> (f64, f64) {
    let coords = render2d::coordinates(size);
    let tile = render2d::TOP_TILE;
    let mut eval = IntervalEval::new(tape);
    let mut simplified = IntervalEval::new(tape);
    let (mut interval, mut simplify, mut tiles) = (0.0, 0.0, 0);
    for y in (0..size).step_by(tile) {
        for x in (0..size).step_by(tile) {
            let (x1, y1) = ((x + tile).min(size) - 1, (y + tile).min(size) - 1);
            let area = [Interval::new(coords[x], coords[x1]), Interval::new(-coords[y], -coords[y1])];
            let start = Instant::now();
            eval.eval(&area, &[]);
            interval += start.elapsed().as_secs_f64();
            let start = Instant::now();
            eval.simplify_into(0, &mut simplified);
            simplify += start.elapsed().as_secs_f64();
            tiles += 1;
        }
    }
    let per_tile = |total: f64| total * 1e6 / tiles.max(1) as f64;
    (per_tile(interval), per_tile(simplify))
}

fn write_pgm(path: &PathBuf, size: usize, pixels: &[u8]) -> Result<(), String> {
    let mut bytes = format!("P5\n{size} {size}\n255\n").into_bytes();
    bytes.extend_from_slice(pixels);
    std::fs::write(path, bytes).map_err(|e| format!("cannot write {}: {e}", path.display()))
}

pub fn run(args: &Render2dArgs) -> Result<ExitCode, String> {
    let threads = args.threads.unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()));
    if threads == 0 || args.runs == 0 || args.size == 0 {
        return Err("--size, --threads and --runs must be at least 1".into());
    }
    let (tape, inside) = load(&args.file)?;
    let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().map_err(|e| e.to_string())?;
    let render = || {
        if args.brute_force {
            render2d::render_brute_force(&tape, args.size, inside, &pool)
        } else {
            render2d::render(&tape, args.size, inside, &pool)
        }
    };
    let image = render(); // warm-up
    let mut ms: Vec<f64> = (0..args.runs)
        .map(|_| {
            let start = Instant::now();
            std::hint::black_box(render());
            start.elapsed().as_secs_f64() * 1e3
        })
        .collect();
    ms.sort_by(f64::total_cmp);
    let (median, min) = (ms[ms.len() / 2], ms[0]);
    let inside_pixels = image.iter().filter(|&&p| p == INSIDE).count();
    let (interval_us, simplify_us) = root_costs(&tape, args.size);
    if let Some(path) = &args.output {
        write_pgm(path, args.size, &image)?;
    }
    let method = if args.brute_force { "brute force" } else { "pruned" };
    if args.json {
        let report = json!({
            "file": args.file.display().to_string(),
            "method": method,
            "size": args.size,
            "threads": threads,
            "runs": args.runs,
            "median_ms": median,
            "min_ms": min,
            "inside_pixels": inside_pixels,
            "tape_instructions": tape.len(),
            "root_interval_us": interval_us,
            "root_simplify_us": simplify_us,
        });
        println!("{report}");
    } else {
        println!(
            "{method}: {size} x {size}, {threads} thread(s): median {median:.2} ms, min {min:.2} ms (of {runs}); {inside_pixels} pixels inside",
            size = args.size,
            runs = args.runs,
        );
        println!(
            "whole tape ({} instructions) per {tile} x {tile} tile: interval evaluation {interval_us:.1} us, simplification {simplify_us:.1} us",
            tape.len(),
            tile = render2d::TOP_TILE,
        );
    }
    Ok(ExitCode::SUCCESS)
}
