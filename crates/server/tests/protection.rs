//! Protection on every evaluation route, against a real server: every route that takes a
//! posted `source` also takes a saved `model` (and a `version`); what each caller receives of
//! a model under each protection level (the authorisation matrix of the evaluation routes,
//! WebSockets included); that no byte sent to a viewer of a `shapes`, `pictures` or `partial`
//! model holds any line of its source, a marker planted in a comment or an unusual constant;
//! and the partial delivery over a camera orbit.
//!
//! The tests with callers other than the local user need accounts: their users are made
//! through the accounts API the CLI uses and sign in by `POST /api/auth/tokens`, and the
//! owner shares models by `PUT /api/models/{id}/access`, as docs/API.md states the contract.

mod common;

use std::collections::HashSet;
use std::net::{TcpListener, TcpStream};
use std::time::Duration;

use common::{start, Server, WireMesh};
use serde_json::{json, Value};
use server::{AppState, ServerSettings};
use tungstenite::client::IntoClientRequest;
use tungstenite::{Message, WebSocket};

type Socket = WebSocket<tungstenite::stream::MaybeTlsStream<TcpStream>>;

/// A model with a unique marker in a comment, an unusual constant, and names of its own; the
/// constant is folded away once its parameter is baked in, as the protected code has it.
const MARKED: &str = "-- SECRET-MARKER-7f3a: the widget's shape\n\
    -- @param a[1] spread 1..5 = 3 (how far the lobes reach)\n\
    secretWidget(x[3], a[1], s[3])\n{\n  array centre[3];\n  centre = [0, 0, 0];\n  \
    lobeRadius = 0.7316529 * a[1] * 4;\n  s = [0.9, 0.2, 0.1];\n  \
    secretWidget = hfSphere(x, centre, lobeRadius);\n}\n";

/// What no response to a viewer of a protected model may hold: the marker, the constant, the
/// names of its own, and every line of the source long enough to be its own (a lone brace is
/// in any code).
fn secrets() -> Vec<String> {
    let mut secrets: Vec<String> =
        ["SECRET-MARKER-7f3a", "0.7316529", "secretWidget", "lobeRadius"].map(String::from).to_vec();
    secrets.extend(MARKED.lines().map(str::trim).filter(|line| line.len() >= 8).map(String::from));
    secrets
}

/// A ball whose radius `a[1]` defaults to `radius`.
fn ball(radius: f64) -> String {
    format!(
        "-- @param a[1] radius 1..9 = {radius}\nball(x[3], a[1])\n{{\n  array c[3];\n  c = [0, 0, 0];\n  \
         ball = hfSphere(x, c, a[1]);\n}}\n"
    )
}

/// A profile that would ray-march: strong hardware on a slow link.
fn strong_on_a_slow_link() -> Value {
    json!({ "webgl": 2, "renderer": "ANGLE (NVIDIA GeForce RTX 3060)", "cores": 8, "memory_gb": 8,
            "gpu_frame_ms": 0.5, "js_score": 400, "bandwidth_mbps": 1, "latency_ms": 20 })
}

fn camera_at(eye: [f64; 3]) -> Value {
    json!({ "eye": eye, "target": [0, 0, 0], "up": [0, 0, 1], "fov": 35, "aspect": 1 })
}

/// Joins a model's name (`{"model": ID}` or `{"source": ...}`) and the rest of a request.
fn with(model: &Value, rest: Value) -> Value {
    let mut body = model.clone();
    for (k, v) in rest.as_object().unwrap() {
        body[k] = v.clone();
    }
    body
}

/// Everything one request of the matrix received: its status and every byte sent.
struct Seen {
    status: u16,
    bytes: Vec<Vec<u8>>,
    /// The session's decision, if it made one.
    decision: Option<Value>,
}

impl Seen {
    fn of(reply: Reply) -> Seen {
        Seen { status: reply.status, bytes: vec![reply.body], decision: None }
    }

    fn text(&self) -> String {
        self.bytes.iter().map(|b| String::from_utf8_lossy(b).into_owned()).collect::<Vec<_>>().join(" | ")
    }
}

/// How a caller authenticates.
#[derive(Clone)]
enum Credentials {
    None,
    Bearer(String),
    /// A session cookie, and the CSRF token to send with it (or not).
    Cookie {
        cookie: String,
        csrf: Option<String>,
    },
}

/// An HTTP and WebSocket client for one caller.
struct Caller {
    base: String,
    agent: ureq::Agent,
    credentials: Credentials,
}

fn agent() -> ureq::Agent {
    ureq::Agent::config_builder()
        .http_status_as_error(false)
        .timeout_global(Some(Duration::from_secs(120)))
        .build()
        .into()
}

/// An HTTP answer: its status and body.
struct Reply {
    status: u16,
    body: Vec<u8>,
}

impl Reply {
    fn json(&self) -> Value {
        serde_json::from_slice(&self.body).unwrap_or_else(|e| {
            panic!("status {}: not JSON ({e}): {}", self.status, String::from_utf8_lossy(&self.body))
        })
    }
}

fn reply(result: Result<ureq::http::Response<ureq::Body>, ureq::Error>) -> Reply {
    let mut response = result.expect("the server answers");
    let body = response.body_mut().with_config().limit(1 << 30).read_to_vec().unwrap();
    Reply { status: response.status().as_u16(), body }
}

impl Caller {
    fn local(server: &Server) -> Caller {
        Caller { base: server.base.clone(), agent: agent(), credentials: Credentials::None }
    }

    fn headers(&self) -> Vec<(&'static str, String)> {
        match &self.credentials {
            Credentials::None => Vec::new(),
            Credentials::Bearer(token) => vec![("authorization", format!("Bearer {token}"))],
            Credentials::Cookie { cookie, csrf } => {
                let mut headers = vec![("cookie", cookie.clone())];
                headers.extend(csrf.iter().map(|t| ("x-csrf-token", t.clone())));
                headers
            }
        }
    }

    fn post(&self, path: &str, body: &Value) -> Reply {
        let mut request = self.agent.post(format!("{}{path}", self.base)).header("content-type", "application/json");
        for (name, value) in self.headers() {
            request = request.header(name, value);
        }
        reply(request.send(body.to_string().as_bytes()))
    }

    fn get(&self, path: &str) -> Reply {
        let mut request = self.agent.get(format!("{}{path}", self.base));
        for (name, value) in self.headers() {
            request = request.header(name, value);
        }
        reply(request.call())
    }

    fn put(&self, path: &str, body: &Value) -> Reply {
        let mut request = self.agent.put(format!("{}{path}", self.base)).header("content-type", "application/json");
        for (name, value) in self.headers() {
            request = request.header(name, value);
        }
        reply(request.send(body.to_string().as_bytes()))
    }

    /// The WebSocket at `path`, or the status and body its upgrade was refused with.
    fn socket(&self, path: &str) -> Result<Socket, Seen> {
        let url = format!("{}{path}", self.base.replacen("http", "ws", 1));
        let mut request = url.into_client_request().unwrap();
        for (name, value) in self.headers() {
            request.headers_mut().insert(name, value.parse().unwrap());
        }
        match tungstenite::connect(request) {
            Ok((socket, _)) => {
                if let tungstenite::stream::MaybeTlsStream::Plain(stream) = socket.get_ref() {
                    stream.set_read_timeout(Some(Duration::from_secs(120))).unwrap();
                }
                Ok(socket)
            }
            Err(tungstenite::Error::Http(response)) => Err(Seen {
                status: response.status().as_u16(),
                bytes: vec![response.body().clone().unwrap_or_default()],
                decision: None,
            }),
            Err(e) => panic!("{path}: {e}"),
        }
    }
}

fn send(socket: &mut Socket, message: Value) {
    socket.send(Message::Text(message.to_string().into())).unwrap();
}

/// Reads messages, keeping every byte, until `done` says one ends the exchange: the status
/// (200 for what was asked for, else the error message's) and what was read.
fn exchange(socket: &mut Socket, mut seen: Seen, done: impl Fn(&Value) -> bool) -> Seen {
    loop {
        match socket.read().expect("the socket answers") {
            Message::Text(text) => {
                seen.bytes.push(text.as_bytes().to_vec());
                let value: Value = serde_json::from_str(text.as_str()).unwrap();
                if value["type"] == "error" {
                    seen.status = value["status"].as_u64().unwrap() as u16;
                    return seen;
                }
                if done(&value) {
                    if value["type"] == "decision" {
                        seen.decision = Some(value);
                    }
                    return seen;
                }
            }
            Message::Binary(bytes) => {
                seen.bytes.push(bytes.to_vec());
                // A live frame's JPEG follows its `frame` message: the exchange is complete.
                return seen;
            }
            _ => {}
        }
    }
}

/// The evaluation routes of the matrix, in the order of its rows.
const ROUTES: [&str; 14] = [
    "mesh",
    "mesh+view",
    "export obj",
    "export glb",
    "slice",
    "convert js",
    "convert glsl",
    "compile",
    "render",
    "slides",
    "adapt",
    "live",
    "session",
    "slide image",
];

/// Calls `route` for `model` as `caller`.
fn call(caller: &Caller, route: &str, model: &Value) -> Seen {
    let post = |path: &str, rest: Value| Seen::of(caller.post(path, &with(model, rest)));
    match route {
        "mesh" => post("/api/mesh", json!({ "resolution": 16 })),
        "mesh+view" => post("/api/mesh", json!({ "resolution": 16, "view": camera_at([30.0, 10.0, 20.0]) })),
        "export obj" => post("/api/export", json!({ "resolution": 16, "format": "obj" })),
        "export glb" => post("/api/export", json!({ "resolution": 16, "format": "glb" })),
        "slice" => post("/api/slice", json!({ "resolution": 16 })),
        "convert js" => post("/api/convert", json!({ "to": "js" })),
        "convert glsl" => post("/api/convert", json!({ "to": "glsl" })),
        "compile" => post("/api/compile", json!({})),
        "render" => post("/api/render", json!({ "width": 32, "height": 32 })),
        "slides" => post("/api/slides", json!({ "grid": [2, 1], "size": [32, 32] })),
        "slide image" => {
            let announced = post("/api/slides", json!({ "grid": [2, 1], "size": [32, 32] }));
            if announced.status != 200 {
                return announced;
            }
            let key =
                serde_json::from_slice::<Value>(&announced.bytes[0]).unwrap()["key"].as_str().unwrap().to_string();
            let mut image = Seen::of(caller.get(&format!("/api/slides/{key}/1/0")));
            image.bytes.extend(announced.bytes);
            image
        }
        "adapt" => post("/api/adapt", json!({ "profile": strong_on_a_slow_link() })),
        "live" => match caller.socket("/api/live") {
            Err(refused) => refused,
            Ok(mut socket) => {
                send(&mut socket, with(model, json!({ "type": "scene" })));
                send(&mut socket, json!({ "type": "camera", "eye": [30, 10, 20], "width": 32, "height": 32 }));
                exchange(&mut socket, Seen { status: 200, bytes: Vec::new(), decision: None }, |_| false)
            }
        },
        "session" => match caller.socket("/api/session") {
            Err(refused) => refused,
            Ok(mut socket) => {
                send(&mut socket, json!({ "type": "profile", "profile": strong_on_a_slow_link() }));
                send(&mut socket, with(model, json!({ "type": "model" })));
                exchange(&mut socket, Seen { status: 200, bytes: Vec::new(), decision: None }, |v| {
                    v["type"] == "decision"
                })
            }
        },
        other => panic!("no route {other}"),
    }
}

// ---- Local mode: the one local user owns every model ----

#[test]
fn every_route_evaluates_a_saved_model_by_its_id_and_version() {
    let server = start();
    let local = Caller::local(&server);
    let created = server.post("/api/models", &json!({ "name": "ball", "source": ball(2.0) }));
    assert_eq!(created.status, 201);
    let id = created.json()["id"].as_i64().unwrap();
    assert_eq!(server.put(&format!("/api/models/{id}"), &json!({ "source": ball(4.0) })).json()["version"], 2);
    let latest = json!({ "model": id });
    let first = json!({ "model": id, "version": 1 });
    for route in ROUTES {
        for model in [&latest, &first] {
            let seen = call(&local, route, model);
            assert_eq!(seen.status, 200, "{route} of {model}: {}", seen.text());
        }
    }
    // The version asked for is the one evaluated.
    let radius = |model: &Value| {
        let reply = local.post("/api/mesh", &with(model, json!({ "resolution": 16 })));
        WireMesh::parse(&reply.body).bounds[3]
    };
    let (r1, r2) = (radius(&first), radius(&latest));
    assert!((r1 - 2.0).abs() < 0.2 && (r2 - 4.0).abs() < 0.2, "radii {r1} and {r2}");
    let compiled = local.post("/api/compile", &first).json();
    assert_eq!(compiled["params"][0]["default"], 2.0);
    // The owner gets the open code, its parameter free.
    let code = local.post("/api/convert", &with(&first, json!({ "to": "js" })));
    assert!(String::from_utf8_lossy(&code.body).contains("export const params = 1;"));
    let key = |model: &Value| {
        local.post("/api/slides", &with(model, json!({ "grid": [2, 1], "size": [32, 32] }))).json()["key"].clone()
    };
    assert_ne!(key(&first), key(&latest));
}

#[test]
fn a_model_named_wrongly_is_refused_for_what_is_wrong() {
    let server = start();
    let local = Caller::local(&server);
    let id = server.post("/api/models", &json!({ "name": "ball", "source": ball(2.0) })).json()["id"].as_i64().unwrap();
    let cases = [
        (json!({ "model": id, "version": 9 }), 404, format!("model {id} has no version 9")),
        (json!({ "model": id + 100 }), 404, format!("there is no model {}", id + 100)),
        (json!({ "model": id, "source": ball(1.0) }), 422, "give either `source` or `model`, not both".into()),
        (json!({ "source": ball(1.0), "version": 1 }), 422, "`version` names a version of a saved `model`".into()),
        (json!({}), 422, "name the model".into()),
    ];
    for route in
        ["mesh", "export obj", "slice", "convert js", "compile", "render", "slides", "adapt", "live", "session"]
    {
        for (model, status, message) in &cases {
            let seen = call(&local, route, model);
            assert_eq!(seen.status, *status, "{route} of {model}: {}", seen.text());
            assert!(seen.text().contains(message.as_str()), "{route} of {model}: {}", seen.text());
        }
    }
}

// ---- Accounts: owners, editors, viewers, other users and anonymous visitors ----

/// The password of every test user.
const PASSWORD: &str = "correct horse battery staple";

/// A server with accounts: `olga` owns the models, `ed` edits and `vera` views those shared
/// with them, `otto` has no grant, `ada` is an administrator without grants.
struct Site {
    base: String,
    _data: tempfile::TempDir,
}

const USERS: [(&str, bool); 5] = [("olga", false), ("ed", false), ("vera", false), ("otto", false), ("ada", true)];

impl Site {
    fn start() -> Site {
        let data = tempfile::tempdir().unwrap();
        let settings = ServerSettings::new(data.path().join("wrmr"));
        let accounts = server::accounts::Accounts::open(&settings.data_dir).unwrap();
        for (name, admin) in USERS {
            accounts.add(name, PASSWORD, admin).unwrap();
        }
        let listener = TcpListener::bind("127.0.0.1:0").unwrap();
        let base = format!("http://{}", listener.local_addr().unwrap());
        let state = AppState::open(&settings).unwrap();
        std::thread::spawn(move || server::serve(listener, state).unwrap());
        Site { base, _data: data }
    }

    fn anonymous(&self) -> Caller {
        Caller { base: self.base.clone(), agent: agent(), credentials: Credentials::None }
    }

    fn with_token(&self, token: &str) -> Caller {
        Caller { credentials: Credentials::Bearer(token.to_string()), ..self.anonymous() }
    }

    /// `name` signed in with a personal API token.
    fn user(&self, name: &str) -> Caller {
        let reply = self.anonymous().post("/api/auth/tokens", &json!({ "username": name, "password": PASSWORD }));
        assert_eq!(reply.status, 201, "a token for {name}: {}", String::from_utf8_lossy(&reply.body));
        self.with_token(reply.json()["token"].as_str().unwrap())
    }

    /// `name` signed in by a browser session, sending its CSRF token or not.
    fn browser(&self, name: &str, send_csrf: bool) -> Caller {
        let anonymous = self.anonymous();
        let request =
            anonymous.agent.post(format!("{}/api/auth/login", self.base)).header("content-type", "application/json");
        let mut response = request
            .send(json!({ "username": name, "password": PASSWORD }).to_string().as_bytes())
            .expect("the server answers");
        assert_eq!(response.status().as_u16(), 200);
        let cookie = response.headers().get("set-cookie").unwrap().to_str().unwrap();
        let cookie = cookie.split(';').next().unwrap().to_string();
        let body: Value = serde_json::from_slice(&response.body_mut().read_to_vec().unwrap()).unwrap();
        let csrf = send_csrf.then(|| body["csrf"].as_str().unwrap().to_string());
        Caller { credentials: Credentials::Cookie { cookie, csrf }, ..anonymous }
    }

    /// A model of `owner`'s with `source`, shared with `visibility` and `protection`, OBJ
    /// exports allowed, `ed` its editor and `vera` its viewer.
    fn model(&self, owner: &Caller, source: &str, visibility: &str, protection: &str) -> i64 {
        let created =
            owner.post("/api/models", &json!({ "name": format!("{visibility} {protection}"), "source": source }));
        assert_eq!(created.status, 201, "{}", String::from_utf8_lossy(&created.body));
        let id = created.json()["id"].as_i64().unwrap();
        let access = json!({
            "visibility": visibility, "protection": protection, "exports": ["obj"],
            "grants": [{ "user": "ed", "role": "editor" }, { "user": "vera", "role": "viewer" }],
        });
        let shared = owner.put(&format!("/api/models/{id}/access"), &access);
        assert!(shared.status < 300, "sharing {id}: {} {}", shared.status, String::from_utf8_lossy(&shared.body));
        id
    }
}

/// What a viewer gets of each route of [`ROUTES`], by protection: 200 or 403.
fn viewer_statuses(protection: &str) -> [u16; 14] {
    match protection {
        "source" => [200; 14],
        //          mesh view obj  glb  slice js   glsl comp rend slid adap live sess image
        "shapes" => [200, 200, 200, 403, 200, 200, 200, 403, 200, 200, 200, 200, 200, 200],
        "pictures" => [403, 403, 403, 403, 403, 403, 403, 403, 200, 200, 200, 200, 200, 200],
        "partial" => [403, 200, 403, 403, 403, 403, 403, 403, 200, 200, 200, 200, 200, 200],
        other => panic!("no protection {other}"),
    }
}

const PROTECTIONS: [&str; 4] = ["source", "shapes", "pictures", "partial"];

#[test]
fn the_matrix_of_callers_protections_and_evaluation_routes() {
    let site = Site::start();
    let owner = site.user("olga");
    let callers = [
        ("owner", site.user("olga")),
        ("editor", site.user("ed")),
        ("viewer", site.user("vera")),
        ("viewer by cookie", site.browser("vera", true)),
        ("other user", site.user("otto")),
        ("anonymous", site.anonymous()),
        ("wrong token", site.with_token("wrmr_not-a-token")),
        ("cookie without CSRF", site.browser("vera", false)),
    ];
    let mut leaks = Vec::new();
    let secrets = secrets();
    for protection in PROTECTIONS {
        for visibility in ["private", "public"] {
            let model = json!({ "model": site.model(&owner, MARKED, visibility, protection) });
            for (who, caller) in &callers {
                let expected: [u16; 14] = match (*who, visibility) {
                    ("owner" | "editor", _) => [200; 14],
                    ("viewer" | "viewer by cookie", _) | ("other user" | "anonymous", "public") => {
                        viewer_statuses(protection)
                    }
                    ("other user" | "anonymous", _) => [404; 14],
                    ("wrong token", _) => [401; 14],
                    // Every evaluation route but the WebSockets and the slide image is a POST.
                    ("cookie without CSRF", _) => {
                        let mut statuses = [403; 14];
                        statuses[11] = viewer_statuses(protection)[11];
                        statuses[12] = viewer_statuses(protection)[12];
                        statuses
                    }
                    _ => unreachable!(),
                };
                for (route, status) in ROUTES.iter().zip(expected) {
                    let seen = call(caller, route, &model);
                    assert_eq!(
                        seen.status,
                        status,
                        "{who}, {route} of a {visibility} {protection} model: {}",
                        seen.text()
                    );
                    if protection != "source" && !matches!(*who, "owner" | "editor") {
                        for secret in &secrets {
                            if seen.bytes.iter().any(|b| contains(b, secret.as_bytes())) {
                                leaks.push(format!("{who}, {route} of a {visibility} {protection} model: `{secret}`"));
                            }
                        }
                    }
                }
            }
        }
    }
    assert!(leaks.is_empty(), "sent to callers who may not read the source:\n{}", leaks.join("\n"));
}

fn contains(haystack: &[u8], needle: &[u8]) -> bool {
    haystack.windows(needle.len()).any(|w| w == needle)
}

#[test]
fn no_byte_sent_to_a_viewer_or_an_administrator_holds_the_source() {
    let site = Site::start();
    let owner = site.user("olga");
    let lookers = [("viewer", site.user("vera")), ("administrator", site.user("ada"))];
    let secrets = secrets();
    // The test can fail: what the owner receives of the open model holds the secrets.
    let open = json!({ "model": site.model(&owner, MARKED, "private", "source") });
    let code = call(&owner, "convert js", &open);
    assert!(contains(&code.bytes[0], b"0.7316529") && contains(&code.bytes[0], b"secretWidget"));
    let mut leaks = Vec::new();
    for protection in ["shapes", "pictures", "partial"] {
        let id = site.model(&owner, MARKED, "private", protection);
        for (who, caller) in &lookers {
            let mut seen: Vec<(String, Seen)> =
                ROUTES.iter().map(|route| (route.to_string(), call(caller, route, &json!({ "model": id })))).collect();
            // The model's own routes too, and the code with other parameter values.
            for path in [format!("/api/models/{id}"), format!("/api/models/{id}/versions"), "/api/models".into()] {
                seen.push((path.clone(), Seen::of(caller.get(&path))));
            }
            let with_params = json!({ "model": id, "params": [1.0] });
            seen.push(("convert js with params".into(), call(caller, "convert js", &with_params)));
            // Failures quote nothing of the source: an unknown object's message would list
            // the objects, a model that does not compile would show its diagnostics.
            let unknown = json!({ "model": id, "object": "nosuch" });
            for route in ["render", "live", "session", "mesh+view"] {
                let failed = call(caller, route, &unknown);
                // 404 for the administrator, who is not granted the model.
                assert!(matches!(failed.status, 403 | 404 | 422), "{who}, {route} of object nosuch: {}", failed.text());
                seen.push((format!("{route} of an unknown object"), failed));
            }
            let broken = site.model(&owner, &MARKED.replace("lobeRadius);", "lobeRadiusTypo);"), "private", protection);
            for route in ["render", "live", "session", "mesh+view", "slides"] {
                let failed = call(caller, route, &json!({ "model": broken }));
                assert!(
                    matches!(failed.status, 400 | 403 | 404),
                    "{who}, {route} of a broken model: {}",
                    failed.text()
                );
                seen.push((format!("{route} of a broken model"), failed));
            }
            for (route, seen) in &seen {
                for secret in &secrets {
                    if seen.bytes.iter().any(|b| contains(b, secret.as_bytes())) {
                        leaks.push(format!("{who}, {route} of a {protection} model ({}): `{secret}`", seen.status));
                    }
                }
            }
        }
    }
    assert!(leaks.is_empty(), "sent to a viewer:\n{}", leaks.join("\n"));
}

#[test]
fn anonymous_visitors_may_not_compute_posted_models_but_users_may() {
    let site = Site::start();
    let (anonymous, user) = (site.anonymous(), site.user("otto"));
    let posted = json!({ "source": ball(2.0) });
    for route in ROUTES.iter().filter(|r| **r != "slide image") {
        let refused = call(&anonymous, route, &posted);
        assert_eq!(refused.status, 401, "{route}: {}", refused.text());
        assert!(refused.text().contains("sign in to compute posted models"), "{route}: {}", refused.text());
        let done = call(&user, route, &posted);
        assert_eq!(done.status, 200, "{route}: {}", done.text());
    }
}

#[test]
fn the_engine_offers_a_viewer_only_the_modes_the_owner_allows() {
    let site = Site::start();
    let (owner, viewer) = (site.user("olga"), site.user("vera"));
    let cases = [
        ("pictures", vec!["server-images"], "the owner allows server pictures only"),
        (
            "partial",
            vec!["server-images", "server-mesh"],
            "the owner allows pictures and the part of the mesh facing the camera only",
        ),
        // Shapes: every mode (this strong client meshes or ray-marches the small model
        // itself), and the reason names no owner.
        ("shapes", vec!["client-mesh", "client-raymarch"], "owner"),
    ];
    for (protection, modes, said) in cases {
        let model = json!({ "model": site.model(&owner, MARKED, "private", protection) });
        let session = call(&viewer, "session", &model);
        let adapted = Seen::of(viewer.post("/api/adapt", &with(&model, json!({ "profile": strong_on_a_slow_link() }))));
        let adapted = serde_json::from_slice::<Value>(&adapted.bytes[0]).unwrap();
        for decision in [session.decision.expect("a decision"), adapted] {
            let mode = decision["mode"].as_str().unwrap();
            assert!(modes.contains(&mode), "{protection}: {decision}");
            let reason = decision["reason"].as_str().unwrap().to_lowercase();
            assert_eq!(reason.contains(said), protection != "shapes", "{protection}: {reason}");
        }
        // The owner is offered every mode.
        let own = call(&owner, "session", &model).decision.expect("a decision");
        assert!(matches!(own["mode"].as_str(), Some("client-mesh" | "client-raymarch")), "{own}");
    }
}

#[test]
fn exports_are_those_the_owner_allows_and_every_export_and_view_is_logged() {
    let site = Site::start();
    let (owner, viewer) = (site.user("olga"), site.user("vera"));
    let id = site.model(&owner, MARKED, "private", "shapes");
    let model = json!({ "model": id });
    let refused = call(&viewer, "export glb", &model);
    assert_eq!(refused.status, 403);
    assert!(refused.text().contains("the owner allows exports of this model as obj only"), "{}", refused.text());
    assert_eq!(call(&viewer, "export obj", &model).status, 200);
    assert_eq!(call(&viewer, "mesh", &model).status, 200);
    let log = owner.get(&format!("/api/activity?model={id}")).json();
    let events = log["events"].as_array().unwrap();
    let by = |user: &str, action: &str| events.iter().any(|e| e["user"] == user && e["action"] == action);
    assert!(by("vera", "export") && by("vera", "view"), "{log}");
    // The owner at work on it is not a viewer looking.
    call(&owner, "mesh", &model);
    let log = owner.get(&format!("/api/activity?model={id}")).json();
    let views = log["events"].as_array().unwrap().iter().filter(|e| e["action"] == "view").count();
    assert!(log["events"].as_array().unwrap().iter().all(|e| e["action"] != "view" || e["user"] == "vera"), "{log}");
    assert_eq!(views, 1, "{log}");
}

/// The triangles of a `WRMS` mesh, each as its three corners' positions (to the float's bits),
/// so the parts of one mesh sent separately can be matched.
fn triangles(bytes: &[u8]) -> HashSet<[[u32; 3]; 3]> {
    let mesh = WireMesh::parse(bytes);
    mesh.triangles
        .iter()
        .map(|t| {
            let mut corners = t.map(|i| mesh.positions[i as usize].map(f32::to_bits));
            corners.sort();
            corners
        })
        .collect()
}

/// No single part of a `partial` model's mesh holds more than this share of its triangles (a
/// ball seen from outside: about half, the facing side with its margin).
const PART_SHARE: f64 = 0.6;
/// The parts seen over a quarter turn hold less than this share of the whole (about 3/4).
const QUARTER_TURN_SHARE: f64 = 0.8;
/// Going all round, the parts hold more than this share (all but the cap turned away from
/// the orbit's height).
const ROUND_SHARE: f64 = 0.95;

/// Partial delivery: the mesh of `model` from cameras round the orbit at `distance`, asked
/// by `caller`, against the whole mesh as the owner gets it.
fn orbit(caller: &Caller, owner: &Caller, model: &Value) {
    let request = |view: Option<Value>| {
        let mut body = with(model, json!({ "resolution": 32 }));
        if let Some(view) = view {
            body["view"] = view;
        }
        body
    };
    let whole = owner.post("/api/mesh", &request(None));
    assert_eq!(whole.status, 200);
    let whole = triangles(&whole.body);
    let part_at = |degrees: f64| {
        let (a, distance) = (degrees.to_radians(), 40.0);
        let eye = [distance * a.cos(), distance * a.sin(), 8.0];
        let reply = caller.post("/api/mesh", &request(Some(camera_at(eye))));
        assert_eq!(reply.status, 200, "{}", String::from_utf8_lossy(&reply.body));
        triangles(&reply.body)
    };
    let mut seen = HashSet::new();
    for step in 0..=24 {
        let degrees = 15.0 * step as f64;
        let part = part_at(degrees);
        assert!(part.is_subset(&whole), "at {degrees} degrees the part has triangles the mesh has not");
        let share = part.len() as f64 / whole.len() as f64;
        assert!(share > 0.2 && share <= PART_SHARE, "at {degrees} degrees one answer holds {share:.2} of the mesh");
        seen.extend(part);
        let union = seen.len() as f64 / whole.len() as f64;
        if degrees <= 90.0 {
            assert!(union < QUARTER_TURN_SHARE, "after {degrees} degrees the parts hold {union:.2} of the mesh");
        }
    }
    // Going round, the viewer has seen the sides all round.
    let union = seen.len() as f64 / whole.len() as f64;
    assert!(union > ROUND_SHARE, "round the orbit the parts hold only {union:.2} of the mesh");
}

#[test]
fn a_mesh_asked_for_from_a_camera_is_only_the_part_facing_it() {
    let server = start();
    let local = Caller::local(&server);
    let id = server.post("/api/models", &json!({ "name": "ball", "source": ball(4.0) })).json()["id"].as_i64().unwrap();
    orbit(&local, &local, &json!({ "model": id }));
}

#[test]
fn a_viewer_of_a_partial_model_gets_only_parts_as_the_camera_moves() {
    let site = Site::start();
    let (owner, viewer) = (site.user("olga"), site.user("vera"));
    let model = json!({ "model": site.model(&owner, &ball(4.0), "private", "partial") });
    orbit(&viewer, &owner, &model);
}
