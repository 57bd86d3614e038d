//! `wrmr bench render2d`: the Prospero task timed. Renders a model's 2-D sign image over
//! [-1, 1]^2 (interval pruning, or every pixel with `--brute-force`) several times after a
//! warm-up and reports the median and fastest run, the inside pixel count, and what one
//! interval evaluation and one simplification of the whole tape cost per top-level tile
//! (evaluated four tiles at a time, as the renderer does).

use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Instant;

use frep::eval::{IntervalEval, IntervalEvaluator};
use frep::interval::{Interval, LANES};
use frep::shape::Shape;
use render::sign_image::{self, Inside, PixelGrid, INSIDE};
use serde_json::json;

use super::subject::{Defaults, Subject, SubjectArgs};

#[derive(clap::Args)]
pub struct Render2dArgs {
    /// The model (a `.hf` model in the plane z = 0, with its default parameters compiled in)
    /// and the square drawn.
    #[command(flatten)]
    subject: SubjectArgs,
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

/// The mean time of interval evaluation and of simplification of the whole tape per
/// top-level tile, in microseconds, the tiles taken [`LANES`] at a time as the renderer takes
/// them.
fn root_costs(shape: &Shape, grid: &PixelGrid) -> (f64, f64) {
    let (size, columns, rows) = (grid.size, grid.columns(), grid.rows());
    let tile = sign_image::TOP_TILE;
    let boxes: Vec<[Interval; 2]> = (0..size)
        .step_by(tile)
        .flat_map(|y| (0..size).step_by(tile).map(move |x| (x, y)))
        .map(|(x, y)| {
            let (x1, y1) = ((x + tile).min(size) - 1, (y + tile).min(size) - 1);
            [Interval::new(columns[x], columns[x1]), Interval::new(rows[y], rows[y1])]
        })
        .collect();
    let mut eval = shape.interval();
    let mut simplified: [IntervalEval; LANES] = Default::default();
    let (mut interval, mut simplify) = (0.0, 0.0);
    // The first pass sizes the buffers; the second is timed.
    for timed in [false, true] {
        for group in boxes.chunks(LANES) {
            let views: Vec<&[Interval]> = group.iter().map(|b| b.as_slice()).collect();
            let start = Instant::now();
            eval.eval_lanes(&views, &[]);
            let evaluated = start.elapsed().as_secs_f64();
            let mut targets: Vec<(usize, &mut IntervalEval)> =
                simplified.iter_mut().enumerate().take(group.len()).collect();
            let start = Instant::now();
            eval.simplify_lanes(&mut targets);
            if timed {
                interval += evaluated;
                simplify += start.elapsed().as_secs_f64();
            }
        }
    }
    let per_tile = |total: f64| total * 1e6 / boxes.len().max(1) as f64;
    (per_tile(interval), per_tile(simplify))
}

fn write_pgm(path: &PathBuf, size: usize, pixels: &[u8]) -> Result<(), String> {
    let mut bytes = format!("P5\n{size} {size}\n255\n").into_bytes();
    bytes.extend_from_slice(pixels);
    std::fs::write(path, bytes).map_err(|e| format!("cannot write {}: {e}", path.display()))
}

/// The figures of a measurement, as `--json` prints them.
fn measure(args: &Render2dArgs) -> Result<serde_json::Value, String> {
    let threads = args.threads.unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()));
    if threads == 0 || args.runs == 0 || args.size == 0 {
        return Err("--size, --threads and --runs must be at least 1".into());
    }
    let Subject { tape, inside, bounds: (lo, hi), x_dim, .. } = args.subject.load(Defaults::CompiledIn)?;
    let shape = Shape::new(tape);
    // A `.vm` file has no plane to draw in; HyperFun models are drawn at z = 0.
    if matches!(inside, Inside::Negative) && x_dim > 2 {
        return Err(format!("{}: the model reads z; render2d draws 2-D models", args.subject.file.display()));
    }
    let grid = PixelGrid { size: args.size, lo, hi };
    let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().map_err(|e| e.to_string())?;
    let render = || {
        if args.brute_force {
            sign_image::render_brute_force(&shape, &grid, inside, &pool)
        } else {
            sign_image::render(&shape, &grid, inside, &pool)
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
    let (interval_us, simplify_us) = root_costs(&shape, &grid);
    if let Some(path) = &args.output {
        write_pgm(path, args.size, &image)?;
    }
    Ok(json!({
        "file": args.subject.file.display().to_string(),
        "method": if args.brute_force { "brute force" } else { "pruned" },
        "size": args.size,
        "bounds": [lo, hi],
        "threads": threads,
        "runs": args.runs,
        "median_ms": ms[ms.len() / 2],
        "min_ms": ms[0],
        "inside_pixels": image.iter().filter(|&&p| p == INSIDE).count(),
        "tape_instructions": shape.tape().len(),
        "root_interval_us": interval_us,
        "root_simplify_us": simplify_us,
    }))
}

pub fn run(args: &Render2dArgs) -> Result<ExitCode, String> {
    let report = measure(args)?;
    if args.json {
        println!("{report}");
    } else {
        let number = |key: &str| report[key].as_f64().unwrap_or(f64::NAN);
        println!(
            "{}: {size} x {size}, {} thread(s): median {:.2} ms, min {:.2} ms (of {}); {} pixels inside",
            report["method"].as_str().unwrap_or_default(),
            report["threads"],
            number("median_ms"),
            number("min_ms"),
            report["runs"],
            report["inside_pixels"],
            size = args.size,
        );
        println!(
            "whole tape ({} instructions) per {tile} x {tile} tile: interval evaluation {:.1} us, simplification {:.1} us",
            report["tape_instructions"],
            number("root_interval_us"),
            number("root_simplify_us"),
            tile = sign_image::TOP_TILE,
        );
    }
    Ok(ExitCode::SUCCESS)
}

#[cfg(test)]
mod tests {
    use super::*;
    use clap::Parser;

    #[derive(Parser)]
    struct Command {
        #[command(flatten)]
        args: Render2dArgs,
    }

    fn args(words: &[&str]) -> Render2dArgs {
        Command::try_parse_from(std::iter::once("render2d").chain(words.iter().copied())).unwrap().args
    }

    fn write(dir: &tempfile::TempDir, name: &str, text: &str) -> String {
        let path = dir.path().join(name);
        std::fs::write(&path, text).unwrap();
        path.display().to_string()
    }

    /// x^2 + y^2 - 0.25 (.vm, inside where negative) and 0.25 - x^2 - y^2 (HyperFun, inside
    /// where non-negative): the same disc of radius 0.5.
    const DISC_VM: &str = "x var-x\ny var-y\nxx square x\nyy square y\nr add xx yy\nq const 0.25\nf sub r q\n";
    const DISC_HF: &str = "disc(x[3], a[1])\n{\n  disc = 0.25 - x[1]^2 - x[2]^2;\n}\n";

    #[test]
    fn writes_the_image_and_counts_what_is_inside() {
        let dir = tempfile::tempdir().unwrap();
        let (vm, hf) = (write(&dir, "disc.vm", DISC_VM), write(&dir, "disc.hf", DISC_HF));
        let out = dir.path().join("disc.pgm").display().to_string();
        let report = measure(&args(&[&vm, "--size", "64", "--runs", "2", "--threads", "2", "-o", &out])).unwrap();
        let pgm = std::fs::read(&out).unwrap();
        let header = b"P5\n64 64\n255\n";
        assert_eq!(&pgm[..header.len()], header);
        let pixels = &pgm[header.len()..];
        assert_eq!(pixels.len(), 64 * 64);
        assert!(pixels.iter().all(|&p| p == 0 || p == 255));
        let inside = pixels.iter().filter(|&&p| p == 255).count();
        assert_eq!(report["inside_pixels"], inside);
        // About pi r^2 / spacing^2 pixels, off by at most the circumference in pixels.
        let spacing = 2.0 / 63.0;
        let (area, circumference) = (std::f64::consts::PI * 0.25, std::f64::consts::PI);
        assert!((inside as f64 - area / (spacing * spacing)).abs() < circumference / spacing, "{inside}");
        assert_eq!(
            (report["size"].as_u64(), report["threads"].as_u64(), report["runs"].as_u64()),
            (Some(64), Some(2), Some(2))
        );
        assert!(report["median_ms"].as_f64().unwrap() >= report["min_ms"].as_f64().unwrap());
        // The HyperFun disc over the same square, and by brute force.
        let hf_report =
            measure(&args(&[&hf, "--size", "64", "--runs", "1", "--bounds", "-1,1", "--brute-force"])).unwrap();
        assert_eq!(hf_report["inside_pixels"], inside);
        assert_eq!(hf_report["method"], "brute force");
        // HyperFun's default square is -10..10: the disc is a few pixels.
        let wide = measure(&args(&[&hf, "--size", "64", "--runs", "1"])).unwrap();
        assert!(wide["inside_pixels"].as_u64().unwrap() < 10);
    }

    #[test]
    fn bad_arguments_are_errors() {
        let dir = tempfile::tempdir().unwrap();
        let vm = write(&dir, "disc.vm", DISC_VM);
        let z = write(&dir, "z.vm", "z var-z\n");
        for (words, expected) in [
            (vec![vm.as_str(), "--size", "0"], "at least 1"),
            (vec![vm.as_str(), "--bounds", "1,-1"], "MIN < MAX"),
            (vec![z.as_str()], "reads z"),
            (vec!["/nonexistent.vm"], "cannot read"),
        ] {
            let message = measure(&args(&words)).unwrap_err();
            assert!(message.contains(expected), "{words:?}: {message}");
        }
    }
}
