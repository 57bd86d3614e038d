//! What the tests that run `wrmr serve` share: starting the real binary on a free loopback port.

use std::io::{BufRead, BufReader};
use std::path::Path;
use std::process::{Child, Command, Stdio};

/// Starts `wrmr serve --data DATA EXTRA...` on a free loopback port with its stderr going to
/// `stderr`, and waits for the line that says where it serves: the process and its base URL.
pub fn start_serve(data: &Path, extra: &[&str], stderr: Stdio) -> (Child, String) {
    let mut child = Command::new(env!("CARGO_BIN_EXE_wrmr"))
        .args(["serve", "--addr", "127.0.0.1:0", "--data"])
        .arg(data)
        .args(extra)
        .stdout(Stdio::piped())
        .stderr(stderr)
        .spawn()
        .expect("wrmr runs");
    let mut line = String::new();
    BufReader::new(child.stdout.take().unwrap()).read_line(&mut line).unwrap();
    // "wrmr: serving on http://127.0.0.1:PORT/ (models in DIR)"
    let url =
        line.split_whitespace().find(|w| w.starts_with("http://")).unwrap_or_else(|| panic!("no address in {line:?}"));
    (child, url.trim_end_matches('/').to_string())
}
