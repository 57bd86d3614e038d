//! `GET /api/activity` against a real server whose data folder the test filled through the
//! log's public API: every field of an entry, the filters, paging, the errors of bad queries,
//! the retention at start, and the append-only table. The events the model routes record are
//! tested here too, in local mode, once those routes record them.

use std::net::TcpListener;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant, SystemTime};

use serde_json::{json, Value};
use server::activity::{append_log, read_log, Action, LogQuery, NewEntry};
use server::{AppState, ServerLimits, ServerSettings};

const DAY: Duration = Duration::from_secs(86_400);
const AGENT: &str = "activity-test/1.0";

struct Server {
    base: String,
    agent: ureq::Agent,
}

impl Server {
    fn get(&self, path: &str) -> (u16, Value) {
        reply(self.agent.get(format!("{}{path}", self.base)).header("user-agent", AGENT).call())
    }

    fn send(&self, method: &str, path: &str, body: &Value) -> (u16, Value) {
        let url = format!("{}{path}", self.base);
        let request = match method {
            "POST" => self.agent.post(url),
            "PUT" => self.agent.put(url),
            _ => unreachable!("{method}"),
        };
        let request = request.header("user-agent", AGENT).header("content-type", "application/json");
        reply(request.send(body.to_string().as_bytes()))
    }
}

fn reply(result: Result<ureq::http::Response<ureq::Body>, ureq::Error>) -> (u16, Value) {
    let mut response = result.expect("the server answers");
    let body = response.body_mut().read_to_vec().unwrap();
    let json =
        serde_json::from_slice(&body).unwrap_or_else(|e| panic!("not JSON ({e}): {}", String::from_utf8_lossy(&body)));
    (response.status().as_u16(), json)
}

/// A data folder with a database, the server not started yet.
fn data_folder() -> (tempfile::TempDir, PathBuf) {
    let dir = tempfile::tempdir().unwrap();
    let data = dir.path().join("wrmr");
    drop(open(&data, 365));
    (dir, data)
}

fn open(data: &Path, retention_days: u32) -> AppState {
    let limits = ServerLimits { activity_retention_days: retention_days, ..ServerLimits::default() };
    AppState::open(&ServerSettings { limits, ..ServerSettings::new(data.to_path_buf()) }).unwrap()
}

fn serve(data: &Path) -> Server {
    let state = open(data, 365);
    let listener = TcpListener::bind("127.0.0.1:0").unwrap();
    let base = format!("http://{}", listener.local_addr().unwrap());
    std::thread::spawn(move || server::serve(listener, state).unwrap());
    let agent = ureq::Agent::config_builder().http_status_as_error(false).build().into();
    Server { base, agent }
}

fn entry(action: Action, user: Option<&str>, model: Option<i64>, at: SystemTime) -> NewEntry {
    NewEntry {
        at,
        user_id: None,
        user_name: user.map(str::to_string),
        address: Some("192.0.2.7".parse().unwrap()),
        agent: "Mozilla/5.0 test".into(),
        action,
        model,
        version: model.map(|_| 3),
        detail: Some(format!("{action:?}")),
    }
}

fn ids(body: &Value) -> Vec<i64> {
    body["events"].as_array().unwrap().iter().map(|e| e["id"].as_i64().unwrap()).collect()
}

#[test]
fn the_local_user_reads_every_field_with_filters_and_pages() {
    let (_dir, data) = data_folder();
    let now = SystemTime::now();
    append_log(
        &data,
        &[
            entry(Action::Login, Some("ann"), None, now - 3 * DAY),
            entry(Action::Create, Some("ann"), Some(1), now - 2 * DAY),
            entry(Action::View, None, Some(1), now - DAY),
            entry(Action::Save, Some("bob"), Some(2), now),
        ],
    )
    .unwrap();
    let server = serve(&data);

    let (status, all) = server.get("/api/activity");
    assert_eq!(status, 200, "{all}");
    assert_eq!(ids(&all), [4, 3, 2, 1]);
    assert_eq!(all["next"], Value::Null);
    let create = &all["events"][2];
    let time = create["time"].as_str().unwrap();
    assert!(time.len() == 24 && time.ends_with('Z'), "{time}");
    assert_eq!(
        create,
        &json!({ "id": 2, "time": time, "user": "ann", "address": "192.0.2.7", "agent": "Mozilla/5.0 test",
                 "action": "create", "model": 1, "version": 3, "detail": "Create" })
    );
    assert_eq!(all["events"][1]["user"], Value::Null);
    assert_eq!(all["events"][0]["model"], 2);

    assert_eq!(ids(&server.get("/api/activity?model=1").1), [3, 2]);
    assert_eq!(ids(&server.get("/api/activity?user=ann").1), [2, 1]);
    assert_eq!(ids(&server.get("/api/activity?user=ann&model=1").1), [2]);
    let since = read_log(&data, &LogQuery::default()).unwrap().events[1].time.clone();
    assert_eq!(ids(&server.get(&format!("/api/activity?since={since}")).1), [4, 3]);
    assert_eq!(ids(&server.get(&format!("/api/activity?until={since}")).1), [2, 1]);

    let (_, first) = server.get("/api/activity?limit=3");
    assert_eq!((ids(&first), &first["next"]), (vec![4, 3, 2], &json!(2)));
    let (_, rest) = server.get("/api/activity?limit=3&before=2");
    assert_eq!((ids(&rest), &rest["next"]), (vec![1], &Value::Null));

    // A model that does not exist has no log for its owner to read, but an administrator (the
    // local user) reads the entries that name it.
    assert_eq!(ids(&server.get("/api/activity?model=2").1), [4]);
}

#[test]
fn bad_queries_are_refused_with_what_is_wrong() {
    let (_dir, data) = data_folder();
    let server = serve(&data);
    for (query, status, says) in [
        ("since=yesterday", 422, "since `yesterday` is not a time"),
        ("until=2024-02-30T25:00:00Z", 422, "until `2024-02-30T25:00:00Z` is not a time"),
        ("limit=0", 422, "limit 0 is out of range: give 1 to 1000"),
        ("limit=1001", 422, "limit 1001 is out of range"),
        ("model=ball", 400, "bad query"),
        ("colour=red", 400, "unknown field `colour`"),
    ] {
        let (got, body) = server.get(&format!("/api/activity?{query}"));
        assert_eq!(got, status, "{query}: {body}");
        let error = body["error"].as_str().unwrap();
        assert!(error.contains(says), "{query}: {error}");
    }
    assert_eq!(server.get("/api/activity?since=2024-05-01&until=2024-05-01T12:00:00%2B02:00").0, 200);
}

#[test]
fn retention_at_start_deletes_only_the_entries_past_it() {
    let (_dir, data) = data_folder();
    let now = SystemTime::now();
    append_log(
        &data,
        &[
            entry(Action::Login, Some("oldest"), None, now - 400 * DAY),
            entry(Action::Login, Some("older"), None, now - 100 * DAY),
            entry(Action::Login, Some("recent"), None, now - 10 * DAY),
        ],
    )
    .unwrap();
    let users = || -> Vec<String> {
        read_log(&data, &LogQuery::default()).unwrap().events.into_iter().map(|e| e.user.unwrap()).collect()
    };
    drop(open(&data, 365));
    assert_eq!(users(), ["recent", "older"]);
    drop(open(&data, 30));
    assert_eq!(users(), ["recent"]);
}

#[test]
fn the_table_refuses_updates() {
    let (_dir, data) = data_folder();
    append_log(&data, &[entry(Action::Delete, Some("ann"), Some(5), SystemTime::now())]).unwrap();
    let conn = rusqlite::Connection::open(data.join("wrmr.sqlite3")).unwrap();
    for sql in ["UPDATE activity SET user_name = 'bob'", "UPDATE activity SET time = '2000-01-01T00:00:00.000Z'"] {
        let refused = conn.execute(sql, []).unwrap_err();
        assert!(refused.to_string().contains("the activity log is append-only"), "{sql}: {refused}");
    }
    assert_eq!(read_log(&data, &LogQuery::default()).unwrap().events[0].user.as_deref(), Some("ann"));
}

/// Waits for the writer to append the entries of model `id`, up to `count` of them.
fn model_log(server: &Server, id: i64, count: usize) -> Vec<Value> {
    let deadline = Instant::now() + Duration::from_secs(10);
    loop {
        let (status, body) = server.get(&format!("/api/activity?model={id}"));
        assert_eq!(status, 200, "{body}");
        let events = body["events"].as_array().unwrap().clone();
        if events.len() >= count || Instant::now() > deadline {
            return events;
        }
        std::thread::sleep(Duration::from_millis(50));
    }
}

#[test]
fn model_routes_record_who_did_what_in_local_mode() {
    let (_dir, data) = data_folder();
    let server = serve(&data);
    let (status, created) = server.send("POST", "/api/models", &json!({ "name": "ball", "source": "-- one" }));
    assert_eq!(status, 201, "{created}");
    let id = created["id"].as_i64().unwrap();
    assert_eq!(server.send("PUT", &format!("/api/models/{id}"), &json!({ "source": "-- two" })).0, 200);
    let events = model_log(&server, id, 2);
    let actions: Vec<(&str, u64)> =
        events.iter().map(|e| (e["action"].as_str().unwrap(), e["version"].as_u64().unwrap())).collect();
    assert_eq!(actions, [("save", 2), ("create", 1)]);
    for event in &events {
        assert_eq!((event["user"].as_str(), event["address"].as_str()), (Some("local"), Some("127.0.0.1")), "{event}");
        assert_eq!((event["agent"].as_str(), event["model"].as_i64()), (Some(AGENT), Some(id)), "{event}");
    }
}
