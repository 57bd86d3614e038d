//! Every function of the JavaScript runtime, run in Node, against its Rust reference
//! implementation in `hyperfun::library`: 400 random calls each, at argument sizes the
//! function's size check accepts, with values mostly in ordinary ranges and sometimes 0, ±1,
//! huge, infinite or NaN. Faults must agree, and the value and every written array item must
//! be within 1e-9 relative to max(1, |value|).

mod common;

use common::*;
use hyperfun::library::{self, Arg, Param};
use serde_json::{json, Value};

const CALLS: usize = 400;

const DRIVER: &str = r#"
import { readFileSync } from 'node:fs';
import { pathToFileURL } from 'node:url';
const lib = await import(pathToFileURL(process.argv[2]).href);
const calls = JSON.parse(readFileSync(process.argv[3], 'utf8'));
const results = calls.map(({ name, args, writes }) => {
  const values = args.map((a) => (Array.isArray(a) ? a.map(num) : num(a)));
  const value = lib[name](...values);
  const written = writes.flatMap((i) => values[i]);
  return value === null ? null : [enc(value), written.map(enc)];
});
console.log(JSON.stringify(results));
"#;

/// A value: mostly ordinary, sometimes a special one.
fn value(rng: &mut Lcg, lo: f64, hi: f64) -> f64 {
    const SPECIAL: [f64; 9] = [0.0, -0.0, 1.0, -1.0, 0.5, 1e12, f64::INFINITY, f64::NEG_INFINITY, f64::NAN];
    if rng.unit() < 0.04 {
        SPECIAL[rng.below(SPECIAL.len())]
    } else if rng.unit() < 0.1 {
        (rng.below(9) as f64) - 3.0
    } else {
        rng.uniform(lo, hi)
    }
}

/// Random arguments of a call; some arguments get ranges that reach the function's
/// interesting branches (vertex numbers, term counts, ascending bands, hue turns).
fn arguments(name: &str, rng: &mut Lcg) -> Vec<Arg> {
    let (n, d) = (1 + rng.below(4), 1 + rng.below(4));
    let sizes = sizes(name, n, d);
    let function = library::lookup(name).unwrap();
    assert_eq!((function.check_sizes)(&sizes), Ok(()), "{name}: sizes {sizes:?}");
    let ascending = |rng: &mut Lcg, k: usize| {
        let mut v: Vec<f64> = (0..k).map(|_| rng.uniform(0.0, 1.0)).collect();
        v.sort_by(f64::total_cmp);
        v
    };
    sizes
        .iter()
        .zip(function.params)
        .enumerate()
        .map(|(i, (&size, param))| match (name, i) {
            // Triangle k on vertices k+1, k+2, k+3 (plus a fraction), or anything.
            ("hfConvMesh", 2) if rng.unit() < 0.5 => {
                Arg::Array((0..size).map(|j| (j / 3 + j % 3 + 1) as f64 + rng.uniform(0.0, 0.9)).collect())
            }
            ("hfConvMesh", 2) => Arg::Array((0..size).map(|_| rng.uniform(0.0, (n + 3) as f64)).collect()),
            ("hfSawtooth", 1) => Arg::Real(rng.uniform(-2.0, 40.0)),
            ("hfBezierVolume", 1..=3) => Arg::Real(rng.uniform(-1.0, 5.0)),
            ("hfBezierVolume", 4) => Arg::Array(vec![-2.0, -2.0, -2.0, 2.0, 2.0, 2.0]),
            ("hfA_Crackles", 4) | ("hfA_Circles", 3) | ("hfA_LookUpTable", 3) | ("hfA_SmoothLookUpTable", 3) => {
                Arg::Array(ascending(rng, size))
            }
            ("hfA_LookUpTable" | "hfA_SmoothLookUpTable", 0) | ("hfA_Spline", 2) => Arg::Real(value(rng, -0.2, 1.2)),
            ("hfA_Spline", 3) => Arg::Real(0.0),
            ("hfA_Spline", 4) => Arg::Real(if rng.unit() < 0.1 { 0.0 } else { 1.0 }),
            ("hfA_HSVToRGB", 0) => {
                Arg::Array(vec![value(rng, -1000.0, 1000.0), value(rng, 0.0, 1.0), value(rng, 0.0, 1.0)])
            }
            ("hfA_Turbulence", 1) => Arg::Real(value(rng, 0.0, 40.0)),
            (_, _) if *param == Param::Real => Arg::Real(value(rng, -3.0, 3.0)),
            (_, _) => Arg::Array((0..size).map(|_| value(rng, -3.0, 3.0)).collect()),
        })
        .collect()
}

fn to_json(args: &[Arg]) -> Vec<Value> {
    args.iter()
        .map(|a| match a {
            Arg::Real(v) => enc(*v),
            Arg::Array(items) => Value::Array(items.iter().map(|&v| enc(v)).collect()),
            Arg::Str(s) => json!(s),
        })
        .collect()
}

#[test]
fn runtime_functions_match_the_reference_implementations() {
    if !tool_available("node", "--version") {
        return;
    }
    let names = codegen::js::runtime::functions();
    let dir = tempfile::tempdir().unwrap();
    let module = dir.path().join("runtime.mjs");
    std::fs::write(
        &module,
        format!("{}export {{ {} }};\n", codegen::js::runtime::code(&names, false), names.join(", ")),
    )
    .unwrap();
    let driver = dir.path().join("driver.mjs");
    std::fs::write(&driver, format!("{JS_NUMBERS}{DRIVER}")).unwrap();

    let mut rng = Lcg(42);
    let mut calls = Vec::new();
    let mut inputs = Vec::new();
    for name in &names {
        let function = library::lookup(name).unwrap();
        let writes: Vec<usize> =
            function.params.iter().enumerate().filter(|(_, p)| p.writes()).map(|(i, _)| i).collect();
        for _ in 0..CALLS {
            let args = arguments(name, &mut rng);
            inputs.push(json!({ "name": name, "args": to_json(&args), "writes": writes }));
            calls.push((function, args));
        }
    }
    let input = dir.path().join("calls.json");
    std::fs::write(&input, Value::Array(inputs).to_string()).unwrap();
    let results: Vec<Value> = serde_json::from_str(&node(&driver, &[&module, &input])).unwrap();

    let mut faults = std::collections::BTreeMap::<&str, usize>::new();
    for ((function, args), got) in calls.into_iter().zip(&results) {
        let mut reference = args.clone();
        let want = library::eval_outputs(function, &mut reference);
        let at = || format!("{}{:?}", function.name, args);
        match (want, got) {
            (Err(_), Value::Null) => *faults.entry(function.name).or_default() += 1,
            (Ok(want), Value::Array(got)) => {
                let mut outputs = vec![dec(&got[0])];
                outputs.extend(got[1].as_array().unwrap().iter().map(dec));
                assert_eq!(outputs.len(), want.len(), "{}: output count", at());
                for (k, (g, w)) in outputs.iter().zip(&want).enumerate() {
                    assert!(close(*g, *w, 1e-9), "{}: output {k} is {g} in JavaScript, {w} in Rust", at());
                }
            }
            (want, got) => panic!("{}: Rust gives {want:?}, JavaScript {got}", at()),
        }
    }
    for name in &names {
        let n = faults.get(name).copied().unwrap_or(0);
        assert!(n < CALLS, "{name}: every call faulted, so nothing was compared");
    }
    eprintln!("faulting calls (agreeing) by function: {faults:?}");
}
