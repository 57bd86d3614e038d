//! The protected form's reordering: a lowered program's steps in a seeded random order that
//! keeps every step after the steps it reads (and every call's outputs after the call), with
//! steps and calls renumbered in the new order, so the text says nothing of the order the
//! source computed things in.

use crate::steps::{Arg, Lowered, Step, Value};

/// SplitMix64: a small, well-mixed generator whose sequence for a seed never changes, so a
/// seed always gives the same text.
struct SplitMix(u64);

impl SplitMix {
    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    }

    /// A number below `n` (> 0).
    fn below(&mut self, n: usize) -> usize {
        ((u128::from(self.next()) * n as u128) >> 64) as usize
    }
}

/// The steps each step reads, as step indices.
fn reads(lowered: &Lowered, call_step: &[usize], step: &Step) -> Vec<usize> {
    let mut out = Vec::new();
    let mut value = |v: &Value| {
        if let Value::Step(j) = v {
            out.push(*j);
        }
    };
    match step {
        Step::Unary(_, a) => value(a),
        Step::Binary(_, a, b) => {
            value(a);
            value(b);
        }
        Step::Select(c, a, b) => {
            value(c);
            value(a);
            value(b);
        }
        Step::Call(c) => {
            for arg in &lowered.calls[*c].args {
                match arg {
                    Arg::Real(v) => value(v),
                    Arg::Array(items) => items.iter().for_each(&mut value),
                    Arg::Str(_) => {}
                }
            }
        }
        Step::Output { call, .. } => out.push(call_step[*call]),
    }
    out
}

/// `lowered` with its steps in a random order drawn from `seed` that respects their
/// dependencies; it computes the same outputs.
pub fn shuffle(lowered: &Lowered, seed: u64) -> Lowered {
    let n = lowered.steps.len();
    let mut call_step = vec![0; lowered.calls.len()];
    for (i, step) in lowered.steps.iter().enumerate() {
        if let Step::Call(c) = step {
            call_step[*c] = i;
        }
    }
    let mut readers: Vec<Vec<usize>> = vec![Vec::new(); n];
    let mut waiting = vec![0usize; n];
    for (i, step) in lowered.steps.iter().enumerate() {
        let mut operands = reads(lowered, &call_step, step);
        operands.sort_unstable();
        operands.dedup();
        waiting[i] = operands.len();
        for j in operands {
            readers[j].push(i);
        }
    }
    // Kahn's topological sort, taking a random step among those whose operands are done.
    let mut rng = SplitMix(seed);
    let mut ready: Vec<usize> = (0..n).filter(|&i| waiting[i] == 0).collect();
    let mut order = Vec::with_capacity(n);
    while !ready.is_empty() {
        let i = ready.swap_remove(rng.below(ready.len()));
        order.push(i);
        for &r in &readers[i] {
            waiting[r] -= 1;
            if waiting[r] == 0 {
                ready.push(r);
            }
        }
    }
    debug_assert_eq!(order.len(), n, "steps only read earlier steps, so all are ordered");

    let mut new_step = vec![0; n];
    for (k, &i) in order.iter().enumerate() {
        new_step[i] = k;
    }
    let mut new_call = vec![0; lowered.calls.len()];
    let mut calls = Vec::with_capacity(lowered.calls.len());
    for &i in &order {
        if let Step::Call(c) = lowered.steps[i] {
            new_call[c] = calls.len();
            calls.push(lowered.calls[c].clone());
        }
    }
    let value = |v: Value| match v {
        Value::Step(j) => Value::Step(new_step[j]),
        leaf => leaf,
    };
    for call in &mut calls {
        for arg in &mut call.args {
            match arg {
                Arg::Real(v) => *v = value(*v),
                Arg::Array(items) => items.iter_mut().for_each(|v| *v = value(*v)),
                Arg::Str(_) => {}
            }
        }
    }
    let steps = order
        .iter()
        .map(|&i| match lowered.steps[i] {
            Step::Unary(op, a) => Step::Unary(op, value(a)),
            Step::Binary(op, a, b) => Step::Binary(op, value(a), value(b)),
            Step::Select(c, a, b) => Step::Select(value(c), value(a), value(b)),
            Step::Call(c) => Step::Call(new_call[c]),
            Step::Output { call, k } => Step::Output { call: new_call[call], k },
        })
        .collect();
    Lowered {
        steps,
        calls,
        outputs: lowered.outputs.iter().map(|&v| value(v)).collect(),
        x_dim: lowered.x_dim,
        a_dim: lowered.a_dim,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use frep::ir::{BinaryOp, Context, UnaryOp};

    #[test]
    fn steps_come_after_what_they_read_in_an_order_the_seed_picks() {
        let mut ctx = Context::new();
        let x = ctx.var(0);
        let roots: Vec<_> = (0..12)
            .map(|i| {
                let c = ctx.constant(f64::from(i) + 0.5);
                let s = ctx.binary(BinaryOp::Mul, x, c);
                ctx.unary(UnaryOp::Sin, s)
            })
            .collect();
        let sum = roots.iter().skip(1).fold(roots[0], |acc, &r| ctx.binary(BinaryOp::Add, acc, r));
        let lowered = Lowered::new(&ctx, &[sum]);
        let orders: Vec<Vec<String>> = [1, 2]
            .iter()
            .map(|&seed| {
                let shuffled = shuffle(&lowered, seed);
                assert_eq!(shuffled.steps.len(), lowered.steps.len());
                for (i, step) in shuffled.steps.iter().enumerate() {
                    let call_step = vec![0; shuffled.calls.len()];
                    assert!(reads(&shuffled, &call_step, step).iter().all(|&j| j < i), "step {i} reads a later one");
                }
                assert_eq!(shuffled.outputs, vec![Value::Step(shuffled.steps.len() - 1)]);
                shuffled.steps.iter().map(|s| format!("{s:?}")).collect()
            })
            .collect();
        assert_ne!(orders[0], orders[1]);
        assert_eq!(shuffle(&lowered, 7).steps.len(), lowered.steps.len());
    }
}
