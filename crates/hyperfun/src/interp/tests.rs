//! Semantics of the reference interpreter, statement by statement, against values worked out
//! by hand from LANGUAGE.md.

use super::*;
use crate::{compile, SourceFile};

fn run_with(src: &str, x: &[f64], a: &[f64], limits: Limits) -> Evaluation {
    let source = SourceFile::new("t.hf", src);
    let compiled = compile(&source);
    let program =
        compiled.program.unwrap_or_else(|| panic!("does not compile:\n{}", source.render_all(&compiled.diagnostics)));
    let object = program.select(None).unwrap();
    evaluate(&program, object, x, a, limits)
}

fn run(src: &str, x: &[f64]) -> Evaluation {
    run_with(src, x, &[], Limits::default())
}

/// The value of `expr` in a one-object model, at x = (x1, x2, x3).
fn value(expr: &str, x: [f64; 3]) -> f64 {
    let e = run(&format!("m(x[3], a[1]) {{ m = {expr}; }}"), &x);
    assert!(e.fault.is_none(), "{expr}: {:?}", e.fault);
    e.f
}

fn fault(src: &str, x: &[f64]) -> RuntimeFault {
    run(src, x).fault.expect("a fault")
}

#[test]
fn arithmetic_precedence_and_associativity() {
    assert_eq!(value("2 + 3 * 2 ^ 2", [0.0; 3]), 14.0);
    assert_eq!(value("2 ^ 3 ^ 2", [0.0; 3]), 64.0, "^ is left-associative");
    assert_eq!(value("2 ^ -1", [0.0; 3]), 0.5);
    assert_eq!(value("-x[1]^2", [3.0, 0.0, 0.0]), 9.0, "unary minus binds tighter than ^");
    assert_eq!(value("-(x[1]^2)", [3.0, 0.0, 0.0]), -9.0);
    assert_eq!(value("0 - x[1]^2", [3.0, 0.0, 0.0]), -9.0);
    assert_eq!(value("10 - 4 - 3", [0.0; 3]), 3.0);
    assert_eq!(value("12 / 3 / 2", [0.0; 3]), 2.0);
    assert_eq!(value("~5", [0.0; 3]), -5.0);
    assert_eq!(value("+5", [0.0; 3]), 5.0);
    assert_eq!(value("--5\n + 1", [0.0; 3]), 1.0, "`--` starts a comment");
}

#[test]
fn set_operators_share_the_additive_level() {
    // (3 | -4) & 1 with the alpha = 0 R-functions, evaluated by hand.
    let union = 3.0 - 4.0 + 5.0;
    let expected = union + 1.0 - (union * union + 1.0f64).sqrt();
    assert!((value("3 | -4 & 1", [0.0; 3]) - expected).abs() < 1e-15);
    // `+` does not bind tighter than `|`: (1 + 2) | 3.
    let expected = 3.0 + 3.0 + (18.0f64).sqrt();
    assert!((value("1 + 2 | 3", [0.0; 3]) - expected).abs() < 1e-15);
    assert!((value("3 \\ 4", [0.0; 3]) - (3.0 - 4.0 - 5.0)).abs() < 1e-15);
    assert_eq!(value("3 @ 4", [0.0; 3]), value("3 & 4", [0.0; 3]));
}

#[test]
fn division_below_eps_faults_where_it_happens() {
    let src = "m(x[3], a[1]) {\n  d = x[1] - 1;\n  m = 1 / d;\n}";
    let f = fault(src, &[1.0, 0.0, 0.0]);
    assert_eq!(f.fault.kind, FaultKind::DivisionByZero);
    assert_eq!(&src[f.span.start..f.span.end], "1 / d");
    let e = run(src, &[1.0, 0.0, 0.0]);
    assert!(e.f.is_nan() && e.s.iter().all(|s| s.is_nan()));
    assert_eq!(run(src, &[3.0, 0.0, 0.0]).f, 0.5);
}

#[test]
fn while_loops_and_if_statements() {
    let src = "m(x[3], a[1]) {
        sum = 0; i = 1;
        while i <= 10 loop
            if i = 5 or i > 8 then sum = sum + 100; else sum = sum + i; endif;
            i = i + 1;
        endloop;
        m = sum;
    }";
    // 1+2+3+4 + 100 + 6+7+8 + 100 + 100
    assert_eq!(run(src, &[0.0; 3]).f, 331.0);
}

#[test]
fn conditions_use_eps_equality_and_truth() {
    let cond = |c: &str, x1: f64| {
        run(&format!("m(x[3], a[1]) {{ r = 0; if {c} then r = 1; endif; m = r; }}"), &[x1, 0.0, 0.0]).f
    };
    assert_eq!(cond("x[1] = 1", 1.0000009), 1.0);
    assert_eq!(cond("x[1] = 1", 1.000002), 0.0);
    assert_eq!(cond("x[1] /= 1", 1.000002), 1.0);
    assert_eq!(cond("x[1]", 1e-7), 0.0, "|v| < EPS is false");
    assert_eq!(cond("x[1]", -2e-6), 1.0);
    assert_eq!(cond("x[1] < 1", 1.0), 0.0);
    assert_eq!(cond("x[1] <= 1", 1.0), 1.0);
    assert_eq!(cond("x[1] >= 2 and x[1] < 3", 2.5), 1.0);
    assert_eq!(cond("not (x[1] > 1)", 2.0), 0.0);
    // `not` takes the next atom: (not x) < 1 is 0 < 1 when x is 2.
    assert_eq!(cond("not x[1] < 1", 2.0), 1.0);
    assert_eq!(cond("(x[1] > 1 and x[1] < 3) or x[1] = 10", 10.0), 1.0);
    // A parenthesised expression that goes on with an operator (the original rejects it).
    assert_eq!(cond("(x[1] + 1) * 2 > 5", 2.0), 1.0);
    assert_eq!(cond("2 * (x[1] + 1) > 7", 2.0), 0.0);
}

#[test]
fn and_or_evaluate_both_sides() {
    // The right side faults even though the left side already decides `or`.
    let f = fault("m(x[3], a[1]) { r = 0; if 1 or 1 / x[1] then r = 1; endif; m = r; }", &[0.0; 3]);
    assert_eq!(f.fault.kind, FaultKind::DivisionByZero);
}

#[test]
fn arrays_items_lists_copies_and_index_rounding() {
    let src = "m(x[3], a[1]) {
        array c[3], d[3];
        c = [1, -2, +3];
        c[1.5] = 20;      -- rounds half up to 2
        d = c;
        d[3] = x[1];
        m = c[1] * 1000 + c[2] * 10 + d[3] + d[2];
    }";
    assert_eq!(run(src, &[7.0, 0.0, 0.0]).f, 1000.0 + 200.0 + 7.0 + 20.0);
    let list = "m(x[3], a[1]) { array c[2]; r = 4; c = [r, r * 2]; m = c[2]; }";
    assert_eq!(run(list, &[0.0; 3]).f, 8.0);
}

#[test]
fn index_out_of_range_and_unset_items_fault() {
    let src = "m(x[3], a[1]) { array c[3]; c[1] = 1; i = x[1]; m = c[i]; }";
    assert_eq!(fault(src, &[4.0, 0.0, 0.0]).fault.kind, FaultKind::IndexOutOfRange);
    assert_eq!(fault(src, &[0.4, 0.0, 0.0]).fault.kind, FaultKind::IndexOutOfRange);
    assert_eq!(fault(src, &[2.0, 0.0, 0.0]).fault.kind, FaultKind::Uninitialised);
    assert_eq!(run(src, &[1.0, 0.0, 0.0]).f, 1.0);
    assert_eq!(fault(src, &[f64::NAN, 0.0, 0.0]).fault.kind, FaultKind::IndexOutOfRange);
}

#[test]
fn a_variable_set_only_on_a_branch_not_taken_faults() {
    let src = "m(x[3], a[1]) { if x[1] > 0 then t = 1; endif; m = t; }";
    assert_eq!(run(src, &[1.0, 0.0, 0.0]).f, 1.0);
    let f = fault(src, &[-1.0, 0.0, 0.0]);
    assert_eq!(f.fault.kind, FaultKind::Uninitialised);
    assert!(f.fault.detail.contains("`t`"));
}

#[test]
fn attributes_start_at_zero_and_are_returned() {
    let src = "m(x[3], a[1], s[3]) { if x[1] > 0 then s = [1, 0.5, 0.25]; else s[3] = 9; endif; m = 1; }";
    assert_eq!(run(src, &[1.0, 0.0, 0.0]).s, vec![1.0, 0.5, 0.25]);
    // The next point does not see the previous point's s.
    assert_eq!(run(src, &[-1.0, 0.0, 0.0]).s, vec![0.0, 0.0, 9.0]);
    assert_eq!(run("m(x[3], a[1]) { m = 1; }", &[0.0; 3]).s, vec![0.0], "an implicit s[1]");
}

#[test]
fn parameters_a_and_missing_values() {
    let src = "m(x[3], a[2]) { m = a[1] * 10 + a[2]; }";
    assert_eq!(run_with(src, &[0.0; 3], &[3.0, 4.0], Limits::default()).f, 34.0);
    assert_eq!(run_with(src, &[0.0; 3], &[3.0], Limits::default()).f, 30.0, "missing parameters are 0");
}

#[test]
fn object_calls_pass_by_value_and_copy_s_back() {
    let src = "
        ball(x[3], a[1], s[3]) {
            s[1] = 0.5;
            ball = 4 - x[1]*x[1] - x[2]*x[2] - x[3]*x[3];
        }
        grey(x[3], a[1]) { grey = 1; }
        my_model(x[3], a[1], s[3]) {
            array p[3], q[1];
            p[1] = x[1] - 1; p[2] = x[2]; p[3] = x[3];
            q[1] = 0;
            s[2] = 0.25;
            b = ball(p, q, s);
            my_model = b + grey(x, a) * 0;
        }";
    let e = run(src, &[1.0, 1.0, 0.0]);
    assert_eq!(e.f, 3.0);
    assert_eq!(e.s, vec![0.5, 0.25, 0.0], "the callee's s is copied back, keeping what it did not change");
}

#[test]
fn the_default_object_is_my_model_else_the_first() {
    let first = "one(x[3], a[1]) { one = 1; } two(x[3], a[1]) { two = 2; }";
    assert_eq!(run(first, &[0.0; 3]).f, 1.0);
    let named = "one(x[3], a[1]) { one = 1; } My_Model(x[3], a[1]) { my_model = 2; }";
    assert_eq!(run(named, &[0.0; 3]).f, 2.0);
    let program = compile(&SourceFile::new("t.hf", first)).program.unwrap();
    assert_eq!(program.select(Some("TWO")), Ok(1));
    assert!(program.select(Some("three")).unwrap_err().to_string().contains("one, two"));
}

#[test]
fn case_does_not_matter() {
    let src = "MyObj(X[3], A[1]) { ARRAY C[1]; c[1] = 2; Tmp = C[1] * X[1]; MYOBJ = tmp + SQRT(4); }";
    assert_eq!(run(src, &[3.0, 0.0, 0.0]).f, 8.0);
}

#[test]
fn endless_loops_stop_at_the_step_limit() {
    let src = "m(x[3], a[1]) { i = 0; while 1 loop i = i + 1; endloop; m = i; }";
    let limits = Limits { max_steps: 10_000, ..Limits::default() };
    let e = run_with(src, &[0.0; 3], &[], limits);
    assert_eq!(e.fault.expect("a fault").fault.kind, FaultKind::StepLimit);
}

#[test]
fn exponential_object_call_chains_stop_at_the_step_limit() {
    let mut src = String::from("o0(x[3], a[1]) { o0 = 1; }\n");
    for i in 1..40 {
        src += &format!("o{i}(x[3], a[1]) {{ o{i} = o{}(x, a) + o{}(x, a); }}\n", i - 1, i - 1);
    }
    let limits = Limits { max_steps: 100_000, ..Limits::default() };
    let source = SourceFile::new("t.hf", src);
    let program = compile(&source).program.unwrap();
    let e = evaluate(&program, 39, &[0.0; 3], &[], limits);
    assert_eq!(e.fault.expect("a fault").fault.kind, FaultKind::StepLimit);
}

#[test]
fn faults_inside_called_objects_point_into_the_callee() {
    let src = "inner(x[3], a[1]) { inner = sqrt(x[1]); }\nmy_model(x[3], a[1]) { my_model = inner(x, a); }";
    let f = fault(src, &[-1.0, 0.0, 0.0]);
    assert_eq!(f.fault.kind, FaultKind::Domain);
    assert_eq!(&src[f.span.start..f.span.end], "sqrt(x[1])");
}

#[test]
fn deep_object_call_nesting_faults_instead_of_overflowing() {
    // `o(x, a) + 0 + ... + 0` nests the call 900 levels deep, and each object calls the one
    // before: far deeper than the interpreter's nesting limit.
    let mut src = String::from("o0(x[3], a[1]) { o0 = 1; }\n");
    for i in 1..30 {
        src += &format!("o{i}(x[3], a[1]) {{ o{i} = o{}(x, a){}; }}\n", i - 1, " + 0".repeat(900));
    }
    let handle = std::thread::Builder::new()
        .stack_size(2 << 20)
        .spawn(move || {
            let source = SourceFile::new("t.hf", src);
            let program = compile(&source).program.expect("compiles");
            evaluate(&program, 29, &[0.0; 3], &[], Limits::default())
        })
        .unwrap();
    let e = handle.join().expect("no stack overflow");
    assert_eq!(e.fault.expect("a fault").fault.kind, FaultKind::StepLimit);
}

#[test]
fn right_operands_and_last_arguments_are_evaluated_first() {
    let prelude = "m(x[3], a[1]) { array xt[3], c[3]; xt[1] = x[1]; xt[2] = x[2]; xt[3] = x[3]; c = [0, 0, 0];";
    // The shift on the right runs first, so the sphere on the left sees the shifted point
    // (-1, 0, 0), where it is 0; 0 + 1.
    let e = run(&format!("{prelude} m = hfSphere(xt, c, 1) + hfShift3D(xt, 1, 0, 0); }}"), &[0.0; 3]);
    assert_eq!(e.f, 1.0);
    // With the shift on the left, the sphere sees the unshifted origin: 1 + 1.
    let e = run(&format!("{prelude} m = hfShift3D(xt, 1, 0, 0) + hfSphere(xt, c, 1); }}"), &[0.0; 3]);
    assert_eq!(e.f, 2.0);
    // The last argument runs first: the sphere sees (-5, 0, 0), 1 - 25.
    let e = run(&format!("{prelude} m = min(hfSphere(xt, c, 1), hfShift3D(xt, 5, 0, 0)); }}"), &[0.0; 3]);
    assert_eq!(e.f, -24.0);
}

#[test]
fn transformations_change_their_array_but_not_the_callers_x() {
    let src = "
        inner(x[3], a[1]) { d = hfShift3D(x, 1, 0, 0); inner = x[1]; }
        my_model(x[3], a[1]) {
            v = inner(x, a);
            t = hfRotate3DZ(x, 0);
            my_model = v * 100 + x[1];
        }";
    assert_eq!(run(src, &[5.0, 0.0, 0.0]).f, 405.0);
}

#[test]
fn arrays_passed_to_functions_must_be_set_unless_only_written() {
    let unset = "m(x[3], a[1]) { array c[3]; c[1] = 0; c[2] = 0; m = hfSphere(x, c, 1); }";
    let f = fault(unset, &[0.0; 3]);
    assert_eq!(f.fault.kind, FaultKind::Uninitialised);
    assert!(f.fault.detail.contains("`c`") && f.fault.detail.contains("item 3"), "{}", f.fault.detail);
    // hfA_RGBToHSV only writes its second argument.
    let out_only =
        "m(x[3], a[1], s[3]) { array rgb[3], hsv[3]; rgb = [1, 0, 0]; t = hfA_RGBToHSV(rgb, hsv); s = hsv; m = 1; }";
    let e = run(out_only, &[0.0; 3]);
    assert!(e.fault.is_none(), "{:?}", e.fault);
    assert_eq!(e.s[1], 1.0, "pure red has full saturation");
}

#[test]
fn a_nan_without_a_fault_is_reported() {
    let f = fault("m(x[3], a[1]) { m = exp(1000) - exp(1000); }", &[0.0; 3]);
    assert_eq!(f.fault.kind, FaultKind::Domain);
    assert!(f.fault.detail.contains("not a number"));
}

#[test]
fn big_arrays_in_loops_count_against_the_step_limit() {
    let src = "big(x[3], a[1]) { array b[100000]; big = 1; }
        my_model(x[3], a[1]) { i = 0; t = 0; while i < 1000000 loop t = t + big(x, a); i = i + 1; endloop; my_model = t; }";
    let started = std::time::Instant::now();
    let f = fault(src, &[0.0; 3]);
    assert_eq!(f.fault.kind, FaultKind::StepLimit);
    assert!(started.elapsed().as_secs() < 20, "stopped in {:?}", started.elapsed());
}
