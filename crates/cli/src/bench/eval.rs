//! `wrmr bench eval`: brute-force batch throughput of a model over a regular grid (every
//! point evaluated, no pruning), as the median of a few runs, in clause evaluations per second
//! (the model's clauses times the points, per second).

use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Instant;

use frep::batch::BatchEval;
use frep::tape::Tape;
use serde_json::json;

#[derive(clap::Args)]
pub struct EvalArgs {
    /// A Fidget `.vm` file or a HyperFun `.hf` model.
    file: PathBuf,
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
    /// The cube the grid covers, as MIN,MAX on every axis [default: -1,1 for `.vm`, HyperFun's
    /// -10,10 for `.hf`].
    #[arg(long, value_name = "MIN,MAX", allow_hyphen_values = true)]
    bounds: Option<String>,
    /// For `.hf` files: the object to measure (default: `my_model`, else the first).
    #[arg(long)]
    object: Option<String>,
    /// Print one JSON object.
    #[arg(long)]
    json: bool,
}

/// What is measured: the tape of the shape, how many clauses it counts as, and the grid.
struct Subject {
    tape: Tape,
    clauses: usize,
    dims: usize,
    params: Vec<f32>,
    bounds: (f32, f32),
}

fn load(args: &EvalArgs) -> Result<Subject, String> {
    let is_vm = args.file.extension().is_some_and(|e| e == "vm");
    let mut subject = if is_vm {
        let text = std::fs::read_to_string(&args.file).map_err(|e| format!("cannot read {}: {e}", args.file.display()))?;
        let model = frep::vm::parse(&text).map_err(|e| format!("{}: {e}", args.file.display()))?;
        let tape = Tape::new(&model.ctx, &[model.root]);
        Subject { tape, clauses: model.clauses, dims: if model.is_3d { 3 } else { 2 }, params: Vec::new(), bounds: (-1.0, 1.0) }
    } else {
        load_hyperfun(args)?
    };
    if let Some(text) = &args.bounds {
        subject.bounds = parse_bounds(text)?;
    }
    Ok(subject)
}

/// A HyperFun model's shape with its documented default parameters; its clauses are the
/// instructions of its tape.
fn load_hyperfun(args: &EvalArgs) -> Result<Subject, String> {
    let source = crate::read_source(&args.file)?;
    let compiled = crate::compile_reporting(&source);
    let program = compiled.program.ok_or_else(|| format!("{} does not compile", args.file.display()))?;
    let object = program.select(args.object.as_deref())?;
    let model = frep::compile::compile_model(&program, object).map_err(|e| format!("{}: {e}", args.file.display()))?;
    let mut params = vec![0.0f32; model.params];
    for spec in hyperfun::params::parse(&source.text).0 {
        if let Some(p) = spec.index.checked_sub(1).and_then(|i| params.get_mut(i)) {
            *p = spec.default as f32;
        }
    }
    let tape = model.shape_tape();
    Ok(Subject { clauses: tape.len(), tape, dims: model.dims, params, bounds: (-10.0, 10.0) })
}

fn parse_bounds(text: &str) -> Result<(f32, f32), String> {
    let parsed = text.split_once(',').and_then(|(a, b)| Some((a.trim().parse::<f32>().ok()?, b.trim().parse::<f32>().ok()?)));
    match parsed {
        Some((lo, hi)) if lo.is_finite() && hi.is_finite() && lo < hi => Ok((lo, hi)),
        _ => Err(format!("--bounds {text}: expected MIN,MAX with MIN < MAX")),
    }
}

/// The coordinates of an N^dims grid of cell centres over the cube, one slice per axis (axis
/// 0 fastest); axes past the third are fixed at the cube's centre.
fn grid(size: usize, dims: usize, (lo, hi): (f32, f32)) -> Vec<Vec<f32>> {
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

pub fn run(args: &EvalArgs) -> Result<ExitCode, String> {
    if args.threads == 0 || args.runs == 0 {
        return Err("--threads and --runs must be at least 1".into());
    }
    let subject = load(args)?;
    let size = args.size.unwrap_or(if subject.dims >= 3 { 128 } else { 1024 });
    let coords = grid(size, subject.dims, subject.bounds);
    let vars: Vec<&[f32]> = coords.iter().map(Vec::as_slice).collect();
    let points = size.checked_pow(subject.dims.min(3) as u32).ok_or("--size is too large")?;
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
    let rate = (subject.clauses * points) as f64 / seconds;
    let inside = f.iter().filter(|v| **v >= 0.0).count();
    if args.json {
        let report = json!({
            "file": args.file.display().to_string(),
            "evaluator": "batch",
            "size": size,
            "threads": args.threads,
            "points": points,
            "clauses": subject.clauses,
            "tape_instructions": subject.tape.len(),
            "seconds": seconds,
            "clause_evals_per_s": rate,
            "inside_points": inside,
        });
        println!("{report}");
    } else {
        println!(
            "batch: {} points ({size}^{}), {} clauses, {} thread(s): {seconds:.4} s (median of {}), {rate:.3e} clause evals/s; {inside} points inside",
            points,
            subject.dims.min(3),
            subject.clauses,
            args.threads,
            args.runs,
        );
    }
    Ok(ExitCode::SUCCESS)
}
