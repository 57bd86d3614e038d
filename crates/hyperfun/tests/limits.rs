//! Bounds on what a bad file costs: the diagnostics are capped and made in time linear in the
//! input, and a file that is not HyperFun at all gets one hint.

use std::time::{Duration, Instant};

use hyperfun::{compile, SourceFile, MAX_DIAGNOSTICS};

#[test]
fn a_million_bad_characters_give_a_bounded_report_quickly() {
    for text in ["$".repeat(1_000_000), "$ ".repeat(500_000), "$\n".repeat(500_000), bad_statements()] {
        let file = SourceFile::new("m.hf", text);
        let start = Instant::now();
        let compiled = compile(&file);
        let rendered = file.render_all(&compiled.diagnostics);
        // Loose: the machine is shared and this may be a debug build; the quadratic version
        // took minutes.
        assert!(start.elapsed() < Duration::from_secs(10), "{:?}", start.elapsed());
        assert!(compiled.program.is_none());
        assert_eq!(compiled.diagnostics.len(), MAX_DIAGNOSTICS + 1);
        assert!(compiled.diagnostics.last().unwrap().message.starts_with("too many errors"));
        assert!(rendered.len() < 100_000, "{} bytes", rendered.len());
    }
}

/// An object of 100,000 statements, each one a syntax error the parser recovers from.
fn bad_statements() -> String {
    format!("m(x[3], a[1]) {{\n{}}}\n", "t = = 1;\n".repeat(100_000))
}

#[test]
fn a_fidget_vm_file_gets_one_hint() {
    let text = "# a circle\n_0 var-x\n_1 var-y\n_2 square _0\n_3 square _1\n_4 add _2 _3\n_5 const 1\n_6 sub _4 _5\n"
        .repeat(10_000);
    let compiled = compile(&SourceFile::new("circle.vm", text));
    assert_eq!(compiled.diagnostics.len(), 1);
    assert!(compiled.diagnostics[0].message.contains("Fidget .vm file"), "{:?}", compiled.diagnostics);
}

#[test]
fn many_warnings_are_capped_without_failing_the_file_and_a_late_error_still_fails_it() {
    let body = "t = 05;\n".repeat(300);
    let warned = compile(&SourceFile::new("m.hf", format!("m(x[3], a[1]) {{\n{body}m = t;\n}}\n")));
    assert!(warned.program.is_some());
    assert_eq!(warned.diagnostics.len(), MAX_DIAGNOSTICS + 1);
    assert!(warned.diagnostics.last().unwrap().message.starts_with("too many warnings"));

    let failed = compile(&SourceFile::new("m.hf", format!("m(x[3], a[1]) {{\n{body}m = t $;\n}}\n")));
    assert!(failed.program.is_none());
    assert!(failed.diagnostics.last().unwrap().is_error());
}
