//! Tape simplification: given the [`Choice`]s an interval evaluation made over a box, a shorter
//! tape that computes the same outputs everywhere in that box: each decided `min`, `max` or
//! `select` becomes the operand it takes, instructions no output needs any more are dropped,
//! and registers are allocated afresh.
//!
//! A forward pass renames registers into values (a decided choice is the value of its chosen
//! operand, so it costs nothing); a backward pass keeps the instructions whose values are
//! read and gives each value a register from its last read back to its definition, freeing it
//! there, so registers are reused as densely as [`Tape::new`] reuses them. The result keeps
//! the original's `vars` and `params` counts, so callers pass the same slices.

use crate::interval::Choice;
use crate::ir::BinaryOp;
use crate::tape::{Instr, Op, Reg, Tape, TapeCall};

/// A value of the forward pass: instruction `i`'s result is value `i`, and a call's outputs
/// get values after the instructions'.
type Value = u32;

/// The value of a register read before anything wrote it (only in a malformed tape); it
/// becomes a NaN constant.
const UNDEFINED: Value = Value::MAX;

const NO_REG: Reg = Reg::MAX;

/// Reusable work space for [`Simplifier::simplify`], so simplifying tile after tile does not
/// allocate more than the result.
#[derive(Default)]
pub struct Simplifier {
    /// The value each original register holds at the current point of the forward pass.
    current: Vec<Value>,
    /// Per instruction: its operand values, or `None` for an instruction replaced by its
    /// chosen operand. A call's are `[start in call_args, first output value, _]`.
    args: Vec<Option<[Value; 3]>>,
    call_args: Vec<Value>,
    /// The new register of each value that is read (`NO_REG` for the others); the last slot
    /// is `UNDEFINED`'s.
    reg_of: Vec<Reg>,
    free: Vec<Reg>,
    high_water: Reg,
}

/// Simplifies `tape` by `choices` (indexed by instruction; missing ones are `Both`).
pub fn simplify(tape: &Tape, choices: &[Choice]) -> Tape {
    Simplifier::default().simplify(tape, choices)
}

impl Simplifier {
    pub fn new() -> Simplifier {
        Simplifier::default()
    }

    pub fn simplify(&mut self, tape: &Tape, choices: &[Choice]) -> Tape {
        let values = self.rename(tape, choices);
        self.reg_of.clear();
        self.reg_of.resize(values as usize + 1, NO_REG);
        self.free.clear();
        self.high_water = 0;

        let outputs: Vec<Value> = tape.outputs.iter().map(|&r| self.current_of(r)).collect();
        for &v in &outputs {
            self.ensure_reg(v);
        }
        // Built backwards, then reversed.
        let mut instrs: Vec<Instr> = Vec::new();
        let mut calls: Vec<TapeCall> = Vec::new();
        let renamed = std::mem::take(&mut self.args);
        for (i, (instr, args)) in tape.instrs.iter().zip(&renamed).enumerate().rev() {
            let Some(args) = *args else { continue };
            if let Op::Call(c) = instr.op {
                let call = &tape.calls[c as usize];
                let first = args[1];
                let outputs: Vec<Option<Reg>> = (0..call.outputs.len() as Value)
                    .map(|k| Some(self.reg_of[(first + k) as usize]).filter(|&r| r != NO_REG))
                    .collect();
                let Some(&Some(out)) = outputs.iter().find(|r| r.is_some()) else { continue };
                // Inputs take registers while the outputs still hold theirs, so they differ
                // (a call reads all its inputs before writing, point by point).
                let start = args[0] as usize;
                let inputs: Vec<Reg> = (start..start + call.inputs.len()).map(|j| self.ensure_reg(self.call_args[j])).collect();
                self.free.extend(outputs.iter().flatten());
                calls.push(TapeCall { function: call.function, layout: call.layout.clone(), inputs, outputs });
                instrs.push(Instr { out, op: Op::Call(calls.len() as u32 - 1) });
                continue;
            }
            let out = self.reg_of[i];
            if out == NO_REG {
                continue;
            }
            // Freed before the operands take registers, so the result may share one of theirs.
            self.free.push(out);
            let op = match instr.op {
                Op::Var(k) => Op::Var(k),
                Op::Param(k) => Op::Param(k),
                Op::Const(v) => Op::Const(v),
                Op::Unary(op, _) => Op::Unary(op, self.ensure_reg(args[0])),
                Op::Binary(op, _, _) => {
                    let a = self.ensure_reg(args[0]);
                    Op::Binary(op, a, self.ensure_reg(args[1]))
                }
                Op::Select(..) => {
                    let c = self.ensure_reg(args[0]);
                    let a = self.ensure_reg(args[1]);
                    Op::Select(c, a, self.ensure_reg(args[2]))
                }
                Op::Call(_) => unreachable!("handled above"),
            };
            instrs.push(Instr { out, op });
        }
        self.args = renamed;
        let undefined_reg = self.reg_of[self.slot(UNDEFINED)];
        if undefined_reg != NO_REG {
            instrs.push(Instr { out: undefined_reg, op: Op::Const(f64::NAN) });
        }
        instrs.reverse();
        calls.reverse();
        let call_count = calls.len() as u32;
        for instr in &mut instrs {
            if let Op::Call(c) = &mut instr.op {
                *c = call_count - 1 - *c;
            }
        }
        let outputs = outputs.iter().map(|&v| self.reg_of[self.slot(v)]).collect();
        Tape { instrs, num_regs: self.high_water as usize, outputs, calls, vars: tape.vars, params: tape.params }
    }

    /// The forward pass: fills `current`, `args` and `call_args`, and returns how many values
    /// there are.
    fn rename(&mut self, tape: &Tape, choices: &[Choice]) -> Value {
        self.current.clear();
        self.current.resize(tape.num_regs, UNDEFINED);
        self.args.clear();
        self.call_args.clear();
        let mut values = tape.instrs.len() as Value;
        for (i, instr) in tape.instrs.iter().enumerate() {
            let choice = choices.get(i).copied().unwrap_or(Choice::Both);
            let chosen = |a: Value, b: Value| match choice {
                Choice::Left => Some(a),
                Choice::Right => Some(b),
                Choice::Both => None,
            };
            let (args, value) = match instr.op {
                Op::Var(_) | Op::Param(_) | Op::Const(_) => (Some([0; 3]), i as Value),
                Op::Unary(_, a) => (Some([self.current_of(a), 0, 0]), i as Value),
                Op::Binary(op, a, b) => {
                    let (a, b) = (self.current_of(a), self.current_of(b));
                    match chosen(a, b).filter(|_| matches!(op, BinaryOp::Min | BinaryOp::Max)) {
                        Some(v) => (None, v),
                        None => (Some([a, b, 0]), i as Value),
                    }
                }
                Op::Select(c, a, b) => {
                    let (c, a, b) = (self.current_of(c), self.current_of(a), self.current_of(b));
                    match chosen(a, b) {
                        Some(v) => (None, v),
                        None => (Some([c, a, b]), i as Value),
                    }
                }
                Op::Call(c) => {
                    // A call naming no call of the tape writes nothing and is dropped.
                    let args = tape.calls.get(c as usize).map(|call| {
                        let start = self.call_args.len() as Value;
                        for &r in &call.inputs {
                            let v = self.current_of(r);
                            self.call_args.push(v);
                        }
                        for (k, r) in call.outputs.iter().enumerate() {
                            if let Some(r) = r {
                                self.set_current(*r, values + k as Value);
                            }
                        }
                        let first = values;
                        values += call.outputs.len() as Value;
                        [start, first, 0]
                    });
                    self.args.push(args);
                    continue;
                }
            };
            self.args.push(args);
            self.set_current(instr.out, value);
        }
        values
    }

    fn current_of(&self, r: Reg) -> Value {
        self.current.get(r as usize).copied().unwrap_or(UNDEFINED)
    }

    fn set_current(&mut self, r: Reg, v: Value) {
        let r = r as usize;
        if r >= self.current.len() {
            self.current.resize(r + 1, UNDEFINED);
        }
        self.current[r] = v;
    }

    /// The index of value `v` in `reg_of`.
    fn slot(&self, v: Value) -> usize {
        if v == UNDEFINED {
            self.reg_of.len() - 1
        } else {
            v as usize
        }
    }

    /// The register of value `v`, taking one (it is read here for the last time, going
    /// forward) if it has none yet.
    fn ensure_reg(&mut self, v: Value) -> Reg {
        let slot = self.slot(v);
        if self.reg_of[slot] == NO_REG {
            self.reg_of[slot] = self.free.pop().unwrap_or_else(|| {
                self.high_water += 1;
                self.high_water - 1
            });
        }
        self.reg_of[slot]
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::interval::tests::{load_vm, points_in_box, random_box, random_dag, Rng};
    use crate::interval::{Interval, IntervalEval};
    use crate::ir::{Call, CallArg, Context, NodeId};

    /// Runs a tape in f64 the plain way.
    fn run(tape: &Tape, vars: &[f64]) -> Vec<f64> {
        let mut regs = vec![f64::NAN; tape.num_regs];
        for instr in &tape.instrs {
            let v = match instr.op {
                Op::Var(k) => vars[k as usize],
                Op::Param(_) => 0.0,
                Op::Const(v) => v,
                Op::Unary(op, a) => op.apply(regs[a as usize]),
                Op::Binary(op, a, b) => op.apply(regs[a as usize], regs[b as usize]),
                Op::Select(c, a, b) => regs[if regs[c as usize] != 0.0 { a } else { b } as usize],
                Op::Call(i) => {
                    let call = &tape.calls[i as usize];
                    let outputs = call.eval(|k| regs[call.inputs[k] as usize]);
                    for (k, r) in call.outputs.iter().enumerate() {
                        if let Some(r) = r {
                            regs[*r as usize] = outputs.as_ref().map_or(f64::NAN, |o| o[k]);
                        }
                    }
                    continue;
                }
            };
            regs[instr.out as usize] = v;
        }
        tape.outputs.iter().map(|&r| regs[r as usize]).collect()
    }

    fn same(a: &[f64], b: &[f64]) -> bool {
        a.len() == b.len() && a.iter().zip(b).all(|(x, y)| x == y || (x.is_nan() && y.is_nan()))
    }

    /// Simplifies over random boxes and compares at points inside; returns the mean ratio of
    /// simplified to original length.
    fn assert_same_in_boxes(tape: &Tape, dims: usize, rng: &mut Rng, boxes: usize, width: Option<f64>) -> f64 {
        let mut eval = IntervalEval::new(tape);
        let mut simplifier = Simplifier::new();
        let mut ratio = 0.0;
        for _ in 0..boxes {
            let area = match width {
                Some(w) => (0..dims)
                    .map(|_| {
                        let c = rng.range(-1.0, 1.0);
                        Interval::new((c - w / 2.0) as f32, (c + w / 2.0) as f32)
                    })
                    .collect(),
                None => random_box(rng, dims),
            };
            eval.eval(&area, &[]);
            let short = simplifier.simplify(tape, eval.choices());
            assert!(short.len() <= tape.len());
            assert!(short.num_regs <= tape.num_regs, "{} registers became {}", tape.num_regs, short.num_regs);
            assert_eq!(short.len() < tape.len(), eval.decided() > 0 || tape.len() == 0, "{area:?}");
            ratio += short.len() as f64 / tape.len().max(1) as f64;
            for p in points_in_box(rng, &area, 10) {
                let (want, got) = (run(tape, &p), run(&short, &p));
                assert!(same(&want, &got), "at {p:?} in {area:?}: {want:?} became {got:?}");
            }
        }
        ratio / boxes as f64
    }

    #[test]
    fn random_models_keep_their_values_in_the_box() {
        let mut rng = Rng(11);
        for _ in 0..300 {
            let (mut ctx, root) = random_dag(&mut rng, 40);
            // A second output and a shared one keep several outputs right.
            let x = ctx.var(0);
            let other = ctx.binary(crate::ir::BinaryOp::Min, root, x);
            let tape = Tape::new(&ctx, &[root, other, root]);
            assert_same_in_boxes(&tape, 3, &mut rng, 20, None);
        }
    }

    #[test]
    fn benchmark_models_shrink_on_small_boxes() {
        let mut rng = Rng(12);
        for name in ["quarter.vm", "hi.vm", "bear.vm", "prospero.vm"] {
            let Some(m) = load_vm(name) else { continue };
            let tape = Tape::new(&m.ctx, &[m.root]);
            let dims = if m.is_3d { 3 } else { 2 };
            assert_same_in_boxes(&tape, dims, &mut rng, 20, None);
            let ratio = assert_same_in_boxes(&tape, dims, &mut rng, 20, Some(1.0 / 64.0));
            if name == "prospero.vm" {
                assert!(ratio < 0.1, "prospero's tape only shrank to {ratio} of its length");
            }
        }
    }

    #[test]
    fn registers_stay_few_and_calls_survive() {
        let mut ctx = Context::new();
        let p: Vec<NodeId> = (0..3).map(|i| ctx.var(i)).collect();
        let shift = hyperfun::library::lookup("hfShift3D").unwrap();
        let one = ctx.constant(1.0);
        let call = ctx.add_call(Call {
            function: shift,
            args: vec![CallArg::Array(p.clone()), CallArg::Real(one), CallArg::Real(one), CallArg::Real(one)],
        });
        let (mx, my) = (ctx.call_output(call, 1), ctx.call_output(call, 2));
        let sum = ctx.binary(crate::ir::BinaryOp::Add, mx, my);
        // max(x + 10, sum) is the left operand where x > 0; the call is still needed by `sum`
        // as a second output.
        let ten = ctx.constant(10.0);
        let x10 = ctx.binary(crate::ir::BinaryOp::Add, p[0], ten);
        let m = ctx.binary(crate::ir::BinaryOp::Max, x10, p[1]);
        let tape = Tape::new(&ctx, &[m, sum]);
        let mut eval = IntervalEval::new(&tape);
        eval.eval(&[Interval::new(0.0, 1.0), Interval::new(-1.0, 1.0), Interval::new(0.0, 0.0)], &[]);
        let short = simplify(&tape, eval.choices());
        assert_eq!(short.len(), tape.len() - 1);
        assert!(short.num_regs <= tape.num_regs);
        // hfShift3D moves the point by -1 on each axis.
        assert_eq!(run(&short, &[0.5, 0.25, 0.0]), vec![10.5, -1.25]);
    }

    #[test]
    fn malformed_and_empty_tapes_do_not_panic() {
        let empty = Tape::new(&Context::new(), &[]);
        assert!(simplify(&empty, &[]).is_empty());
        // A register read before it is written, and a call that does not exist.
        let tape = Tape {
            instrs: vec![
                Instr { out: 0, op: Op::Binary(crate::ir::BinaryOp::Min, 3, 1) },
                Instr { out: 1, op: Op::Call(7) },
            ],
            num_regs: 2,
            outputs: vec![0, 5],
            calls: Vec::new(),
            vars: 0,
            params: 0,
        };
        let short = simplify(&tape, &[Choice::Both]);
        assert!(run(&short, &[]).iter().all(|v| v.is_nan()));
        let short = simplify(&tape, &[Choice::Left, Choice::Right, Choice::Left]);
        assert_eq!(short.outputs.len(), 2);
    }
}
