//! The client's mesher (web/js/mesher.js) in Node: `node --test web/tests/mesher.test.mjs`
//! against this crate's binary, which converts the examples to JavaScript and meshes them on
//! the server side to compare. Needs Node only, no browser; CI (the `CI` variable set) must
//! have it, and elsewhere the test says that it skips.

use std::path::Path;
use std::process::Command;

#[test]
fn client_mesher_in_node() {
    let node = Command::new("node").arg("--version").output().is_ok_and(|o| o.status.success());
    if !node {
        assert!(std::env::var_os("CI").is_none(), "CI must run the client mesher's tests, but node is missing");
        println!("skipping the client mesher's tests: node is not installed");
        return;
    }
    let tests = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../web/tests");
    let status = Command::new("node")
        .args(["--test", "mesher.test.mjs"])
        .current_dir(&tests)
        .env("WRMR_BIN", env!("CARGO_BIN_EXE_wrmr"))
        .status()
        .expect("node runs");
    assert!(status.success(), "the client mesher's tests failed: their report is above");
}
