//! The SSA program that simplification and interval evaluation share: a tape with every
//! register renamed to the value it holds, so each value has one slot ([`SsaProgram`]). The
//! interval evaluator runs it; given the [`Choice`]s an evaluation made over its boxes,
//! [`SsaProgram::prune`] keeps what the outputs still need in each box (a decided `min`, `max`
//! or `select` is its chosen operand's value, and whatever only the other operand needed goes),
//! for up to four boxes in two linear passes and with no register allocation, so a renderer can
//! simplify tile after tile; [`SsaProgram::to_tape`] allocates registers afresh (each value
//! from its last read back to its definition) and gives a [`Tape`] for the other evaluators.
//!
//! The R-functions (`RUnion`, `RIntersection`) decide nothing: `a + b + sqrt(a² + b²)` is `a`
//! only where `a = 0` and `b <= 0` (the intersection likewise), so over no box with volume is
//! it exactly an operand; their steps stay, bounded exactly by interval evaluation.

use crate::callee::{ArgLayout, Callee};
use crate::interval::{Choice, LANES};
use crate::ir::{BinaryOp, UnaryOp};
use crate::tape::{Instr, Op, Reg, Tape};

pub(crate) type Value = u32;

/// One step of a program; operands are values. The operations Prospero-like models and
/// HyperFun's set operations are made of have their own variants, so interval evaluation
/// dispatches them directly.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) enum SsaStep {
    Const(f64),
    Var(u32),
    Param(u32),
    Neg(Value),
    Square(Value),
    Sqrt(Value),
    Add(Value, Value),
    Sub(Value, Value),
    Mul(Value, Value),
    Min(Value, Value),
    Max(Value, Value),
    RUnion(Value, Value),
    RIntersection(Value, Value),
    Unary(UnaryOp, Value),
    Binary(BinaryOp, Value, Value),
    Select(Value, Value, Value),
    /// A library call, by index into [`SsaProgram::calls`]; it writes the values listed there.
    Call(u32),
}

impl SsaStep {
    /// The step of a tape operation whose operands are already values.
    fn from_op(op: &Op) -> SsaStep {
        match *op {
            Op::Var(k) => SsaStep::Var(k),
            Op::Param(k) => SsaStep::Param(k),
            Op::Const(v) => SsaStep::Const(v),
            Op::Unary(UnaryOp::Neg, a) => SsaStep::Neg(a),
            Op::Unary(UnaryOp::Square, a) => SsaStep::Square(a),
            Op::Unary(UnaryOp::Sqrt, a) => SsaStep::Sqrt(a),
            Op::Unary(op, a) => SsaStep::Unary(op, a),
            Op::Binary(BinaryOp::Add, a, b) => SsaStep::Add(a, b),
            Op::Binary(BinaryOp::Sub, a, b) => SsaStep::Sub(a, b),
            Op::Binary(BinaryOp::Mul, a, b) => SsaStep::Mul(a, b),
            Op::Binary(BinaryOp::Min, a, b) => SsaStep::Min(a, b),
            Op::Binary(BinaryOp::Max, a, b) => SsaStep::Max(a, b),
            Op::Binary(BinaryOp::RUnion, a, b) => SsaStep::RUnion(a, b),
            Op::Binary(BinaryOp::RIntersection, a, b) => SsaStep::RIntersection(a, b),
            Op::Binary(op, a, b) => SsaStep::Binary(op, a, b),
            Op::Select(c, a, b) => SsaStep::Select(c, a, b),
            Op::Call(i) => SsaStep::Call(i),
        }
    }

    /// The tape operation, its operands still values.
    fn to_op(self) -> Op {
        match self {
            SsaStep::Const(v) => Op::Const(v),
            SsaStep::Var(k) => Op::Var(k),
            SsaStep::Param(k) => Op::Param(k),
            SsaStep::Neg(a) => Op::Unary(UnaryOp::Neg, a),
            SsaStep::Square(a) => Op::Unary(UnaryOp::Square, a),
            SsaStep::Sqrt(a) => Op::Unary(UnaryOp::Sqrt, a),
            SsaStep::Unary(op, a) => Op::Unary(op, a),
            SsaStep::Add(a, b) => Op::Binary(BinaryOp::Add, a, b),
            SsaStep::Sub(a, b) => Op::Binary(BinaryOp::Sub, a, b),
            SsaStep::Mul(a, b) => Op::Binary(BinaryOp::Mul, a, b),
            SsaStep::Min(a, b) => Op::Binary(BinaryOp::Min, a, b),
            SsaStep::Max(a, b) => Op::Binary(BinaryOp::Max, a, b),
            SsaStep::RUnion(a, b) => Op::Binary(BinaryOp::RUnion, a, b),
            SsaStep::RIntersection(a, b) => Op::Binary(BinaryOp::RIntersection, a, b),
            SsaStep::Binary(op, a, b) => Op::Binary(op, a, b),
            SsaStep::Select(c, a, b) => Op::Select(c, a, b),
            SsaStep::Call(i) => Op::Call(i),
        }
    }

    /// The same step reading `rename(v)` for each operand `v`.
    fn renamed(self, rename: impl Fn(Value) -> Value) -> SsaStep {
        match self {
            SsaStep::Const(_) | SsaStep::Var(_) | SsaStep::Param(_) | SsaStep::Call(_) => self,
            SsaStep::Neg(a) => SsaStep::Neg(rename(a)),
            SsaStep::Square(a) => SsaStep::Square(rename(a)),
            SsaStep::Sqrt(a) => SsaStep::Sqrt(rename(a)),
            SsaStep::Unary(op, a) => SsaStep::Unary(op, rename(a)),
            SsaStep::Add(a, b) => SsaStep::Add(rename(a), rename(b)),
            SsaStep::Sub(a, b) => SsaStep::Sub(rename(a), rename(b)),
            SsaStep::Mul(a, b) => SsaStep::Mul(rename(a), rename(b)),
            SsaStep::Min(a, b) => SsaStep::Min(rename(a), rename(b)),
            SsaStep::Max(a, b) => SsaStep::Max(rename(a), rename(b)),
            SsaStep::RUnion(a, b) => SsaStep::RUnion(rename(a), rename(b)),
            SsaStep::RIntersection(a, b) => SsaStep::RIntersection(rename(a), rename(b)),
            SsaStep::Binary(op, a, b) => SsaStep::Binary(op, rename(a), rename(b)),
            SsaStep::Select(c, a, b) => SsaStep::Select(rename(c), rename(a), rename(b)),
        }
    }
}

/// A library call of a program: what [`crate::tape::TapeCall`] says, with values for
/// registers.
#[derive(Clone, Debug)]
pub(crate) struct SsaCall {
    pub(crate) callee: &'static dyn Callee,
    pub(crate) layout: Vec<ArgLayout>,
    pub(crate) inputs: Vec<Value>,
    /// The values written: the call's value, then the items of the written arrays; `None`
    /// for an output nothing reads.
    pub(crate) outputs: Vec<Option<Value>>,
}

/// A tape in SSA form: step `j` writes value `j`, and the outputs of library calls are the
/// values after the steps (a call step's own value is unused), so values number
/// `0..values`.
#[derive(Clone, Debug, Default)]
pub(crate) struct SsaProgram {
    pub(crate) steps: Vec<SsaStep>,
    pub(crate) calls: Vec<SsaCall>,
    pub(crate) outputs: Vec<Value>,
    pub(crate) values: usize,
    x_dim: usize,
    a_dim: usize,
}

/// While a program is read from a tape, call output `k` is `CALL_OUTPUT | k`, renumbered to
/// follow the steps once they are all known.
const CALL_OUTPUT: Value = 1 << 31;

/// `op` with each register operand `r` replaced by `rename(r)`, in operand order.
fn rename_operands(op: &Op, mut rename: impl FnMut(Reg) -> Reg) -> Op {
    match *op {
        Op::Unary(op, a) => Op::Unary(op, rename(a)),
        Op::Binary(op, a, b) => {
            let a = rename(a);
            Op::Binary(op, a, rename(b))
        }
        Op::Select(c, a, b) => {
            let c = rename(c);
            let a = rename(a);
            Op::Select(c, a, rename(b))
        }
        ref other => other.clone(),
    }
}

/// `tape` with only its first `count` outputs and the instructions they need; each output has
/// the value it has in `tape`, bit for bit.
pub fn leading_outputs(tape: &Tape, count: usize) -> Tape {
    let mut program = SsaProgram::from_tape(tape);
    program.outputs.truncate(count);
    program.to_tape()
}

/// Registers for values, allocated backwards from each value's last read.
struct Registers {
    reg_of: Vec<Reg>,
    free: Vec<Reg>,
    high_water: Reg,
}

impl Registers {
    /// The register of `v`, taking one if it has none yet.
    fn ensure(&mut self, v: Value) -> Reg {
        if self.reg_of[v as usize] == NO_REG {
            self.reg_of[v as usize] = self.free.pop().unwrap_or_else(|| {
                self.high_water += 1;
                self.high_water - 1
            });
        }
        self.reg_of[v as usize]
    }
}

/// Work space of [`SsaProgram::prune`], kept between calls: for each value, the lanes whose
/// outputs need it (a bit each) and its number in each lane's program.
#[derive(Clone, Debug, Default)]
pub(crate) struct PruneScratch {
    live: Vec<u8>,
    renamed: Vec<[Value; LANES]>,
}

/// The lanes (bits) whose choice is `Left`, and those whose choice is `Right`.
fn sides(choices: [Choice; LANES]) -> (u8, u8) {
    choices.iter().enumerate().fold((0, 0), |(left, right), (i, c)| match c {
        Choice::Left => (left | 1 << i, right),
        Choice::Right => (left, right | 1 << i),
        Choice::Both => (left, right),
    })
}

/// The lanes set in `mask`.
fn lanes_of(mut mask: u8) -> impl Iterator<Item = usize> {
    std::iter::from_fn(move || {
        let lane = mask.trailing_zeros() as usize;
        mask &= mask.wrapping_sub(1);
        (lane < LANES).then_some(lane)
    })
}

const NO_REG: Reg = Reg::MAX;

impl SsaProgram {
    /// Renames the registers of `tape` into values. A register read before anything writes
    /// it (only in a malformed tape) reads NaN, and a call naming no call of the tape writes
    /// nothing.
    pub(crate) fn from_tape(tape: &Tape) -> SsaProgram {
        let mut p = SsaProgram { x_dim: tape.x_dim, a_dim: tape.a_dim, ..SsaProgram::default() };
        let mut current: Vec<Option<Value>> = vec![None; tape.num_regs];
        let mut undefined = None;
        let mut read =
            |p: &mut SsaProgram, current: &[Option<Value>], r: Reg| match current.get(r as usize).copied().flatten() {
                Some(v) => v,
                None => *undefined.get_or_insert_with(|| {
                    p.steps.push(SsaStep::Const(f64::NAN));
                    p.steps.len() as Value - 1
                }),
            };
        let set = |current: &mut Vec<Option<Value>>, r: Reg, v: Value| {
            let r = r as usize;
            if r >= current.len() {
                current.resize(r + 1, None);
            }
            current[r] = Some(v);
        };
        let mut call_outputs = 0;
        for instr in &tape.instrs {
            if let Op::Call(c) = instr.op {
                let Some(call) = tape.calls.get(c as usize) else { continue };
                let inputs = call.inputs.iter().map(|&r| read(&mut p, &current, r)).collect();
                let outputs = call
                    .outputs
                    .iter()
                    .map(|r| {
                        r.map(|r| {
                            let v = CALL_OUTPUT | call_outputs;
                            call_outputs += 1;
                            set(&mut current, r, v);
                            v
                        })
                    })
                    .collect();
                p.calls.push(SsaCall { callee: call.callee, layout: call.layout.clone(), inputs, outputs });
                p.steps.push(SsaStep::Call(p.calls.len() as u32 - 1));
                continue;
            }
            let step = SsaStep::from_op(&rename_operands(&instr.op, |r| read(&mut p, &current, r)));
            p.steps.push(step);
            set(&mut current, instr.out, p.steps.len() as Value - 1);
        }
        p.outputs = tape.outputs.iter().map(|&r| read(&mut p, &current, r)).collect();
        p.number_call_outputs(call_outputs);
        p
    }

    /// Numbers the `count` call outputs, `CALL_OUTPUT | k` so far, after the steps.
    fn number_call_outputs(&mut self, count: Value) {
        let n = self.steps.len() as Value;
        self.values = (n + count) as usize;
        if count == 0 {
            return;
        }
        let number = |v: Value| if v & CALL_OUTPUT != 0 { n + (v & !CALL_OUTPUT) } else { v };
        for step in &mut self.steps {
            *step = step.renamed(number);
        }
        for call in &mut self.calls {
            call.inputs.iter_mut().for_each(|v| *v = number(*v));
            call.outputs.iter_mut().flatten().for_each(|v| *v = number(*v));
        }
        self.outputs.iter_mut().for_each(|v| *v = number(*v));
    }

    /// Writes into each `outs[k].1` the steps the outputs need where lane `outs[k].0`'s
    /// choices hold (`choices(j)` are step `j`'s, a lane each), telling `constant` each
    /// constant kept (`k`, its value there, the number). One backward pass finds what every
    /// lane needs, one forward pass writes the programs.
    pub(crate) fn prune(
        &self,
        choices: impl Fn(usize) -> [Choice; LANES],
        outs: &mut [(usize, &mut SsaProgram)],
        scratch: &mut PruneScratch,
        mut constant: impl FnMut(usize, Value, f64),
    ) {
        let mut slot = [0; LANES];
        let mut lanes = 0u8;
        for (k, (lane, _)) in outs.iter().enumerate() {
            if *lane < LANES {
                slot[*lane] = k;
                lanes |= 1 << lane;
            }
        }
        let live = &mut scratch.live;
        live.clear();
        live.resize(self.values, 0);
        scratch.renamed.resize(self.values, [0; LANES]);
        for &v in &self.outputs {
            live[v as usize] |= lanes;
        }
        let calls_live =
            |live: &[u8], call: &SsaCall| call.outputs.iter().flatten().fold(0, |m, &o| m | live[o as usize]);
        // Backwards: a step makes what it reads live in its lanes; a decided one only its
        // choice.
        for (j, &step) in self.steps.iter().enumerate().rev() {
            let m = live[j];
            macro_rules! mark {
                ($lanes:expr, $($operand:expr),*) => {{
                    $(live[$operand as usize] |= $lanes;)*
                }};
            }
            match step {
                SsaStep::Call(c) => {
                    let call = &self.calls[c as usize];
                    let m = calls_live(live, call);
                    call.inputs.iter().for_each(|&i| live[i as usize] |= m);
                }
                _ if m == 0 => {}
                SsaStep::Const(_) | SsaStep::Var(_) | SsaStep::Param(_) => {}
                SsaStep::Neg(a) | SsaStep::Square(a) | SsaStep::Sqrt(a) | SsaStep::Unary(_, a) => mark!(m, a),
                SsaStep::Min(a, b) | SsaStep::Max(a, b) => {
                    let (left, right) = sides(choices(j));
                    mark!(m & !right, a);
                    mark!(m & !left, b);
                }
                SsaStep::Select(c, a, b) => {
                    let (left, right) = sides(choices(j));
                    mark!(m & !(left | right), c);
                    mark!(m & !right, a);
                    mark!(m & !left, b);
                }
                SsaStep::Add(a, b)
                | SsaStep::Sub(a, b)
                | SsaStep::Mul(a, b)
                | SsaStep::RUnion(a, b)
                | SsaStep::RIntersection(a, b)
                | SsaStep::Binary(_, a, b) => mark!(m, a, b),
            }
        }
        // Forwards: each lane numbers its steps densely (call outputs after them, once
        // counted); a decided step is its choice's value.
        for (_, out) in outs.iter_mut() {
            out.steps.clear();
            out.steps.reserve(self.steps.len());
            out.calls.clear();
            out.x_dim = self.x_dim;
            out.a_dim = self.a_dim;
        }
        let mut call_outputs = [0; LANES];
        let renamed = &mut scratch.renamed;
        for (j, &step) in self.steps.iter().enumerate() {
            if let SsaStep::Call(c) = step {
                let call = &self.calls[c as usize];
                for lane in lanes_of(calls_live(live, call)) {
                    let out = &mut *outs[slot[lane]].1;
                    let inputs = call.inputs.iter().map(|&i| renamed[i as usize][lane]).collect();
                    let outputs = call
                        .outputs
                        .iter()
                        .map(|o| {
                            o.filter(|&o| live[o as usize] >> lane & 1 != 0).map(|o| {
                                renamed[o as usize][lane] = CALL_OUTPUT | call_outputs[lane];
                                call_outputs[lane] += 1;
                                renamed[o as usize][lane]
                            })
                        })
                        .collect();
                    out.calls.push(SsaCall { callee: call.callee, layout: call.layout.clone(), inputs, outputs });
                    out.steps.push(SsaStep::Call(out.calls.len() as u32 - 1));
                }
                continue;
            }
            let m = live[j];
            if m == 0 {
                continue;
            }
            let ((left, right), chosen) = match step {
                SsaStep::Min(a, b) | SsaStep::Max(a, b) | SsaStep::Select(_, a, b) => (sides(choices(j)), [a, b]),
                _ => ((0, 0), [0, 0]),
            };
            for lane in lanes_of(m) {
                if (left | right) >> lane & 1 != 0 {
                    let operand = chosen[(right >> lane & 1) as usize];
                    renamed[j][lane] = renamed[operand as usize][lane];
                    continue;
                }
                let out = &mut *outs[slot[lane]].1;
                let new = out.steps.len() as Value;
                if let SsaStep::Const(c) = step {
                    constant(slot[lane], new, c);
                }
                out.steps.push(step.renamed(|u| renamed[u as usize][lane]));
                renamed[j][lane] = new;
            }
        }
        for (lane, out) in outs.iter_mut() {
            let lane = *lane;
            out.outputs.clear();
            out.outputs.extend(self.outputs.iter().map(|&v| renamed[v as usize][lane]));
            out.number_call_outputs(call_outputs[lane]);
        }
    }

    /// The program as a register tape: each value gets a register from its last read back to
    /// its definition, where the register is freed for earlier values.
    pub(crate) fn to_tape(&self) -> Tape {
        let mut regs = Registers { reg_of: vec![NO_REG; self.values], free: Vec::new(), high_water: 0 };
        for &v in &self.outputs {
            regs.ensure(v);
        }
        // Built backwards, then reversed.
        let mut instrs: Vec<Instr> = Vec::new();
        let mut calls = Vec::new();
        for (v, &step) in self.steps.iter().enumerate().rev() {
            if let SsaStep::Call(c) = step {
                let call = &self.calls[c as usize];
                let outputs: Vec<Option<Reg>> =
                    call.outputs.iter().map(|o| o.map(|o| regs.reg_of[o as usize]).filter(|&r| r != NO_REG)).collect();
                let Some(&Some(out)) = outputs.iter().find(|r| r.is_some()) else { continue };
                // Inputs take registers while the outputs still hold theirs, so they differ
                // (a call reads all its inputs before writing, point by point).
                let inputs = call.inputs.iter().map(|&i| regs.ensure(i)).collect();
                regs.free.extend(outputs.iter().flatten());
                calls.push(crate::tape::TapeCall { callee: call.callee, layout: call.layout.clone(), inputs, outputs });
                instrs.push(Instr { out, op: Op::Call(calls.len() as u32 - 1) });
                continue;
            }
            let out = regs.reg_of[v];
            if out == NO_REG {
                continue;
            }
            // Freed before the operands take registers, so the result may share one.
            regs.free.push(out);
            let op = rename_operands(&step.to_op(), |u| regs.ensure(u));
            instrs.push(Instr { out, op });
        }
        instrs.reverse();
        calls.reverse();
        let call_count = calls.len() as u32;
        for instr in &mut instrs {
            if let Op::Call(c) = &mut instr.op {
                *c = call_count - 1 - *c;
            }
        }
        let outputs = self.outputs.iter().map(|&v| regs.reg_of[v as usize]).collect();
        Tape { instrs, num_regs: regs.high_water as usize, outputs, calls, x_dim: self.x_dim, a_dim: self.a_dim }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::callee::testing::Shift;
    use crate::eval::{IntervalEval, IntervalEvaluator, PointEval, PointEvaluator};
    use crate::interval::tests::{load_vm, points_in_box, random_box, random_dag, Rng};
    use crate::interval::{Interval, LANES};
    use crate::ir::{Call, CallArg, Context, NodeId};

    /// The tape's outputs at a point, in f64.
    fn run(tape: &Tape, vars: &[f64]) -> Vec<f64> {
        PointEval::new(tape).eval(vars, &[]).to_vec()
    }

    fn same(a: &[f64], b: &[f64]) -> bool {
        a.len() == b.len() && a.iter().zip(b).all(|(x, y)| x == y || (x.is_nan() && y.is_nan()))
    }

    /// Simplifies over random boxes (of edge `width`, or any; four at a time, one a lane) and
    /// compares the tapes at points inside, and a simplification of the simplified program
    /// too; returns the mean ratio of simplified to original length.
    fn assert_same_in_boxes(tape: &Tape, dims: usize, rng: &mut Rng, rounds: usize, width: Option<f64>) -> f64 {
        let mut eval = IntervalEval::new(tape);
        let mut single = IntervalEval::new(tape);
        assert_ne!(eval.program_id(), single.program_id());
        let (mut simplified, mut twice) = (IntervalEval::default(), IntervalEval::default());
        assert!(
            same(&run(&eval.tape(), &vec![0.5; dims]), &run(tape, &vec![0.5; dims])),
            "the program's own tape differs"
        );
        let mut ratio = 0.0;
        for _ in 0..rounds {
            let boxes: Vec<Vec<Interval>> = (0..LANES)
                .map(|_| match width {
                    Some(w) => (0..dims)
                        .map(|_| {
                            let c = rng.range(-1.0, 1.0);
                            Interval::new((c - w / 2.0) as f32, (c + w / 2.0) as f32)
                        })
                        .collect(),
                    None => random_box(rng, dims),
                })
                .collect();
            let views: Vec<&[Interval]> = boxes.iter().map(Vec::as_slice).collect();
            eval.eval_lanes(&views, &[]);
            for (lane, area) in boxes.iter().enumerate() {
                // A lane is the box evaluated alone.
                let alone = single.eval(area, &[]).to_vec();
                let lanes: Vec<Interval> = (0..alone.len()).map(|k| eval.result(lane, k)).collect();
                assert_eq!(lanes, alone, "lane {lane} of {boxes:?}");
                assert!(eval.choices(lane).eq(single.choices(0)), "lane {lane}'s choices");
                eval.simplify_into(lane, &mut simplified);
                assert_eq!(simplified.len() < eval.len(), eval.decided(lane) > 0, "{area:?}");
                // The same function everywhere keeps the id.
                assert_eq!(simplified.program_id() == eval.program_id(), eval.decided(lane) == 0);
                // Evaluating the simplified program on a smaller box and simplifying again.
                let inner: Vec<Interval> =
                    area.iter().map(|v| Interval::new(v.lo, v.lo + (v.hi - v.lo) / 2.0)).collect();
                simplified.eval(&inner, &[]);
                simplified.simplify_into(0, &mut twice);
                let short = single.simplify(0);
                assert!(short.len() <= tape.len());
                assert!(short.num_regs <= tape.num_regs, "{} registers became {}", tape.num_regs, short.num_regs);
                ratio += short.len() as f64 / tape.len().max(1) as f64;
                for p in points_in_box(rng, area, 10) {
                    let (want, got) = (run(tape, &p), run(&short, &p));
                    assert!(same(&want, &got), "at {p:?} in {area:?}: {want:?} became {got:?}");
                }
                let shorter = twice.tape();
                for p in points_in_box(rng, &inner, 10) {
                    let (want, got) = (run(tape, &p), run(&shorter, &p));
                    assert!(same(&want, &got), "at {p:?} in {inner:?}: {want:?} became {got:?}");
                }
            }
        }
        ratio / (rounds * LANES) as f64
    }

    #[test]
    fn random_models_keep_their_values_in_the_box() {
        let mut rng = Rng(11);
        for _ in 0..300 {
            let (mut ctx, root) = random_dag(&mut rng, 40);
            // A second output and a repeated one keep several outputs right.
            let x = ctx.var(0);
            let other = ctx.binary(BinaryOp::Min, root, x);
            let tape = Tape::new(&ctx, &[root, other, root]);
            assert_same_in_boxes(&tape, 3, &mut rng, 5, None);
        }
    }

    #[test]
    fn benchmark_models_shrink_on_small_boxes() {
        let mut rng = Rng(12);
        for name in ["quarter.vm", "hi.vm", "bear.vm", "prospero.vm"] {
            let Some(m) = load_vm(name) else { continue };
            let tape = Tape::new(&m.ctx, &[m.root]);
            let dims = if m.is_3d { 3 } else { 2 };
            assert_same_in_boxes(&tape, dims, &mut rng, 5, None);
            let ratio = assert_same_in_boxes(&tape, dims, &mut rng, 5, Some(1.0 / 64.0));
            if name == "prospero.vm" {
                assert!(ratio < 0.1, "prospero's tape only shrank to {ratio} of its length");
            }
        }
    }

    #[test]
    fn calls_survive_with_their_outputs() {
        let mut ctx = Context::new();
        let p: Vec<NodeId> = (0..3).map(|i| ctx.var(i)).collect();
        let one = ctx.constant(1.0);
        let call = ctx.add_call(Call {
            callee: &Shift,
            args: vec![CallArg::Array(p.clone()), CallArg::Real(one), CallArg::Real(one), CallArg::Real(one)],
        });
        let (mx, my) = (ctx.call_output(call, 1), ctx.call_output(call, 2));
        let sum = ctx.binary(BinaryOp::Add, mx, my);
        // max(x + 10, y) is its left operand where x >= 0 and |y| <= 1.
        let ten = ctx.constant(10.0);
        let x10 = ctx.binary(BinaryOp::Add, p[0], ten);
        let m = ctx.binary(BinaryOp::Max, x10, p[1]);
        let tape = Tape::new(&ctx, &[m, sum]);
        let mut eval = IntervalEval::new(&tape);
        eval.eval(&[Interval::new(0.0, 1.0), Interval::new(-1.0, 1.0), Interval::new(0.0, 0.0)], &[]);
        assert_eq!(eval.decided(0), 1);
        let short = eval.simplify(0);
        assert_eq!(short.len(), tape.len() - 1);
        // hfShift3D moves the point by -1 on each axis.
        assert_eq!(run(&short, &[0.5, 0.25, 0.0]), vec![10.5, -1.25]);
        // A call none of whose outputs is needed goes.
        let only_m = Tape::new(&ctx, &[m]);
        assert!(IntervalEval::new(&only_m).tape().calls.is_empty());
        // And so does it when the outputs that need it are dropped.
        let leading = leading_outputs(&tape, 1);
        assert!(leading.calls.is_empty() && leading.len() < tape.len());
        assert_eq!(run(&leading, &[0.5, 0.25, 0.0]), vec![10.5]);
    }

    #[test]
    fn malformed_and_empty_tapes_do_not_panic() {
        let empty = Tape::new(&Context::new(), &[]);
        let mut eval = IntervalEval::new(&empty);
        assert!(eval.eval(&[], &[]).is_empty());
        assert!(eval.simplify(0).is_empty());
        // A register read before it is written, and a call that does not exist.
        let tape = Tape {
            instrs: vec![Instr { out: 0, op: Op::Binary(BinaryOp::Min, 3, 1) }, Instr { out: 1, op: Op::Call(7) }],
            num_regs: 2,
            outputs: vec![0, 5],
            calls: Vec::new(),
            x_dim: 0,
            a_dim: 0,
        };
        let mut eval = IntervalEval::new(&tape);
        assert_eq!(eval.eval(&[], &[]), &[Interval::UNKNOWN, Interval::UNKNOWN]);
        let short = eval.simplify(0);
        assert!(run(&short, &[]).iter().all(|v| v.is_nan()));
    }
}
