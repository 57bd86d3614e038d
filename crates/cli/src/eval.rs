//! `wrmr eval`: a model's value and attributes at given points, as text or JSON.

use std::collections::BTreeMap;
use std::path::PathBuf;
use std::process::ExitCode;

use clap::Args;
use frep::eval::{PointEval, PointEvaluator};
use hyperfun::interp::{self, Evaluation};
use hyperfun::library::FaultKind;
use hyperfun::SourceFile;
use serde_json::json;

#[derive(Args)]
pub struct EvalArgs {
    file: PathBuf,
    /// A point, as comma-separated coordinates (repeat for more points).
    #[arg(long = "at", value_name = "X,Y,Z", required = true, allow_hyphen_values = true)]
    at: Vec<String>,
    /// The parameters a[1], a[2], ... (missing ones are 0).
    #[arg(short = 'a', value_name = "A1,A2,...", allow_hyphen_values = true)]
    params: Option<String>,
    /// The object to evaluate (default: `my_model`, else the first object).
    #[arg(long)]
    object: Option<String>,
    /// Print {"points":[{"x":[..],"f":..,"s":[..]}]}.
    #[arg(long)]
    json: bool,
    /// Evaluate with the reference interpreter instead of the compiled model.
    #[arg(long)]
    reference: bool,
}

pub fn run(args: &EvalArgs) -> Result<ExitCode, String> {
    let source = crate::read_source(&args.file)?;
    let compiled = crate::compile_reporting(&source);
    let Some(program) = compiled.program else {
        return Ok(ExitCode::FAILURE);
    };
    let object = program.select(args.object.as_deref()).map_err(|e| e.to_string())?;
    let target = &program.objects[object];
    let params = match &args.params {
        Some(text) => crate::numbers(text, "-a")?,
        None => Vec::new(),
    };
    if params.len() > target.a_dim() {
        return Err(format!("`{}` takes a[{}], but -a gives {} values", target.name, target.a_dim(), params.len()));
    }
    let points = args
        .at
        .iter()
        .map(|text| {
            let x = crate::numbers(text, "--at")?;
            if x.len() != target.x_dim() {
                return Err(format!(
                    "--at {text}: `{}` takes x[{}], so give {} coordinates",
                    target.name,
                    target.x_dim(),
                    target.x_dim()
                ));
            }
            Ok(x)
        })
        .collect::<Result<Vec<_>, String>>()?;
    let reference = |x: &[f64]| interp::evaluate(&program, object, x, &params, Default::default());
    let results: Vec<(Vec<f64>, Evaluation)> = if args.reference {
        points.into_iter().map(|x| (x.clone(), reference(&x))).collect()
    } else {
        let model = lower::compile::compile_model(&program, object).map_err(|e| e.to_string())?;
        let mut eval = PointEval::new(&model.tape());
        points
            .into_iter()
            .map(|x| {
                let out = eval.eval(&x, &params);
                // A faulted point is described by the interpreter, which knows where and why.
                let e = if out[model.s_dim + 1] != 0.0 {
                    reference(&x)
                } else {
                    Evaluation { f: out[0], s: out[1..=model.s_dim].to_vec(), fault: None }
                };
                (x, e)
            })
            .collect()
    };
    if args.json {
        print_json(&source, &results);
    } else {
        print_text(&source, &results);
    }
    report_faults(&source, &results);
    Ok(ExitCode::SUCCESS)
}

/// A number as people read it: integers plain, very large or small values in exponent form.
fn number(v: f64) -> String {
    let magnitude = v.abs();
    if v.is_nan() {
        "NaN".into()
    } else if magnitude == 0.0 || (1e-4..1e15).contains(&magnitude) {
        format!("{v}")
    } else {
        format!("{v:e}")
    }
}

fn list(values: &[f64]) -> String {
    values.iter().map(|v| number(*v)).collect::<Vec<_>>().join(", ")
}

fn print_text(source: &SourceFile, results: &[(Vec<f64>, Evaluation)]) {
    for (x, e) in results {
        let mut line = format!("x = {}    f = {}    s = {}", list(x), number(e.f), list(&e.s));
        if let Some(fault) = &e.fault {
            let at = source.line_col(fault.span.start);
            line += &format!("    fault: {}:{}:{}: {}", source.name, at.line, at.col, fault.fault);
        }
        println!("{line}");
    }
}

fn print_json(source: &SourceFile, results: &[(Vec<f64>, Evaluation)]) {
    let finite = |v: f64| if v.is_finite() { json!(v) } else { serde_json::Value::Null };
    let points: Vec<_> = results
        .iter()
        .map(|(x, e)| {
            let mut point = json!({
                "x": x,
                "f": finite(e.f),
                "s": e.s.iter().map(|v| finite(*v)).collect::<Vec<_>>(),
            });
            if let Some(fault) = &e.fault {
                let at = source.line_col(fault.span.start);
                point["fault"] = json!({
                    "kind": fault.fault.kind.to_string(),
                    "message": fault.fault.detail,
                    "line": at.line,
                    "col": at.col,
                });
            }
            point
        })
        .collect();
    println!("{}", json!({ "points": points }));
}

/// Counts faulted points by kind on stderr, with where each kind first happened.
fn report_faults(source: &SourceFile, results: &[(Vec<f64>, Evaluation)]) {
    let mut by_kind: BTreeMap<FaultKind, (usize, &interp::RuntimeFault)> = BTreeMap::new();
    for fault in results.iter().filter_map(|(_, e)| e.fault.as_ref()) {
        by_kind.entry(fault.fault.kind).or_insert((0, fault)).0 += 1;
    }
    for (kind, (count, first)) in by_kind {
        let at = source.line_col(first.span.start);
        eprintln!(
            "{}:{}:{}: warning: {kind} at {count} of {} points (first: {}); f and s are NaN there",
            source.name,
            at.line,
            at.col,
            results.len(),
            first.fault
        );
    }
}
