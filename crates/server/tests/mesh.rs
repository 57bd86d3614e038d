//! Meshes and exports against a real server: bad requests are refused; meshing itself is not
//! built in yet (501).

mod common;

use common::{start, BALL};
use serde_json::json;

#[test]
fn mesh_and_export_answer_501_until_meshing_is_built_in() {
    let server = start();
    for route in ["/api/mesh", "/api/export"] {
        let reply = server.post(route, &json!({ "source": BALL, "resolution": 16, "format": "glb" }));
        assert_eq!(reply.status, 501, "{route}");
        assert!(reply.error().contains("meshing"));
    }
    let unknown = server.post("/api/export", &json!({ "source": BALL, "resolution": 12, "format": "dxf" }));
    assert_eq!(unknown.status, 422);
    assert!(unknown.json()["detail"]["formats"].as_array().unwrap().len() == 6);
}

#[test]
fn bad_mesh_requests_are_422() {
    let server = start();
    for bad in [
        json!({ "source": BALL, "resolution": 3 }),
        json!({ "source": BALL, "resolution": 513 }),
        json!({ "source": BALL }),
        json!({ "source": BALL, "resolution": 8, "bounds": [0, 0, 0, 0, 1, 1] }),
        json!({ "source": BALL, "resolution": 8, "bounds": [0, 0, 0, 1, 1] }),
        json!({ "source": BALL, "resolution": 8, "params": ["big"] }),
        json!({ "source": BALL, "resolution": 8, "object": "other" }),
    ] {
        let reply = server.post("/api/mesh", &bad);
        assert_eq!(reply.status, 422, "{bad}");
        reply.error();
    }
    assert_eq!(server.post_raw("/api/mesh", b"resolution=8").status, 400);
}
