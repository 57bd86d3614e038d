//! Point evaluation in f64: one point at a time, straight off the tape, with exactly the
//! meaning of [`crate::ir::Context::eval`] (the same `apply` functions, in the same order).

use crate::tape::{Op, Tape};

/// Evaluates a tape at one point at a time in f64.
#[derive(Clone, Debug)]
pub struct PointEval {
    tape: Tape,
    regs: Vec<f64>,
    outputs: Vec<f64>,
}

impl PointEval {
    pub fn new(tape: &Tape) -> PointEval {
        PointEval { tape: tape.clone(), regs: vec![f64::NAN; tape.num_regs], outputs: vec![0.0; tape.outputs.len()] }
    }

    /// Every output of the tape at the point `vars`; missing coordinates and parameters read
    /// 0, and a faulting library call gives NaN in all its outputs.
    pub fn eval(&mut self, vars: &[f64], params: &[f64]) -> &[f64] {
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
