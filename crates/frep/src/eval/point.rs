//! Point evaluation in f64: one point at a time, straight off the tape, with exactly the
//! meaning of [`crate::ir::Context::eval`] (the same `apply` functions, in the same order).

use super::PointEvaluator;
use crate::tape::{Op, Tape};

/// Evaluates a tape at one point at a time in f64.
#[derive(Clone, Debug)]
pub struct PointEval {
    tape: Tape,
    regs: Vec<f64>,
    outputs: Vec<f64>,
}

impl PointEvaluator for PointEval {
    fn new(tape: &Tape) -> PointEval {
        PointEval { tape: tape.clone(), regs: vec![f64::NAN; tape.num_regs], outputs: vec![0.0; tape.outputs.len()] }
    }

    fn eval(&mut self, vars: &[f64], params: &[f64]) -> &[f64] {
        let regs = &mut self.regs;
        let read = |regs: &[f64], r: u32| regs.get(r as usize).copied().unwrap_or(f64::NAN);
        for instr in &self.tape.instrs {
            let v = match instr.op {
                Op::Var(k) => vars.get(k as usize).copied().unwrap_or(0.0),
                Op::Param(k) => params.get(k as usize).copied().unwrap_or(0.0),
                Op::Const(c) => c,
                Op::Unary(op, a) => op.apply(read(regs, a)),
                Op::Binary(op, a, b) => op.apply(read(regs, a), read(regs, b)),
                Op::Select(c, a, b) => {
                    if read(regs, c) != 0.0 {
                        read(regs, a)
                    } else {
                        read(regs, b)
                    }
                }
                Op::Call(i) => {
                    let Some(call) = self.tape.calls.get(i as usize) else { continue };
                    let values = call.eval(|k| call.inputs.get(k).map_or(f64::NAN, |&r| read(regs, r)));
                    for (k, r) in call.outputs.iter().enumerate() {
                        if let Some(slot) = r.and_then(|r| regs.get_mut(r as usize)) {
                            *slot = values.as_ref().and_then(|v| v.get(k).copied()).unwrap_or(f64::NAN);
                        }
                    }
                    continue;
                }
            };
            if let Some(slot) = regs.get_mut(instr.out as usize) {
                *slot = v;
            }
        }
        for (o, &r) in self.outputs.iter_mut().zip(&self.tape.outputs) {
            *o = read(regs, r);
        }
        &self.outputs
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::eval::testing::*;
    use crate::ir::{BinaryOp, Context};

    /// Bitwise equality, with every NaN equal to every other.
    fn same(a: f64, b: f64) -> bool {
        a.to_bits() == b.to_bits() || (a.is_nan() && b.is_nan())
    }

    /// Checks `PointEval` against `Context::eval` exactly at `n` points from `coordinate`.
    fn check(case: &Case, dims: usize, n: usize, params: &[f64], rng: &mut Rng, coordinate: impl Fn(&mut Rng) -> f64) {
        let mut eval = PointEval::new(&case.tape());
        for _ in 0..n {
            let point: Vec<f64> = (0..dims).map(|_| coordinate(rng)).collect();
            let expected = case.ctx.eval(&case.roots, &point, params);
            let got = eval.eval(&point, params);
            assert_eq!(got.len(), expected.len());
            for (j, (g, e)) in got.iter().zip(&expected).enumerate() {
                assert!(same(*g, *e), "{}: output {j} at {point:?}: PointEval {g} but Context::eval {e}", case.name);
            }
        }
    }

    /// Mostly full-precision f64 values, sometimes the edge values.
    fn f64_coordinate(rng: &mut Rng) -> f64 {
        if rng.next().is_multiple_of(2) {
            rng.edgy() as f64
        } else {
            (rng.next() >> 11) as f64 / (1u64 << 53) as f64 * 20.0 - 10.0
        }
    }

    #[test]
    fn every_operation_equals_the_reference_exactly() {
        let mut rng = Rng::new(11);
        for case in op_cases() {
            check(&case, 2, 3000, &[], &mut rng, f64_coordinate);
        }
    }

    #[test]
    fn selects_calls_and_several_outputs_equal_the_reference_exactly() {
        let mut rng = Rng::new(12);
        check(&select_case(), 3, 3000, &[], &mut rng, f64_coordinate);
        check(&call_case(), 3, 3000, &[1.5], &mut rng, |r| r.uniform(-3.0, 3.0) as f64);
    }

    #[test]
    fn the_shared_models_equal_the_reference_exactly() {
        let mut rng = Rng::new(13);
        for (name, model) in vm_models() {
            let case = Case { name, ctx: model.ctx, roots: vec![model.root] };
            check(&case, 3, 300, &[], &mut rng, |r| r.uniform(-1.0, 1.0) as f64);
        }
    }

    #[test]
    fn missing_inputs_read_zero() {
        let mut ctx = Context::new();
        let (z, p) = (ctx.var(2), ctx.param(1));
        let sum = ctx.binary(BinaryOp::Add, z, p);
        let c = ctx.constant(-4.0);
        let mut eval = PointEval::new(&Tape::new(&ctx, &[sum, c]));
        assert_eq!(eval.eval(&[1.0], &[]), &[0.0, -4.0]);
        assert_eq!(eval.eval(&[1.0, 2.0, 3.0], &[5.0, 6.0]), &[9.0, -4.0]);
        assert!(PointEval::new(&Tape::new(&Context::new(), &[])).eval(&[], &[]).is_empty());
    }
}
