//! Embeds the bundled examples (`examples/*.hf`) and the web client (`web/`) in the binary:
//! writes `embedded.rs` into OUT_DIR with a table of `(path, contents)` per folder, sorted by
//! path, and has cargo rerun this when either folder changes.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

fn main() {
    let manifest = PathBuf::from(std::env::var("CARGO_MANIFEST_DIR").expect("cargo sets it"));
    let root = manifest.join("../..");
    let mut out = String::new();
    let examples = files(&root.join("examples"), false).into_iter().filter(|(p, _)| p.ends_with(".hf")).collect();
    table(&mut out, "EXAMPLES", "str", "include_str", examples);
    table(&mut out, "WEB", "[u8]", "include_bytes", files(&root.join("web"), true));
    let dest = PathBuf::from(std::env::var("OUT_DIR").expect("cargo sets it")).join("embedded.rs");
    std::fs::write(dest, out).expect("OUT_DIR is writable");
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
