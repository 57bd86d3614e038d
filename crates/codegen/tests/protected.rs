//! The protected form a viewer who may not read the source receives: compiled with the
//! parameters fixed, it holds no comment, no name, no line and no folded-away constant of the
//! source, yet evaluates as the readable form does (in Node, at random points), whatever the
//! seed; two seeds give different text; its shaders compile under glslangValidator (skipped
//! with a message where a tool is missing, unless CI is set). The models: one with a marker,
//! an unusual constant and names planted, and every example.

mod common;

use std::process::Command;

use common::*;
use frep::model::Model;
use hyperfun::{compile, params, SourceFile};
use lower::compile::{compile_with, Params};
use serde_json::{json, Value};

const MARKER: &str = "PROTECT_MARKER_q7zx";
/// Only ever multiplied with the parameter, so it folds away once the parameter is fixed.
const UNUSUAL: &str = "3.7171717";
/// The names the source gives (object, variables, arrays), none of which may be sent.
const NAMES: &[&str] = &["secret_widget", "blobwidth", "lumps", "weights", "ringradius", "hue_shift", "girth"];

const SOURCE: &str = "-- PROTECT_MARKER_q7zx: a model whose source must not be sent.
-- @param a[1] girth 0.5..3 = 1.25  (how thick it is)
secret_widget(x[3], a[1], s[3])
{
  array lumps[6], weights[2];
  blobwidth = a[1] * 3.7171717;
  ringradius = sqrt(x[1]^2 + x[3]^2) - blobwidth;
  lumps[1] = 1.5; lumps[2] = x[2] * 0.25; lumps[3] = 0;
  lumps[4] = -1.5; lumps[5] = 0; lumps[6] = x[1] * 0.125;
  weights[1] = 1; weights[2] = 0.75;
  hue_shift = hfConvPoint(x, lumps, weights, 0.3);
  s[1] = 0.5 + 0.5 * sin(x[1] * 1.913);
  s[2] = hue_shift;
  s[3] = 0.25;
  secret_widget = hue_shift + 1.5 - ringradius * ringradius - x[2] * x[2];
}
";

/// A model compiled with its parameters as inputs (readable) and fixed at their defaults
/// (protected), with the defaults and the documented parameters.
struct Compiled {
    name: String,
    readable: Model,
    baked: Model,
    defaults: Vec<f64>,
    specs: Vec<hyperfun::params::ParamSpec>,
    scale: f64,
}

fn compiled(name: &str, text: &str, scale: f64) -> Compiled {
    let source = SourceFile::new(name, text);
    let program = compile(&source).program.unwrap_or_else(|| panic!("{name} does not compile"));
    let object = program.select(None).unwrap();
    let readable = compile_with(&program, object, Params::Inputs).unwrap();
    let (specs, _) = params::parse(text);
    let defaults = params::defaults(&specs, readable.a_dim);
    let baked = compile_with(&program, object, Params::Fixed(&defaults)).unwrap();
    Compiled { name: name.to_string(), readable, baked, defaults, specs, scale }
}

/// The secret model, then every example.
fn models() -> Vec<Compiled> {
    let mut all = vec![compiled("secret.hf", SOURCE, 3.0)];
    let dir = root().join("examples");
    let mut files: Vec<_> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "hf"))
        .collect();
    files.sort();
    for path in files {
        let name = path.file_name().unwrap().to_string_lossy().into_owned();
        all.push(compiled(&name, &std::fs::read_to_string(&path).unwrap(), 10.0));
    }
    all
}

fn protected(seed: u64) -> codegen::Options {
    codegen::Options {
        protected: Some(seed),
        source: Some("secret.hf".into()),
        object: Some("secret_widget".into()),
        ..Default::default()
    }
}

fn readable() -> codegen::Options {
    codegen::Options { source: Some("secret.hf".into()), object: Some("secret_widget".into()), ..Default::default() }
}

/// What of the source `text` shows in `code`: the marker, the unusual constant, a name, a
/// line.
fn leaks(code: &str) -> Vec<String> {
    let mut found: Vec<String> =
        [MARKER, UNUSUAL].iter().chain(NAMES).filter(|s| code.contains(*s)).map(|s| s.to_string()).collect();
    found.extend(SOURCE.lines().map(str::trim).filter(|l| l.len() > 3 && code.contains(l)).map(str::to_string));
    if code.contains("//") || code.contains("/*") || code.contains("--") {
        found.push("a comment".into());
    }
    found
}

fn scene(case: &Compiled) -> codegen::glsl::Scene {
    let s = case.scale;
    codegen::glsl::Scene { bbox: [-s, -s, -s, s, s, s], params: case.specs.clone() }
}

#[test]
fn the_protected_form_holds_nothing_of_the_source() {
    let secret = compiled("secret.hf", SOURCE, 3.0);
    // The readable form names the object and keeps the constant: the checks can fail.
    let plain = codegen::js::generate(&secret.readable, &readable()).unwrap();
    assert!(plain.contains("secret_widget") && plain.contains(UNUSUAL) && plain.contains("//"), "{plain}");
    assert!(plain.contains("const a1 = a[0]"), "{plain}");
    let plain_glsl = codegen::glsl::generate(&secret.readable, &readable(), &scene(&secret)).unwrap();
    assert!(plain_glsl.contains("secret_widget") && plain_glsl.contains("//") && plain_glsl.contains("u_a[0]"));

    for seed in [1, 2, 0xdead_beef] {
        let js = codegen::js::generate(&secret.baked, &protected(seed)).unwrap();
        assert_eq!(leaks(&js), Vec::<String>::new(), "the protected JavaScript leaks:\n{js}");
        let glsl = codegen::glsl::generate(&secret.baked, &protected(seed), &scene(&secret)).unwrap();
        assert_eq!(leaks(&glsl), Vec::<String>::new(), "the protected shader leaks:\n{glsl}");
        // The fixed parameter is gone: nothing reads a[].
        assert!(!js.contains("const a1") && !glsl.contains("u_a[0]"), "{js}\n{glsl}");
    }
}

#[test]
fn two_seeds_give_different_javascript() {
    for case in models() {
        let [a, b] = [1, 2].map(|seed| codegen::js::generate(&case.baked, &protected(seed)).unwrap());
        assert_ne!(a, b, "{}: the seeds give the same JavaScript", case.name);
        assert_eq!(
            a,
            codegen::js::generate(&case.baked, &protected(1)).unwrap(),
            "{}: a seed's text changes",
            case.name
        );
    }
}

const DRIVER: &str = r#"
import { readFileSync } from 'node:fs';
import { pathToFileURL } from 'node:url';
const input = JSON.parse(readFileSync(process.argv[2], 'utf8'));
const results = [];
for (const file of input.modules) {
  const mod = await import(pathToFileURL(file).href);
  const points = input.points.map((p) => p.map(num));
  const a = input.a.map(num);
  results.push(points.map((x) => {
    const r = mod.evaluate(x, a);
    return [enc(r.f), r.s.map(enc), r.fault];
  }));
}
console.log(JSON.stringify(results));
"#;

#[test]
fn the_protected_form_evaluates_as_the_readable_one_whatever_the_seed() {
    if !tool_available("node", "--version") {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let driver = dir.path().join("driver.mjs");
    std::fs::write(&driver, format!("{JS_NUMBERS}{DRIVER}")).unwrap();
    for case in models() {
        let stem = case.name.replace(".hf", "");
        let mut modules = Vec::new();
        let texts = [
            codegen::js::generate(&case.readable, &readable()).unwrap(),
            codegen::js::generate(&case.baked, &protected(11)).unwrap(),
            codegen::js::generate(&case.baked, &protected(12)).unwrap(),
        ];
        for (k, text) in texts.iter().enumerate() {
            let path = dir.path().join(format!("{stem}.{k}.mjs"));
            std::fs::write(&path, text).unwrap();
            modules.push(path.display().to_string());
        }
        let mut rng = Lcg(0x9407 ^ case.name.len() as u64);
        let points: Vec<Vec<Value>> =
            (0..500).map(|_| (0..3).map(|_| enc(rng.uniform(-case.scale, case.scale))).collect()).collect();
        let input = json!({ "modules": modules, "points": points, "a": case.defaults.iter().map(|&v| enc(v)).collect::<Vec<_>>() });
        let input_path = dir.path().join(format!("{stem}.json"));
        std::fs::write(&input_path, input.to_string()).unwrap();
        let output: Vec<Vec<Value>> = serde_json::from_str(&node(&driver, &[&input_path])).unwrap();
        // Two seeds order the same operations differently: the very same values.
        assert_eq!(output[1], output[2], "{}: two seeds evaluate differently", case.name);
        let mut inside = 0;
        for (i, (want, got)) in output[0].iter().zip(&output[1]).enumerate() {
            let at = || format!("{} at {:?}", case.name, points[i]);
            assert_eq!(want[2], got[2], "{}: fault flags differ", at());
            if want[2] == json!(true) {
                continue;
            }
            let (f, g) = (dec(&want[0]), dec(&got[0]));
            // Folding runs the parameters' arithmetic in Rust rather than in JavaScript.
            assert!(close(g, f, 1e-12), "{}: protected f {g}, readable {f}", at());
            inside += usize::from(f >= 0.0);
            for (s, t) in want[1].as_array().unwrap().iter().zip(got[1].as_array().unwrap()) {
                assert!(close(dec(t), dec(s), 1e-12), "{}: protected s {t}, readable {s}", at());
            }
        }
        assert!(inside > 0 || case.name != "secret.hf", "no random point is inside the secret model");
    }
}

#[test]
fn protected_shaders_differ_by_seed_and_compile() {
    if !tool_available("glslangValidator", "--version") {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    for case in models() {
        let scene = scene(&case);
        let settings = codegen::lipschitz::settings(&scene.params, case.baked.a_dim);
        let estimate = codegen::lipschitz::estimate(&case.baked, scene.bbox, &settings);
        let shaders =
            [5, 6].map(|seed| codegen::glsl::shader(&case.baked, &protected(seed), &scene, &estimate).unwrap());
        assert_ne!(shaders[0], shaders[1], "{}: the seeds give the same shader", case.name);
        for (seed, shader) in [5, 6].into_iter().zip(&shaders) {
            let path = dir.path().join(format!("{}.{seed}.frag", case.name));
            std::fs::write(&path, &shader).unwrap();
            let output = Command::new("glslangValidator").arg("-S").arg("frag").arg(&path).output().unwrap();
            assert!(
                output.status.success(),
                "{} (seed {seed}) does not compile:\n{}",
                case.name,
                String::from_utf8_lossy(&output.stdout)
            );
        }
    }
}
