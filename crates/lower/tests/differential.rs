//! Differential fuzzing: random mutations of every example and corpus model that still
//! compile are compiled to IR and evaluated beside the reference interpreter; the two must
//! agree on faults and values. The budget is `WRMR_FUZZ_CASES` cases (default 1500).

#[path = "../../hyperfun/tests/mutate/mod.rs"]
mod mutate;

use hyperfun::interp::{evaluate, Limits};
use hyperfun::library::FaultKind;
use hyperfun::{compile, SourceFile};
use lower::compile::compile_model;
use mutate::{apply, mutation, seeds};
use proptest::prelude::*;

fn cases() -> u32 {
    std::env::var("WRMR_FUZZ_CASES").ok().and_then(|v| v.parse().ok()).unwrap_or(1500)
}

fn close(a: f64, b: f64) -> bool {
    a == b || (a - b).abs() <= 1e-9 * a.abs().max(b.abs()).max(1.0)
}

/// Compares the compiled model with the interpreter at a few points. Where the interpreter
/// stops at its step limit, or a point-dependent loop runs past the compiler's unrolling
/// bound, the two legitimately differ.
fn differential(text: &str) -> Result<(), TestCaseError> {
    let source = SourceFile::new("fuzz.hf", text);
    let Some(program) = compile(&source).program else { return Ok(()) };
    let object = program.select(None).unwrap();
    let Ok(model) = compile_model(&program, object) else { return Ok(()) };
    let limits = Limits { max_steps: 200_000, ..Limits::default() };
    let has_loop = text.to_ascii_lowercase().contains("while");
    for x in [[0.0, 0.0, 0.0], [1.5, -2.0, 0.25], [-7.0, 3.0, 9.5]] {
        let dims = program.objects[object].x_dim();
        let x = &x[..dims.min(3)];
        let a = [0.5, -1.0];
        let reference = evaluate(&program, object, x, &a, limits);
        if reference.fault.as_ref().is_some_and(|f| f.fault.kind == FaultKind::StepLimit) {
            continue;
        }
        let compiled = model.ctx.eval(&model.outputs, x, &a);
        let faulted = compiled[model.s_dim + 1] != 0.0;
        if faulted && reference.fault.is_none() && has_loop {
            continue;
        }
        prop_assert_eq!(faulted, reference.fault.is_some(), "at {:?}: reference {:?}\n{}", x, reference.fault, text);
        if !faulted {
            prop_assert!(close(compiled[0], reference.f), "f at {:?}: {} vs {}\n{}", x, compiled[0], reference.f, text);
            for (c, r) in compiled[1..=model.s_dim].iter().zip(&reference.s) {
                prop_assert!(close(*c, *r), "s at {:?}: {} vs {}\n{}", x, c, r, text);
            }
        }
    }
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig { cases: cases(), failure_persistence: None, ..ProptestConfig::default() })]

    #[test]
    fn mutated_models_compile_to_the_reference_semantics(seed in any::<prop::sample::Index>(), mutations in prop::collection::vec(mutation(), 1..3)) {
        let seeds = seeds();
        let mut text = seeds[seed.index(seeds.len())].clone();
        for m in &mutations {
            apply(&mut text, m);
        }
        differential(&text)?;
    }
}
