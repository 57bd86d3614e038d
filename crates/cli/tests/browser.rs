//! The web client's tests: `web/tests/run.mjs` drives the real page in headless Chromium
//! against this crate's binary (`wrmr serve`); it runs when Chromium and playwright-core are
//! installed, which CI (the `CI` variable set) must have and elsewhere it says what it skips.
//! Also checks that the editor's list of library names (web/js/hyperfun.js) is the library's.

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

#[test]
fn the_editor_knows_every_library_function() {
    let script = std::fs::read_to_string(web().join("js/hyperfun.js")).expect("web/js/hyperfun.js");
    let start = script.find("const SIGNATURES = [").expect("the SIGNATURES list");
    let end = start + script[start..].find("];").expect("the end of SIGNATURES");
    let listed: Vec<String> = script[start..end].split('\'').skip(1).step_by(2).map(str::to_string).collect();
    let library: Vec<String> = hyperfun::library::functions()
        .map(|f| {
            let kinds: Vec<&str> = f.params.iter().map(|p| if p.is_array() { "array" } else { "real" }).collect();
            format!("{}({})", f.name, kinds.join(", "))
        })
        .collect();
    assert_eq!(listed, library, "web/js/hyperfun.js SIGNATURES differs from hyperfun::library::functions()");
}
