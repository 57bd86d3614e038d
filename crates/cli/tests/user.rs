//! `wrmr user` and the accounts side of `wrmr serve`, as a user runs them: the real binary on
//! a temporary data folder, passwords on standard input.

mod common;

use std::io::Write;
use std::path::Path;
use std::process::{Command, Output, Stdio};
use std::time::Duration;

use serde_json::{json, Value};

const PASSWORD: &str = "a long enough password";

/// Runs `wrmr ARGS --data DIR` with `stdin` as standard input.
fn wrmr(data: &Path, args: &[&str], stdin: &str) -> Output {
    let mut child = Command::new(env!("CARGO_BIN_EXE_wrmr"))
        .args(args)
        .arg("--data")
        .arg(data)
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("wrmr runs");
    child.stdin.take().unwrap().write_all(stdin.as_bytes()).unwrap();
    child.wait_with_output().unwrap()
}

fn text(bytes: &[u8]) -> String {
    String::from_utf8_lossy(bytes).into_owned()
}

#[test]
fn users_are_added_listed_given_new_passwords_and_removed() {
    let dir = tempfile::tempdir().unwrap();
    let data = dir.path();
    let added = wrmr(data, &["user", "add", "ann", "--admin", "--password-stdin"], &format!("{PASSWORD}\n"));
    assert!(added.status.success(), "{}", text(&added.stderr));
    assert_eq!(text(&added.stdout), "added admin ann\n");
    let short = wrmr(data, &["user", "add", "bob", "--password-stdin"], "short\n");
    assert!(!short.status.success());
    assert_eq!(text(&short.stderr), "wrmr: the password has 5 characters; it needs at least 10\n");
    let again = wrmr(data, &["user", "add", "ann", "--password-stdin"], &format!("{PASSWORD}\n"));
    assert_eq!(text(&again.stderr), "wrmr: a user named ann already exists\n");
    let bad = wrmr(data, &["user", "add", "Bob Smith", "--password-stdin"], &format!("{PASSWORD}\n"));
    assert!(text(&bad.stderr).contains("is not allowed: use 1 to 32 lowercase letters"), "{}", text(&bad.stderr));
    let no_stdin_flag = wrmr(data, &["user", "add", "bob"], "");
    assert!(!no_stdin_flag.status.success());
    assert!(text(&no_stdin_flag.stderr).contains("--password-stdin"), "{}", text(&no_stdin_flag.stderr));
    assert!(wrmr(data, &["user", "add", "bob", "--password-stdin"], &format!("{PASSWORD}\r\n")).status.success());

    let passwd = wrmr(data, &["user", "passwd", "bob", "--password-stdin"], "another long password\n");
    assert!(passwd.status.success(), "{}", text(&passwd.stderr));
    let nobody = wrmr(data, &["user", "passwd", "carol", "--password-stdin"], "another long password\n");
    assert_eq!(text(&nobody.stderr), "wrmr: there is no user named carol\n");
    let removed = wrmr(data, &["user", "remove", "bob"], "");
    assert!(removed.status.success(), "{}", text(&removed.stderr));
    assert_eq!(text(&wrmr(data, &["user", "remove", "bob"], "").stderr), "wrmr: there is no user named bob\n");

    let list = text(&wrmr(data, &["user", "list"], "").stdout);
    let lines: Vec<&str> = list.lines().collect();
    assert_eq!(lines.len(), 2, "{list}");
    assert!(lines[0].starts_with("ann\tadmin\tadded 20") && !lines[0].contains("removed"), "{list}");
    assert!(lines[1].starts_with("bob\tuser\tadded 20") && lines[1].contains("removed 20"), "{list}");
    let reuse = wrmr(data, &["user", "add", "bob", "--password-stdin"], &format!("{PASSWORD}\n"));
    assert!(text(&reuse.stderr).contains("was removed; its name is not reused"), "{}", text(&reuse.stderr));
}

#[test]
fn serve_refuses_an_exposed_address_or_a_proxy_with_no_accounts() {
    let dir = tempfile::tempdir().unwrap();
    let refused = |args: &[&str], env: Option<(&str, &str)>| {
        let mut command = Command::new(env!("CARGO_BIN_EXE_wrmr"));
        command.args(args).arg("--data").arg(dir.path());
        if let Some((name, value)) = env {
            command.env(name, value);
        }
        let output = command.output().unwrap();
        assert!(!output.status.success());
        let stderr = text(&output.stderr);
        assert!(stderr.contains("with no accounts"), "{stderr}");
        assert!(stderr.contains("wrmr user add NAME --admin --password-stdin"), "{stderr}");
        stderr
    };
    assert!(refused(&["serve", "--addr", "0.0.0.0:0"], None).contains("on 0.0.0.0:0"));
    assert!(refused(&["serve", "--addr", "127.0.0.1:0", "--behind-tls"], None).contains("behind a TLS proxy"));
    refused(&["serve", "--addr", "127.0.0.1:0"], Some(("WRMR_BEHIND_TLS", "1")));
}

/// `wrmr serve` on a free loopback port, its log in a file.
struct Serve {
    child: std::process::Child,
    base: String,
    log: std::path::PathBuf,
}

impl Serve {
    fn start(data: &Path, extra: &[&str]) -> Serve {
        let log = data.join("serve.log");
        let (child, base) = common::start_serve(data, extra, Stdio::from(std::fs::File::create(&log).unwrap()));
        Serve { child, base, log }
    }

    /// A request with `headers`: the status, the `Set-Cookie` header and the body.
    fn send(&self, method: &str, path: &str, headers: &[(&str, &str)], body: Option<Value>) -> (u16, String, Value) {
        let agent: ureq::Agent = ureq::Agent::config_builder()
            .http_status_as_error(false)
            .timeout_global(Some(Duration::from_secs(30)))
            .build()
            .into();
        let mut request = ureq::http::Request::builder().method(method).uri(format!("{}{path}", self.base));
        for (name, value) in headers {
            request = request.header(*name, *value);
        }
        let body = body.map(|b| b.to_string()).unwrap_or_else(|| "{}".to_string());
        let mut response = agent.run(request.body(body).unwrap()).expect("the server answers");
        let cookie = response.headers().get("set-cookie").map(|v| v.to_str().unwrap().to_string()).unwrap_or_default();
        let text = response.body_mut().read_to_string().unwrap();
        (response.status().as_u16(), cookie, serde_json::from_str(&text).unwrap_or(Value::Null))
    }

    /// Stops the server and answers its log.
    fn stop(mut self) -> String {
        self.child.kill().unwrap();
        self.child.wait().unwrap();
        std::fs::read_to_string(&self.log).unwrap()
    }
}

#[test]
fn signing_in_behind_tls_sets_a_secure_cookie_and_the_log_holds_no_secret() {
    let dir = tempfile::tempdir().unwrap();
    let data = dir.path();
    assert!(wrmr(data, &["user", "add", "ann", "--password-stdin"], &format!("{PASSWORD}\n")).status.success());
    let serve = Serve::start(data, &["--behind-tls"]);
    let credentials = json!({ "username": "ann", "password": PASSWORD });
    let (status, cookie, body) = serve.send("POST", "/api/auth/login", &[], Some(credentials.clone()));
    assert_eq!(status, 200, "{body}");
    assert!(cookie.contains("; Secure") && cookie.contains("HttpOnly"), "{cookie}");
    let session = cookie.split(';').next().unwrap().to_string();
    let csrf = body["csrf"].as_str().unwrap().to_string();
    let wrong = json!({ "username": "ann", "password": "the wrong password" });
    assert_eq!(serve.send("POST", "/api/auth/login", &[], Some(wrong)).0, 401);
    let (status, _, made) = serve.send("POST", "/api/auth/tokens", &[], Some(credentials));
    assert_eq!(status, 201, "{made}");
    let token = made["token"].as_str().unwrap().to_string();
    let bearer = format!("Bearer {token}");
    assert_eq!(serve.send("GET", "/api/models", &[("authorization", &bearer)], None).0, 200);
    assert_eq!(serve.send("GET", "/api/models", &[("authorization", "Bearer wrmr_wrong")], None).0, 401);
    let (status, _, _) = serve.send("POST", "/api/auth/logout", &[("cookie", &session), ("x-csrf-token", &csrf)], None);
    assert_eq!(status, 204);
    let log = serve.stop();
    let session_id = session.trim_start_matches("wrmr_session=");
    for secret in [PASSWORD, "the wrong password", &token, session_id, &csrf] {
        assert!(!log.contains(secret), "the log holds a secret: {log}");
    }
}
