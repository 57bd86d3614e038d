//! Register tapes: the nodes a model's outputs need, in evaluation order, each writing one
//! register, with registers reused once their value is dead so a tape stays small enough for
//! batch evaluation to run in cache. Every evaluator runs a [`Tape`].

use std::collections::HashMap;

use crate::callee::{ArgLayout, Callee};
use crate::ir::{BinaryOp, Context, Node, NodeId, UnaryOp};

pub type Reg = u32;

#[derive(Clone, Debug, PartialEq)]
pub enum Op {
    Var(u32),
    Param(u32),
    Const(f64),
    Unary(UnaryOp, Reg),
    Binary(BinaryOp, Reg, Reg),
    /// `a` where `c` is not 0, else `b`.
    Select(Reg, Reg, Reg),
    /// A library call by its reference implementation: `calls[i]` says what it reads and
    /// writes; the instruction's own `out` is its first output.
    Call(u32),
}

#[derive(Clone, Debug, PartialEq)]
pub struct Instr {
    pub out: Reg,
    pub op: Op,
}

#[derive(Clone, Debug)]
pub struct TapeCall {
    pub callee: &'static dyn Callee,
    pub layout: Vec<ArgLayout>,
    /// The registers of the reals and array items read, in argument order.
    pub inputs: Vec<Reg>,
    /// The registers written: the value, then the items of the written arrays. `None` for an
    /// output nothing reads.
    pub outputs: Vec<Option<Reg>>,
}

impl TapeCall {
    /// Runs the reference implementation on the input values; every output, or `None` where
    /// the function faults.
    pub fn eval(&self, input: impl Fn(usize) -> f64) -> Option<Vec<f64>> {
        self.callee.eval(&self.layout, &input)
    }
}

/// A straight-line program over registers.
#[derive(Clone, Debug)]
pub struct Tape {
    pub instrs: Vec<Instr>,
    pub num_regs: usize,
    /// The registers holding the outputs, in the order they were asked for.
    pub outputs: Vec<Reg>,
    pub calls: Vec<TapeCall>,
    /// How many coordinates `x` and parameters `a` the tape reads (one more than the largest
    /// index).
    pub x_dim: usize,
    pub a_dim: usize,
}

impl Tape {
    /// Linearises the nodes `roots` need (in creation order, which is topological) and
    /// allocates registers, reusing each one after the last read of its value.
    pub fn new(ctx: &Context, roots: &[NodeId]) -> Tape {
        let needed = ctx.reachable(roots);
        let order: Vec<NodeId> = (0..ctx.len() as u32).map(NodeId).filter(|n| needed[n.0 as usize]).collect();

        // Nodes are created after their operands, so `order` is topological. Call outputs
        // other than the first are written by the call's instruction, emitted at the first of
        // them.
        let mut last_use: HashMap<NodeId, usize> = HashMap::new();
        for (i, &n) in order.iter().enumerate() {
            for operand in ctx.node(n).operands(ctx) {
                last_use.insert(operand, i);
            }
        }
        for &r in roots {
            last_use.insert(r, usize::MAX);
        }

        let mut alloc = Allocator::default();
        let mut reg_of: HashMap<NodeId, Reg> = HashMap::new();
        let mut instrs = Vec::new();
        let mut calls: Vec<TapeCall> = Vec::new();
        let mut call_slot: HashMap<u32, usize> = HashMap::new();
        let (mut x_dim, mut a_dim) = (0, 0);

        for (i, &n) in order.iter().enumerate() {
            let node = ctx.node(n);
            let reg = |m: NodeId, reg_of: &HashMap<NodeId, Reg>| reg_of[&m];
            let op = match node {
                Node::Var(k) => {
                    x_dim = x_dim.max(k as usize + 1);
                    Op::Var(k)
                }
                Node::Param(k) => {
                    a_dim = a_dim.max(k as usize + 1);
                    Op::Param(k)
                }
                Node::Const(v) => Op::Const(v),
                Node::Unary(op, a) => Op::Unary(op, reg(a, &reg_of)),
                Node::Binary(op, a, b) => Op::Binary(op, reg(a, &reg_of), reg(b, &reg_of)),
                Node::Select(c, a, b) => Op::Select(reg(c, &reg_of), reg(a, &reg_of), reg(b, &reg_of)),
                Node::CallOutput(call, k) => {
                    if let Some(&slot) = call_slot.get(&call.0) {
                        // Already written by the call's instruction.
                        let r = calls[slot].outputs[k as usize].expect("allocated with the call");
                        reg_of.insert(n, r);
                        continue;
                    }
                    let c = ctx.call(call);
                    let layout = c.layout();
                    let inputs: Vec<Reg> = c.inputs().map(|m| reg_of[&m]).collect();
                    // Every output another node reads gets a register, distinct from the
                    // inputs (they are all read before any is written, per point).
                    let outputs: Vec<Option<Reg>> = (0..c.output_count() as u32)
                        .map(|k| {
                            let out_node = order[i..].iter().find(|&&m| ctx.node(m) == Node::CallOutput(call, k));
                            out_node.map(|&m| {
                                let r = alloc.take();
                                reg_of.insert(m, r);
                                r
                            })
                        })
                        .collect();
                    call_slot.insert(call.0, calls.len());
                    calls.push(TapeCall { callee: c.callee, layout, inputs, outputs });
                    let out = calls.last().unwrap().outputs[k as usize].expect("this output is read");
                    instrs.push(Instr { out, op: Op::Call(calls.len() as u32 - 1) });
                    free_dead(ctx, n, i, &last_use, &reg_of, &mut alloc);
                    continue;
                }
            };
            // Free the operands first, so the result may reuse one of their registers.
            free_dead(ctx, n, i, &last_use, &reg_of, &mut alloc);
            let out = alloc.take();
            reg_of.insert(n, out);
            instrs.push(Instr { out, op });
            if !last_use.contains_key(&n) {
                alloc.free(out);
            }
        }
        let outputs = roots.iter().map(|r| reg_of[r]).collect();
        Tape { instrs, num_regs: alloc.high_water as usize, outputs, calls, x_dim, a_dim }
    }

    pub fn len(&self) -> usize {
        self.instrs.len()
    }

    pub fn is_empty(&self) -> bool {
        self.instrs.is_empty()
    }
}

/// Frees the registers of the operands of `n` whose last read is instruction `i`.
fn free_dead(
    ctx: &Context,
    n: NodeId,
    i: usize,
    last_use: &HashMap<NodeId, usize>,
    reg_of: &HashMap<NodeId, Reg>,
    alloc: &mut Allocator,
) {
    let mut operands = ctx.node(n).operands(ctx);
    operands.sort();
    operands.dedup();
    for operand in operands {
        if last_use.get(&operand) == Some(&i) {
            alloc.free(reg_of[&operand]);
        }
    }
}

#[derive(Default)]
struct Allocator {
    free: Vec<Reg>,
    high_water: Reg,
}

impl Allocator {
    fn take(&mut self) -> Reg {
        self.free.pop().unwrap_or_else(|| {
            self.high_water += 1;
            self.high_water - 1
        })
    }

    fn free(&mut self, r: Reg) {
        self.free.push(r);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::callee::testing::Shift;
    use crate::ir::CallArg;

    /// Runs a tape in f64 the plain way, for checking the allocation.
    fn run(tape: &Tape, vars: &[f64]) -> Vec<f64> {
        let mut regs = vec![f64::NAN; tape.num_regs];
        for instr in &tape.instrs {
            let v = match &instr.op {
                Op::Var(k) => vars[*k as usize],
                Op::Param(_) => 0.0,
                Op::Const(v) => *v,
                Op::Unary(op, a) => op.apply(regs[*a as usize]),
                Op::Binary(op, a, b) => op.apply(regs[*a as usize], regs[*b as usize]),
                Op::Select(c, a, b) => {
                    if regs[*c as usize] != 0.0 {
                        regs[*a as usize]
                    } else {
                        regs[*b as usize]
                    }
                }
                Op::Call(i) => {
                    let call = &tape.calls[*i as usize];
                    let outputs = call.eval(|k| regs[call.inputs[k] as usize]).unwrap();
                    for (r, v) in call.outputs.iter().zip(&outputs) {
                        if let Some(r) = r {
                            regs[*r as usize] = *v;
                        }
                    }
                    continue;
                }
            };
            regs[instr.out as usize] = v;
        }
        tape.outputs.iter().map(|r| regs[*r as usize]).collect()
    }

    #[test]
    fn registers_are_reused_and_values_stay_right() {
        let mut ctx = Context::new();
        let x = ctx.var(0);
        // A chain of 100 operations needs only a couple of registers.
        let mut acc = x;
        for i in 1..=100 {
            let c = ctx.constant(i as f64);
            let t = ctx.binary(BinaryOp::Mul, acc, c);
            acc = ctx.binary(BinaryOp::Sub, t, x);
        }
        let tape = Tape::new(&ctx, &[acc]);
        assert!(tape.num_regs <= 4, "{} registers", tape.num_regs);
        let expected = ctx.eval(&[acc], &[0.5], &[]);
        assert_eq!(run(&tape, &[0.5]), expected);
    }

    #[test]
    fn shared_subexpressions_and_several_outputs() {
        let mut ctx = Context::new();
        let (x, y) = (ctx.var(0), ctx.var(1));
        let s = ctx.binary(BinaryOp::Add, x, y);
        let a = ctx.unary(UnaryOp::Square, s);
        let b = ctx.binary(BinaryOp::Max, s, x);
        let tape = Tape::new(&ctx, &[a, b, s]);
        assert_eq!(tape.x_dim, 2);
        assert_eq!(run(&tape, &[2.0, -5.0]), vec![9.0, 2.0, -3.0]);
    }

    #[test]
    fn calls_write_several_registers() {
        let mut ctx = Context::new();
        let p: Vec<NodeId> = (0..3).map(|i| ctx.var(i)).collect();
        let one = ctx.constant(1.0);
        let zero = ctx.constant(0.0);
        let call = ctx.add_call(crate::ir::Call {
            callee: &Shift,
            args: vec![CallArg::Array(p), CallArg::Real(one), CallArg::Real(zero), CallArg::Real(zero)],
        });
        let moved_x = ctx.call_output(call, 1);
        let moved_y = ctx.call_output(call, 2);
        let sum = ctx.binary(BinaryOp::Add, moved_x, moved_y);
        let tape = Tape::new(&ctx, &[sum]);
        assert_eq!(run(&tape, &[5.0, 2.0, 0.0]), vec![6.0]);
    }
}
