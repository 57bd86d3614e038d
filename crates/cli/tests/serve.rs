//! `wrmr serve` as a user runs it: the real binary on a free port with its own data folder.
//! Every save that was acknowledged survives `kill -9` right after the acknowledgement.

mod common;

use std::path::Path;
use std::process::{Child, Stdio};
use std::time::Duration;

use serde_json::{json, Value};

/// A running `wrmr serve` and the address it printed.
struct Serve {
    child: Child,
    base: String,
}

impl Serve {
    fn start(data: &Path) -> Serve {
        let (child, base) = common::start_serve(data, &[], Stdio::inherit());
        Serve { child, base }
    }

    fn request(&self, method: &str, path: &str, body: Option<Value>) -> (u16, Value) {
        let agent: ureq::Agent = ureq::Agent::config_builder()
            .http_status_as_error(false)
            .timeout_global(Some(Duration::from_secs(30)))
            .build()
            .into();
        let url = format!("{}{path}", self.base);
        let response = match (method, body) {
            ("GET", None) => agent.get(&url).call(),
            ("POST", Some(b)) => agent.post(&url).send(b.to_string().as_bytes()),
            ("PUT", Some(b)) => agent.put(&url).send(b.to_string().as_bytes()),
            other => panic!("no such request {other:?}"),
        };
        let mut response = response.expect("the server answers");
        let text = response.body_mut().read_to_string().unwrap();
        (response.status().as_u16(), serde_json::from_str(&text).unwrap_or(Value::Null))
    }

    fn kill(mut self) {
        self.child.kill().unwrap(); // SIGKILL: no chance to flush or shut down
        self.child.wait().unwrap();
    }
}

#[test]
fn acknowledged_saves_survive_kill_9() {
    let data = tempfile::tempdir().unwrap();
    let folder = data.path().join("fresh").join("wrmr");
    let mut expected = Vec::new();
    let mut id = None;
    for round in 0..3 {
        let server = Serve::start(&folder);
        for save in 0..5 {
            let source = format!("-- round {round}, save {save}\nm(x[3], a[1]) {{ m = {save} - x[1]; }}\n");
            let (status, reply) = match id {
                None => server.request("POST", "/api/models", Some(json!({ "name": "durable", "source": source }))),
                Some(id) => server.request("PUT", &format!("/api/models/{id}"), Some(json!({ "source": source }))),
            };
            assert!(status == 200 || status == 201, "{status} {reply}");
            id = reply["id"].as_i64();
            expected.push(source);
            assert_eq!(reply["version"], expected.len());
        }
        server.kill();
    }
    let server = Serve::start(&folder);
    let id = id.unwrap();
    let (_, versions) = server.request("GET", &format!("/api/models/{id}/versions"), None);
    assert_eq!(versions["versions"].as_array().unwrap().len(), expected.len());
    for (n, source) in expected.iter().enumerate() {
        let (status, version) = server.request("GET", &format!("/api/models/{id}/versions/{}", n + 1), None);
        assert_eq!(status, 200);
        assert_eq!(version["source"].as_str(), Some(source.as_str()));
    }
    let (_, list) = server.request("GET", "/api/models", None);
    assert_eq!(list["models"][0]["version"], expected.len());
    server.kill();
}
