//! The page's facts module (`/js/facts.js`, written by build.rs) against the Rust constants
//! it comes from: every value equal, nothing else exported.

mod common;

use std::collections::BTreeMap;

use serde_json::{json, Value};

/// The `export const NAME = VALUE;` lines of a module, by name, their values read as JSON.
fn exports(module: &str) -> BTreeMap<String, Value> {
    module
        .lines()
        .filter_map(|line| line.strip_prefix("export const "))
        .map(|line| {
            let (name, value) = line.split_once(" = ").expect("export const NAME = VALUE;");
            let value = value.strip_suffix(';').expect("a statement ending in ;");
            let parsed = serde_json::from_str(value).unwrap_or_else(|e| panic!("{name} is not JSON ({e}): {value}"));
            (name.to_string(), parsed)
        })
        .collect()
}

#[test]
fn the_facts_module_has_the_values_of_the_rust_constants() {
    let reply = common::start().get("/js/facts.js");
    assert_eq!(reply.status, 200);
    assert_eq!(reply.content_type, "text/javascript; charset=utf-8");
    let served = exports(std::str::from_utf8(&reply.body).expect("UTF-8"));

    let [lo, hi] = render::DEFAULT_BOUNDS;
    let bench = adapt::profile::GPU_BENCH;
    let signatures: Vec<String> = hyperfun::library::functions().map(|f| f.signature()).collect();
    let expected: BTreeMap<String, Value> = [
        ("DEFAULT_BOUNDS", json!([lo[0], lo[1], lo[2], hi[0], hi[1], hi[2]])),
        ("DEFAULT_EYE", json!(render::camera::DEFAULT_EYE)),
        ("DEFAULT_FOV", json!(render::camera::DEFAULT_FOV)),
        ("DEFAULT_COLOUR", json!(render::DEFAULT_COLOUR)),
        ("SHOWN_MESH_RESOLUTION", json!(adapt::cost::SHOWN_MESH_RESOLUTION)),
        (
            "GPU_BENCH",
            json!({ "size": bench.size, "iterations": bench.iterations, "opsPerIteration": bench.ops_per_iteration }),
        ),
        ("MAX_PROBE_BYTES", json!(adapt::profile::MAX_PROBE_BYTES)),
        ("SOFTWARE_RENDERERS", json!(adapt::profile::SOFTWARE_RENDERERS)),
        ("LIBRARY_SIGNATURES", json!(signatures)),
    ]
    .into_iter()
    .map(|(name, value)| (name.to_string(), value))
    .collect();
    assert_eq!(served, expected);
}
