//! Server-side images against a real server: `/api/render` (PNG and JPEG, cameras and views,
//! saved models, the cut plane, bad values, the time limit), `/api/slides` (the grid, images
//! on demand, the cache) and the `/api/live` WebSocket (frames, errors, latest wins).

mod common;

use std::net::TcpStream;
use std::time::{Duration, Instant};

use common::{heavy_model, start, start_with, Reply, BALL};
use serde_json::{json, Value};
use server::ServerLimits;
use tungstenite::{Message, WebSocket};

fn png(reply: &Reply) -> (u32, u32, Vec<u8>) {
    assert_eq!(reply.status, 200, "{}", String::from_utf8_lossy(&reply.body));
    assert_eq!(reply.content_type, "image/png");
    let mut reader = png::Decoder::new(std::io::Cursor::new(&reply.body)).read_info().unwrap();
    let mut pixels = vec![0; reader.output_buffer_size()];
    let info = reader.next_frame(&mut pixels).unwrap();
    pixels.truncate(info.buffer_size());
    (info.width, info.height, pixels)
}

fn jpeg(bytes: &[u8]) -> (u16, u16, Vec<u8>) {
    let mut decoder = jpeg_decoder::Decoder::new(std::io::Cursor::new(bytes));
    let pixels = decoder.decode().unwrap();
    let info = decoder.info().unwrap();
    (info.width, info.height, pixels)
}

fn at(pixels: &[u8], width: u32, col: u32, row: u32) -> [u8; 3] {
    let i = 3 * (row * width + col) as usize;
    [pixels[i], pixels[i + 1], pixels[i + 2]]
}

/// Red for x > 0, blue for x < 0, inside a ball of radius 5; green within radius 2.
const COLOURS: &str = "m(x[3], a[1], s[3]) { r = x[1]*x[1] + x[2]*x[2] + x[3]*x[3]; \
    if (r < 4) then s = [0, 1, 0]; else if (x[1] > 0) then s = [1, 0, 0]; else s = [0, 0, 1]; endif; endif; m = 25 - r; }";

#[test]
fn a_render_is_an_image_of_the_model() {
    let server = start();
    let (w, h, pixels) = png(&server.post("/api/render", &json!({ "source": BALL, "width": 64, "height": 48 })));
    assert_eq!((w, h), (64, 48));
    let [r, g, b] = at(&pixels, w, 32, 24);
    assert!(r > 100 && g == 0 && b == 0, "the red ball in the middle: {:?}", [r, g, b]);
    assert_eq!(at(&pixels, w, 0, 0), render::DEFAULT_BACKGROUND);
    // JPEG, and views from either side of the two-coloured ball.
    for (azimuth, red) in [(0, true), (180, false)] {
        let body = json!({ "source": COLOURS, "width": 48, "height": 48, "format": "jpeg",
            "view": { "azimuth": azimuth, "elevation": 0 } });
        let reply = server.post("/api/render", &body);
        assert_eq!((reply.status, reply.content_type.as_str()), (200, "image/jpeg"));
        let (w, h, pixels) = jpeg(&reply.body);
        assert_eq!((w, h), (48, 48));
        let [r, _, b] = at(&pixels, 48, 24, 24);
        assert!(if red { r > 100 && b < 40 } else { b > 100 && r < 40 }, "azimuth {azimuth}: {:?}", [r, b]);
    }
    // An explicit camera looking down the x axis from +x sees the red side too.
    let body = json!({ "source": COLOURS, "width": 32, "height": 32, "camera": { "eye": [30, 0, 0], "up": [0, 0, 1], "fov": 30 } });
    let (w, _, pixels) = png(&server.post("/api/render", &body));
    assert!(at(&pixels, w, 16, 16)[0] > 100);
    // Cutting away x > -1 shows the cut face: blue, green in its middle.
    let body = json!({ "source": COLOURS, "width": 48, "height": 48, "view": { "azimuth": 0, "elevation": 0 },
        "plane": { "point": [-1, 0, 0], "normal": [1, 0, 0] } });
    let (w, _, pixels) = png(&server.post("/api/render", &body));
    let [r, g, b] = at(&pixels, w, 24, 24);
    assert!(g > 100 && r == 0 && b == 0, "the inside on the cut face: {:?}", [r, g, b]);
    let [r, _, b] = at(&pixels, w, 24, 19);
    assert!(b > 100 && r == 0, "blue around it: {:?}", [r, b]);
}

#[test]
fn a_saved_model_renders_as_its_source() {
    let server = start();
    let created = server.post("/api/models", &json!({ "name": "ball", "source": BALL })).json();
    let by_id = server.post("/api/render", &json!({ "model": created["id"], "width": 40, "height": 40 }));
    let by_source = server.post("/api/render", &json!({ "source": BALL, "width": 40, "height": 40 }));
    assert_eq!(png(&by_id).2, png(&by_source).2);
    assert_eq!(server.post("/api/render", &json!({ "model": 999, "width": 40, "height": 40 })).status, 404);
    let both =
        server.post("/api/render", &json!({ "model": created["id"], "source": BALL, "width": 40, "height": 40 }));
    assert_eq!(both.status, 422);
    assert!(both.error().contains("not both"), "{}", both.error());
    let neither = server.post("/api/render", &json!({ "width": 40, "height": 40 }));
    assert_eq!(neither.status, 422);
    assert!(neither.error().contains("give `source` (its text) or `model`"), "{}", neither.error());
}

#[test]
fn bad_render_requests_are_refused() {
    let server = start();
    let cases = [
        json!({ "source": BALL, "width": 8, "height": 40 }),
        json!({ "source": BALL, "width": 40, "height": 5000 }),
        json!({ "source": BALL, "width": 40, "height": 40, "format": "gif" }),
        json!({ "source": BALL, "width": 40, "height": 40, "camera": { "eye": [0, 0, 0] } }),
        json!({ "source": BALL, "width": 40, "height": 40, "camera": { "eye": [0, 0, 9], "up": [0, 0, 1] } }),
        json!({ "source": BALL, "width": 40, "height": 40, "view": { "azimuth": 0, "elevation": 0, "distance": -1 } }),
        json!({ "source": BALL, "width": 40, "height": 40, "plane": { "normal": [0, 0, 0] } }),
        json!({ "width": 40, "height": 40 }),
    ];
    for body in cases {
        let reply = server.post("/api/render", &body);
        assert_eq!(reply.status, 422, "{body}: {}", String::from_utf8_lossy(&reply.body));
        reply.error();
    }
    let broken =
        server.post("/api/render", &json!({ "source": "m(x[3], a[1]) { m = q; }", "width": 40, "height": 40 }));
    assert_eq!(broken.status, 400);
    assert!(broken.json()["diagnostics"][0]["message"].as_str().unwrap().contains('q'));
}

#[test]
fn a_render_past_the_time_limit_is_504() {
    let server = start_with(ServerLimits { time: Duration::from_millis(500), workers: 1, ..ServerLimits::default() });
    let started = Instant::now();
    let reply = server.post("/api/render", &json!({ "source": heavy_model(), "width": 512, "height": 512 }));
    assert_eq!(reply.status, 504, "{}", String::from_utf8_lossy(&reply.body));
    assert!(started.elapsed() < Duration::from_secs(4), "{:?}", started.elapsed());
}

#[test]
fn slides_are_rendered_on_demand_and_kept() {
    let server = start();
    let announced = server.post("/api/slides", &json!({ "source": COLOURS, "grid": [22, 22], "size": [40, 30] }));
    assert_eq!(announced.status, 200, "{}", String::from_utf8_lossy(&announced.body));
    let deck = announced.json();
    let key = deck["key"].as_str().unwrap().to_string();
    assert_eq!((deck["grid"].clone(), deck["size"].clone()), (json!([22, 22]), json!([40, 30])));
    assert_eq!(deck["url"], format!("/api/slides/{key}/{{lon}}/{{lat}}"));
    assert_eq!((deck["latitudes"][0].as_f64(), deck["longitudes"][11].as_f64()), (Some(-90.0), Some(180.0)));
    // The same request names the same slides.
    let again = server.post("/api/slides", &json!({ "source": COLOURS, "grid": [22, 22], "size": [40, 30] })).json();
    assert_eq!(again["key"], deck["key"]);
    // From longitude 0 at the equator-most row the red side, from 180 the blue.
    let slide = |i: usize, j: usize| server.get(&format!("/api/slides/{key}/{i}/{j}"));
    let started = Instant::now();
    let first = slide(0, 11);
    let rendering = started.elapsed();
    assert_eq!((first.status, first.content_type.as_str()), (200, "image/jpeg"));
    let (w, h, pixels) = jpeg(&first.body);
    assert_eq!((w, h), (40, 30));
    assert!(at(&pixels, 40, 20, 15)[0] > 100);
    let (_, _, back) = jpeg(&slide(11, 11).body);
    assert!(at(&back, 40, 20, 15)[2] > 100);
    // Kept: the second request returns the same bytes at once.
    let started = Instant::now();
    assert_eq!(slide(0, 11).body, first.body);
    assert!(started.elapsed() <= rendering + Duration::from_millis(50));
    for (i, j) in [(22, 0), (0, 22)] {
        assert_eq!(slide(i, j).status, 404);
    }
    assert_eq!(server.get("/api/slides/0123456789abcdef/0/0").status, 404);
    // The largest grids and sizes that must work; past them 422.
    let big = server.post("/api/slides", &json!({ "source": BALL, "grid": [45, 45], "size": [64, 64] }));
    assert_eq!(big.status, 200);
    let key = big.json()["key"].as_str().unwrap().to_string();
    assert_eq!(server.get(&format!("/api/slides/{key}/44/44")).status, 200);
    for body in [
        json!({ "source": BALL, "grid": [91, 4], "size": [64, 64] }),
        json!({ "source": BALL, "grid": [0, 4], "size": [64, 64] }),
        json!({ "source": BALL, "grid": [4, 4], "size": [2000, 64] }),
    ] {
        assert_eq!(server.post("/api/slides", &body).status, 422, "{body}");
    }
    assert_eq!(
        server.post("/api/slides", &json!({ "source": "m(x[3]) { m = q; }", "grid": [4, 4], "size": [64, 64] })).status,
        400
    );
}

#[test]
fn the_slide_cache_keeps_to_its_budget() {
    let server = start_with(ServerLimits { slide_cache_bytes: 4000, ..ServerLimits::default() });
    let deck = server.post("/api/slides", &json!({ "source": COLOURS, "grid": [8, 3], "size": [48, 48] })).json();
    let key = deck["key"].as_str().unwrap();
    let mut bytes = 0;
    for i in 0..8 {
        let reply = server.get(&format!("/api/slides/{key}/{i}/1"));
        assert_eq!(reply.status, 200);
        bytes += reply.body.len();
    }
    // The images are more than the budget, yet every one is still served (rendered again).
    assert!(bytes > 4000, "{bytes} bytes");
    assert_eq!(server.get(&format!("/api/slides/{key}/0/1")).status, 200);
}

/// A WebSocket to the server's live view, with a read timeout.
fn connect(base: &str) -> WebSocket<tungstenite::stream::MaybeTlsStream<TcpStream>> {
    let url = format!("{}/api/live", base.replace("http://", "ws://"));
    let (socket, _) = tungstenite::connect(url).unwrap();
    if let tungstenite::stream::MaybeTlsStream::Plain(stream) = socket.get_ref() {
        stream.set_read_timeout(Some(Duration::from_secs(60))).unwrap();
    }
    socket
}

fn send(socket: &mut WebSocket<tungstenite::stream::MaybeTlsStream<TcpStream>>, message: Value) {
    socket.send(Message::Text(message.to_string().into())).unwrap();
}

/// The next text message, as JSON, and the binary one after it when it is a frame.
fn next(socket: &mut WebSocket<tungstenite::stream::MaybeTlsStream<TcpStream>>) -> (Value, Option<Vec<u8>>) {
    loop {
        match socket.read().unwrap() {
            Message::Text(text) => {
                let value: Value = serde_json::from_str(text.as_str()).unwrap();
                if value["type"] != "frame" {
                    return (value, None);
                }
                match socket.read().unwrap() {
                    Message::Binary(jpeg) => return (value, Some(jpeg.to_vec())),
                    other => panic!("a frame without its image: {other:?}"),
                }
            }
            Message::Ping(_) | Message::Pong(_) => continue,
            other => panic!("unexpected {other:?}"),
        }
    }
}

fn camera(width: usize, height: usize, quality: &str, seq: u64) -> Value {
    json!({ "type": "camera", "eye": [30, 0, 0], "target": [0, 0, 0], "up": [0, 0, 1], "fov": 35,
        "width": width, "height": height, "quality": quality, "seq": seq })
}

#[test]
fn the_live_view_answers_cameras_with_frames() {
    let server = start();
    let mut socket = connect(&server.base);
    send(&mut socket, camera(64, 48, "full", 1));
    let (error, _) = next(&mut socket);
    assert_eq!(error["type"], "error", "a camera before a scene: {error}");
    send(&mut socket, json!({ "type": "scene", "source": COLOURS }));
    send(&mut socket, camera(32, 24, "draft", 2));
    let (frame, image) = next(&mut socket);
    assert_eq!((frame["type"].as_str(), frame["seq"].as_u64()), (Some("frame"), Some(2)));
    assert_eq!((frame["width"].as_u64(), frame["height"].as_u64()), (Some(32), Some(24)));
    assert!(frame["ms"].as_f64().unwrap() >= 0.0);
    let (w, h, pixels) = jpeg(&image.unwrap());
    assert_eq!((w, h), (32, 24));
    assert!(at(&pixels, 32, 16, 12)[0] > 100, "the red side");
    // A broken scene answers its diagnostics and keeps the last good one.
    send(&mut socket, json!({ "type": "scene", "source": "m(x[3], a[1]) { m = q; }" }));
    let (error, _) = next(&mut socket);
    assert_eq!(error["type"], "error");
    assert!(error["diagnostics"][0]["message"].as_str().unwrap().contains('q'));
    send(&mut socket, json!({ "type": "nonsense" }));
    assert_eq!(next(&mut socket).0["type"], "error");
    send(&mut socket, camera(8, 8, "full", 3));
    assert_eq!(next(&mut socket).0["type"], "error", "too small");
    // Latest wins: of many cameras sent at once, the last is answered and stale ones dropped.
    for seq in 10..30 {
        send(&mut socket, camera(200, 150, "draft", seq));
    }
    let mut answered = Vec::new();
    while answered.last() != Some(&29) {
        let (frame, image) = next(&mut socket);
        assert_eq!(frame["type"], "frame", "{frame}");
        assert!(image.is_some());
        answered.push(frame["seq"].as_u64().unwrap());
    }
    assert!(answered.len() < 20, "every stale camera was rendered: {answered:?}");
    // A new scene redraws the last camera in full.
    send(&mut socket, json!({ "type": "scene", "source": BALL }));
    let (frame, _) = next(&mut socket);
    assert_eq!((frame["type"].as_str(), frame["seq"].as_u64()), (Some("frame"), Some(29)));
    socket.close(None).unwrap();
}

#[test]
fn a_view_distance_out_of_range_is_refused_for_what_it_is() {
    let server = start();
    for distance in [json!(1e308), json!(-1), json!(0), json!(1e7)] {
        let body = json!({ "source": BALL, "width": 40, "height": 40,
            "view": { "azimuth": 0, "elevation": 0, "distance": distance } });
        let reply = server.post("/api/render", &body);
        assert_eq!(reply.status, 422, "{body}: {}", String::from_utf8_lossy(&reply.body));
        let error = reply.error();
        assert!(error.contains("the view's distance must be more than 0 and at most 1000000"), "{distance}: {error}");
    }
    let huge = server.post(
        "/api/render",
        &json!({ "source": BALL, "width": 40, "height": 40,
        "view": { "azimuth": 0, "elevation": 0, "distance": 1e308 } }),
    );
    assert!(huge.error().ends_with("not 1e308"), "{}", huge.error());
    // The bound itself and the default are drawn.
    let far = json!({ "source": BALL, "width": 16, "height": 16,
        "view": { "azimuth": 0, "elevation": 0, "distance": 1e6 } });
    png(&server.post("/api/render", &far));
}

#[test]
fn a_plain_get_of_a_websocket_route_answers_the_json_error_shape() {
    let server = start();
    for route in ["/api/live", "/api/session"] {
        let reply = server.get(route);
        assert_eq!(reply.status, 400, "{route}: {}", String::from_utf8_lossy(&reply.body));
        assert_eq!(reply.content_type, "application/json", "{route}");
        let error = reply.error();
        assert!(error.starts_with(&format!("{route} is a WebSocket: ")), "{error}");
        assert!(error.to_lowercase().contains("upgrade"), "{error}");
    }
    // As docs/API.md shows it.
    assert_eq!(
        server.get("/api/live").error(),
        "/api/live is a WebSocket: Connection header did not include 'upgrade'"
    );
}
