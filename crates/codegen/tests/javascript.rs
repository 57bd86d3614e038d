//! The generated JavaScript, run in Node, against the native f64 `PointEval` on every example
//! and corpus model, with the documented parameters and with `a` all zeros, at 2000 random
//! points each, readable and compact (representable in f32, so the batch function sees the same points):
//! - `evaluate`: fault flags equal, f and s within 1e-9 relative to max(1, |value|);
//! - `evaluateBatch`: f and s within 2^-22 relative to max(1, |value|) of the native f64
//!   value rounded to f32 (the module computes in f64 and rounds once when it stores, so
//!   it is off by at most one f32 rounding more than that).
//!
//! Models calling a function the runtime has not ported are listed and skipped; an example
//! may not be.

mod common;

use common::*;
use frep::eval::{PointEval, PointEvaluator};
use serde_json::{json, Value};

const POINTS: usize = 2000;
const F64_TOLERANCE: f64 = 1e-9;
const F32_TOLERANCE: f64 = 1.0 / (1u64 << 22) as f64;

const DRIVER: &str = r#"
import { readFileSync } from 'node:fs';
import { pathToFileURL } from 'node:url';
const mod = await import(pathToFileURL(process.argv[2]).href);
const input = JSON.parse(readFileSync(process.argv[3], 'utf8'));
const results = [];
for (const aRaw of input.settings) {
  const a = aRaw.map(num);
  const points = input.points.map((p) => p.map(num));
  const single = points.map((x) => {
    const r = mod.evaluate(x, a);
    return [enc(r.f), r.s.map(enc), r.fault];
  });
  const n = points.length;
  const columns = [0, 1, 2].map((k) => Float32Array.from(points, (p) => p[k] ?? 0));
  const outF = new Float32Array(n);
  const outS = Array.from({ length: mod.attributes }, () => new Float32Array(n));
  mod.evaluateBatch(columns[0], columns[1], columns[2], a, outF, outS);
  results.push({ single, f: Array.from(outF, enc), s: outS.map((c) => Array.from(c, enc)) });
}
console.log(JSON.stringify(results));
"#;

#[test]
fn generated_javascript_matches_the_native_evaluator() {
    if !tool_available("node", "--version") {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let driver = dir.path().join("driver.mjs");
    std::fs::write(&driver, format!("{JS_NUMBERS}{DRIVER}")).unwrap();
    let mut skipped = Vec::new();
    let mut checked = 0;
    for case in cases() {
        let mut modules = Vec::new();
        for compact in [false, true] {
            let options = codegen::Options { compact, source: Some(case.name.clone()), ..Default::default() };
            match codegen::js::generate(&case.model, &options) {
                Ok(module) => {
                    let path = dir.path().join(case.name.replace(".hf", if compact { ".min.mjs" } else { ".mjs" }));
                    std::fs::write(&path, module).unwrap();
                    modules.push(path);
                }
                Err(e @ codegen::Error::Unsupported { .. }) => {
                    eprintln!("skipping {}: {e}", case.name);
                    skipped.push((case.name.clone(), case.is_example, e.to_string()));
                    break;
                }
                Err(e) => panic!("{}: {e}", case.name),
            }
        }
        if modules.is_empty() {
            continue;
        }

        let mut rng = Lcg(0x5eed ^ case.name.len() as u64);
        let dims = case.model.x_dim;
        let points: Vec<Vec<f64>> = (0..POINTS)
            .map(|_| (0..dims).map(|_| rng.uniform(-case.scale, case.scale) as f32 as f64).collect())
            .collect();
        let settings = [case.params.clone(), vec![0.0; case.model.a_dim]];
        let input = json!({
            "settings": settings.iter().map(|a| a.iter().map(|&v| enc(v)).collect::<Vec<_>>()).collect::<Vec<_>>(),
            "points": points.iter().map(|p| p.iter().map(|&v| enc(v)).collect::<Vec<_>>()).collect::<Vec<_>>(),
        });
        let input_path = dir.path().join("input.json");
        std::fs::write(&input_path, input.to_string()).unwrap();
        let mut native = PointEval::new(&case.model.tape());
        let s_dim = case.model.s_dim;
        for module in &modules {
            let output: Vec<Value> = serde_json::from_str(&node(&driver, &[module, &input_path])).unwrap();
            for (a, result) in settings.iter().zip(&output) {
                for (i, x) in points.iter().enumerate() {
                    let want = native.eval(x, a).to_vec();
                    let got = &result["single"][i];
                    let at = || format!("{} at {x:?} with a = {a:?}", module.display());
                    assert_eq!(got[2].as_bool().unwrap(), want[s_dim + 1] != 0.0, "{}: fault flags differ", at());
                    let f = dec(&got[0]);
                    assert!(close(f, want[0], F64_TOLERANCE), "{}: evaluate's f is {f}, native {}", at(), want[0]);
                    let batch_f = dec(&result["f"][i]);
                    assert!(
                        close(batch_f, want[0] as f32 as f64, F32_TOLERANCE),
                        "{}: evaluateBatch's f is {batch_f}, native {}",
                        at(),
                        want[0]
                    );
                    for j in 0..s_dim {
                        let s = dec(&got[1][j]);
                        assert!(
                            close(s, want[1 + j], F64_TOLERANCE),
                            "{}: evaluate's s[{}] is {s}, native {}",
                            at(),
                            j + 1,
                            want[1 + j]
                        );
                        let batch_s = dec(&result["s"][j][i]);
                        let native_s = want[1 + j] as f32 as f64;
                        assert!(
                            close(batch_s, native_s, F32_TOLERANCE),
                            "{}: evaluateBatch's s[{}] is {batch_s}, native {native_s}",
                            at(),
                            j + 1
                        );
                    }
                }
            }
        }
        checked += 1;
    }
    eprintln!("{checked} models agree; skipped: {skipped:?}");
    assert!(skipped.iter().all(|(_, is_example, _)| !is_example), "examples must not be skipped: {skipped:?}");
}
