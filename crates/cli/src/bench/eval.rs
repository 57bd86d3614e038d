//! `wrmr bench eval`: brute-force batch throughput of a model over a regular grid (every
//! point evaluated, no pruning), as the median of a few runs, in clause evaluations per second
//! (the model's clauses times the points, per second).

use std::process::ExitCode;
use std::time::Instant;

use frep::eval::{BatchEval, BulkEvaluator};
use serde_json::json;

use super::subject::{Defaults, SubjectArgs};

#[derive(clap::Args)]
pub struct EvalArgs {
    #[command(flatten)]
    subject: SubjectArgs,
    /// Points per axis: an N x N x N grid (N x N for 2-D `.vm` files) [default: 1024 for 2-D,
    /// 128 for 3-D].
    #[arg(long)]
    size: Option<usize>,
    /// Threads to evaluate on (each with its own evaluator).
    #[arg(long, default_value_t = 1)]
    threads: usize,
    /// Timed runs; the median is reported.
    #[arg(long, default_value_t = 5)]
    runs: usize,
    /// Print one JSON object.
    #[arg(long)]
    json: bool,
}

/// The coordinates of an N^dims grid of cell centres over the cube, one slice per axis (axis
/// 0 fastest); axes past the third are fixed at the cube's centre.
fn grid(size: usize, dims: usize, (lo, hi): (f64, f64)) -> Vec<Vec<f32>> {
    let (lo, hi) = (lo as f32, hi as f32);
    let axes = dims.min(3);
    let points = size.pow(axes as u32);
    let step = (hi - lo) / size as f32;
    (0..dims)
        .map(|axis| {
            if axis >= axes {
                return vec![(lo + hi) / 2.0; points];
            }
            let stride = size.pow(axis as u32);
            (0..points).map(|i| lo + ((i / stride % size) as f32 + 0.5) * step).collect()
        })
        .collect()
}

fn median(mut seconds: Vec<f64>) -> f64 {
    seconds.sort_by(f64::total_cmp);
    seconds[seconds.len() / 2]
}

/// One measurement.
#[derive(Debug)]
struct Report {
    size: usize,
    dims: usize,
    points: usize,
    clauses: usize,
    tape_instructions: usize,
    seconds: f64,
    /// Grid points where f >= 0, a check that the evaluation computed something.
    inside: usize,
}

impl Report {
    fn clause_evals_per_s(&self) -> f64 {
        (self.clauses * self.points) as f64 / self.seconds
    }
}

fn measure(args: &EvalArgs) -> Result<Report, String> {
    if args.threads == 0 || args.runs == 0 || args.size == Some(0) {
        return Err("--size, --threads and --runs must be at least 1".into());
    }
    let subject = args.subject.load(Defaults::Inputs)?;
    let size = args.size.unwrap_or(if subject.x_dim >= 3 { 128 } else { 1024 });
    let points = size.checked_pow(subject.x_dim.min(3) as u32).ok_or("--size is too large")?;
    let coords = grid(size, subject.x_dim, subject.bounds);
    let vars: Vec<&[f32]> = coords.iter().map(Vec::as_slice).collect();
    let mut f = vec![0.0f32; points];
    let pool = rayon::ThreadPoolBuilder::new().num_threads(args.threads).build().map_err(|e| e.to_string())?;
    let mut eval = BatchEval::new(&subject.tape);
    let mut timed = || {
        let start = Instant::now();
        if args.threads == 1 {
            eval.eval(&vars, &subject.params, &mut [&mut f]);
        } else {
            pool.install(|| eval.eval_parallel(&vars, &subject.params, &mut [&mut f]));
        }
        start.elapsed().as_secs_f64()
    };
    timed(); // warm-up: page in the grid and the output
    let seconds = median((0..args.runs).map(|_| timed()).collect());
    Ok(Report {
        size,
        dims: subject.x_dim.min(3),
        points,
        clauses: subject.clauses,
        tape_instructions: subject.tape.len(),
        seconds,
        inside: f.iter().filter(|v| **v >= 0.0).count(),
    })
}

pub fn run(args: &EvalArgs) -> Result<ExitCode, String> {
    let r = measure(args)?;
    if args.json {
        let report = json!({
            "file": args.subject.file.display().to_string(),
            "evaluator": "batch",
            "size": r.size,
            "threads": args.threads,
            "points": r.points,
            "clauses": r.clauses,
            "tape_instructions": r.tape_instructions,
            "seconds": r.seconds,
            "clause_evals_per_s": r.clause_evals_per_s(),
            "inside_points": r.inside,
        });
        println!("{report}");
    } else {
        println!(
            "batch: {} points ({}^{}), {} clauses, {} thread(s): {:.4} s (median of {}), {:.3e} clause evals/s; {} points inside",
            r.points,
            r.size,
            r.dims,
            r.clauses,
            args.threads,
            r.seconds,
            args.runs,
            r.clause_evals_per_s(),
            r.inside,
        );
    }
    Ok(ExitCode::SUCCESS)
}

#[cfg(test)]
mod tests {
    use std::path::PathBuf;

    use super::*;

    fn args(file: PathBuf, size: usize, threads: usize) -> EvalArgs {
        let subject = SubjectArgs { file, bounds: None, object: None };
        EvalArgs { subject, size: Some(size), threads, runs: 1, json: false }
    }

    #[test]
    fn the_grid_is_cell_centres_with_x_fastest() {
        let g = grid(2, 2, (-1.0, 1.0));
        assert_eq!(g, vec![vec![-0.5, 0.5, -0.5, 0.5], vec![-0.5, -0.5, 0.5, 0.5]]);
        assert_eq!(grid(2, 4, (0.0, 4.0))[3], vec![2.0; 8], "axes past z sit at the centre");
    }

    #[test]
    fn a_vm_file_is_measured_over_its_grid() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("circle.vm");
        std::fs::write(&path, "x var-x\ny var-y\nxx square x\nyy square y\nr add xx yy\none const 1\nf sub r one\n")
            .unwrap();
        for threads in [1, 2] {
            let r = measure(&args(path.clone(), 4, threads)).unwrap();
            assert_eq!((r.points, r.dims, r.clauses), (16, 2, 7));
            // Cell centres at ±0.25 and ±0.75: only the four corners lie outside the circle.
            assert_eq!(r.inside, 4);
            assert!(r.seconds > 0.0);
        }
    }

    #[test]
    fn bad_arguments_are_errors() {
        assert!(measure(&args("/nonexistent.vm".into(), 4, 1)).unwrap_err().contains("cannot read"));
        assert!(measure(&args("x.vm".into(), 0, 1)).is_err());
    }
}
