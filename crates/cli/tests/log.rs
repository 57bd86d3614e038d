//! `wrmr log` on a data folder filled through the server crate's log API: the table, JSON
//! lines, the filters and the errors; and, with accounts, who may read which log over HTTP.

use std::io::Write;
use std::net::TcpListener;
use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::time::{Duration, SystemTime};

use serde_json::{json, Value};
use server::activity::{append_log, Action, NewEntry};
use server::{AppState, ServerSettings};

const DAY: Duration = Duration::from_secs(86_400);

fn wrmr(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_wrmr")).args(args).output().expect("wrmr runs")
}

fn text(bytes: &[u8]) -> String {
    String::from_utf8(bytes.to_vec()).unwrap()
}

fn settings(data: &Path) -> ServerSettings {
    ServerSettings::new(data.to_path_buf())
}

/// A data folder whose log holds four entries, oldest first: ann's login, ann's save of model
/// 1, an anonymous view of model 1, bob's export of model 2 (today).
fn filled() -> (tempfile::TempDir, PathBuf) {
    let dir = tempfile::tempdir().unwrap();
    let data = dir.path().join("wrmr");
    drop(AppState::open(&settings(&data)).unwrap());
    let now = SystemTime::now();
    let entry = |action, user: Option<&str>, model: Option<i64>, at| NewEntry {
        at,
        user_id: None,
        user_name: user.map(str::to_string),
        address: Some("198.51.100.4".parse().unwrap()),
        agent: "curl/8.5".into(),
        action,
        model,
        version: model.map(|_| 2),
        detail: (action == Action::Export).then(|| "stl".to_string()),
    };
    append_log(
        &data,
        &[
            entry(Action::Login, Some("ann"), None, now - 3 * DAY),
            entry(Action::Save, Some("ann"), Some(1), now - 2 * DAY),
            entry(Action::View, None, Some(1), now - DAY),
            entry(Action::Export, Some("bob"), Some(2), now),
        ],
    )
    .unwrap();
    (dir, data)
}

fn json_lines(out: &Output) -> Vec<Value> {
    assert!(out.status.success(), "{}", text(&out.stderr));
    text(&out.stdout).lines().map(|l| serde_json::from_str(l).unwrap()).collect()
}

fn actions(lines: &[Value]) -> Vec<&str> {
    lines.iter().map(|l| l["action"].as_str().unwrap()).collect()
}

#[test]
fn json_lines_with_every_field_and_the_filters() {
    let (_dir, data) = filled();
    let data = data.to_str().unwrap();
    let all = json_lines(&wrmr(&["log", "--json", "--data", data]));
    assert_eq!(actions(&all), ["export", "view", "save", "login"]);
    let export = &all[0];
    let time = export["time"].as_str().unwrap();
    assert_eq!(
        export,
        &json!({ "id": 4, "time": time, "user": "bob", "address": "198.51.100.4", "agent": "curl/8.5",
                 "action": "export", "model": 2, "version": 2, "detail": "stl" })
    );
    assert_eq!(actions(&json_lines(&wrmr(&["log", "--json", "--model", "1", "--data", data]))), ["view", "save"]);
    assert_eq!(actions(&json_lines(&wrmr(&["log", "--json", "--user", "ann", "--data", data]))), ["save", "login"]);
    let since = all[1]["time"].as_str().unwrap();
    assert_eq!(actions(&json_lines(&wrmr(&["log", "--json", "--since", since, "--data", data]))), ["export", "view"]);
    assert_eq!(actions(&json_lines(&wrmr(&["log", "--json", "--until", since, "--data", data]))), ["save", "login"]);
    assert_eq!(
        actions(&json_lines(&wrmr(&["log", "--json", "--limit", "3", "--data", data]))),
        ["export", "view", "save"]
    );
}

#[test]
fn the_table_has_a_line_per_entry() {
    let (_dir, data) = filled();
    let out = wrmr(&["log", "--data", data.to_str().unwrap()]);
    assert!(out.status.success(), "{}", text(&out.stderr));
    let stdout = text(&out.stdout);
    let lines: Vec<&str> = stdout.lines().collect();
    assert_eq!(lines.len(), 5, "{stdout}");
    let head: Vec<&str> = lines[0].split_whitespace().collect();
    assert_eq!(head, ["TIME", "USER", "ADDRESS", "ACTION", "MODEL", "VERSION", "DETAIL"]);
    let export: Vec<&str> = lines[1].split_whitespace().collect();
    assert_eq!(export[1..], ["bob", "198.51.100.4", "export", "2", "2", "stl", "[curl/8.5]"]);
    let view: Vec<&str> = lines[2].split_whitespace().collect();
    assert_eq!(view[1..], ["(anonymous)", "198.51.100.4", "view", "1", "2", "[curl/8.5]"]);
    let login: Vec<&str> = lines[4].split_whitespace().collect();
    assert_eq!(login[1..], ["ann", "198.51.100.4", "login", "-", "-", "[curl/8.5]"]);
}

#[test]
fn errors_say_what_is_wrong() {
    let (dir, data) = filled();
    let out = wrmr(&["log", "--since", "last tuesday", "--data", data.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(1));
    assert!(text(&out.stderr).contains("since `last tuesday` is not a time"), "{}", text(&out.stderr));

    let empty = dir.path().join("nothing here");
    let out = wrmr(&["log", "--data", empty.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(1));
    assert!(text(&out.stderr).contains("there is no wrmr database in"), "{}", text(&out.stderr));
    assert!(!empty.exists(), "reading the log created the data folder");

    let out = wrmr(&["serve", "--log-retention-days", "0", "--data", data.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(2));
    assert!(text(&out.stderr).contains("--log-retention-days"), "{}", text(&out.stderr));
}

/// A signed-in client: its session cookie and CSRF token.
struct Session {
    cookie: String,
    csrf: String,
}

struct Http {
    base: String,
    agent: ureq::Agent,
}

impl Http {
    fn call(
        &self,
        method: &str,
        path: &str,
        session: Option<&Session>,
        body: Option<&Value>,
    ) -> (u16, Value, Vec<String>) {
        let url = format!("{}{path}", self.base);
        let mut request =
            ureq::http::Request::builder().method(method).uri(url).header("content-type", "application/json");
        if let Some(session) = session {
            request = request.header("cookie", &session.cookie).header("x-csrf-token", &session.csrf);
        }
        let body = body.map_or_else(Vec::new, |b| b.to_string().into_bytes());
        let mut response = self.agent.run(request.body(body).unwrap()).expect("the server answers");
        let cookies =
            response.headers().get_all("set-cookie").iter().map(|v| v.to_str().unwrap().to_string()).collect();
        let bytes = response.body_mut().read_to_vec().unwrap();
        let json = if bytes.is_empty() { Value::Null } else { serde_json::from_slice(&bytes).unwrap() };
        (response.status().as_u16(), json, cookies)
    }

    fn login(&self, name: &str) -> Session {
        let (status, body, cookies) =
            self.call("POST", "/api/auth/login", None, Some(&json!({ "username": name, "password": PASSWORD })));
        assert_eq!(status, 200, "login {name}: {body}");
        let cookie = cookies.iter().find(|c| c.starts_with("wrmr_session=")).expect("a session cookie");
        Session {
            cookie: cookie.split(';').next().unwrap().to_string(),
            csrf: body["csrf"].as_str().unwrap().to_string(),
        }
    }
}

const PASSWORD: &str = "a long enough password";

fn add_user(data: &str, name: &str, admin: bool) {
    let mut args = vec!["user", "add", name, "--password-stdin", "--data", data];
    if admin {
        args.push("--admin");
    }
    let mut child = Command::new(env!("CARGO_BIN_EXE_wrmr"))
        .args(&args)
        .stdin(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    child.stdin.take().unwrap().write_all(format!("{PASSWORD}\n").as_bytes()).unwrap();
    let out = child.wait_with_output().unwrap();
    assert!(out.status.success(), "user add {name}: {}", text(&out.stderr));
}

#[test]
fn owners_read_their_models_log_and_admins_everything() {
    let dir = tempfile::tempdir().unwrap();
    let data = dir.path().join("wrmr");
    let data_arg = data.to_str().unwrap();
    add_user(data_arg, "root", true);
    add_user(data_arg, "ann", false);
    add_user(data_arg, "bob", false);
    let state = AppState::open(&settings(&data)).unwrap();
    let listener = TcpListener::bind("127.0.0.1:0").unwrap();
    let http = Http {
        base: format!("http://{}", listener.local_addr().unwrap()),
        agent: ureq::Agent::config_builder().http_status_as_error(false).build().into(),
    };
    std::thread::spawn(move || server::serve(listener, state).unwrap());

    let (ann, bob, root) = (http.login("ann"), http.login("bob"), http.login("root"));
    let (status, created, _) =
        http.call("POST", "/api/models", Some(&ann), Some(&json!({ "name": "m", "source": "-- m" })));
    assert_eq!(status, 201, "{created}");
    let id = created["id"].as_i64().unwrap();
    let model_log = format!("/api/activity?model={id}");

    // The owner reads the model's log (the create, once the writer has appended it), not all.
    let mut events = Vec::new();
    for _ in 0..100 {
        let (status, body, _) = http.call("GET", &model_log, Some(&ann), None);
        assert_eq!(status, 200, "{body}");
        events = body["events"].as_array().unwrap().clone();
        if !events.is_empty() {
            break;
        }
        std::thread::sleep(Duration::from_millis(50));
    }
    assert_eq!((events[0]["action"].as_str(), events[0]["user"].as_str()), (Some("create"), Some("ann")), "{events:?}");
    assert_eq!(http.call("GET", "/api/activity", Some(&ann), None).0, 403);
    // Another user does not learn that the private model exists; anonymous visitors neither.
    assert_eq!(http.call("GET", &model_log, Some(&bob), None).0, 404);
    assert_eq!(http.call("GET", "/api/activity", Some(&bob), None).0, 403);
    assert_eq!(http.call("GET", &model_log, None, None).0, 404);
    assert_eq!(http.call("GET", "/api/activity", None, None).0, 403);
    // The administrator reads everything: every sign-in, the model's entries.
    let (status, all, _) = http.call("GET", "/api/activity", Some(&root), None);
    assert_eq!(status, 200, "{all}");
    let logins: Vec<&str> = all["events"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|e| e["action"] == "login")
        .map(|e| e["user"].as_str().unwrap())
        .collect();
    assert_eq!(logins, ["root", "bob", "ann"]);
    assert_eq!(http.call("GET", &model_log, Some(&root), None).0, 200);
    // And `wrmr log` reads the same log from the data folder while the server runs.
    let lines = json_lines(&wrmr(&["log", "--json", "--model", &id.to_string(), "--data", data_arg]));
    assert_eq!(actions(&lines)[lines.len() - 1], "create");
}
