//! The saved-model routes against a real server: create, read, save, versions, delete, and
//! the errors for unknown ids, bad versions and bad bodies.

mod common;

use common::{start, BALL};
use serde_json::json;

#[test]
fn create_read_save_list_versions_delete() {
    let server = start();
    assert_eq!(server.get("/api/models").json(), json!({ "models": [] }));

    let created = server.post("/api/models", &json!({ "name": "ball", "source": BALL }));
    assert_eq!(created.status, 201);
    let id = created.json()["id"].as_i64().unwrap();
    assert_eq!(created.json()["version"], 1);

    let read = server.get(&format!("/api/models/{id}")).json();
    assert_eq!(
        (read["name"].as_str(), read["version"].as_u64(), read["source"].as_str()),
        (Some("ball"), Some(1), Some(BALL))
    );
    assert!(read["updated"].as_str().unwrap().ends_with('Z'));

    let saved = server.put(&format!("/api/models/{id}"), &json!({ "source": "two" }));
    assert_eq!(saved.status, 200);
    assert_eq!(saved.json(), json!({ "id": id, "version": 2 }));
    let renamed = server.put(&format!("/api/models/{id}"), &json!({ "source": "three", "name": "sphere" })).json();
    assert_eq!(renamed["version"], 3);

    let list = server.get("/api/models").json();
    let models = list["models"].as_array().unwrap();
    assert_eq!(models.len(), 1);
    assert_eq!(
        (models[0]["id"].as_i64(), models[0]["name"].as_str(), models[0]["version"].as_u64()),
        (Some(id), Some("sphere"), Some(3))
    );

    let versions = server.get(&format!("/api/models/{id}/versions")).json();
    let versions = versions["versions"].as_array().unwrap();
    let numbers: Vec<u64> = versions.iter().map(|v| v["version"].as_u64().unwrap()).collect();
    assert_eq!(numbers, [1, 2, 3]);
    assert_eq!(versions[0]["bytes"], BALL.len());
    assert!(versions[2]["created"].is_string());

    let first = server.get(&format!("/api/models/{id}/versions/1")).json();
    assert_eq!(
        (first["source"].as_str(), first["name"].as_str(), first["version"].as_u64()),
        (Some(BALL), Some("ball"), Some(1))
    );
    assert!(first["created"].is_string());
    assert_eq!(server.get(&format!("/api/models/{id}")).json()["source"], "three");

    assert_eq!(server.delete(&format!("/api/models/{id}")).status, 204);
    assert_eq!(server.get("/api/models").json(), json!({ "models": [] }));
    assert_eq!(server.get(&format!("/api/models/{id}")).status, 404);
    assert_eq!(server.delete(&format!("/api/models/{id}")).status, 404);
}

#[test]
fn unknown_ids_and_versions() {
    let server = start();
    let id = server.post("/api/models", &json!({ "name": "m", "source": "" })).json()["id"].as_i64().unwrap();
    for path in ["/api/models/999", "/api/models/999/versions", "/api/models/999/versions/1"] {
        let reply = server.get(path);
        assert_eq!(reply.status, 404, "{path}");
        assert!(reply.error().contains("999"));
    }
    assert_eq!(server.put("/api/models/999", &json!({ "source": "" })).status, 404);
    let missing = server.get(&format!("/api/models/{id}/versions/7"));
    assert_eq!(missing.status, 404);
    assert!(missing.error().contains("no version 7"));
    for bad in
        [format!("/api/models/{id}/versions/-1"), format!("/api/models/{id}/versions/x"), "/api/models/abc".to_string()]
    {
        let reply = server.get(&bad);
        assert_eq!(reply.status, 400, "{bad}");
        reply.error();
    }
}

#[test]
fn bad_bodies_are_clear_4xx() {
    let server = start();
    let malformed = server.post_raw("/api/models", b"{\"name\": ");
    assert_eq!(malformed.status, 400);
    assert!(malformed.error().contains("not valid JSON"));
    let wrong_type = server.post("/api/models", &json!({ "name": 5, "source": "" }));
    assert_eq!(wrong_type.status, 422);
    assert!(wrong_type.error().contains("invalid type"));
    let missing = server.post("/api/models", &json!({ "name": "m" }));
    assert_eq!(missing.status, 422);
    assert!(missing.error().contains("source"));
    assert_eq!(server.post("/api/models", &json!({ "name": "  ", "source": "" })).status, 422);
    assert_eq!(server.post("/api/models", &json!({ "name": "x".repeat(201), "source": "" })).status, 422);
    let wrong_method = server.put("/api/models", &json!({}));
    assert_eq!(wrong_method.status, 405);
    wrong_method.error();
}

#[test]
fn oversized_bodies_and_sources_are_413() {
    let server = start();
    let body = format!("{{\"name\": \"big\", \"source\": \"{}\"}}", "x".repeat(3 << 20));
    let reply = server.post_raw("/api/models", body.as_bytes());
    assert_eq!(reply.status, 413);
    assert!(reply.error().contains("limit"));
    // Within the body limit, past the source limit.
    let reply = server.post("/api/models", &json!({ "name": "big", "source": "x".repeat((1 << 20) + 1) }));
    assert_eq!(reply.status, 413);
    assert!(reply.error().contains("source"));
    assert_eq!(server.get("/api/models").json()["models"].as_array().unwrap().len(), 0);
}
