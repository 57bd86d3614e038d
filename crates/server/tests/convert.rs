//! `/api/convert` against a real server: the JavaScript module evaluates the model (run in
//! Node where it is installed, which CI requires), the shader is the one `codegen` makes with
//! its whole-box estimate, and broken, unknown, oversized and slow requests answer as the
//! other evaluation routes do.

mod common;

use std::process::Command;
use std::time::{Duration, Instant};

use common::{heavy_model, start, start_with, BALL};
use serde_json::json;
use server::Limits;

/// Runs `script` as an ES module in Node with the generated module at `module.mjs` beside it;
/// `None` where Node is missing outside CI.
fn node(module: &[u8], script: &str) -> Option<String> {
    if Command::new("node").arg("--version").output().is_err() {
        assert!(std::env::var_os("CI").is_none(), "CI must have node");
        println!("skipping: node is not installed");
        return None;
    }
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("module.mjs"), module).unwrap();
    std::fs::write(dir.path().join("main.mjs"), script).unwrap();
    let output = Command::new("node").arg(dir.path().join("main.mjs")).output().unwrap();
    assert!(output.status.success(), "node: {}", String::from_utf8_lossy(&output.stderr));
    Some(String::from_utf8(output.stdout).unwrap())
}

#[test]
fn javascript_modules_evaluate_the_model_readable_and_compact() {
    let server = start();
    let mut sizes = Vec::new();
    for compact in [false, true] {
        let reply = server.post("/api/convert", &json!({ "source": BALL, "to": "js", "compact": compact }));
        assert_eq!(reply.status, 200, "{}", String::from_utf8_lossy(&reply.body));
        assert_eq!(reply.content_type, "text/javascript; charset=utf-8");
        sizes.push(reply.body.len());
        // hfSphere is r² - |x|², and s is [1, 0, 0]: values anyone can check by hand.
        let script = "import { evaluate, params, attributes } from './module.mjs';\n\
                      const at = (x, a) => { const { f, s } = evaluate(x, a); return [f, ...s].join(' '); };\n\
                      console.log(params, attributes, at([1, 2, 2], [3]), '|', at([0, 0, 0], [2]), '|', at([4, 0, 0], [3]));\n";
        if let Some(out) = node(&reply.body, script) {
            assert_eq!(out.trim(), "1 3 0 1 0 0 | 4 1 0 0 | -7 1 0 0", "compact: {compact}");
        }
    }
    assert!(sizes[1] < sizes[0], "compact output is not smaller: {sizes:?}");
}

#[test]
fn shaders_are_codegens_with_the_estimate_over_every_parameter_setting() {
    let server = start();
    let reply = server.post("/api/convert", &json!({ "source": BALL, "to": "glsl" }));
    assert_eq!(reply.status, 200, "{}", String::from_utf8_lossy(&reply.body));
    assert_eq!(reply.content_type, "text/plain; charset=utf-8");
    let program = hyperfun::compile(&hyperfun::SourceFile::new("model.hf", BALL)).program.unwrap();
    let model = lower::compile::compile_model(&program, 0).unwrap();
    let options = codegen::Options { object: Some("ball".into()), ..Default::default() };
    let (params, _) = hyperfun::params::parse(BALL);
    let scene = codegen::glsl::Scene { bbox: [-10.0, -10.0, -10.0, 10.0, 10.0, 10.0], params };
    let expected = codegen::glsl::generate(&model, &options, &scene).unwrap();
    assert_eq!(String::from_utf8(reply.body).unwrap(), expected);
}

#[test]
fn objects_are_chosen_by_name() {
    let server = start();
    let two = "first(x[3], a[1]) { first = 1 - x[1]^2; }\nsecond(x[3], a[1]) { second = 4 - x[2]^2; }\n";
    let reply = server.post("/api/convert", &json!({ "source": two, "to": "js", "object": "SECOND" }));
    assert_eq!(reply.status, 200);
    let text = String::from_utf8(reply.body).unwrap();
    assert!(text.contains("object `second`"), "{}", &text[..200]);
    let script = "import { evaluate } from './module.mjs';\nconsole.log(evaluate([0, 1, 0]).f);\n";
    if let Some(out) = node(text.as_bytes(), script) {
        assert_eq!(out.trim(), "3");
    }
    let unknown = server.post("/api/convert", &json!({ "source": two, "to": "js", "object": "third" }));
    assert_eq!(unknown.status, 422);
    assert!(unknown.error().contains("third"), "{}", unknown.error());
}

#[test]
fn a_broken_model_answers_400_with_the_diagnostics_compile_reports() {
    let server = start();
    let broken = "m(x[3], a[1])\n{\n  r = q;\n  m = sqrt(1, 2);\n}\n";
    let compiled = server.post("/api/compile", &json!({ "source": broken })).json();
    for to in ["js", "glsl"] {
        let reply = server.post("/api/convert", &json!({ "source": broken, "to": to }));
        assert_eq!(reply.status, 400);
        assert_eq!(reply.error(), "the model does not compile");
        assert_eq!(reply.json()["diagnostics"], compiled["diagnostics"]);
        assert_eq!(reply.json()["diagnostics"][0]["line"], 3);
    }
}

#[test]
fn bad_requests_are_refused_with_their_reasons() {
    let server = start_with(Limits { source_bytes: 4096, operations: 1000, ..Limits::default() });
    let wrong = server.post("/api/convert", &json!({ "source": BALL, "to": "wasm" }));
    assert_eq!(wrong.status, 422);
    wrong.error();
    assert_eq!(server.post("/api/convert", &json!({ "to": "js" })).status, 422);
    let long = format!("{BALL}--{}\n", "x".repeat(5000));
    assert_eq!(server.post("/api/convert", &json!({ "source": long, "to": "js" })).status, 413);
    let heavy = server.post("/api/convert", &json!({ "source": heavy_model(), "to": "js" }));
    assert_eq!(heavy.status, 422);
    assert!(heavy.error().contains("too complex"), "{}", heavy.error());
}

#[test]
fn shaders_of_models_too_heavy_to_estimate_are_refused() {
    let server = start();
    let reply = server.post("/api/convert", &json!({ "source": heavy_model(), "to": "glsl" }));
    assert_eq!(reply.status, 422);
    assert!(reply.error().contains("ray-marching"), "{}", reply.error());
    // The JavaScript module of the same model is fine.
    assert_eq!(server.post("/api/convert", &json!({ "source": heavy_model(), "to": "js" })).status, 200);
}

#[test]
fn a_slow_estimate_stops_at_the_time_limit_and_frees_its_worker() {
    let server = start_with(Limits { time: Duration::from_millis(300), workers: 1, ..Limits::default() });
    // 41 parameter settings of a few hundred operations each: far longer than the limit.
    let mut source: String = (1..=20).map(|i| format!("-- @param a[{i}] p{i} 0..1 = 0.5\n")).collect();
    source.push_str("m(x[3], a[20])\n{\n  r = 0;\n  i = 1;\n  while i < 300 loop\n    r = r + sin(x[1] * i + a[1]) * cos(x[2] + a[2]);\n    i = i + 1;\n  endloop;\n  m = r;\n}\n");
    let started = Instant::now();
    let reply = server.post("/api/convert", &json!({ "source": source, "to": "glsl" }));
    assert_eq!(reply.status, 504, "{}", String::from_utf8_lossy(&reply.body));
    assert!(started.elapsed() < Duration::from_secs(4), "{:?}", started.elapsed());
    // The worker is free again once the setting in progress ends.
    let deadline = Instant::now() + Duration::from_secs(30);
    loop {
        let next = server.post("/api/convert", &json!({ "source": BALL, "to": "js" }));
        if next.status == 200 {
            break;
        }
        assert!(Instant::now() < deadline, "the worker stayed busy: {}", next.status);
        std::thread::sleep(Duration::from_millis(200));
    }
}
