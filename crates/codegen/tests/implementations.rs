//! docs/CODEGEN.md prints the table of the library functions' implementations exactly as
//! `codegen::implementations::markdown` makes it. `UPDATE_DOCS=1 cargo test -p codegen --test
//! implementations` writes the current table into the document instead of comparing.

use std::path::Path;

const BEGIN: &str = "<!-- The table of implementations, made by codegen::implementations::markdown. -->\n";
const END: &str = "<!-- The end of the table. -->\n";

#[test]
fn codegen_md_prints_the_table_of_implementations() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../docs/CODEGEN.md");
    let document = std::fs::read_to_string(&path).expect("docs/CODEGEN.md");
    let start = document.find(BEGIN).expect("docs/CODEGEN.md marks the table's beginning") + BEGIN.len();
    let end = start + document[start..].find(END).expect("docs/CODEGEN.md marks the table's end");
    let table = codegen::implementations::markdown();
    if std::env::var_os("UPDATE_DOCS").is_some() {
        std::fs::write(&path, format!("{}{table}{}", &document[..start], &document[end..]))
            .expect("docs/CODEGEN.md is writable");
        return;
    }
    assert!(
        document[start..end] == table,
        "docs/CODEGEN.md's table of implementations is not the code's; \
         run `UPDATE_DOCS=1 cargo test -p codegen --test implementations` to print it there"
    );
}
