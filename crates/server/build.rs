//! Embeds the bundled examples (`examples/*.hf`) and the web client (`web/`) in the binary:
//! writes `embedded.rs` into OUT_DIR with a table of `(path, contents)` per folder, sorted by
//! path, and has cargo rerun this when either folder changes. The client's `js/facts.js` is
//! not in `web/`: it is written into OUT_DIR from the Rust constants the page shares (the
//! crates that own them are build dependencies), so the page imports them instead of
//! repeating them.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

fn main() {
    let manifest = PathBuf::from(std::env::var("CARGO_MANIFEST_DIR").expect("cargo sets it"));
    let root = manifest.join("../..");
    let mut out = String::new();
    let examples = files(&root.join("examples"), false).into_iter().filter(|(p, _)| p.ends_with(".hf")).collect();
    table(&mut out, "EXAMPLES", "str", "include_str", examples);
    let out_dir = PathBuf::from(std::env::var("OUT_DIR").expect("cargo sets it"));
    let facts = out_dir.join("facts.js");
    std::fs::write(&facts, facts_module()).expect("OUT_DIR is writable");
    let mut web = files(&root.join("web"), true);
    assert!(web.iter().all(|(p, _)| p != FACTS), "web/{FACTS} would stand in for the generated one");
    web.push((FACTS.to_string(), facts));
    web.sort();
    table(&mut out, "WEB", "[u8]", "include_bytes", web);
    std::fs::write(out_dir.join("embedded.rs"), out).expect("OUT_DIR is writable");
}

/// Where the client finds the facts module, below `web/`.
const FACTS: &str = "js/facts.js";

/// The facts module: one `export const NAME = VALUE;` per fact, each value JSON, with the
/// Rust constant it comes from in its comment.
fn facts_module() -> String {
    let [lo, hi] = render::DEFAULT_BOUNDS;
    let bench = adapt::profile::GPU_BENCH;
    let signatures: Vec<String> = hyperfun::library::functions().map(|f| f.signature()).collect();
    // Debug prints these numbers, strings and lists as JSON (the strings are plain ASCII).
    let facts = [
        ("The box models are drawn in unless they say otherwise: [xmin, ymin, zmin, xmax, ymax, zmax] (render::DEFAULT_BOUNDS).",
         "DEFAULT_BOUNDS", format!("{:?}", [lo, hi].concat())),
        ("The viewer's starting eye point, looking at the origin with z up (render::camera::DEFAULT_EYE).",
         "DEFAULT_EYE", format!("{:?}", render::camera::DEFAULT_EYE)),
        ("The viewer's vertical field of view in degrees (render::camera::DEFAULT_FOV).",
         "DEFAULT_FOV", format!("{:?}", render::camera::DEFAULT_FOV)),
        ("The colour of a model without RGB attributes, as sRGB bytes (render::DEFAULT_COLOUR).",
         "DEFAULT_COLOUR", format!("{:?}", render::DEFAULT_COLOUR)),
        ("The mesh the viewer shows once the model rests, in cells along the box's longest side (adapt::cost::SHOWN_MESH_RESOLUTION).",
         "SHOWN_MESH_RESOLUTION", format!("{:?}", adapt::cost::SHOWN_MESH_RESOLUTION)),
        ("The probe's GPU benchmark frame: size x size pixels, iterations loops of opsPerIteration operations (adapt::profile::GPU_BENCH).",
         "GPU_BENCH", format!(r#"{{"size": {}, "iterations": {}, "opsPerIteration": {}}}"#, bench.size, bench.iterations, bench.ops_per_iteration)),
        ("The largest download the probe times, in bytes (adapt::profile::MAX_PROBE_BYTES).",
         "MAX_PROBE_BYTES", format!("{:?}", adapt::profile::MAX_PROBE_BYTES)),
        ("Renderer strings, in lower case, of GPUs that run on the CPU (adapt::profile::SOFTWARE_RENDERERS).",
         "SOFTWARE_RENDERERS", format!("{:?}", adapt::profile::SOFTWARE_RENDERERS)),
        ("The library functions with the kinds of their parameters, in the order of Appendix A (hyperfun::library::functions).",
         "LIBRARY_SIGNATURES", format!("{signatures:?}")),
    ];
    let mut module = String::from(
        "// Facts the page shares with the server, written from the Rust constants that own them when\n\
         // the server is built (crates/server/build.rs).\n",
    );
    for (doc, name, value) in facts {
        let _ = writeln!(module, "\n/** {doc} */\nexport const {name} = {value};");
    }
    module
}

/// The files under `dir` as (path relative to it with `/`, absolute path), sorted; hidden
/// files and `node_modules` are left out. A missing folder has no files.
fn files(dir: &Path, recursive: bool) -> Vec<(String, PathBuf)> {
    println!("cargo:rerun-if-changed={}", dir.display());
    let mut found = Vec::new();
    let mut pending = vec![(String::new(), dir.to_path_buf())];
    while let Some((prefix, folder)) = pending.pop() {
        let Ok(entries) = std::fs::read_dir(&folder) else { continue };
        for entry in entries {
            let entry = entry.expect("readable folder");
            let name = entry.file_name().to_string_lossy().into_owned();
            if name.starts_with('.') || name == "node_modules" {
                continue;
            }
            let path = entry.path().canonicalize().expect("existing file");
            let relative = format!("{prefix}{name}");
            if path.is_dir() {
                if recursive {
                    pending.push((format!("{relative}/"), path));
                }
            } else {
                found.push((relative, path));
            }
        }
    }
    found.sort();
    found
}

fn table(out: &mut String, name: &str, kind: &str, include: &str, files: Vec<(String, PathBuf)>) {
    let _ = writeln!(out, "pub static {name}: &[(&str, &{kind})] = &[");
    for (relative, path) in files {
        let _ = writeln!(out, "    ({relative:?}, {include}!({:?})),", path.display().to_string());
    }
    let _ = writeln!(out, "];");
}
