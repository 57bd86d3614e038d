//! What the lowering's integration tests share: the HyperFun models they run over.

use std::path::{Path, PathBuf};

/// Every `.hf` file of the bundled examples and of the third-party corpus in
/// `../shared/hyperfun/corpus` (said to be skipped when absent), sorted.
pub fn model_files() -> Vec<PathBuf> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let mut files = Vec::new();
    for dir in ["examples", "../shared/hyperfun/corpus"] {
        match std::fs::read_dir(root.join(dir)) {
            Ok(entries) => {
                files.extend(entries.map(|e| e.unwrap().path()).filter(|p| p.extension().is_some_and(|e| e == "hf")))
            }
            Err(_) => eprintln!("skipping {dir}: absent"),
        }
    }
    files.sort();
    files
}
