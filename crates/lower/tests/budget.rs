//! A compile is bounded: models whose symbolic execution multiplies (object calls that call
//! the previous object twice, nested point-dependent loops) stop with the budget error
//! quickly, as does a constant loop of a billion iterations, and a cancelled token stops a
//! compile.

use std::time::{Duration, Instant};

use frep::Cancel;
use hyperfun::{compile, SourceFile};
use lower::compile::{compile_model, compile_within, Budget, CompileError, Params, MAX_STEPS};

fn program(src: &str) -> hyperfun::checked::Program {
    let source = SourceFile::new("t.hf", src);
    let compiled = compile(&source);
    compiled.program.unwrap_or_else(|| panic!("{}", source.render_all(&compiled.diagnostics)))
}

/// 40 objects, each calling the previous one twice: the lowering's work doubles per level.
const DOUBLING_CHAIN: &str = include_str!("models/doubling_chain.hf");

const NESTED_LOOPS: &str = "m(x[3], a[1]) {
  i = 0; t = 0;
  while i < x[1] loop
    j = 0;
    while j < x[2] loop
      k = 0;
      while k < x[3] loop
        l = 0;
        while l < x[1] * x[2] loop
          t = t + sin(i * j * k * l + x[1]);
          l = l + 1;
        endloop;
        k = k + 1;
      endloop;
      j = j + 1;
    endloop;
    i = i + 1;
  endloop;
  m = t;
}";

fn over_budget(src: &str) -> (CompileError, Duration) {
    let program = program(src);
    let object = program.select(None).unwrap();
    let start = Instant::now();
    let error = compile_model(&program, object).unwrap_err();
    (error, start.elapsed())
}

#[test]
fn a_chain_of_doubling_calls_runs_out_of_budget() {
    let (error, took) = over_budget(DOUBLING_CHAIN);
    let CompileError::OverBudget { limit, object, .. } = &error else { panic!("{error:?}") };
    assert_eq!(*limit, MAX_STEPS);
    assert!(object.starts_with('o'), "{object}");
    assert!(error.to_string().contains("too large to compile"), "{error}");
    // Loose: a shared machine, perhaps a debug build; unbounded, this ran for hours.
    assert!(took < Duration::from_secs(30), "{took:?}");
}

#[test]
fn nested_point_dependent_loops_run_out_of_budget() {
    let (error, took) = over_budget(NESTED_LOOPS);
    let CompileError::OverBudget { object, span, .. } = &error else { panic!("{error:?}") };
    assert_eq!(object, "m");
    assert!(span.start < NESTED_LOOPS.len());
    assert!(took < Duration::from_secs(30), "{took:?}");
}

#[test]
fn a_billion_iteration_constant_loop_is_refused_quickly() {
    let src = "m(x[3], a[1]) { i = 0; t = 0; while i < 1000000000 loop t = t + 1; i = i + 1; endloop; m = x[1] + t; }";
    let (error, took) = over_budget(src);
    // The iteration limit or the budget, whichever comes first.
    assert!(error.to_string().contains("too large to compile"), "{error}");
    assert!(took < Duration::from_secs(30), "{took:?}");
}

#[test]
fn a_smaller_budget_and_a_cancelled_token_stop_a_compile() {
    let program = program(DOUBLING_CHAIN);
    let object = program.select(None).unwrap();
    let small = Budget { steps: 1000, cancel: Cancel::never() };
    let error = compile_within(&program, object, Params::Inputs, small).unwrap_err();
    assert!(matches!(error, CompileError::OverBudget { limit: 1000, .. }), "{error:?}");

    let cancel = Cancel::new();
    cancel.cancel();
    let error = compile_within(&program, object, Params::Inputs, Budget { steps: MAX_STEPS, cancel }).unwrap_err();
    assert_eq!(error, CompileError::Cancelled);

    let late = Budget { steps: u64::MAX, cancel: Cancel::with_timeout(Duration::from_millis(50)) };
    assert_eq!(compile_within(&program, object, Params::Inputs, late).unwrap_err(), CompileError::Cancelled);
}
