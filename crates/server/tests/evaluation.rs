//! Slices and the evaluation limits against a real server: pictures where the model is, bad
//! values, models that do not compile, the time limit, the full pool, that a heavy mesh
//! stalls neither health nor compile requests, that expensive compiles stop (over budget or
//! at the deadline) and free their workers, and that a garbage source gets a short report.

mod common;

use std::time::{Duration, Instant};

use common::{heavy_model, start, start_with, Reply, Server, Slice, BALL};
use serde_json::json;
use server::ServerLimits;

#[test]
fn a_slice_is_coloured_inside_and_clear_outside() {
    let server = start();
    let reply = server.post(
        "/api/slice",
        &json!({ "source": BALL, "point": [0, 0, 0], "normal": [0, 0, 1], "extent": 5, "resolution": 16 }),
    );
    assert_eq!(reply.status, 200, "{}", String::from_utf8_lossy(&reply.body));
    assert_eq!(reply.content_type, "application/octet-stream");
    let slice = Slice::parse(&reply.body);
    assert_eq!(slice.size, 16);
    assert_eq!((slice.u, slice.v), ([0.0, -1.0, 0.0], [1.0, 0.0, 0.0]));
    // The ball has radius 3 in a square of half-size 5: red in the middle, clear at corners.
    assert_eq!(slice.pixel(8, 8), [255, 0, 0, 255]);
    assert_eq!(slice.pixel(0, 0)[3], 0);
    assert_eq!(slice.pixel(15, 15)[3], 0);
    let inside = slice.pixels.iter().filter(|p| p[3] == 255).count() as f64;
    // Pixels of 10/16 units: the disc of radius 3 covers about pi * 9 / 0.39 of them.
    assert!((inside - std::f64::consts::PI * 9.0 / 0.390625).abs() < 8.0, "{inside}");

    // A larger radius from the parameters, and the default colour without s[3].
    let wide = Slice::parse(
        &server.post("/api/slice", &json!({ "source": BALL, "params": [4.9], "extent": 5, "resolution": 16 })).body,
    );
    assert!(wide.pixels.iter().filter(|p| p[3] == 255).count() as f64 > inside * 2.0);
    let plain = "m(x[3], a[1]) { m = 4 - x[1]*x[1] - x[2]*x[2] - x[3]*x[3]; }";
    let green = Slice::parse(&server.post("/api/slice", &json!({ "source": plain, "resolution": 8 })).body);
    assert_eq!(green.pixel(4, 4), [50, 200, 80, 255]);
}

#[test]
fn slice_values_out_of_range_are_422() {
    let server = start();
    for bad in [
        json!({ "source": BALL, "resolution": 7 }),
        json!({ "source": BALL, "resolution": 513 }),
        json!({ "source": BALL, "resolution": 16, "normal": [0, 0, 0] }),
        json!({ "source": BALL, "resolution": 16, "extent": -1 }),
        json!({ "source": BALL, "resolution": "many" }),
        json!({ "source": BALL, "resolution": 16, "object": "nothing" }),
    ] {
        let reply = server.post("/api/slice", &bad);
        assert_eq!(reply.status, 422, "{bad}");
        reply.error();
    }
}

#[test]
fn evaluating_a_broken_model_is_400_with_diagnostics() {
    let server = start();
    for route in ["/api/slice", "/api/mesh", "/api/export"] {
        let reply =
            server.post(route, &json!({ "source": "m(x[3], a[1]) {\n  m = q;\n}", "resolution": 16, "format": "obj" }));
        assert_eq!(reply.status, 400, "{route}");
        let body = reply.json();
        assert_eq!(body["error"], "the model does not compile");
        assert_eq!(
            (body["diagnostics"][0]["line"].as_u64(), body["diagnostics"][0]["col"].as_u64()),
            (Some(2), Some(7))
        );
    }
}

#[test]
fn models_past_the_complexity_limit_are_422() {
    let server = start_with(ServerLimits { operations: 1000, ..ServerLimits::default() });
    let reply = server.post("/api/slice", &json!({ "source": heavy_model(), "resolution": 8 }));
    assert_eq!(reply.status, 422);
    assert!(reply.error().contains("too complex"));
}

#[test]
fn evaluation_past_the_time_limit_is_504_and_frees_its_worker() {
    let server = start_with(ServerLimits { time: Duration::from_millis(500), workers: 1, ..ServerLimits::default() });
    for (route, resolution) in [("/api/mesh", 512), ("/api/slice", 512), ("/api/export", 256)] {
        let started = Instant::now();
        let reply = server.post(route, &json!({ "source": heavy_model(), "resolution": resolution, "format": "glb" }));
        assert_eq!(reply.status, 504, "{route}: {}", String::from_utf8_lossy(&reply.body));
        assert!(reply.error().contains("limit"));
        assert!(started.elapsed() < Duration::from_secs(3), "{route}: {:?}", started.elapsed());
        // The single worker is free again soon: the job stopped, it did not run on to the end
        // (meshing this model at this resolution takes far longer than the wait allowed).
        let next = soon_ok(&server, "/api/slice", &json!({ "source": BALL, "resolution": 8 }));
        assert_eq!(next.status, 200, "after {route}: {}", String::from_utf8_lossy(&next.body));
    }
}

#[test]
fn a_heavy_mesh_stalls_neither_health_nor_compile_and_a_full_pool_is_503() {
    let limits = ServerLimits { workers: 1, queue: 0, time: Duration::from_secs(4), ..ServerLimits::default() };
    let server = std::sync::Arc::new(start_with(limits));
    let heavy = {
        let server = server.clone();
        std::thread::spawn(move || {
            server.post("/api/mesh", &json!({ "source": heavy_model(), "resolution": 512 })).status
        })
    };
    // Let the heavy request reach its worker.
    std::thread::sleep(Duration::from_millis(500));
    for _ in 0..5 {
        let started = Instant::now();
        assert_eq!(server.get("/api/health").status, 200);
        assert_eq!(server.post("/api/compile", &json!({ "source": BALL })).json()["ok"], true);
        assert!(started.elapsed() < Duration::from_millis(500), "{:?}", started.elapsed());
    }
    let refused = server.post("/api/mesh", &json!({ "source": BALL, "resolution": 8 }));
    assert_eq!(refused.status, 503);
    refused.error();
    assert_eq!(heavy.join().unwrap(), 504);
    assert_eq!(soon_ok(&server, "/api/mesh", &json!({ "source": BALL, "resolution": 8 })).status, 200);
}

/// 40 objects, each calling the previous one twice: the lowering's work doubles per level.
const DOUBLING_CHAIN: &str = include_str!("../../lower/tests/models/doubling_chain.hf");

#[test]
fn expensive_compiles_fail_over_budget_and_leave_the_pool_free() {
    let server = std::sync::Arc::new(start_with(ServerLimits { workers: 2, ..ServerLimits::default() }));
    let heavy: Vec<_> = (0..2)
        .map(|_| {
            let server = server.clone();
            std::thread::spawn(move || server.post("/api/mesh", &json!({ "source": DOUBLING_CHAIN, "resolution": 8 })))
        })
        .collect();
    for reply in heavy {
        let reply = reply.join().unwrap();
        assert_eq!(reply.status, 422, "{}", String::from_utf8_lossy(&reply.body));
        let error = reply.error();
        assert!(error.contains("too large to compile") && error.contains("at line"), "{error}");
    }
    let started = Instant::now();
    let cheap = server.post("/api/mesh", &json!({ "source": BALL, "resolution": 8 }));
    assert_eq!(cheap.status, 200, "{}", String::from_utf8_lossy(&cheap.body));
    // Loose, for a shared machine: before the budget these held their workers for minutes.
    assert!(started.elapsed() < Duration::from_secs(5), "{:?}", started.elapsed());
}

#[test]
fn a_compile_past_the_time_limit_is_504_and_frees_its_worker() {
    // The budget's ten million steps take twice this deadline or more.
    let server = start_with(ServerLimits { time: Duration::from_millis(250), workers: 1, ..ServerLimits::default() });
    for _ in 0..2 {
        let reply = server.post("/api/mesh", &json!({ "source": DOUBLING_CHAIN, "resolution": 8 }));
        assert_eq!(reply.status, 504, "{}", String::from_utf8_lossy(&reply.body));
    }
    let next = soon_ok(&server, "/api/mesh", &json!({ "source": BALL, "resolution": 8 }));
    assert_eq!(next.status, 200, "{}", String::from_utf8_lossy(&next.body));
}

#[test]
fn a_million_bad_characters_compile_to_a_short_report() {
    let server = start();
    let reply = server.post("/api/compile", &json!({ "source": "$".repeat(1_000_000) }));
    assert_eq!(reply.status, 200, "{}", String::from_utf8_lossy(&reply.body[..reply.body.len().min(500)]));
    assert!(reply.body.len() < 50_000, "{} bytes", reply.body.len());
    let report = reply.json();
    assert_eq!(report["ok"], false);
    let diagnostics = report["diagnostics"].as_array().unwrap();
    assert_eq!(diagnostics.len(), hyperfun::MAX_DIAGNOSTICS + 1);
    assert!(diagnostics.last().unwrap()["message"].as_str().unwrap().starts_with("too many errors"));

    let vm = "_0 var-x\n_1 const 2.5\n_2 add _0 _1\n".repeat(1000);
    let report = server.post("/api/compile", &json!({ "source": vm })).json();
    assert_eq!(report["diagnostics"].as_array().unwrap().len(), 1, "{report}");
    assert!(report["diagnostics"][0]["message"].as_str().unwrap().contains("Fidget .vm file"), "{report}");
}

/// The reply to a request retried while the server says it is busy, for at most five seconds
/// (a stopped job may take a moment to give its worker back on a loaded machine).
fn soon_ok(server: &Server, route: &str, body: &serde_json::Value) -> Reply {
    let started = Instant::now();
    loop {
        let reply = server.post(route, body);
        if reply.status != 503 || started.elapsed() > Duration::from_secs(5) {
            return reply;
        }
        std::thread::sleep(Duration::from_millis(50));
    }
}

#[test]
fn deeply_nested_models_are_answered_not_crashed() {
    let server = start();
    let nested = |depth: usize| {
        let expr = format!("{}1 - x[1]*x[1]{}", "sin(".repeat(depth), ")".repeat(depth));
        format!("m(x[3], a[1]) {{ m = {expr}; }}")
    };
    // Each object calls the one before: the compiler inlines the whole chain.
    let chain = |depth: usize| {
        let mut source = "o0(x[3], a[1]) { o0 = 1 - x[1]*x[1]; }\n".to_string();
        for i in 1..depth {
            source += &format!("o{i}(x[3], a[1]) {{ o{i} = o{}(x, a); }}\n", i - 1);
        }
        source + &format!("my_model(x[3], a[1]) {{ my_model = o{}(x, a); }}\n", depth - 1)
    };
    for (source, expected) in [(nested(150), 200), (nested(100_000), 400), (chain(1000), 200), (chain(3000), 422)] {
        for route in ["/api/slice", "/api/mesh"] {
            let reply = server.post(route, &json!({ "source": source, "resolution": 8 }));
            assert_eq!(
                reply.status,
                expected,
                "{route}: {}",
                String::from_utf8_lossy(&reply.body[..reply.body.len().min(300)])
            );
        }
    }
    assert_eq!(server.get("/api/health").status, 200);
}
