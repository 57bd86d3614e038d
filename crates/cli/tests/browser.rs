//! The web client's tests: `web/tests/run.mjs` drives the real page in headless Chromium
//! against this crate's binary (`wrmr serve`); it runs when Chromium and playwright-core are
//! installed, which CI (the `CI` variable set) must have and elsewhere it says what it skips.

use std::path::{Path, PathBuf};
use std::process::Command;

fn web() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../web")
}

#[test]
fn browser_tests() {
    let tests = web().join("tests");
    let needed = [
        ("/usr/bin/chromium (apt-get install chromium)", PathBuf::from("/usr/bin/chromium")),
        ("playwright-core (cd web/tests && npm install)", tests.join("node_modules/playwright-core")),
    ];
    let missing: Vec<&str> = needed.iter().filter(|(_, path)| !path.exists()).map(|(what, _)| *what).collect();
    if !missing.is_empty() {
        assert!(
            std::env::var_os("CI").is_none(),
            "CI must run the browser tests, but these are missing: {}",
            missing.join(", ")
        );
        println!("skipping browser tests: missing {}", missing.join(", "));
        return;
    }
    let status = Command::new("node")
        .arg("run.mjs")
        .current_dir(&tests)
        .env("WRMR_BIN", env!("CARGO_BIN_EXE_wrmr"))
        .status()
        .expect("node runs");
    assert!(status.success(), "the browser tests failed: their report is above");
}
