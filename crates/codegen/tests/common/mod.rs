//! What the codegen tests share: the example and corpus models, running tools that may be
//! missing (skipped with a message, but required where the CI variable is set), a small
//! random generator, and numbers in JSON (non-finite ones as strings).

#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::process::Command;

use frep::model::Model;
use hyperfun::params::ParamSpec;
use hyperfun::{compile, params, SourceFile};
use lower::compile::compile_model;
use serde_json::Value;

#[derive(Clone)]
pub struct Case {
    pub name: String,
    pub is_example: bool,
    pub model: Model,
    pub specs: Vec<ParamSpec>,
    /// The parameter defaults the model documents (0 elsewhere).
    pub params: Vec<f64>,
    /// Random points are drawn from -scale..scale on every axis.
    pub scale: f64,
}

pub fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// Every example, then every corpus model (the corpus is skipped with a message if absent).
pub fn cases() -> Vec<Case> {
    let mut files: Vec<(PathBuf, bool)> = Vec::new();
    for (dir, is_example) in [("examples", true), ("../shared/hyperfun/corpus", false)] {
        match std::fs::read_dir(root().join(dir)) {
            Ok(entries) => {
                let mut found: Vec<PathBuf> =
                    entries.map(|e| e.unwrap().path()).filter(|p| p.extension().is_some_and(|e| e == "hf")).collect();
                found.sort();
                files.extend(found.into_iter().map(|p| (p, is_example)));
            }
            Err(_) => eprintln!("skipping {dir}: absent"),
        }
    }
    files
        .into_iter()
        .map(|(path, is_example)| {
            let source = SourceFile::new(path.display().to_string(), std::fs::read_to_string(&path).unwrap());
            let program = compile(&source).program.unwrap_or_else(|| panic!("{} does not compile", path.display()));
            let object = program.select(None).unwrap();
            let model = compile_model(&program, object).unwrap();
            let (specs, _) = params::parse(&source.text);
            let params = params::defaults(&specs, model.a_dim);
            let name = path.file_name().unwrap().to_string_lossy().into_owned();
            Case { name, is_example, model, specs, params, scale: if is_example { 10.0 } else { 2.0 } }
        })
        .collect()
}

/// Whether `tool` runs; if not, says so and returns false, or panics where CI is set.
pub fn tool_available(tool: &str, version_flag: &str) -> bool {
    if Command::new(tool).arg(version_flag).output().is_ok_and(|o| o.status.success()) {
        return true;
    }
    if std::env::var_os("CI").is_some() {
        panic!("`{tool}` is required where CI is set, but it does not run");
    }
    eprintln!("skipping: `{tool}` is not installed");
    false
}

/// Runs `node SCRIPT ARGS...` and returns its standard output; panics with its standard error.
pub fn node(script: &Path, args: &[&Path]) -> String {
    let output = Command::new("node").arg(script).args(args).output().expect("node runs");
    assert!(output.status.success(), "node {}: {}", script.display(), String::from_utf8_lossy(&output.stderr));
    String::from_utf8(output.stdout).unwrap()
}

pub struct Lcg(pub u64);

impl Lcg {
    pub fn unit(&mut self) -> f64 {
        self.0 = self.0.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }

    pub fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.unit()
    }

    pub fn below(&mut self, n: usize) -> usize {
        ((self.unit() * n as f64) as usize).min(n - 1)
    }
}

/// A number for JSON: finite ones as numbers, the rest as "NaN", "Infinity", "-Infinity"
/// (which JavaScript's `Number()` reads back).
pub fn enc(v: f64) -> Value {
    if v.is_finite() {
        serde_json::json!(v)
    } else if v.is_nan() {
        "NaN".into()
    } else if v > 0.0 {
        "Infinity".into()
    } else {
        "-Infinity".into()
    }
}

pub fn dec(v: &Value) -> f64 {
    match v {
        Value::Number(n) => n.as_f64().unwrap(),
        Value::String(s) => match s.as_str() {
            "NaN" => f64::NAN,
            "Infinity" => f64::INFINITY,
            "-Infinity" => f64::NEG_INFINITY,
            other => panic!("not a number: {other}"),
        },
        other => panic!("not a number: {other}"),
    }
}

/// `a` and `b` agree within `tolerance` relative to max(1, |b|); NaN agrees with NaN and
/// infinities with themselves.
pub fn close(a: f64, b: f64, tolerance: f64) -> bool {
    (a.is_nan() && b.is_nan()) || a == b || (a - b).abs() <= tolerance * b.abs().max(1.0)
}

/// The array sizes of a call of `name` (0 for reals) with `n` items (segments, points,
/// triangles, bands) of `d` components each where the function has such counts.
pub fn sizes(name: &str, n: usize, d: usize) -> Vec<usize> {
    match name {
        "hfConvPoint" => vec![3, 3 * n, n, 0],
        "hfConvLine" => vec![3, 3 * n, 3 * n, n, 0],
        "hfConvCurve" => vec![3, 3 * n + 3, n, 0],
        "hfConvLineR" => vec![3, 3 * n, 3 * n, 0],
        "hfConvArc" => vec![3, 3 * n, n, n, 3 * n, n, n, 0],
        "hfConvTriangle" => vec![3, 9 * n, n, 0],
        "hfConvMesh" => vec![3, 3 * (n + 2), 3 * n, n, 0],
        "hfBezierVolume" => vec![3, 0, 0, 0, 6, 64],
        "hfDConeX" | "hfDConeY" | "hfDConeZ" => vec![3, 3, 0],
        "hfDTorusX" | "hfDTorusY" | "hfDTorusZ" => vec![3, 3, 0, 0],
        "hfDCylinder" => vec![3, 3, 3, 0],
        "hfDEllipsoid" => vec![3, 3, 0, 0, 0],
        "hfA_CheckerBoard" => vec![3, 3, 3, d + n % 2, d, if n == 4 { d + 1 } else { d }],
        "hfA_Crackles" => vec![3, d, 0, d * n + n % 2, n + 1],
        "hfA_Circles" => vec![3, d, d * n + n % 2, n + 1],
        "hfA_NoiseG" => vec![3 + n % 2, 0, 0],
        "hfA_NoiseP" => vec![3],
        "hfA_Turbulence" => vec![3, 0],
        "hfA_LookUpTable" | "hfA_SmoothLookUpTable" => vec![0, d, d * n + n % 2, n],
        "hfA_Spline" => vec![d, d * (3 + n) + n % 2, 0, 0, 0],
        "hfA_RGBToHSV" | "hfA_HSVToRGB" => vec![3, 3],
        _ => hyperfun::library::lookup(name).unwrap().params.iter().map(|_| 0).collect(),
    }
}

/// A model whose f is the sum of every output of one call of `function`, on arguments of
/// the sizes `sizes` gives: the point is x, the first real and the first item of every
/// other array depend on x, the rest are constants (so both shared constant arrays and
/// per-point arrays occur).
pub fn model_calling(function: &'static hyperfun::library::Function) -> frep::model::Model {
    use frep::ir::{BinaryOp, Call, CallArg, Context};
    let mut ctx = Context::new();
    let p: Vec<_> = (0..3).map(|i| ctx.var(i)).collect();
    let varying = ctx.binary(BinaryOp::Add, p[0], p[1]);
    // Scattered constants, so that points are not collinear and bounds not equal.
    let scattered = |ctx: &mut Context, i: usize, j: usize| ctx.constant(((i * 7 + j * 5) % 11) as f64 * 0.35 - 1.5);
    let args = sizes(function.name, 2, 3)
        .iter()
        .zip(function.params)
        .enumerate()
        .map(|(j, (&size, param))| {
            if *param == hyperfun::library::Param::Real {
                let first_real = function.params[..j].iter().all(|p| p.is_array());
                return CallArg::Real(if first_real { varying } else { scattered(&mut ctx, 0, j) });
            }
            let items = (0..size)
                .map(|i| match (function.name, j, i) {
                    (_, 0, 0..=2) => p[i],
                    // Triangle k of a mesh on vertices k+1, k+2, k+3.
                    ("hfConvMesh", 2, _) => ctx.constant((i / 3 + i % 3 + 1) as f64),
                    _ if j % 2 == 1 && i == 0 => varying,
                    _ => scattered(&mut ctx, i, j),
                })
                .collect();
            CallArg::Array(items)
        })
        .collect();
    let call = Call { callee: lower::callee::library_callee(function), args };
    let count = call.output_count() as u32;
    let id = ctx.add_call(call);
    let mut f = ctx.call_output(id, 0);
    for k in 1..count {
        let item = ctx.call_output(id, k);
        f = ctx.binary(BinaryOp::Add, f, item);
    }
    let fault = ctx.constant(0.0);
    frep::model::Model { ctx, outputs: vec![f, fault], x_dim: 3, a_dim: 0, s_dim: 0 }
}

/// The JavaScript helpers every driver uses to read and write numbers.
pub const JS_NUMBERS: &str =
    "const num = (v) => (typeof v === 'string' ? Number(v) : v);\nconst enc = (v) => (Number.isFinite(v) ? v : String(v));\n";
