//! One conformance suite for every evaluator back end, written against the traits of
//! `frep::eval` and instantiated per back end by [`conformance_tests!`]: on every example and
//! corpus model, at thousands of random points, the point (f64), batch (f32) and gradient
//! evaluators agree with the reference interpreter. Tolerances: f64 1e-9 relative, at every point; f32 values 1e-5
//! relative to the largest magnitude among the point's intermediate values (at least 1),
//! since f32 rounding errors scale with what a sum cancels, not with its result, at 99% of
//! the points or more (the rest are ill-conditioned in f32: hash-like noise such as
//! `frac(big * sin(..))`, or fault thresholds that fall differently); gradients 2e-2 relative
//! to max(1, |grad|) against central differences of the f64 evaluation, where the field is
//! smooth there, at 99% of those points or more. Interval bounds over random boxes contain
//! every point value sampled in the box, and the tape simplified for a box gives exactly the
//! same values there.

mod common;

use frep::eval::{BackEnd, BulkEvaluator, Grad, IntervalEvaluator, PointEvaluator};
use frep::interval::Interval;
use frep::ir::NodeId;
use frep::model::Model;
use hyperfun::checked::Program;
use hyperfun::interp::{evaluate, Limits};
use hyperfun::{compile, params, SourceFile};
use lower::compile::compile_model;

struct Case {
    name: String,
    program: Program,
    object: usize,
    model: Model,
    params: Vec<f64>,
    scale: f64,
}

fn cases() -> Vec<Case> {
    common::model_files()
        .into_iter()
        .map(|path| {
            let text = std::fs::read_to_string(&path).unwrap();
            let source = SourceFile::new(path.display().to_string(), text);
            let program = compile(&source).program.unwrap();
            let object = program.select(None).unwrap();
            let model = compile_model(&program, object).unwrap();
            let (specs, _) = params::parse(&source.text);
            let params = params::defaults(&specs, program.objects[object].a_dim());
            let scale = if path.to_string_lossy().contains("corpus") { 2.0 } else { 10.0 };
            Case {
                name: path.file_name().unwrap().to_string_lossy().into_owned(),
                program,
                object,
                model,
                params,
                scale,
            }
        })
        .collect()
}

struct Lcg(u64);

impl Lcg {
    fn unit(&mut self) -> f64 {
        self.0 = self.0.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }
}

/// Random points exactly representable in f32, so both precisions see the same inputs.
fn points(case: &Case, n: usize) -> Vec<Vec<f64>> {
    let mut rng = Lcg(0xc0ffee);
    let dims = case.program.objects[case.object].x_dim();
    (0..n).map(|_| (0..dims).map(|_| ((2.0 * rng.unit() - 1.0) * case.scale) as f32 as f64).collect()).collect()
}

/// The suite's tests for a back end, in a module of their own: `conformance_tests!(name,
/// BackEndType);` for each back end.
macro_rules! conformance_tests {
    ($name:ident, $back_end:ty) => {
        mod $name {
            #[test]
            fn point_evaluation_matches_the_reference() {
                super::point_evaluation_matches_the_reference::<$back_end>();
            }

            #[test]
            fn batch_evaluation_matches_the_reference_in_f32() {
                super::batch_evaluation_matches_the_reference_in_f32::<$back_end>();
            }

            #[test]
            fn gradients_match_finite_differences() {
                super::gradients_match_finite_differences::<$back_end>();
            }

            #[test]
            fn interval_bounds_contain_the_values_and_simplified_tapes_agree() {
                super::interval_bounds_contain_the_values_and_simplified_tapes_agree::<$back_end>();
            }
        }
    };
}

conformance_tests!(interpreter, frep::eval::Interpreter);

fn point_evaluation_matches_the_reference<B: BackEnd>() {
    for case in cases() {
        let mut eval = B::Point::new(&case.model.tape());
        let s_dim = case.model.s_dim;
        for x in points(&case, 2000) {
            let reference = evaluate(&case.program, case.object, &x, &case.params, Limits::default());
            let out = eval.eval(&x, &case.params);
            assert_eq!(out[s_dim + 1] != 0.0, reference.fault.is_some(), "{} at {x:?}", case.name);
            if reference.fault.is_none() {
                let tolerance = 1e-9 * reference.f.abs().max(1.0);
                assert!(
                    (out[0] - reference.f).abs() <= tolerance,
                    "{} at {x:?}: {} vs {}",
                    case.name,
                    out[0],
                    reference.f
                );
                for (c, r) in out[1..=s_dim].iter().zip(&reference.s) {
                    assert!((c - r).abs() <= 1e-9 * r.abs().max(1.0), "{} s at {x:?}: {c} vs {r}", case.name);
                }
            }
        }
    }
}

fn batch_evaluation_matches_the_reference_in_f32<B: BackEnd>() {
    for case in cases() {
        let tape = case.model.tape();
        let points = points(&case, 4096);
        let dims = case.program.objects[case.object].x_dim();
        let columns: Vec<Vec<f32>> = (0..dims).map(|k| points.iter().map(|p| p[k] as f32).collect()).collect();
        let vars: Vec<&[f32]> = columns.iter().map(|c| c.as_slice()).collect();
        let params: Vec<f32> = case.params.iter().map(|&v| v as f32).collect();
        let mut outputs = vec![vec![0.0f32; points.len()]; tape.outputs.len()];
        let mut out: Vec<&mut [f32]> = outputs.iter_mut().map(|o| o.as_mut_slice()).collect();
        B::Batch::new(&tape).eval(&vars, &params, &mut out);
        let s_dim = case.model.s_dim;
        let (mut compared, mut fault_mismatches) = (0, 0);
        let mut outside = Vec::new();
        let needed = case.model.ctx.reachable(&case.model.outputs);
        let reachable: Vec<NodeId> =
            (0..case.model.ctx.len() as u32).map(NodeId).filter(|n| needed[n.0 as usize]).collect();
        for (i, x) in points.iter().enumerate() {
            let reference = evaluate(&case.program, case.object, x, &case.params, Limits::default());
            let faulted = outputs[s_dim + 1][i] != 0.0;
            if faulted != reference.fault.is_some() {
                // A fault threshold (|d| < 1e-6, ...) can fall differently in f32.
                fault_mismatches += 1;
                continue;
            }
            if faulted {
                continue;
            }
            let magnitude = case
                .model
                .ctx
                .eval(&reachable, x, &case.params)
                .into_iter()
                .filter(|v| v.is_finite())
                .fold(1.0f64, |m, v| m.max(v.abs()));
            let tolerance = 1e-5 * magnitude;
            let f = outputs[0][i] as f64;
            let within = (f - reference.f).abs() <= tolerance
                && (0..s_dim).all(|k| (outputs[1 + k][i] as f64 - reference.s[k]).abs() <= tolerance);
            if !within {
                outside.push((x.clone(), f, reference.f));
            }
            compared += 1;
        }
        let off = outside.len() + fault_mismatches;
        assert!(
            off * 100 <= points.len(),
            "{}: {off} of {} points differ in f32, e.g. {:?}",
            case.name,
            points.len(),
            outside.first()
        );
        eprintln!("{}: {compared} points compared in f32, {off} ill-conditioned", case.name);
    }
}

fn gradients_match_finite_differences<B: BackEnd>() {
    for case in cases() {
        let tape = case.model.shape_tape();
        let mut point = B::Point::new(&tape);
        let mut full = B::Point::new(&case.model.tape());
        let fault_output = case.model.s_dim + 1;
        let points = points(&case, 512);
        let dims = case.program.objects[case.object].x_dim();
        if dims != 3 {
            continue;
        }
        let columns: Vec<Vec<f32>> = (0..3).map(|k| points.iter().map(|p| p[k] as f32).collect()).collect();
        let vars: Vec<&[f32]> = columns.iter().map(|c| c.as_slice()).collect();
        let params: Vec<f32> = case.params.iter().map(|&v| v as f32).collect();
        let mut grads = vec![Grad::default(); points.len()];
        B::Gradient::new(&tape).eval(&vars, &params, &mut [grads.as_mut_slice()]);
        let h = 1e-4 * case.scale;
        let mut checked = 0;
        let mut off = Vec::new();
        for (x, g) in points.iter().zip(&grads) {
            if full.eval(x, &case.params)[fault_output] != 0.0 {
                continue;
            }
            let mut value = |p: &[f64]| point.eval(p, &case.params)[0];
            let mut numeric = [0.0; 3];
            let mut smooth = true;
            for k in 0..3 {
                let at = |d: f64| {
                    let mut p = x.clone();
                    p[k] += d;
                    p
                };
                let (fp, fm, fp2, fm2) = (value(&at(h)), value(&at(-h)), value(&at(2.0 * h)), value(&at(-2.0 * h)));
                numeric[k] = (fp - fm) / (2.0 * h);
                // Central differences of two step sizes agree where the field is smooth.
                let wide = (fp2 - fm2) / (4.0 * h);
                smooth &= numeric[k].is_finite() && (wide - numeric[k]).abs() <= 1e-3 * numeric[k].abs().max(1.0);
            }
            if !smooth {
                continue;
            }
            let size = numeric.iter().map(|d| d * d).sum::<f64>().sqrt().max(1.0);
            if (0..3).any(|k| (g.d[k] as f64 - numeric[k]).abs() > 2e-2 * size) {
                off.push((x.clone(), g.d, numeric));
            }
            checked += 1;
        }
        assert!(
            off.len() * 100 <= checked.max(1),
            "{}: {} of {checked} gradients differ, e.g. {:?}",
            case.name,
            off.len(),
            off.first()
        );
        eprintln!("{}: {checked} gradients checked, {} ill-conditioned", case.name, off.len());
    }
}

fn interval_bounds_contain_the_values_and_simplified_tapes_agree<B: BackEnd>() {
    for case in cases() {
        let tape = case.model.tape();
        let mut interval = B::Interval::new(&tape);
        let mut point = B::Point::new(&tape);
        let dims = case.program.objects[case.object].x_dim();
        let mut rng = Lcg(0xb0c5);
        let (mut shorter, mut boxes) = (0, 0);
        for _ in 0..60 {
            let centre: Vec<f64> = (0..dims).map(|_| (2.0 * rng.unit() - 1.0) * case.scale).collect();
            let half = case.scale * 10f64.powf(-3.0 + 3.0 * rng.unit());
            let bounds: Vec<Interval> =
                centre.iter().map(|c| Interval::new((c - half) as f32, (c + half) as f32)).collect();
            let outputs = interval.eval(&bounds, &case.params).to_vec();
            let simplified = interval.simplify(0);
            shorter += usize::from(simplified.len() < tape.len());
            boxes += 1;
            let mut simple = B::Point::new(&simplified);
            for _ in 0..40 {
                let x: Vec<f64> = bounds
                    .iter()
                    .map(|b| (b.lo as f64 + (b.hi as f64 - b.lo as f64) * rng.unit()) as f32 as f64)
                    .collect();
                let values = point.eval(&x, &case.params).to_vec();
                for (k, (v, b)) in values.iter().zip(&outputs).enumerate() {
                    assert!(b.contains(*v), "{}: output {k} = {v} at {x:?} outside {b:?} over {bounds:?}", case.name);
                }
                let again = simple.eval(&x, &case.params);
                for (v, w) in values.iter().zip(again) {
                    assert!(v == w || (v.is_nan() && w.is_nan()), "{}: simplified {w} vs {v} at {x:?}", case.name);
                }
            }
        }
        eprintln!("{}: {shorter} of {boxes} boxes simplified the tape", case.name);
    }
}
