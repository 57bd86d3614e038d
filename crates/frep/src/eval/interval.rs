//! The interval evaluator: it runs a tape's [`SsaProgram`] over boxes with the interval
//! arithmetic of [`crate::interval`], [`LANES`] boxes at once (one dispatch per step for all
//! of them, the common operations lane-wise in vector registers), which is how a renderer
//! bounds the four quarters of a tile, and simplifies it by each box's choices with
//! [`SsaProgram::prune`].

use super::IntervalEvaluator;
use crate::interval::{Choice, Interval, Lanes, LANES};
use crate::ssa::{PruneScratch, SsaProgram, SsaStep, Value};
use crate::tape::Tape;

/// The interpreter's [`IntervalEvaluator`].
#[derive(Clone, Debug, Default)]
pub struct IntervalEval {
    program: SsaProgram,
    /// One slot per value; constants are written once, when the program is loaded.
    values: Vec<Lanes>,
    choices: Vec<[Choice; LANES]>,
    decided: [usize; LANES],
    /// The first lane's outputs, for [`IntervalEvaluator::eval`].
    results: Vec<Interval>,
    /// Whether `choices` hold an evaluation of the current program.
    evaluated: bool,
    /// See [`IntervalEvaluator::program_id`].
    program_id: u64,
    scratch: PruneScratch,
}

/// The next [`IntervalEvaluator::program_id`] to hand out.
static NEXT_PROGRAM_ID: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(1);

fn new_program_id() -> u64 {
    NEXT_PROGRAM_ID.fetch_add(1, std::sync::atomic::Ordering::Relaxed)
}

impl IntervalEval {
    /// Sizes the buffers for a newly loaded program, whose constants are written.
    fn loaded(&mut self) {
        let p = &self.program;
        self.choices.resize(p.steps.len(), [Choice::Both; LANES]);
        self.results.resize(p.outputs.len(), Interval::UNKNOWN);
        self.evaluated = false;
    }
}

impl IntervalEvaluator for IntervalEval {
    fn new(tape: &Tape) -> IntervalEval {
        let mut eval = IntervalEval {
            program: SsaProgram::from_tape(tape),
            program_id: new_program_id(),
            ..IntervalEval::default()
        };
        eval.values.resize(eval.program.values, Lanes::default());
        for (j, &step) in eval.program.steps.iter().enumerate() {
            if let SsaStep::Const(c) = step {
                eval.values[j] = Lanes::splat(Interval::point(c));
            }
        }
        eval.loaded();
        eval
    }

    fn eval(&mut self, vars: &[Interval], params: &[f64]) -> &[Interval] {
        self.eval_lanes(&[vars], params);
        for (result, &v) in self.results.iter_mut().zip(&self.program.outputs) {
            *result = self.values[v as usize].lane(0);
        }
        &self.results
    }

    fn eval_lanes(&mut self, boxes: &[&[Interval]], params: &[f64]) {
        let values = &mut self.values;
        let choices = &mut self.choices;
        let mut decided = [0; LANES];
        let coordinate = |k: u32| {
            let of =
                |i: usize| boxes.get(i.min(boxes.len().saturating_sub(1))).and_then(|b| b.get(k as usize)).copied();
            Lanes::from_fn(|i| of(i).unwrap_or(Interval::constant(0.0)))
        };
        for (j, &step) in self.program.steps.iter().enumerate() {
            let out = j;
            // Each arm stores its own result, which keeps it in registers.
            macro_rules! put {
                ($v:expr) => {{
                    let v = $v;
                    values[out] = v;
                }};
            }
            macro_rules! choose {
                ($e:expr) => {{
                    let (v, c) = $e;
                    choices[j] = c;
                    for (d, c) in decided.iter_mut().zip(c) {
                        *d += (c != Choice::Both) as usize;
                    }
                    values[out] = v;
                }};
            }
            let at = |v: Value| values[v as usize];
            match step {
                SsaStep::Const(_) => {}
                SsaStep::Var(k) => put!(coordinate(k)),
                SsaStep::Param(k) => {
                    put!(Lanes::splat(Interval::point(params.get(k as usize).copied().unwrap_or(0.0))))
                }
                SsaStep::Neg(a) => put!(at(a).neg()),
                SsaStep::Square(a) => put!(at(a).square()),
                SsaStep::Sqrt(a) => put!(at(a).sqrt()),
                SsaStep::Add(a, b) => put!(at(a).add(at(b))),
                SsaStep::Sub(a, b) => put!(at(a).sub(at(b))),
                SsaStep::RUnion(a, b) => put!(at(a).r_union(at(b))),
                SsaStep::RIntersection(a, b) => put!(at(a).neg().r_union(at(b).neg()).neg()),
                SsaStep::Mul(a, b) => put!(at(a).zip(at(b), Interval::mul)),
                SsaStep::Min(a, b) => choose!(at(a).min(at(b))),
                SsaStep::Max(a, b) => choose!(at(a).max(at(b))),
                SsaStep::Unary(op, a) => put!(at(a).map(|v| v.unary(op))),
                SsaStep::Binary(op, a, b) => put!(at(a).zip(at(b), |x, y| x.binary(op, y))),
                SsaStep::Select(c, a, b) => {
                    let (c, a, b) = (at(c), at(a), at(b));
                    choose!(Lanes::choose(|i| Interval::select(c.lane(i), a.lane(i), b.lane(i))))
                }
                SsaStep::Call(c) => {
                    let call = &self.program.calls[c as usize];
                    for &v in call.outputs.iter().flatten() {
                        values[v as usize] = Lanes::splat(Interval::UNKNOWN);
                    }
                    // Calls that write arrays keep them unknown; a few values have bounds.
                    if let [Some(value)] = call.outputs[..] {
                        let lane = |i: usize| {
                            let input = |k: usize| values[call.inputs[k] as usize].lane(i);
                            call.callee.bound(&call.layout, &input).unwrap_or(Interval::UNKNOWN)
                        };
                        values[value as usize] = Lanes::from_fn(lane);
                    }
                }
            }
        }
        self.decided = decided;
        self.evaluated = true;
    }

    fn result(&self, lane: usize, output: usize) -> Interval {
        self.values[self.program.outputs[output] as usize].lane(lane)
    }

    fn choices(&self, lane: usize) -> impl Iterator<Item = Choice> + '_ {
        self.choices.iter().take(if self.evaluated { self.len() } else { 0 }).map(move |c| c[lane])
    }

    fn decided(&self, lane: usize) -> usize {
        if self.evaluated {
            self.decided[lane]
        } else {
            0
        }
    }

    fn len(&self) -> usize {
        self.program.steps.len()
    }

    fn simplify_lanes(&self, targets: &mut [(usize, &mut IntervalEval)]) {
        let Some((_, first)) = targets.first_mut() else { return };
        let mut scratch = std::mem::take(&mut first.scratch);
        let (choices, evaluated) = (&self.choices, self.evaluated);
        let choice = |j: usize| if evaluated { choices[j] } else { [Choice::Both; LANES] };
        let (mut outs, mut values): (Vec<(usize, &mut SsaProgram)>, Vec<&mut Vec<Lanes>>) =
            targets.iter_mut().map(|(lane, eval)| ((*lane, &mut eval.program), &mut eval.values)).unzip();
        // A simplified program has no more values than this one.
        for v in values.iter_mut() {
            v.resize(self.program.values.max(v.len()), Lanes::default());
        }
        let constant = |k: usize, v: Value, c: f64| values[k][v as usize] = Lanes::splat(Interval::point(c));
        self.program.prune(choice, &mut outs, &mut scratch, constant);
        for (lane, eval) in targets.iter_mut() {
            eval.loaded();
            // Deciding nothing removes nothing from a tape's program, or only dead code.
            eval.program_id = if self.decided(*lane) > 0 { new_program_id() } else { self.program_id };
        }
        targets[0].1.scratch = scratch;
    }

    fn program_id(&self) -> u64 {
        self.program_id
    }

    fn tape(&self) -> Tape {
        self.program.to_tape()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::interval::tests::{check, load_vm, points_in_box, random_box, random_dag, Rng};
    use crate::ir::{BinaryOp, Context, NodeId};

    fn assert_tape_bounds(ctx: &Context, root: NodeId, dims: usize, rng: &mut Rng, boxes: usize) {
        let tape = Tape::new(ctx, &[root]);
        let mut eval = IntervalEval::new(&tape);
        for _ in 0..boxes {
            let area = random_box(rng, dims);
            let r = eval.eval(&area, &[])[0];
            check(r);
            for p in points_in_box(rng, &area, 20) {
                let v = ctx.eval(&[root], &p, &[])[0];
                assert!(r.contains(v), "at {p:?} in {area:?}: {v} outside {r:?}");
            }
        }
    }

    #[test]
    fn random_models_with_every_op_are_bounded() {
        let mut rng = Rng(4);
        for _ in 0..300 {
            let (ctx, root) = random_dag(&mut rng, 30);
            assert_tape_bounds(&ctx, root, 3, &mut rng, 20);
        }
    }

    #[test]
    fn the_benchmark_models_are_bounded() {
        let mut rng = Rng(5);
        for name in ["quarter.vm", "hi.vm", "tanglecube.vm", "bear.vm", "colonnade.vm", "prospero.vm"] {
            let Some(m) = load_vm(name) else { continue };
            assert_tape_bounds(&m.ctx, m.root, if m.is_3d { 3 } else { 2 }, &mut rng, 40);
        }
    }

    #[test]
    fn calls_are_unknown_and_missing_inputs_are_zero() {
        let mut ctx = Context::new();
        let p: Vec<NodeId> = (0..3).map(|i| ctx.var(i)).collect();
        let zero = ctx.constant(0.0);
        let call = ctx.add_call(crate::ir::Call {
            callee: &crate::callee::testing::Sphere,
            args: vec![
                crate::ir::CallArg::Array(p),
                crate::ir::CallArg::Array(vec![zero; 3]),
                crate::ir::CallArg::Real(zero),
            ],
        });
        let f = ctx.call_output(call, 0);
        let a = ctx.param(0);
        let y = ctx.var(1);
        let sum = ctx.binary(BinaryOp::Add, a, y);
        let tape = Tape::new(&ctx, &[f, sum]);
        let mut eval = IntervalEval::new(&tape);
        let r = eval.eval(&[Interval::new(0.0, 1.0)], &[]);
        assert_eq!(r[0], Interval::UNKNOWN);
        assert_eq!(r[1], Interval::constant(0.0));
        let empty = Tape::new(&Context::new(), &[]);
        assert!(IntervalEval::new(&empty).eval(&[], &[]).is_empty());
    }
}
