//! Gradient evaluation: forward-mode derivatives in f32, a value with d/dx, d/dy, d/dz per
//! point, over slices of points like [`super::BatchEval`] (meshers want normals for
//! many vertices at once). It runs the batch interpreter with [`Grad`] lanes, so its values are
//! exactly the batch evaluator's.
//!
//! Every operation carries the derivative of its f32 meaning: `Select`, `Min` and `Max` the
//! derivative of the operand chosen; comparisons, logic, `Not`, `IsNan` and the rounding
//! functions zero. Where an operand does not vary along an axis, it contributes nothing along
//! it, even at a point where the operation's slope is infinite or NaN (so `sqrt(a[1])` has a
//! zero gradient at `a[1] = 0`). Library calls are differentiated by central finite
//! differences of their f64 reference implementation along each axis's direction.

use super::batch::{ChunkedEval, Lane, CHUNK, SMALL_CHUNK};
use super::BulkEvaluator;
use crate::ir::{BinaryOp, UnaryOp};
use crate::tape::{Tape, TapeCall};

/// A value and its derivatives along x, y and z.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Grad {
    pub v: f32,
    pub d: [f32; 3],
}

/// The finite-difference step of library calls, relative to the largest input's magnitude
/// (at least 1).
const CALL_STEP: f64 = 1e-4;

/// The contribution `d * slope` of an operand's derivative, nothing where it does not vary.
#[inline(always)]
fn chain(d: [f32; 3], slope: f32) -> [f32; 3] {
    d.map(|d| if d == 0.0 || slope == 0.0 { 0.0 } else { d * slope })
}

/// `chain(da, sa) + chain(db, sb)`.
#[inline(always)]
fn chain2(da: [f32; 3], sa: f32, db: [f32; 3], sb: f32) -> [f32; 3] {
    let (a, b) = (chain(da, sa), chain(db, sb));
    [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
}

/// The derivative of `op` at `a` (its value there is `v`).
#[inline(always)]
fn unary_slope(op: UnaryOp, a: f32, v: f32) -> f32 {
    match op {
        UnaryOp::Neg => -1.0,
        UnaryOp::Abs => {
            if a > 0.0 {
                1.0
            } else if a < 0.0 {
                -1.0
            } else {
                0.0
            }
        }
        UnaryOp::Square => 2.0 * a,
        UnaryOp::Sqrt => 0.5 / v,
        UnaryOp::Exp => v,
        UnaryOp::Ln => 1.0 / a,
        UnaryOp::Log10 => 1.0 / (a * std::f32::consts::LN_10),
        UnaryOp::Sin => a.cos(),
        UnaryOp::Cos => -a.sin(),
        UnaryOp::Tan => 1.0 + v * v,
        UnaryOp::Asin => 1.0 / (1.0 - a * a).sqrt(),
        UnaryOp::Acos => -1.0 / (1.0 - a * a).sqrt(),
        UnaryOp::Atan => 1.0 / (1.0 + a * a),
        UnaryOp::Sinh => a.cosh(),
        UnaryOp::Cosh => a.sinh(),
        UnaryOp::Tanh => 1.0 - v * v,
        UnaryOp::Floor | UnaryOp::Ceil | UnaryOp::Trunc | UnaryOp::Round | UnaryOp::Not | UnaryOp::IsNan => 0.0,
    }
}

#[inline(always)]
fn unary_grad(op: UnaryOp, a: Grad) -> Grad {
    let v = op.apply(a.v);
    Grad { v, d: chain(a.d, unary_slope(op, a.v, v)) }
}

#[inline(always)]
fn binary_grad(op: BinaryOp, a: Grad, b: Grad) -> Grad {
    let v = op.apply(a.v, b.v);
    let (x, y) = (a.v, b.v);
    // The slopes of `op` in its first and second operand.
    let (sa, sb) = match op {
        BinaryOp::Add => (1.0, 1.0),
        BinaryOp::Sub => (1.0, -1.0),
        BinaryOp::Mul => (y, x),
        BinaryOp::Div => (1.0 / y, -v / y),
        // `f32::min`/`max` take the other operand where one is NaN.
        BinaryOp::Min if x.is_nan() || y < x => (0.0, 1.0),
        BinaryOp::Max if x.is_nan() || y > x => (0.0, 1.0),
        BinaryOp::Min | BinaryOp::Max => (1.0, 0.0),
        BinaryOp::Atan2 => {
            let r = x * x + y * y;
            (y / r, -x / r)
        }
        BinaryOp::Pow => (y * x.powf(y - 1.0), v * x.ln()),
        BinaryOp::Mod => (1.0, -(x / y).trunc()),
        BinaryOp::Lt | BinaryOp::Le | BinaryOp::Eq | BinaryOp::And | BinaryOp::Or => (0.0, 0.0),
        BinaryOp::RUnion | BinaryOp::RIntersection => {
            // 1 ± f_i / r. At r = 0 the root contributes nothing to the value (it is
            // f1 + f2 there), and its slope is taken as 0 too: (1, 1), the mean of the
            // one-sided slopes along either operand (2 and 0).
            let r = (x * x + y * y).sqrt();
            let (cx, cy) = if r == 0.0 { (0.0, 0.0) } else { (x / r, y / r) };
            if op == BinaryOp::RUnion {
                (1.0 + cx, 1.0 + cy)
            } else {
                (1.0 - cx, 1.0 - cy)
            }
        }
    };
    Grad { v, d: chain2(a.d, sa, b.d, sb) }
}

impl Lane for Grad {
    #[inline(always)]
    fn var(v: f32, var: u32) -> Grad {
        let mut d = [0.0; 3];
        if let Some(slot) = d.get_mut(var as usize) {
            *slot = 1.0;
        }
        Grad { v, d }
    }
    #[inline(always)]
    fn splat(v: f32) -> Grad {
        Grad { v, d: [0.0; 3] }
    }
    #[inline(always)]
    fn unary(op: UnaryOp, a: Grad) -> Grad {
        unary_grad(op, a)
    }
    #[inline(always)]
    fn binary(op: BinaryOp, a: Grad, b: Grad) -> Grad {
        binary_grad(op, a, b)
    }
    #[inline(always)]
    fn is_nonzero(self) -> bool {
        self.v != 0.0
    }

    /// The reference implementation at the values, and central differences along each axis:
    /// the inputs move together by their derivatives along it, so one pair of evaluations per
    /// axis gives the chain rule through every input at once.
    fn call(call: &TapeCall, input: impl Fn(usize) -> Grad) -> Option<Vec<Grad>> {
        let inputs: Vec<Grad> = (0..call.inputs.len()).map(input).collect();
        let at: Vec<f64> = inputs.iter().map(|g| g.v as f64).collect();
        let centre = call.eval(|k| at[k])?;
        let mut out: Vec<Grad> = centre.iter().map(|&v| Grad::splat(v as f32)).collect();
        let magnitude = at.iter().fold(1.0f64, |m, v| m.max(v.abs()));
        for axis in 0..3 {
            let direction: Vec<f64> = inputs.iter().map(|g| g.d[axis] as f64).collect();
            let largest = direction.iter().fold(0.0f64, |m, d| m.max(d.abs()));
            if largest == 0.0 && !direction.iter().any(|d| d.is_nan()) {
                continue;
            }
            let h = CALL_STEP * magnitude / largest;
            let moved = |sign: f64| call.eval(|k| at[k] + sign * h * direction[k]);
            let differences = match (moved(1.0), moved(-1.0)) {
                (Some(plus), Some(minus)) if h.is_finite() => Some((plus, minus)),
                _ => None,
            };
            for (k, o) in out.iter_mut().enumerate() {
                o.d[axis] = differences.as_ref().map_or(f32::NAN, |(p, m)| ((p[k] - m[k]) / (2.0 * h)) as f32);
            }
        }
        Some(out)
    }

    fn nan() -> Grad {
        Grad { v: f32::NAN, d: [f32::NAN; 3] }
    }
}

/// Evaluates a tape and its gradient in f32 at many points at once, with the conventions of
/// [`BulkEvaluator::eval`]; the derivatives are along coordinates 0, 1 and 2.
#[derive(Clone)]
pub struct GradientEval(ChunkedEval<Grad>);

impl BulkEvaluator for GradientEval {
    type Value = Grad;

    fn new(tape: &Tape) -> GradientEval {
        GradientEval(ChunkedEval::new(tape, CHUNK))
    }

    fn for_small_batches(tape: &Tape) -> GradientEval {
        GradientEval(ChunkedEval::new(tape, SMALL_CHUNK))
    }

    fn eval(&mut self, vars: &[&[f32]], params: &[f32], out: &mut [&mut [Grad]]) {
        self.0.eval(vars, params, out)
    }

    fn outputs(&self) -> usize {
        self.0.outputs()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::eval::testing::*;
    use crate::eval::BatchEval;

    /// The step of the f64 reference differences.
    const H: f64 = 1e-5;

    fn gradients(tape: &Tape, points: &[Vec<f32>], params: &[f32]) -> Vec<Vec<Grad>> {
        let n = points[0].len();
        let mut out = vec![vec![Grad::default(); n]; tape.outputs.len()];
        let vars: Vec<&[f32]> = points.iter().map(Vec::as_slice).collect();
        let mut slices: Vec<&mut [Grad]> = out.iter_mut().map(Vec::as_mut_slice).collect();
        GradientEval::new(tape).eval(&vars, params, &mut slices);
        out
    }

    /// Compares every derivative with central differences of `Context::eval` at the points
    /// where the reference is smooth (its one-sided differences agree, so no kink, jump or
    /// pole lies within the step) and f32 stays in range; returns how many derivatives were
    /// compared.
    fn check(case: &Case, points: &[Vec<f32>], params: &[f32], tolerance: f64) -> usize {
        let got = gradients(&case.tape(), points, params);
        let mut compared = 0;
        for i in 0..points[0].len() {
            let point: Vec<f32> = points.iter().map(|c| c[i]).collect();
            if !case.f32_comparable(&point) {
                continue;
            }
            let at = |axis: usize, step: f64| {
                let mut p: Vec<f64> = point.iter().map(|&v| v as f64).collect();
                p[axis] += step;
                let params: Vec<f64> = params.iter().map(|&v| v as f64).collect();
                case.ctx.eval(&case.roots, &p, &params)
            };
            let centre = at(0, 0.0);
            for axis in 0..3 {
                let (plus, minus) = (at(axis, H), at(axis, -H));
                for j in 0..case.roots.len() {
                    let (right, left) = ((plus[j] - centre[j]) / H, (centre[j] - minus[j]) / H);
                    let want = (right + left) / 2.0;
                    let scale = want.abs().max(1.0);
                    if !want.is_finite() || (right - left).abs() > 1e-3 * scale {
                        continue;
                    }
                    let g = got[j][i].d[axis] as f64;
                    assert!(
                        (g - want).abs() <= tolerance * scale,
                        "{}: output {j}, d/dx{axis} at {point:?}: {g} but the reference's differences give {want}",
                        case.name
                    );
                    compared += 1;
                }
            }
        }
        compared
    }

    #[test]
    fn every_operation_has_the_derivative_of_the_reference() {
        let mut rng = Rng::new(21);
        for case in op_cases() {
            let points = rng.points(3, 1000, |r| r.uniform(-3.0, 3.0));
            let compared = check(&case, &points, &[], 1e-4);
            assert!(compared >= 300, "{}: only {compared} derivatives compared", case.name);
        }
    }

    #[test]
    fn selects_and_calls_have_the_derivative_of_the_reference() {
        let mut rng = Rng::new(22);
        let points = rng.points(3, 1000, |r| r.uniform(-3.0, 3.0));
        assert!(check(&select_case(), &points, &[], 1e-4) >= 3000);
        // Calls are differentiated by differences themselves, in f64 but at f32 inputs.
        assert!(check(&call_case(), &points, &[1.5], 1e-3) >= 10000);
    }

    #[test]
    fn the_shared_models_have_the_derivative_of_the_reference() {
        for (name, model) in vm_models() {
            let case = Case { name, ctx: model.ctx, roots: vec![model.root] };
            let mut rng = Rng::new(23);
            let points = rng.points(3, 500, |r| r.uniform(-1.0, 1.0));
            let compared = check(&case, &points, &[], 1e-3);
            assert!(compared >= 400, "{}: only {compared} derivatives compared", case.name);
        }
    }

    #[test]
    fn values_are_the_batch_values() {
        let mut rng = Rng::new(24);
        let mut cases = op_cases();
        cases.extend([select_case(), call_case()]);
        for case in cases {
            let tape = case.tape();
            let points = rng.points(3, 300, Rng::edgy);
            let grads = gradients(&tape, &points, &[2.0]);
            let mut values = vec![vec![0.0f32; 300]; tape.outputs.len()];
            let vars: Vec<&[f32]> = points.iter().map(Vec::as_slice).collect();
            let mut slices: Vec<&mut [f32]> = values.iter_mut().map(Vec::as_mut_slice).collect();
            BatchEval::new(&tape).eval(&vars, &[2.0], &mut slices);
            for (g, v) in grads.iter().zip(&values) {
                assert!(g.iter().zip(v).all(|(g, v)| g.v.to_bits() == v.to_bits()), "{}", case.name);
            }
        }
    }

    #[test]
    fn r_functions_pass_each_gradient_once_at_the_origin() {
        let mut ctx = crate::ir::Context::new();
        let (x, y) = (ctx.var(0), ctx.var(1));
        let union = ctx.binary(BinaryOp::RUnion, x, y);
        let intersection = ctx.binary(BinaryOp::RIntersection, x, y);
        let tape = Tape::new(&ctx, &[union, intersection]);
        let got = gradients(&tape, &[vec![0.0, 3.0], vec![0.0, 4.0], vec![0.0, 0.0]], &[]);
        // At f1 = f2 = 0: the slopes (1, 1) of f1 + f2, the value there.
        assert_eq!(got[0][0], Grad { v: 0.0, d: [1.0, 1.0, 0.0] });
        assert_eq!(got[1][0], Grad { v: 0.0, d: [1.0, 1.0, 0.0] });
        // At (3, 4), r = 5: 1 + (0.6, 0.8) and 1 - (0.6, 0.8).
        let near = |g: Grad, want: [f32; 2]| {
            (g.d[0] - want[0]).abs() < 1e-6 && (g.d[1] - want[1]).abs() < 1e-6 && g.d[2] == 0.0
        };
        assert!(near(got[0][1], [1.6, 1.8]) && got[0][1].v == 12.0, "{:?}", got[0][1]);
        assert!(near(got[1][1], [0.4, 0.2]) && got[1][1].v == 2.0, "{:?}", got[1][1]);
    }

    #[test]
    fn constant_operands_contribute_nothing() {
        let mut ctx = crate::ir::Context::new();
        let (x, p) = (ctx.var(0), ctx.param(0));
        let root = ctx.unary(UnaryOp::Sqrt, p);
        let sum = ctx.binary(BinaryOp::Add, root, x);
        let got = gradients(&Tape::new(&ctx, &[sum]), &[vec![0.5; 3]], &[0.0]);
        assert_eq!(got[0], vec![Grad { v: 0.5, d: [1.0, 0.0, 0.0] }; 3]);
    }
}
