//! Authentication on a real server: local mode and the first account, sign-in with its one
//! answer for unknown users and wrong passwords, rate limits with growing delays, sessions
//! (expiry, logout, CSRF), bearer tokens, the same-origin rule, and that no answer or stored
//! row holds a password or token.

mod common;

use std::time::{Duration, Instant};

use common::{Reply, Server};
use serde_json::{json, Value};
use server::accounts::Accounts;
use server::{AuthLimits, ServerLimits};

const ANN: &str = "ann's long password";
const BOB: &str = "bob's long password";

/// The default limits with `auth` changed, looking for new accounts on every request.
fn limits(change: impl FnOnce(&mut AuthLimits)) -> ServerLimits {
    let mut auth = AuthLimits { accounts_recheck: Duration::ZERO, ..AuthLimits::default() };
    change(&mut auth);
    ServerLimits { auth, ..ServerLimits::default() }
}

/// A server with accounts: ann (admin) and bob.
fn with_accounts(limits: ServerLimits) -> Server {
    let server = common::start_with(limits);
    let accounts = Accounts::open(&server.data_dir()).unwrap();
    accounts.add("ann", ANN, true).unwrap();
    accounts.add("bob", BOB, false).unwrap();
    server
}

fn login(server: &Server, username: &str, password: &str) -> Reply {
    server.post("/api/auth/login", &json!({ "username": username, "password": password }))
}

/// A signed-in browser: its cookie header and CSRF token.
struct Browser {
    cookie: String,
    csrf: String,
}

impl Browser {
    fn sign_in(server: &Server, username: &str, password: &str) -> Browser {
        let reply = login(server, username, password);
        assert_eq!(reply.status, 200, "{}", String::from_utf8_lossy(&reply.body));
        let set = reply.header("set-cookie").expect("a session cookie");
        let cookie = set.split(';').next().unwrap().to_string();
        Browser { cookie, csrf: reply.json()["csrf"].as_str().unwrap().to_string() }
    }

    fn get(&self, server: &Server, path: &str) -> Reply {
        server.send("GET", path, &[("cookie", &self.cookie)], None)
    }

    fn post(&self, server: &Server, path: &str, body: &Value) -> Reply {
        server.send("POST", path, &[("cookie", &self.cookie), ("x-csrf-token", &self.csrf)], Some(body))
    }
}

fn database(server: &Server) -> rusqlite::Connection {
    rusqlite::Connection::open(server.data_dir().join("wrmr.sqlite3")).unwrap()
}

fn model(name: &str) -> Value {
    json!({ "name": name, "source": common::BALL })
}

#[test]
fn local_mode_is_the_local_user_and_refuses_cross_origin_changes() {
    let server = common::start();
    let me = server.get("/api/auth/me").json();
    assert_eq!(me, json!({ "mode": "local", "user": { "name": "local", "admin": true }, "setup": true }));
    let own = server.base.clone();
    let reply = server.send("POST", "/api/models", &[("origin", "http://evil.example")], Some(&model("a")));
    assert_eq!((reply.status, reply.error().contains("cross-origin")), (403, true));
    let reply = server.send("POST", "/api/models", &[("sec-fetch-site", "cross-site")], Some(&model("a")));
    assert_eq!(reply.status, 403);
    let reply = server.send("DELETE", "/api/models/1", &[("origin", "null")], None);
    assert_eq!(reply.status, 403);
    let reply =
        server.send("POST", "/api/models", &[("origin", &own), ("sec-fetch-site", "same-origin")], Some(&model("a")));
    assert_eq!(reply.status, 201, "the page's own requests pass");
    assert_eq!(server.send("GET", "/api/models", &[("origin", "http://evil.example")], None).status, 200);
    assert_eq!(server.get("/api/models").json()["models"].as_array().unwrap().len(), 1);
}

#[test]
fn a_cross_origin_websocket_is_refused() {
    use tungstenite::client::IntoClientRequest;
    let server = common::start();
    let url = format!("{}/api/live", server.base.replace("http://", "ws://"));
    let open = |origin: &str| {
        let mut request = url.as_str().into_client_request().unwrap();
        request.headers_mut().insert("origin", origin.parse().unwrap());
        tungstenite::connect(request)
    };
    match open("http://evil.example") {
        Err(tungstenite::Error::Http(response)) => assert_eq!(response.status(), 403),
        other => panic!("a cross-origin WebSocket opened: {:?}", other.map(|(_, r)| r.status())),
    }
    let (mut socket, _) = open(&server.base).expect("the page's own WebSocket opens");
    socket.close(None).unwrap();
}

#[test]
fn setup_makes_the_first_admin_who_claims_the_models_and_turns_accounts_on() {
    let server = common::start_with(limits(|_| {}));
    assert_eq!(server.post("/api/models", &model("made locally")).status, 201);
    let setup = |password: &str| server.post("/api/auth/setup", &json!({ "username": "ann", "password": password }));
    let short = setup("short");
    assert_eq!((short.status, short.error()), (422, "the password has 5 characters; it needs at least 10".to_string()));
    let bad_name = server.post("/api/auth/setup", &json!({ "username": "Ann Smith", "password": ANN }));
    assert_eq!(bad_name.status, 422, "{}", bad_name.error());
    let made = setup(ANN);
    assert_eq!(made.status, 201, "{}", String::from_utf8_lossy(&made.body));
    assert_eq!(made.json()["user"], json!({ "name": "ann", "admin": true }));
    let cookie = made.header("set-cookie").unwrap();
    assert!(cookie.starts_with("wrmr_session=") && cookie.contains("HttpOnly") && cookie.contains("SameSite=Lax"));
    assert!(cookie.contains("Path=/") && cookie.contains(&format!("Max-Age={}", 14 * 24 * 3600)));
    assert!(!cookie.contains("Secure"), "not behind TLS");
    assert_eq!(server.get("/api/auth/me").json(), json!({ "mode": "accounts", "user": null }));
    let cookie = cookie.split(';').next().unwrap();
    let me = server.send("GET", "/api/auth/me", &[("cookie", cookie)], None).json();
    assert_eq!((me["mode"].as_str(), &me["user"]), (Some("accounts"), &json!({ "name": "ann", "admin": true })));
    assert_eq!(me["csrf"], made.json()["csrf"]);
    assert_eq!(setup(ANN).status, 403, "only the first account is made this way");
    let owner: Option<i64> = database(&server).query_row("SELECT owner FROM models", [], |r| r.get(0)).unwrap();
    let ann: i64 = database(&server).query_row("SELECT id FROM users WHERE name = 'ann'", [], |r| r.get(0)).unwrap();
    assert_eq!(owner, Some(ann));
}

#[test]
fn an_account_added_by_the_cli_turns_accounts_on_within_the_recheck() {
    let server = common::start();
    assert_eq!(server.get("/api/auth/me").json()["mode"], "local");
    Accounts::open(&server.data_dir()).unwrap().add("ann", ANN, true).unwrap();
    let start = Instant::now();
    while server.get("/api/auth/me").json()["mode"] == "local" {
        assert!(start.elapsed() < Duration::from_secs(5), "still local mode 5 s after the first account");
        std::thread::sleep(Duration::from_millis(100));
    }
    assert_eq!(server.post("/api/auth/setup", &json!({ "username": "bob", "password": BOB })).status, 403);
    Browser::sign_in(&server, "ann", ANN);
}

#[test]
fn unknown_users_and_wrong_passwords_get_the_same_answer_in_the_same_time() {
    let server = with_accounts(limits(|a| a.failures_per_account = 100));
    let unknown = login(&server, "nobody", ANN);
    let wrong = login(&server, "ann", "not ann's password");
    assert_eq!((unknown.status, wrong.status), (401, 401));
    assert_eq!(unknown.body, wrong.body);
    assert_eq!(wrong.error(), "wrong user name or password");
    assert_eq!(unknown.header("set-cookie"), None);
    // Interleaved, so a change in the machine's load touches both alike.
    let (mut unknown, mut known) = (Vec::new(), Vec::new());
    for _ in 0..5 {
        for (name, times) in [("nobody", &mut unknown), ("ann", &mut known)] {
            let start = Instant::now();
            assert_eq!(login(&server, name, "not the password!").status, 401);
            times.push(start.elapsed());
        }
    }
    unknown.sort();
    known.sort();
    let (unknown, known) = (unknown[2], known[2]);
    // Without the dummy hash an unknown user would be answered in a fraction of a millisecond.
    assert!(unknown * 3 > known && known * 3 > unknown, "unknown {unknown:?}, known {known:?}");
    assert_eq!(login(&server, "ann", ANN).status, 200);
}

#[test]
fn failed_sign_ins_are_delayed_more_and_more_and_a_success_resets_the_account() {
    let server = with_accounts(limits(|a| a.failures_per_account = 2));
    assert_eq!(login(&server, "ann", "wrong password 1").status, 401);
    assert_eq!(login(&server, "ann", "wrong password 2").status, 401);
    let mut waits = Vec::new();
    for _ in 0..2 {
        let barred = login(&server, "ann", ANN);
        assert_eq!(barred.status, 429, "even the right password waits");
        let wait: u64 = barred.header("retry-after").unwrap().parse().unwrap();
        assert_eq!(barred.json()["detail"]["retry_after_seconds"], wait);
        waits.push(wait);
        std::thread::sleep(Duration::from_secs(wait) + Duration::from_millis(100));
        assert_eq!(login(&server, "ann", "wrong again").status, 401);
    }
    let barred = login(&server, "ann", ANN);
    waits.push(barred.header("retry-after").unwrap().parse().unwrap());
    assert_eq!(waits, [1, 2, 4]);
    assert_eq!(login(&server, "bob", BOB).status, 200, "another account is not barred");
    std::thread::sleep(Duration::from_secs(4) + Duration::from_millis(100));
    assert_eq!(login(&server, "ann", ANN).status, 200);
    assert_eq!(login(&server, "ann", "wrong password 3").status, 401, "the count started again");
    assert_eq!(login(&server, "ann", ANN).status, 200);
}

#[test]
fn one_address_is_limited_across_account_names() {
    let server = with_accounts(limits(|a| {
        a.failures_per_account = 100;
        a.failures_per_address = 3;
    }));
    for name in ["ann", "bob", "carol"] {
        assert_eq!(login(&server, name, "a wrong password").status, 401);
    }
    let barred = login(&server, "dave", "a wrong password");
    assert_eq!((barred.status, barred.header("retry-after").as_deref()), (429, Some("1")));
}

#[test]
fn passwords_are_stored_as_argon2id_with_the_documented_parameters() {
    let server = with_accounts(limits(|_| {}));
    let stored: Vec<String> = {
        let db = database(&server);
        let mut stmt = db.prepare("SELECT password FROM users ORDER BY id").unwrap();
        stmt.query_map([], |r| r.get(0)).unwrap().map(Result::unwrap).collect()
    };
    assert_eq!(stored.len(), 2);
    for phc in &stored {
        let fields: Vec<&str> = phc.split('$').collect();
        assert_eq!(&fields[1..4], ["argon2id", "v=19", "m=19456,t=2,p=1"], "{phc}");
        assert!(fields[4].len() >= 22 && fields[5].len() == 43, "a 16-byte salt and a 32-byte hash: {phc}");
    }
    assert_ne!(stored[0].split('$').nth(4), stored[1].split('$').nth(4), "each its own salt");
}

#[test]
fn sessions_expire_and_logout_ends_them() {
    let server = with_accounts(limits(|a| a.session_lifetime = Duration::from_secs(1)));
    let browser = Browser::sign_in(&server, "ann", ANN);
    assert_eq!(browser.get(&server, "/api/auth/me").json()["user"]["name"], "ann");
    std::thread::sleep(Duration::from_millis(1200));
    assert_eq!(browser.get(&server, "/api/auth/me").json()["user"], Value::Null, "expired");

    let server = with_accounts(limits(|_| {}));
    let browser = Browser::sign_in(&server, "ann", ANN);
    let without_csrf = server.send("POST", "/api/auth/logout", &[("cookie", &browser.cookie)], None);
    assert_eq!(without_csrf.status, 403, "logging out is a change too");
    let out = browser.post(&server, "/api/auth/logout", &json!({}));
    assert_eq!(out.status, 204);
    assert!(out.header("set-cookie").unwrap().contains("Max-Age=0"));
    assert_eq!(browser.get(&server, "/api/auth/me").json()["user"], Value::Null, "the cookie is worth nothing now");
    let sessions: i64 = database(&server).query_row("SELECT COUNT(*) FROM sessions", [], |r| r.get(0)).unwrap();
    assert_eq!(sessions, 0);
}

#[test]
fn a_change_by_cookie_needs_the_sessions_csrf_token() {
    let server = with_accounts(limits(|_| {}));
    let ann = Browser::sign_in(&server, "ann", ANN);
    let bob = Browser::sign_in(&server, "bob", BOB);
    let missing = server.send("POST", "/api/models", &[("cookie", &ann.cookie)], Some(&model("m")));
    assert_eq!((missing.status, missing.error().contains("X-CSRF-Token")), (403, true));
    let wrong =
        server.send("POST", "/api/models", &[("cookie", &ann.cookie), ("x-csrf-token", &bob.csrf)], Some(&model("m")));
    assert_eq!(wrong.status, 403, "another session's token");
    assert_eq!(ann.post(&server, "/api/models", &model("m")).status, 201);
    assert_eq!(ann.get(&server, "/api/auth/me").json()["csrf"], ann.csrf.as_str(), "reads need none");
    let cross = server.send(
        "POST",
        "/api/models",
        &[("cookie", &ann.cookie), ("x-csrf-token", &ann.csrf), ("origin", "http://evil.example")],
        Some(&model("m")),
    );
    assert_eq!(cross.status, 403, "the same-origin rule holds for signed-in users too");
}

#[test]
fn bearer_tokens_sign_scripts_in_until_revoked_or_expired() {
    let server = with_accounts(limits(|_| {}));
    let made = server.post("/api/auth/tokens", &json!({ "username": "ann", "password": ANN, "name": "script" }));
    assert_eq!(made.status, 201, "{}", String::from_utf8_lossy(&made.body));
    let made = made.json();
    let token = made["token"].as_str().unwrap().to_string();
    assert!(token.starts_with("wrmr_") && token.len() == 69, "{token}");
    assert_eq!(made["name"], "script");
    let bearer = format!("Bearer {token}");
    let me = server.send("GET", "/api/auth/me", &[("authorization", &bearer)], None).json();
    assert_eq!(
        me,
        json!({ "mode": "accounts", "user": { "name": "ann", "admin": true } }),
        "no CSRF token for scripts"
    );
    let created = server.send("POST", "/api/models", &[("authorization", &bearer)], Some(&model("by script")));
    assert_eq!(created.status, 201, "a bearer-token change needs no CSRF token");

    let wrong = server.send("GET", "/api/models", &[("authorization", "Bearer wrmr_0123")], None);
    assert_eq!(wrong.status, 401, "a wrong token is refused, not anonymous");
    assert!(wrong.header("www-authenticate").unwrap().starts_with("Bearer"));
    assert_eq!(server.send("GET", "/api/models", &[("authorization", "Basic YTpi")], None).status, 401);

    let listed = server.send("GET", "/api/auth/tokens", &[("authorization", &bearer)], None);
    let tokens = listed.json()["tokens"].clone();
    assert_eq!(tokens.as_array().unwrap().len(), 1);
    assert_eq!(tokens[0]["name"], "script");
    assert!(tokens[0]["last_used"].is_string());
    assert!(!String::from_utf8_lossy(&listed.body).contains(&token), "the list never shows a token");

    let id = made["id"].as_i64().unwrap();
    let bob = Browser::sign_in(&server, "bob", BOB);
    let by_bob = server.send(
        "DELETE",
        &format!("/api/auth/tokens/{id}"),
        &[("cookie", &bob.cookie), ("x-csrf-token", &bob.csrf)],
        None,
    );
    assert_eq!(by_bob.status, 404, "only its owner revokes a token");
    let revoke = || server.send("DELETE", &format!("/api/auth/tokens/{id}"), &[("authorization", &bearer)], None);
    assert_eq!(revoke().status, 204);
    assert_eq!(revoke().status, 401, "the revoked token no longer signs in");
    assert_eq!(server.send("GET", "/api/auth/me", &[("authorization", &bearer)], None).status, 401);

    let short = bob.post(&server, "/api/auth/tokens", &json!({ "name": "brief", "expires_in": 1 })).json();
    let bearer = format!("Bearer {}", short["token"].as_str().unwrap());
    assert_eq!(server.send("GET", "/api/auth/me", &[("authorization", &bearer)], None).status, 200);
    std::thread::sleep(Duration::from_millis(1200));
    assert_eq!(server.send("GET", "/api/auth/me", &[("authorization", &bearer)], None).status, 401, "expired");

    assert_eq!(server.post("/api/auth/tokens", &json!({})).status, 401, "anonymous");
    let wrong = server.post("/api/auth/tokens", &json!({ "username": "ann", "password": "not ann's password" }));
    assert_eq!(wrong.status, 401);
}

#[test]
fn no_answer_or_stored_row_holds_a_password_token_or_session_id() {
    let server = with_accounts(limits(|_| {}));
    let browser = Browser::sign_in(&server, "ann", ANN);
    let session_id = browser.cookie.trim_start_matches("wrmr_session=").to_string();
    let made = browser.post(&server, "/api/auth/tokens", &json!({ "name": "t" }));
    let token = made.json()["token"].as_str().unwrap().to_string();
    let mut answers = Vec::new();
    for path in ["/api/auth/me", "/api/auth/tokens", "/api/models"] {
        answers.push(browser.get(&server, path).body);
        answers.push(server.send("GET", path, &[("authorization", &format!("Bearer {token}"))], None).body);
    }
    answers.push(login(&server, "ann", "a wrong password").body);
    answers.push(browser.post(&server, "/api/auth/logout", &json!({})).body);
    for answer in &answers {
        let text = String::from_utf8_lossy(answer);
        for secret in [ANN, &token, &session_id] {
            assert!(!text.contains(secret), "an answer holds a secret: {text}");
        }
    }
    let mut stored = Vec::new();
    for file in std::fs::read_dir(server.data_dir()).unwrap() {
        stored.extend(std::fs::read(file.unwrap().path()).unwrap());
    }
    assert!(stored.len() > 4096, "the database files were read");
    for secret in [ANN, &token, &session_id] {
        assert!(!stored.windows(secret.len()).any(|w| w == secret.as_bytes()), "the database holds a secret");
    }
}
