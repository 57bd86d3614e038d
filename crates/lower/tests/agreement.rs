//! The compiled IR agrees with the reference interpreter: on every example and corpus model,
//! at random points, the fault flag is set exactly where the interpreter faults, and elsewhere
//! `f` and `s` are equal within 1e-9 relative.

mod common;

use std::path::Path;

use frep::ir::{BinaryOp, Node, NodeId};
use frep::model::Model;
use hyperfun::checked::Program;
use hyperfun::interp::{evaluate, Limits};
use hyperfun::{compile, params, SourceFile};
use lower::compile::{compile_model, compile_with, Params};

/// A small deterministic generator, so failures reproduce.
struct Lcg(u64);

impl Lcg {
    fn unit(&mut self) -> f64 {
        self.0 = self.0.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }
}

fn close(a: f64, b: f64) -> bool {
    a == b || (a - b).abs() <= 1e-9 * a.abs().max(b.abs()).max(1.0)
}

fn load(path: &Path) -> (SourceFile, Program) {
    let source = SourceFile::new(path.display().to_string(), std::fs::read_to_string(path).unwrap());
    let program = compile(&source).program.expect("compiles");
    (source, program)
}

/// Compares model and reference at `points` random points in [-scale, scale]^dims.
fn agree(name: &str, program: &Program, object: usize, model: &Model, a: &[f64], scale: f64, points: usize) {
    let mut rng = Lcg(0x5eed);
    let target = &program.objects[object];
    let (mut faults, mut checked) = (0, 0);
    for _ in 0..points {
        let x: Vec<f64> = (0..target.x_dim()).map(|_| (2.0 * rng.unit() - 1.0) * scale).collect();
        let reference = evaluate(program, object, &x, a, Limits::default());
        let compiled = model.ctx.eval(&model.outputs, &x, a);
        let faulted = compiled[model.s_dim + 1] != 0.0;
        assert_eq!(
            faulted,
            reference.fault.is_some(),
            "{name} at {x:?}: fault {:?} vs compiled {faulted}",
            reference.fault
        );
        if faulted {
            faults += 1;
            continue;
        }
        assert!(
            close(compiled[0], reference.f),
            "{name} at {x:?}: f = {} but the reference gives {}",
            compiled[0],
            reference.f
        );
        for (k, (c, r)) in compiled[1..=model.s_dim].iter().zip(&reference.s).enumerate() {
            assert!(close(*c, *r), "{name} at {x:?}: s[{}] = {c} but the reference gives {r}", k + 1);
        }
        checked += 1;
    }
    eprintln!("{name}: {checked} points agree, {faults} faulted in both");
}

#[test]
fn every_model_agrees_with_the_reference_interpreter() {
    for path in common::model_files() {
        let (source, program) = load(&path);
        let object = program.select(None).unwrap();
        let model = compile_model(&program, object).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        let (specs, _) = params::parse(&source.text);
        let a = params::defaults(&specs, program.objects[object].a_dim());
        let scale = if path.to_string_lossy().contains("corpus") { 2.0 } else { 10.0 };
        agree(&path.display().to_string(), &program, object, &model, &a, scale, 300);
    }
}

#[test]
fn fixed_parameters_give_the_same_values() {
    for path in common::model_files()
        .into_iter()
        .filter(|p| p.starts_with(Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples")))
    {
        let (source, program) = load(&path);
        let object = program.select(None).unwrap();
        let (specs, _) = params::parse(&source.text);
        let a = params::defaults(&specs, program.objects[object].a_dim());
        let model = compile_with(&program, object, Params::Fixed(&a)).unwrap();
        agree(&format!("{} (fixed a)", path.display()), &program, object, &model, &a, 10.0, 100);
    }
}

fn check_snippet(src: &str, points: &[[f64; 3]]) {
    let source = SourceFile::new("t.hf", src);
    let program = compile(&source).program.unwrap_or_else(|| panic!("does not compile: {src}"));
    let object = program.select(None).unwrap();
    let model = compile_model(&program, object).unwrap();
    for x in points {
        let reference = evaluate(&program, object, x, &[0.7], Limits::default());
        let compiled = model.ctx.eval(&model.outputs, x, &[0.7]);
        let faulted = compiled[model.s_dim + 1] != 0.0;
        assert_eq!(faulted, reference.fault.is_some(), "{src} at {x:?}: {:?}", reference.fault);
        if !faulted {
            assert!(close(compiled[0], reference.f), "{src} at {x:?}: {} vs {}", compiled[0], reference.f);
            for (c, r) in compiled[1..=model.s_dim].iter().zip(&reference.s) {
                assert!(close(*c, *r), "{src} at {x:?}: s {c} vs {r}");
            }
        }
    }
}

#[test]
fn control_flow_faults_and_operators_agree() {
    let points: Vec<[f64; 3]> =
        (-4..=4).flat_map(|i| [[i as f64 * 0.5, 1.0 - i as f64 * 0.25, 0.3], [0.0, i as f64, -1.0]]).collect();
    let snippets = [
        // Point-dependent if, with a variable set on one branch only.
        "m(x[3], a[1]) { if x[1] > 0 then t = x[1] * 2; endif; m = t; }",
        "m(x[3], a[1]) { if x[1] > 0 and not (x[2] < 0) then t = 1; else t = -1; endif; m = t; }",
        // Faults under a path are only faults where the path is taken.
        "m(x[3], a[1]) { r = 0; if x[1] > 1 then r = 1 / (x[1] - 2); endif; m = r; }",
        "m(x[3], a[1]) { m = sqrt(x[1]) + log(x[2] + 2) + asin(x[1] / 2) + tan(x[2]); }",
        // Power in all its cases.
        "m(x[3], a[1]) { m = x[1] ^ 2 + x[2] ^ 3 - x[1] ^ -1 + (x[2] ^ x[1]) + 2 ^ x[1] + x[1] ^ 0.5; }",
        "m(x[3], a[1]) { m = x[1] ^ 180 / 7 + x[2] ^ 37 - x[1] ^ -25; }",
        "m(x[3], a[1]) { m = -x[1]^2 + (x[1] | x[2]) - (x[1] & x[2]) + (x[1] \\ x[2]) + (x[2] @ x[3]) + ~x[3]; }",
        // Loops: one resolved at compile time, one point-dependent.
        "m(x[3], a[1]) { i = 0; s2 = 0; while i < 5 loop s2 = s2 + i * x[1]; i = i + 1; endloop; m = s2; }",
        "m(x[3], a[1]) { v = abs(x[2]) + 1; n = 0; while v > 0.1 loop v = v / 2; n = n + 1; endloop; m = n; }",
        "m(x[3], a[1]) { i = 0; while i < a[1] * 10 loop i = i + 1; endloop; m = i; }",
        // Arrays with point-dependent indices, in range and out of it.
        "m(x[3], a[1]) { array c[4]; c = [10, 20, 30, 40]; i = x[2] + 2; c[i] = -1; m = c[i] + c[2]; }",
        "m(x[3], a[1]) { array c[3]; c[1] = 1; c[3] = 3; m = c[abs(x[2]) + 1]; }",
        // Built-ins.
        "m(x[3], a[1]) { m = sign(x[1]) + mod(x[2] * 3, 2) + frac(x[1]) + int(x[2]) + min(x[1], x[2]) + atan2(x[1], x[2]) + floor(x[3]) + ceil(x[3]) + exp(x[1]) + sinh(x[2]) + cosh(x[1]) + tanh(x[2]) + cos(x[1]) + sin(x[2]) + abs(x[3]) + atan(x[1]); }",
        "m(x[3], a[1]) { m = mod(x[1], x[2]); }",
        "m(x[3], a[1]) { if x[1] = 0.5 or x[2] /= 1 then r = 1; else r = 2; endif; if x[1] >= 1 then r = r + 10; endif; if x[1] <= -1 then r = r + 100; endif; m = r; }",
        // Library calls with in-place arrays, attributes, object calls.
        "m(x[3], a[1], s[3]) { array c[3], xt[3]; c = [0, 0, 0]; xt = x; d = hfRotate3DZ(xt, x[3]); f = hfSphere(xt, c, 2); q = hfA_SetColor(f, s, 1, 0.5, x[1]); m = f + hfShift3D(xt, 1, 0, 0) + xt[1]; }",
        "ball(x[3], a[1], s[3]) { s[1] = x[1]; ball = 1 - x[1] * x[1]; }\nmy_model(x[3], a[1], s[3]) { array p[3]; p = [x[2], x[1], 0]; s[2] = 0.5; my_model = ball(p, a, s) + ball(x, a, s); }",
        "m(x[3], a[1], s[2]) { if x[1] > 0 then s = [1, 2]; else s[2] = x[2]; endif; m = 1; }",
        // A value that is NaN without any other fault.
        "m(x[3], a[1]) { m = exp(x[1] * 1000) - exp(x[1] * 1000); }",
    ];
    for src in snippets {
        check_snippet(src, &points);
    }
}

#[test]
fn loops_past_the_dynamic_bound_fault() {
    let src = "m(x[3], a[1]) { n = 0; while n < x[1] loop n = n + 1; endloop; m = n; }";
    let source = SourceFile::new("t.hf", src);
    let program = compile(&source).program.unwrap();
    let model = compile_model(&program, 0).unwrap();
    let within = model.ctx.eval(&model.outputs, &[10.0, 0.0, 0.0], &[]);
    assert_eq!((within[0], within[2]), (10.0, 0.0));
    let beyond = model.ctx.eval(&model.outputs, &[1000.0, 0.0, 0.0], &[]);
    assert_eq!(beyond[2], 1.0);
}

#[test]
fn huge_compile_time_loops_are_refused() {
    let src = "m(x[3], a[1]) { i = 0; r = 0; while i < 10000000 loop r = r + x[1] * i; i = i + 1; endloop; m = r; }";
    let source = SourceFile::new("t.hf", src);
    let program = compile(&source).program.unwrap();
    let error = compile_model(&program, 0).unwrap_err().to_string();
    assert!(error.contains("too large to compile"), "{error}");
}

#[test]
fn endless_compile_time_loops_and_deep_nesting_are_refused() {
    let source = SourceFile::new("t.hf", "m(x[3], a[1]) { while 1 loop endloop; m = 1; }");
    let program = compile(&source).program.unwrap();
    assert!(compile_model(&program, 0).unwrap_err().to_string().contains("more than"));

    let mut src = String::from("o0(x[3], a[1]) { o0 = x[1]; }\n");
    for i in 1..30 {
        src += &format!("o{i}(x[3], a[1]) {{ o{i} = o{}(x, a){}; }}\n", i - 1, " + 0".repeat(900));
    }
    let handle = std::thread::Builder::new()
        .stack_size(2 << 20)
        .spawn(move || {
            let program = compile(&SourceFile::new("t.hf", src)).program.unwrap();
            compile_model(&program, 29).map(|_| ())
        })
        .unwrap();
    let result = handle.join().expect("no stack overflow");
    assert!(result.unwrap_err().to_string().contains("nested too deeply"));
}

fn compile_snippet(src: &str) -> (Program, Model) {
    let program = compile(&SourceFile::new("t.hf", src)).program.unwrap_or_else(|| panic!("does not compile: {src}"));
    let model = compile_model(&program, 0).unwrap();
    (program, model)
}

#[test]
fn loops_bounded_by_a_clamped_parameter_unroll_only_as_far_as_it_reaches() {
    // The caterpillar's pattern: a count clamped to 3..12, arrays filled and read by it.
    let src = "m(x[3], a[1]) { array c[12]; n = max(3, min(12, floor(a[1] + 0.5))); i = 1; t = 0; \
               while i <= n loop c[i] = i * x[1]; if i = n then c[i] = c[i] + x[2]; endif; i = i + 1; endloop; \
               i = 1; while i <= n loop if c[i] > x[3] then t = t + c[i]; endif; i = i + 1; endloop; m = t + c[n]; }";
    let (program, model) = compile_snippet(src);
    // The tests `i <= n` compiled: i = 1..=13 and no further, where no input can loop on.
    let mut tested: Vec<f64> = (0..model.ctx.len() as u32)
        .filter_map(|i| match model.ctx.node(NodeId(i)) {
            Node::Binary(BinaryOp::Le, i, _) => model.ctx.constant_value(i),
            _ => None,
        })
        .collect();
    tested.sort_by(f64::total_cmp);
    assert_eq!(tested, (1..=13).map(f64::from).collect::<Vec<_>>());
    for a in [-5.0, 0.0, 2.6, 3.5, 7.4, 11.6, 12.0, 30.0, f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
        agree(&format!("clamped loop, a = {a}"), &program, 0, &model, &[a], 5.0, 100);
    }
}

#[test]
fn loops_bounded_by_a_nan_able_parameter_still_unroll_and_fault() {
    let src =
        "m(x[3], a[1]) { n = floor(a[1]); i = 1; t = 0; while i <= n loop t = t + x[1]; i = i + 1; endloop; m = t; }";
    let (program, model) = compile_snippet(src);
    assert_eq!(model.ctx.constant_value(model.fault()), None);
    for a in [-2.0, 5.0, 64.0, f64::NAN] {
        agree(&format!("floor loop, a = {a}"), &program, 0, &model, &[a], 5.0, 50);
    }
    // Past the unrolling bound (and for an endless loop) the compiled model faults.
    for a in [65.0, 1000.0, f64::INFINITY] {
        let out = model.ctx.eval(&model.outputs, &[1.0, 0.0, 0.0], &[a]);
        assert_eq!(out[model.s_dim + 1], 1.0, "a = {a}");
    }
}

#[test]
fn the_caterpillar_agrees_for_every_segment_count() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples/caterpillar.hf");
    let (_, program) = load(&path);
    let object = program.select(None).unwrap();
    let model = compile_model(&program, object).unwrap();
    for a in [[-4.0, 0.5], [3.0, 0.0], [9.0, 1.0], [12.0, 2.0], [20.0, 1.0], [f64::NAN, 1.0], [7.0, f64::NAN]] {
        agree(&format!("caterpillar, a = {a:?}"), &program, object, &model, &a, 10.0, 200);
    }
}
