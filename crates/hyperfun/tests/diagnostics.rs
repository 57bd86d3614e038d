//! Every kind of compile error is reported as `FILE:LINE:COL: error: MESSAGE` with the line
//! and a caret, and independent errors are all reported in one run.

use hyperfun::{compile, SourceFile};

/// `(line, col, message)` of every error.
fn errors(src: &str) -> Vec<(usize, usize, String)> {
    let source = SourceFile::new("m.hf", src);
    compile(&source)
        .diagnostics
        .iter()
        .filter(|d| d.is_error())
        .map(|d| {
            let at = source.line_col(d.span.start);
            (at.line, at.col, d.message.clone())
        })
        .collect()
}

/// Asserts exactly one error, at `line:col`, whose message contains `needle`.
#[track_caller]
fn one_error(src: &str, line: usize, col: usize, needle: &str) {
    let found = errors(src);
    assert_eq!(found.len(), 1, "expected one error, found {found:#?}");
    let (l, c, message) = &found[0];
    assert_eq!((*l, *c), (line, col), "position of `{message}`");
    assert!(message.contains(needle), "`{message}` should contain `{needle}`");
}

fn model(body: &str) -> String {
    format!("m(x[3], a[1], s[3])\n{{\n{body}\n  m = 1;\n}}\n")
}

#[test]
fn rendered_form_names_file_line_and_column() {
    let source = SourceFile::new("dir/ball.hf", model("  array c[3];\n  r = hfSphre(x, c, 1);"));
    let compiled = compile(&source);
    let text = source.render_all(&compiled.diagnostics);
    let first = text.lines().next().unwrap();
    assert!(first.starts_with("dir/ball.hf:4:7: error: unknown function or object `hfSphre`"), "{text}");
    assert!(first.ends_with("did you mean `hfsphere`?"), "{text}");
    assert_eq!(text.lines().nth(1), Some("  r = hfSphre(x, c, 1);"));
    assert_eq!(text.lines().nth(2), Some("      ^^^^^^^"));
}

#[test]
fn lexical_errors() {
    one_error(&model("  r = 1 #;"), 3, 9, "unexpected character `#`");
    one_error(&model("  r = \"open;"), 3, 7, "unterminated string");
}

#[test]
fn syntax_errors() {
    one_error(&model("  r = (1 + 2;"), 3, 13, "expected `)`");
    one_error(&model("  r = 1 +;"), 3, 10, "expected an expression");
    one_error(&model("  if r then r = 1; endif"), 4, 3, "expected `;` after `endif`");
    one_error(&model("  r = 1;\n  if r > 0 then\n    r = 2;\n"), 7, 3, "`endif` to close this `if`");
    one_error("m(y[3], a[1]) { m = 1; }", 1, 3, "the coordinate array `x[N]`");
    one_error(&model("  hfSphere(x, c, 1);"), 3, 3, "a call is not a statement");
    one_error(&model("  r = 1;\n  array c[3];"), 4, 3, "array declarations must come before");
}

#[test]
fn the_final_assignment() {
    one_error("m(x[3], a[1]) { r = 1; }", 1, 24, "has no final assignment `m = ...;`");
    one_error("m(x[3], a[1]) { m = 1; r = 2; }", 1, 24, "must be the last statement");
    one_error("m(x[3], a[1]) { if 1 then m = 1; endif; m = 2; }", 1, 27, "must be the final statement");
}

#[test]
fn name_errors() {
    one_error(&model("  r = q + 1;"), 3, 7, "unknown name `q`");
    one_error(&model("  r = t + 1;\n  t = 2;"), 3, 7, "`t` is used before it is assigned");
    one_error(&model("  array c[3];\n  r = c + 1;"), 4, 7, "`c` is an array");
    one_error(&model("  r = m + 1;"), 3, 7, "this object's name");
    one_error(&model("  min = 1;"), 3, 3, "`min` is a library function and cannot be a variable");
    one_error(&model("  r = c[1];"), 3, 7, "unknown array `c`");
    one_error(&model("  r = 1; r[1] = 2;"), 3, 10, "`r` is a variable, not an array");
}

#[test]
fn assignments_to_x_and_a_are_rejected() {
    one_error(&model("  x[1] = 0;"), 3, 3, "`x` cannot be assigned");
    one_error(&model("  a = [1];"), 3, 3, "`a` cannot be assigned");
}

#[test]
fn arity_and_argument_kinds() {
    one_error(
        &model("  array c[3];\n  r = hfSphere(x, c);"),
        4,
        7,
        "`hfSphere` takes 3 arguments (array, array, number), not 2",
    );
    one_error(&model("  r = sqrt(1, 2);"), 3, 7, "`sqrt` takes 1 argument (number), not 2");
    one_error(&model("  r = hfSphere(x, x[1], 1);"), 3, 19, "argument 2 of `hfSphere` must be an array name");
    one_error(
        &model("  array c[3];\n  r = hfSphere(x, c, c);"),
        4,
        22,
        "argument 3 of `hfSphere` must be a number, but `c` is an array",
    );
    one_error(&model("  t = 1;\n  r = hfSphere(t, x, 1);"), 4, 16, "`t` is a number");
    one_error(&model("  r = sin(\"a\");"), 3, 11, "a string is only allowed");
}

#[test]
fn array_sizes() {
    one_error(&model("  array c[3];\n  c = [1, 2];"), 4, 7, "array size mismatch: `c` has 3 items but the list has 2");
    one_error(&model("  array c[2];\n  r = hfSphere(x, c, 1);"), 4, 7, "`hfSphere`: ");
    one_error(&model("  array c[0];"), 3, 11, "must be a whole number from 1");
    one_error(&model("  array c[3];\n  r = c[4];"), 4, 9, "index 4 is out of range for `c[3]`");
    one_error(&model("  array c[3], d[2];\n  c = d;"), 4, 7, "array size mismatch: `c` has 3 items but `d` has 2");
}

#[test]
fn object_calls() {
    let src = "ball(x[3], a[2]) { ball = 1; }\nm(x[3], a[1]) { m = ball(x, a); }";
    one_error(src, 2, 29, "array size mismatch: `a` has 1 items but `ball` takes a[2]");
    let src = "m(x[3], a[1]) { m = later(x, a); }\nlater(x[3], a[1]) { later = 1; }";
    one_error(src, 1, 21, "defined later in the file");
    one_error("m(x[3], a[1]) { m = m(x, a); }", 1, 21, "cannot call itself");
    let src = "ball(x[3], a[1]) { ball = 1; }\nball(x[3], a[1]) { ball = 2; }";
    one_error(src, 2, 1, "already defined");
    let src = "ball(x[3], a[1]) { ball = 1; }\nm(x[3], a[1]) { m = ball(x); }";
    one_error(src, 2, 21, "two or three arrays");
}

#[test]
fn independent_errors_are_all_reported() {
    let src = "m(x[3], a[1])\n{\n  r = q;\n  t = sqrt(1, 2);\n  x[1] = 2;\n  u = 1 +;\n  v = u * w;\n  m = r;\n}\nn(x[3], a[1]) { n = zz; }\n";
    let found = errors(src);
    let lines: Vec<usize> = found.iter().map(|e| e.0).collect();
    assert_eq!(lines, vec![3, 4, 5, 6, 7, 10], "{found:#?}");
}

#[test]
fn a_broken_assignment_still_declares_its_variable() {
    let found = errors(&model("  t = 1 +;\n  r = t * 2;"));
    assert_eq!(found.len(), 1, "{found:#?}");
}

#[test]
fn an_empty_file_and_garbage_are_errors() {
    one_error("", 1, 1, "defines no object");
    one_error("-- only a comment\n", 2, 1, "defines no object");
    assert!(!errors("}}}{{{ ;;; )))").is_empty());
}

#[test]
fn nesting_is_bounded() {
    let deep_parens = model(&format!("  r = {}1{};", "(".repeat(5000), ")".repeat(5000)));
    assert!(errors(&deep_parens).iter().any(|e| e.2.contains("nested too deeply")));
    let long_chain = model(&format!("  r = 1{};", " + 1".repeat(5000)));
    assert!(errors(&long_chain).iter().any(|e| e.2.contains("expression too deep")));
    let deep_ifs = model(&format!("{}  r = 1;{}", "  if 1 then\n".repeat(500), "  endif;\n".repeat(500)));
    assert!(errors(&deep_ifs).iter().any(|e| e.2.contains("nested too deeply")));
    let signs = model(&format!("  r = {}1;", "- ".repeat(5000)));
    assert!(errors(&signs).iter().any(|e| e.2.contains("nested too deeply")));
}

#[test]
fn warnings_do_not_fail_a_model() {
    let source = SourceFile::new("m.hf", model("  r = -x[1]^2 + 05;"));
    let compiled = compile(&source);
    assert!(compiled.program.is_some());
    let warnings: Vec<_> = compiled.diagnostics.iter().map(|d| d.message.as_str()).collect();
    assert_eq!(warnings.len(), 2, "{warnings:?}");
    assert!(warnings[0].contains("`-x^2` is `(-x)^2`"));
    assert!(warnings[1].contains("leading zero"));
}

#[test]
fn oversized_sources_are_refused() {
    let huge = " ".repeat(hyperfun::MAX_SOURCE_BYTES + 1);
    one_error(&huge, 1, 1, "the limit is");
}
