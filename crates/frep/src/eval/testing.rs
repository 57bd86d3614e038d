//! Test support shared by the evaluator tests: random points, a case per operation, the
//! shared `.vm` models, and tapes with selects, calls and several outputs.

use crate::callee::testing::{Cone, Shift, Sphere, Torus};
use crate::ir::{BinaryOp, Call, CallArg, Context, NodeId, UnaryOp};
use crate::tape::Tape;

pub const UNARY: [UnaryOp; 22] = UnaryOp::ALL;

pub const BINARY: [BinaryOp; 16] = BinaryOp::ALL;

/// A small deterministic generator (xorshift64*).
pub struct Rng(u64);

impl Rng {
    pub fn new(seed: u64) -> Rng {
        Rng(seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) | 1)
    }

    pub fn next(&mut self) -> u64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        self.0.wrapping_mul(0x2545_F491_4F6C_DD1D)
    }

    /// Uniform in `lo..hi`, as an f32.
    pub fn uniform(&mut self, lo: f32, hi: f32) -> f32 {
        lo + (hi - lo) * ((self.next() >> 40) as f32 / (1u64 << 24) as f32)
    }

    /// Mostly uniform in -10..10, a quarter of the time a value where operations have
    /// edges: zeros, integers, halves, NaN, infinities.
    pub fn edgy(&mut self) -> f32 {
        const EDGES: [f32; 12] =
            [0.0, -0.0, 1.0, -1.0, 0.5, -0.5, 2.0, 1e-7, f32::NAN, f32::INFINITY, f32::NEG_INFINITY, -3.0];
        if self.next().is_multiple_of(4) {
            EDGES[(self.next() % EDGES.len() as u64) as usize]
        } else {
            self.uniform(-10.0, 10.0)
        }
    }

    /// `n` points of `dims` coordinates, one vector per coordinate.
    pub fn points(&mut self, dims: usize, n: usize, mut coordinate: impl FnMut(&mut Rng) -> f32) -> Vec<Vec<f32>> {
        (0..dims).map(|_| (0..n).map(|_| coordinate(self)).collect()).collect()
    }
}

/// A model of the IR with the outputs to check.
pub struct Case {
    pub name: String,
    pub ctx: Context,
    pub roots: Vec<NodeId>,
}

impl Case {
    pub fn tape(&self) -> Tape {
        Tape::new(&self.ctx, &self.roots)
    }

    /// The reference outputs at one point.
    pub fn expected(&self, point: &[f32], params: &[f32]) -> Vec<f64> {
        let vars: Vec<f64> = point.iter().map(|&v| v as f64).collect();
        let params: Vec<f64> = params.iter().map(|&v| v as f64).collect();
        self.ctx.eval(&self.roots, &vars, &params)
    }

    /// Whether every intermediate value at the point stays in f32's normal range (or is 0,
    /// infinite or NaN), so f32 and f64 can be compared: elsewhere f32 underflows or
    /// overflows where f64 does not, e.g. a soft minimum's `ln(exp(-108))`.
    pub fn f32_comparable(&self, point: &[f32]) -> bool {
        let vars: Vec<f64> = point.iter().map(|&v| v as f64).collect();
        let every: Vec<NodeId> = (0..self.ctx.len() as u32).map(NodeId).collect();
        self.ctx.eval(&every, &vars, &[]).iter().all(|v| {
            let m = v.abs();
            m == 0.0 || !m.is_finite() || (f32::MIN_POSITIVE as f64..=f32::MAX as f64).contains(&m)
        })
    }
}

/// Each operation alone on coordinates, and with a constant on either side (the
/// register-immediate steps).
pub fn op_cases() -> Vec<Case> {
    let mut cases = Vec::new();
    for op in UNARY {
        let mut ctx = Context::new();
        let x = ctx.var(0);
        let root = ctx.unary(op, x);
        cases.push(Case { name: format!("{op:?}(x)"), ctx, roots: vec![root] });
    }
    for op in BINARY {
        for form in ["x, y", "x, c", "c, x", "x, x"] {
            let mut ctx = Context::new();
            let (x, y, c) = (ctx.var(0), ctx.var(1), ctx.constant(1.75));
            let (a, b) = match form {
                "x, y" => (x, y),
                "x, c" => (x, c),
                "c, x" => (c, x),
                _ => (x, x),
            };
            let root = ctx.binary(op, a, b);
            cases.push(Case { name: format!("{op:?}({form})"), ctx, roots: vec![root] });
        }
    }
    cases
}

/// Selects on computed conditions, with a constant branch.
pub fn select_case() -> Case {
    let mut ctx = Context::new();
    let (x, y, z) = (ctx.var(0), ctx.var(1), ctx.var(2));
    let lt = ctx.binary(BinaryOp::Lt, x, y);
    let two = ctx.constant(2.0);
    let xx = ctx.binary(BinaryOp::Mul, x, two);
    let yz = ctx.binary(BinaryOp::Add, y, z);
    let inner = ctx.select(lt, xx, yz);
    let half = ctx.constant(0.5);
    let far = ctx.binary(BinaryOp::Lt, half, z);
    let root = ctx.select(far, half, inner);
    Case { name: "select".into(), ctx, roots: vec![root, inner] }
}

/// Library calls: `hfSphere` with a constant centre and a parameter radius, `hfShift3D`
/// writing several outputs, `hfConeZ` with a radius `floor(y)`, which faults where it is
/// 0, and `hfTorusZ` (not a polynomial); outputs are the call values, arithmetic on them,
/// and a coordinate.
pub fn call_case() -> Case {
    let mut ctx = Context::new();
    let p: Vec<NodeId> = (0..3).map(|i| ctx.var(i)).collect();
    let zero = ctx.constant(0.0);
    let r = ctx.param(0);
    let sphere = ctx.add_call(Call {
        callee: &Sphere,
        args: vec![CallArg::Array(p.clone()), CallArg::Array(vec![zero; 3]), CallArg::Real(r)],
    });
    let sphere = ctx.call_output(sphere, 0);
    let d = ctx.constant(0.25);
    let shift = ctx.add_call(Call {
        callee: &Shift,
        args: vec![CallArg::Array(p.clone()), CallArg::Real(d), CallArg::Real(r), CallArg::Real(zero)],
    });
    let moved: Vec<NodeId> = (1..4).map(|k| ctx.call_output(shift, k)).collect();
    let shifted = ctx.binary(BinaryOp::Mul, moved[0], moved[1]);
    let radius = ctx.unary(UnaryOp::Floor, p[1]);
    let cone = ctx.add_call(Call {
        callee: &Cone,
        args: vec![CallArg::Array(moved), CallArg::Array(vec![zero; 3]), CallArg::Real(radius)],
    });
    let cone = ctx.call_output(cone, 0);
    let blend = ctx.binary(BinaryOp::Max, sphere, cone);
    let two = ctx.constant(2.0);
    let torus = ctx.add_call(Call {
        callee: &Torus,
        args: vec![CallArg::Array(p.clone()), CallArg::Array(vec![zero; 3]), CallArg::Real(two), CallArg::Real(r)],
    });
    let torus = ctx.call_output(torus, 0);
    Case { name: "calls".into(), ctx, roots: vec![blend, sphere, shifted, cone, torus, p[2]] }
}

/// The shared `.vm` benchmark models, or none (with a message) where they are absent.
pub fn vm_models() -> Vec<(String, crate::vm::VmModel)> {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../../shared/models/prospero");
    let Ok(entries) = std::fs::read_dir(&dir) else {
        eprintln!("skipping the .vm models: {} is absent", dir.display());
        return Vec::new();
    };
    let mut models: Vec<_> = entries
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|e| e == "vm"))
        .map(|p| {
            let text = std::fs::read_to_string(&p).unwrap();
            (p.file_name().unwrap().to_string_lossy().into_owned(), crate::vm::parse(&text).unwrap())
        })
        .collect();
    models.sort_by(|a, b| a.0.cmp(&b.0));
    models
}

/// Whether an f32 result matches the f64 reference: both NaN, or within `tolerance`
/// relative to the reference's magnitude (absolute below 1), after rounding the reference
/// to f32 (so values past f32's range compare as infinities).
pub fn close(got: f32, expected: f64, tolerance: f32) -> bool {
    let want = expected as f32;
    if want.is_nan() || got.is_nan() {
        return want.is_nan() && got.is_nan();
    }
    got == want || (got - want).abs() <= tolerance * want.abs().max(1.0)
}
