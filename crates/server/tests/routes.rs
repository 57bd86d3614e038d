//! Health, examples, compile and the static client against a real server.

mod common;

use common::{start, BALL};
use serde_json::json;

#[test]
fn health() {
    let reply = start().get("/api/health");
    assert_eq!(reply.status, 200);
    assert_eq!(reply.json()["ok"], true);
    assert!(reply.json()["version"].is_string());
}

#[test]
fn examples_are_listed_with_their_sources() {
    let list = start().get("/api/examples").json();
    let examples = list["examples"].as_array().unwrap();
    assert!(examples.len() >= 10);
    let android = examples.iter().find(|e| e["name"] == "android").expect("android is bundled");
    assert_eq!(android["file"], "android.hf");
    assert!(android["description"].as_str().unwrap().contains("android"));
    assert!(android["source"].as_str().unwrap().contains("my_model"));
}

#[test]
fn compile_reports_diagnostics_at_line_and_column() {
    let server = start();
    let broken = "m(x[3], a[1])\n{\n  r = q;\n  m = sqrt(1, 2);\n}\n";
    let report = server.post("/api/compile", &json!({ "source": broken })).json();
    assert_eq!(report["ok"], false);
    let first = &report["diagnostics"][0];
    assert_eq!((first["line"].as_u64(), first["col"].as_u64()), (Some(3), Some(7)));
    assert_eq!((first["end_line"].as_u64(), first["end_col"].as_u64()), (Some(3), Some(8)));
    assert_eq!(first["severity"], "error");
    assert!(first["message"].as_str().unwrap().contains("unknown name `q`"));
    assert_eq!(report["diagnostics"][1]["line"], 4);

    let good = server.post("/api/compile", &json!({ "source": BALL })).json();
    assert_eq!(good["ok"], true);
    assert_eq!(good["diagnostics"], json!([]));
    assert_eq!(good["objects"], json!(["ball"]));
    assert_eq!(good["s_dim"], 3);
    assert_eq!(
        good["params"],
        json!([{ "index": 1, "name": "radius", "min": 1.0, "max": 5.0, "default": 3.0, "description": "" }])
    );
}

#[test]
fn compile_survives_hostile_sources() {
    let server = start();
    for source in
        ["(".repeat(200_000), "m(x[3]) { m = ".to_string() + &"-".repeat(100_000) + "1; }", "\u{0}\u{feff}é".into()]
    {
        let reply = server.post("/api/compile", &json!({ "source": source }));
        assert_eq!(reply.status, 200);
        assert_eq!(reply.json()["ok"], false);
    }
    assert_eq!(server.get("/api/health").status, 200);
}

#[test]
fn the_client_is_served_at_the_root() {
    let server = start();
    let index = server.get("/");
    assert_eq!(index.status, 200);
    assert_eq!(index.content_type, "text/html; charset=utf-8");
    assert!(String::from_utf8_lossy(&index.body).contains("<html"));
    assert_eq!(server.get("/index.html").body, index.body);
    assert_eq!(server.get("/no-such-file.js").status, 404);
    let api = server.get("/api/nothing");
    assert_eq!(api.status, 404);
    api.error();
}
