//! `/api/adapt`, `/api/probe/download` and the `/api/session` WebSocket against a real server.

mod common;

use std::net::TcpStream;
use std::time::Duration;

use common::{start, Server, WireMesh, BALL};
use serde_json::{json, Value};
use tungstenite::stream::MaybeTlsStream;
use tungstenite::{Message, WebSocket};

/// A client with a fast GPU and a JavaScript engine fast enough to count as strong (but slow
/// enough that meshing even the ball takes it longer than ray marching), on a link of `mbps`.
fn strong(mbps: f64) -> Value {
    json!({ "webgl": 2, "renderer": "ANGLE (NVIDIA GeForce RTX 3060)", "bandwidth_mbps": mbps, "latency_ms": 20,
            "cores": 8, "memory_gb": 8, "device": "desktop", "gpu_frame_ms": 0.5, "js_score": 100 })
}

fn adapt(server: &Server, body: Value) -> Value {
    let reply = server.post("/api/adapt", &body);
    assert_eq!(reply.status, 200, "{}", String::from_utf8_lossy(&reply.body));
    reply.json()
}

#[test]
fn no_webgl_gets_pictures_with_the_reason() {
    let server = start();
    let answer = adapt(&server, json!({ "profile": { "webgl": 0, "device": "mobile" }, "source": BALL }));
    assert_eq!(answer["mode"], "server-images");
    assert!(
        answer["reason"].as_str().unwrap().starts_with("WebGL is not available, so the server sends pictures"),
        "{answer}"
    );
    let estimates = answer["estimates"].as_object().unwrap();
    assert_eq!(
        estimates.keys().collect::<Vec<_>>(),
        ["client-mesh", "client-raymarch", "server-images", "server-mesh"]
    );
    assert!(estimates["server-images"].as_f64().unwrap() > 0.0);
    assert!(estimates["client-raymarch"].is_null() && estimates["server-mesh"].is_null());
}

#[test]
fn a_strong_client_on_a_slow_link_ray_marches_the_ball() {
    let server = start();
    let answer = adapt(&server, json!({ "profile": strong(1.0), "source": BALL }));
    assert_eq!(answer["mode"], "client-raymarch", "{answer}");
    assert!(answer["reason"].as_str().unwrap().contains("cross the 1 Mbit/s link"), "{answer}");
    let estimates = &answer["estimates"];
    for mode in ["server-images", "server-mesh", "client-mesh", "client-raymarch"] {
        assert!(estimates[mode].as_f64().unwrap() > 20.0, "{mode}: {answer}");
    }
    // A faster link makes every mode faster.
    let fast = adapt(&server, json!({ "profile": strong(50.0), "source": BALL }));
    for mode in ["server-images", "server-mesh", "client-mesh", "client-raymarch"] {
        assert!(fast["estimates"][mode].as_f64() < estimates[mode].as_f64(), "{mode}");
    }
}

#[test]
fn the_cost_matches_the_real_mesh_and_code() {
    let server = start();
    let cost = adapt(&server, json!({ "profile": {}, "source": BALL }))["cost"].clone();
    // The expected mesh at 96 against the mesh the server really makes at 96.
    let real = server.post("/api/mesh", &json!({ "source": BALL, "resolution": cost["mesh_resolution"] }));
    assert_eq!(real.status, 200);
    let mesh = WireMesh::parse(&real.body);
    let ratio = cost["mesh_triangles"].as_f64().unwrap() / mesh.triangles.len() as f64;
    assert!(
        (0.8..1.25).contains(&ratio),
        "estimated {} triangles, made {}",
        cost["mesh_triangles"],
        mesh.triangles.len()
    );
    let bytes = cost["mesh_bytes"].as_f64().unwrap() / real.body.len() as f64;
    assert!((0.8..1.25).contains(&bytes), "estimated {} bytes, sent {}", cost["mesh_bytes"], real.body.len());
    // The code sizes are those of the compact module and shader of the same model.
    let file = hyperfun::SourceFile::new("ball.hf", BALL);
    let program = hyperfun::compile(&file).program.unwrap();
    let model = lower::compile::compile_with(&program, 0, lower::compile::Params::Fixed(&[3.0])).unwrap();
    let options = codegen::Options { compact: true, ..Default::default() };
    assert_eq!(cost["js_bytes"], codegen::js::generate(&model, &options).unwrap().len());
    assert_eq!(cost["tape_ops"], model.tape().len());
    assert_eq!(cost["attributes"], 3);
    let scene = codegen::glsl::Scene { bbox: [-10.0, -10.0, -10.0, 10.0, 10.0, 10.0], params: Vec::new() };
    let shader = codegen::glsl::generate(&model, &options, &scene).unwrap().len() as f64;
    let ratio = cost["shader_bytes"].as_f64().unwrap() / shader;
    assert!((0.9..1.1).contains(&ratio), "estimated {} shader bytes, generated {shader}", cost["shader_bytes"]);
    assert!(cost["server_mesh_ms"].as_f64().unwrap() > 0.0 && cost["server_render_ms_per_mpx"].as_f64().unwrap() > 0.0);
}

#[test]
fn a_saved_model_is_adapted_by_its_id() {
    let server = start();
    let created = server.post("/api/models", &json!({ "name": "ball", "source": BALL })).json();
    let by_id = adapt(&server, json!({ "profile": strong(1.0), "model": created["id"] }));
    let by_source = adapt(&server, json!({ "profile": strong(1.0), "source": BALL }));
    assert_eq!(by_id["mode"], by_source["mode"]);
    assert_eq!(by_id["cost"]["mesh_triangles"], by_source["cost"]["mesh_triangles"]);
    let missing = server.post("/api/adapt", &json!({ "profile": {}, "model": 9999 }));
    assert_eq!(missing.status, 404);
    assert!(missing.error().contains("9999"));
}

#[test]
fn malformed_requests_get_clear_errors() {
    let server = start();
    for (body, status, words) in [
        (json!({ "profile": { "webgl": 3 }, "source": BALL }), 400, "`webgl` must be 0, 1 or 2"),
        (json!({ "profile": { "bandwidth_mbps": "fast" }, "source": BALL }), 400, "the profile is malformed"),
        (json!({ "profile": { "bandwidth_mbps": -2 }, "source": BALL }), 400, "bandwidth_mbps"),
        (json!({ "profile": { "device": "fridge" }, "source": BALL }), 400, "fridge"),
        (json!({ "profile": [1, 2], "source": BALL }), 400, "the profile is malformed"),
        (json!({ "source": BALL }), 400, "no `profile`"),
        (json!({ "profile": {} }), 422, "give `source` (its text) or `model`"),
        (json!({ "profile": {}, "source": BALL, "model": 1 }), 422, "not both"),
        (json!({ "profile": {}, "model": "one" }), 422, "does not fit"),
        (json!({ "profile": {}, "source": "m(x[3]) { m = q; }" }), 400, "does not compile"),
    ] {
        let reply = server.post("/api/adapt", &body);
        assert_eq!(reply.status, status, "{body}: {}", String::from_utf8_lossy(&reply.body));
        assert!(reply.error().contains(words), "{body}: {}", reply.error());
    }
    assert_eq!(server.post_raw("/api/adapt", b"{\"profile\": ").status, 400);
}

#[test]
fn probe_downloads_are_random_capped_and_uncached() {
    let server = start();
    let small = server.get("/api/probe/download?bytes=100000");
    assert_eq!((small.status, small.body.len()), (200, 100_000));
    assert_eq!(small.content_type, "application/octet-stream");
    let again = server.get("/api/probe/download?bytes=100000");
    assert_ne!(small.body, again.body, "each probe is fresh");
    let zeros = small.body.iter().filter(|&&b| b == 0).count();
    assert!(zeros < 1000, "{zeros} zero bytes in 100000");
    let capped = server.get("/api/probe/download?bytes=999999999999");
    assert_eq!(capped.body.len(), 16 << 20);
    assert_eq!(server.get("/api/probe/download").body.len(), 64 << 10);
    let bad = server.get("/api/probe/download?bytes=lots");
    assert_eq!(bad.status, 400);
    assert!(bad.error().contains("bytes"));
}

#[test]
fn probe_downloads_say_not_to_cache() {
    let server = start();
    let response = ureq::get(format!("{}/api/probe/download?bytes=10", server.base)).call().unwrap();
    assert_eq!(response.headers()["cache-control"], "no-store");
    assert_eq!(response.headers()["content-length"], "10");
}

type Socket = WebSocket<MaybeTlsStream<TcpStream>>;

fn connect(server: &Server) -> Socket {
    let url = format!("{}/api/session", server.base.replacen("http", "ws", 1));
    let (socket, _) = tungstenite::connect(url).expect("the session opens");
    if let MaybeTlsStream::Plain(stream) = socket.get_ref() {
        stream.set_read_timeout(Some(Duration::from_secs(120))).unwrap();
    }
    socket
}

fn send(socket: &mut Socket, message: Value) {
    socket.send(Message::text(message.to_string())).unwrap();
}

fn receive(socket: &mut Socket) -> Value {
    loop {
        match socket.read().expect("an answer") {
            Message::Text(text) => return serde_json::from_str(text.as_str()).unwrap(),
            Message::Ping(_) | Message::Pong(_) => continue,
            other => panic!("unexpected {other:?}"),
        }
    }
}

#[test]
fn a_session_answers_pings_and_decides_with_hysteresis() {
    let server = start();
    let mut socket = connect(&server);
    send(&mut socket, json!({ "type": "ping", "t": 12.5 }));
    assert_eq!(receive(&mut socket), json!({ "type": "pong", "t": 12.5 }));
    // A profile alone is kept until the model comes; the ping after it is answered first.
    send(&mut socket, json!({ "type": "profile", "profile": strong(1.0) }));
    send(&mut socket, json!({ "type": "ping", "t": 1 }));
    assert_eq!(receive(&mut socket)["type"], "pong");
    send(&mut socket, json!({ "type": "model", "source": BALL }));
    let first = receive(&mut socket);
    assert_eq!(
        (first["type"].as_str(), first["mode"].as_str(), first["switched"].as_bool()),
        (Some("decision"), Some("client-raymarch"), Some(true)),
        "{first}"
    );
    assert!(first["reason"].as_str().unwrap().contains("1 Mbit/s"));
    assert!(first["estimates"]["server-mesh"].as_f64().is_some());

    send(&mut socket, json!({ "type": "profile", "profile": strong(1.0) }));
    let same = receive(&mut socket);
    assert_eq!((same["mode"].as_str(), same["switched"].as_bool()), (Some("client-raymarch"), Some(false)));

    // WebGL gone: the mode changes at once.
    send(&mut socket, json!({ "type": "profile", "profile": { "webgl": 0 } }));
    let lost = receive(&mut socket);
    assert_eq!((lost["mode"].as_str(), lost["switched"].as_bool()), (Some("server-images"), Some(true)), "{lost}");

    // Back to the strong profile: ray marching is better, but takes over only after it lasts.
    let mut modes = Vec::new();
    for _ in 0..3 {
        send(&mut socket, json!({ "type": "profile", "profile": strong(1.0) }));
        modes.push(receive(&mut socket)["mode"].as_str().unwrap().to_string());
    }
    assert_eq!(modes, ["server-images", "server-images", "client-raymarch"], "switches on the third profile");

    // A second connection has its own decider.
    let mut other = connect(&server);
    send(&mut other, json!({ "type": "profile", "profile": strong(1.0) }));
    send(&mut other, json!({ "type": "model", "source": BALL }));
    assert_eq!(receive(&mut other)["switched"], true);
}

#[test]
fn a_session_takes_overrides_and_reports_bad_messages() {
    let server = start();
    let mut socket = connect(&server);
    send(&mut socket, json!({ "type": "profile", "profile": strong(1.0) }));
    send(&mut socket, json!({ "type": "model", "source": BALL }));
    assert_eq!(receive(&mut socket)["mode"], "client-raymarch");
    send(&mut socket, json!({ "type": "override", "mode": "server-mesh" }));
    let pinned = receive(&mut socket);
    assert_eq!((pinned["mode"].as_str(), pinned["switched"].as_bool()), (Some("server-mesh"), Some(true)));
    assert!(pinned["reason"].as_str().unwrap().starts_with("You chose server-mesh"), "{pinned}");
    send(&mut socket, json!({ "type": "profile", "profile": strong(0.5) }));
    assert_eq!(receive(&mut socket)["mode"], "server-mesh");
    send(&mut socket, json!({ "type": "override", "mode": null }));
    let lifted = receive(&mut socket);
    let fresh = adapt(&server, json!({ "profile": strong(0.5), "source": BALL }));
    assert_eq!(lifted["mode"], fresh["mode"], "lifting the override decides at once");
    assert_eq!(lifted["switched"], true);

    for (message, words) in [
        (json!({ "type": "override", "mode": "client-magic" }), "there is no mode `client-magic`"),
        (json!({ "type": "profile", "profile": { "webgl": 7 } }), "`webgl` must be 0, 1 or 2"),
        (json!({ "type": "dance" }), "not understood"),
        (json!({ "type": "model", "source": "m(x[3]) { m = q; }" }), "does not compile"),
        (json!({ "type": "model", "model": 424242 }), "there is no model 424242"),
        (json!({ "type": "model", "source": BALL, "model": 1 }), "not both"),
    ] {
        send(&mut socket, message.clone());
        let answer = receive(&mut socket);
        assert_eq!(answer["type"], "error", "{message}: {answer}");
        assert!(answer["error"].as_str().unwrap().contains(words), "{message}: {answer}");
    }
    let diagnostics = {
        send(&mut socket, json!({ "type": "model", "source": "m(x[3]) { m = q; }" }));
        receive(&mut socket)["diagnostics"].clone()
    };
    assert_eq!(diagnostics[0]["line"], 1);
    socket.send(Message::text("not json")).unwrap();
    assert_eq!(receive(&mut socket)["status"], 400);
    // The session is still alive after all that.
    send(&mut socket, json!({ "type": "ping", "t": "x" }));
    assert_eq!(receive(&mut socket)["t"], "x");
}

#[test]
fn the_session_route_without_a_websocket_is_a_json_400() {
    let reply = start().get("/api/session");
    assert_eq!(reply.status, 400);
    assert!(reply.error().contains("WebSocket"));
}

#[test]
fn a_model_too_slow_to_measure_stops_at_the_time_limit() {
    let server =
        common::start_with(server::ServerLimits { time: Duration::from_secs(1), ..server::ServerLimits::default() });
    let started = std::time::Instant::now();
    let reply = server.post("/api/adapt", &json!({ "profile": {}, "source": common::heavy_model() }));
    assert_eq!(reply.status, 504, "{}", String::from_utf8_lossy(&reply.body));
    assert!(started.elapsed() < Duration::from_secs(10), "{:?}", started.elapsed());
    // The measurement let go of its worker: the next request is answered.
    assert_eq!(server.post("/api/adapt", &json!({ "profile": {}, "source": BALL })).status, 200);
    let mut socket = connect(&server);
    send(&mut socket, json!({ "type": "model", "source": common::heavy_model() }));
    let answer = receive(&mut socket);
    assert_eq!((answer["type"].as_str(), answer["status"].as_u64()), (Some("error"), Some(504)), "{answer}");
}

/// Polls the progress of slides `key` until `done` holds (or a minute passes) and returns it.
fn progress_until(server: &Server, key: &str, done: impl Fn(&Value) -> bool) -> Value {
    let started = std::time::Instant::now();
    loop {
        let progress = server.get(&format!("/api/slides/{key}"));
        assert_eq!(progress.status, 200, "{}", String::from_utf8_lossy(&progress.body));
        let progress = progress.json();
        if done(&progress) {
            return progress;
        }
        assert!(started.elapsed() < Duration::from_secs(60), "the slides did not get there: {progress}");
        std::thread::sleep(Duration::from_millis(50));
    }
}

/// The slides a client would turn through, as its `slides` session message.
fn slides_message(deck: &Value) -> Value {
    let mut message = deck.clone();
    message["type"] = json!("slides");
    message["view"] = json!({ "azimuth": 120, "elevation": 0 });
    message
}

/// A session pinned to server-images on BALL that asks for `deck`; the socket and the deck's key.
fn deck_ahead(server: &Server, deck: Value) -> (Socket, String) {
    let mut socket = connect(server);
    send(&mut socket, json!({ "type": "override", "mode": "server-images" }));
    send(&mut socket, json!({ "type": "profile", "profile": strong(50.0) }));
    send(&mut socket, json!({ "type": "model", "source": BALL }));
    assert_eq!(receive(&mut socket)["mode"], "server-images");
    send(&mut socket, slides_message(&deck));
    let key = receive(&mut socket)["key"].as_str().unwrap().to_string();
    (socket, key)
}

#[test]
fn in_server_images_mode_the_slides_are_rendered_ahead_and_shared() {
    let server = start();
    let deck = json!({ "source": BALL, "params": [2.0], "grid": [6, 3], "size": [32, 24] });
    let mut socket = connect(&server);
    send(&mut socket, slides_message(&deck));
    send(&mut socket, json!({ "type": "profile", "profile": strong(1.0) }));
    send(&mut socket, json!({ "type": "model", "source": BALL }));
    assert_eq!(receive(&mut socket)["mode"], "client-raymarch");
    // Not in server-images mode: no slides (the pong comes next).
    send(&mut socket, json!({ "type": "ping", "t": 1 }));
    assert_eq!(receive(&mut socket)["type"], "pong");

    send(&mut socket, json!({ "type": "profile", "profile": { "webgl": 0 } }));
    assert_eq!(receive(&mut socket)["mode"], "server-images");
    let announced = receive(&mut socket);
    assert_eq!(announced["type"], "slides", "{announced}");
    let key = announced["key"].as_str().unwrap().to_string();
    assert_eq!((announced["grid"].clone(), announced["size"].clone()), (json!([6, 3]), json!([32, 24])));
    assert_eq!(announced["url"], format!("/api/slides/{key}/{{lon}}/{{lat}}"));
    // The page's own announcement of the same deck names the same slides.
    assert_eq!(server.post("/api/slides", &deck).json()["key"], key);

    // No slide is asked for, yet all 18 come to be kept, and the job ends.
    let done = progress_until(&server, &key, |p| p["kept"] == 18 && p["rendering_ahead"] == false);
    assert_eq!((done["views"].as_u64(), done["grid"].clone()), (Some(18), json!([6, 3])), "{done}");
    // Each is the picture of its view, as /api/render draws it.
    for (i, j) in [(2, 1), (0, 0), (5, 2)] {
        let slide = server.get(&format!("/api/slides/{key}/{i}/{j}"));
        let view = json!({ "azimuth": 60.0 * i as f64, "elevation": -90.0 + 90.0 * j as f64 });
        let render = server.post(
            "/api/render",
            &json!({ "source": BALL, "params": [2.0], "width": 32, "height": 24, "view": view, "format": "jpeg" }),
        );
        assert_eq!((slide.status, render.status), (200, 200));
        assert!(slide.body == render.body, "slide ({i}, {j}) is not the render of its view");
    }

    // A second client in that mode is given the same slides, all there already.
    let mut other = connect(&server);
    send(&mut other, json!({ "type": "profile", "profile": { "webgl": 0 } }));
    send(&mut other, json!({ "type": "model", "source": BALL }));
    assert_eq!(receive(&mut other)["mode"], "server-images");
    send(&mut other, slides_message(&deck));
    let shared = receive(&mut other);
    assert_eq!((shared["type"].as_str(), shared["key"].as_str()), (Some("slides"), Some(key.as_str())), "{shared}");
    let progress = server.get(&format!("/api/slides/{key}")).json();
    assert_eq!(
        (progress["kept"].as_u64(), progress["rendering_ahead"].as_bool()),
        (Some(18), Some(false)),
        "{progress}"
    );

    // A deck that cannot be made is an error message, once.
    send(&mut other, slides_message(&json!({ "source": BALL, "grid": [0, 3], "size": [32, 24] })));
    assert_eq!(receive(&mut other)["status"], 422);
    send(&mut other, json!({ "type": "ping", "t": 2 }));
    assert_eq!(receive(&mut other)["t"], 2);
}

#[test]
fn slides_rendered_ahead_stop_at_their_byte_limit() {
    let server = common::start_with(server::ServerLimits { slides_ahead_bytes: 1, ..server::ServerLimits::default() });
    let (_socket, key) = deck_ahead(&server, json!({ "source": BALL, "grid": [4, 3], "size": [32, 24] }));
    // The first view makes more than the byte, so the job ends with it: the rest wait to be asked for.
    let done = progress_until(&server, &key, |p| p["rendering_ahead"] == false && p["kept"] != 0);
    assert_eq!(done["kept"], 1, "{done}");
    assert_eq!(server.get(&format!("/api/slides/{key}/0/1")).status, 200);
    assert_eq!(server.get(&format!("/api/slides/{key}")).json()["kept"], 2);
}

#[test]
fn slides_rendered_ahead_stop_when_the_client_leaves_the_mode() {
    let server = start();
    let (mut socket, key) = deck_ahead(&server, json!({ "source": BALL, "grid": [45, 45], "size": [64, 64] }));
    progress_until(&server, &key, |p| p["kept"].as_u64() > Some(0));
    send(&mut socket, json!({ "type": "override", "mode": "client-raymarch" }));
    assert_eq!(receive(&mut socket)["mode"], "client-raymarch");
    // No one wants the rest: the job ends with the view it was on.
    let stopped = progress_until(&server, &key, |p| p["rendering_ahead"] == false)["kept"].as_u64().unwrap();
    let kept = || server.get(&format!("/api/slides/{key}")).json()["kept"].as_u64().unwrap();
    std::thread::sleep(Duration::from_millis(600));
    let settled = kept();
    assert!(settled <= stopped + 1 && settled < 2025, "{stopped} views when it stopped, {settled} later");
    std::thread::sleep(Duration::from_millis(600));
    assert_eq!(kept(), settled);
}
