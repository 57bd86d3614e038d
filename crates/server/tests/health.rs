//! `/api/health` tells a busy server from an idle one and answers at once while the pool is
//! full; the store's quick query and the caches' bytes are in it.

mod common;

use std::time::{Duration, Instant};

use serde_json::json;
use server::ServerLimits;

#[test]
fn health_reports_the_pool_and_the_store_and_answers_at_once_when_busy() {
    let limits = ServerLimits { workers: 1, queue: 2, time: Duration::from_secs(4), ..ServerLimits::default() };
    let server = common::start_with(limits);
    let idle = server.get("/api/health");
    assert_eq!(idle.status, 200);
    let body = idle.json();
    assert_eq!(body["ok"], true);
    assert_eq!(body["pool"], json!({ "workers": 1, "busy": 0, "queued": 0, "stuck": 0 }));
    assert_eq!(body["store"]["ok"], true, "{body}");
    assert!(body["memory"]["compiled_bytes"].is_u64(), "{body}");
    // Two heavy meshes: one on the only worker, one waiting for it.
    let heavy = json!({ "source": common::heavy_model(), "resolution": 96 });
    std::thread::scope(|scope| {
        let meshes: Vec<_> = (0..2).map(|_| scope.spawn(|| server.post("/api/mesh", &heavy).status)).collect();
        let started = Instant::now();
        let busy = loop {
            let asked = Instant::now();
            let health = server.get("/api/health");
            let took = asked.elapsed();
            assert_eq!(health.status, 200, "a busy server is healthy");
            assert!(took < Duration::from_millis(250), "health took {took:?} while busy");
            let body = health.json();
            if body["pool"]["busy"] == 1 && body["pool"]["queued"] == 1 {
                break body;
            }
            assert!(started.elapsed() < Duration::from_secs(10), "the pool never showed both jobs: {body}");
            std::thread::sleep(Duration::from_millis(20));
        };
        assert_eq!((busy["ok"].clone(), busy["pool"]["stuck"].clone()), (json!(true), json!(0)), "{busy}");
        for mesh in meshes {
            assert!([200, 503, 504].contains(&mesh.join().unwrap()));
        }
    });
    assert_eq!(server.get("/api/health").json()["pool"], json!({ "workers": 1, "busy": 0, "queued": 0, "stuck": 0 }));
}
