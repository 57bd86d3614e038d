//! The range of every IR node over all inputs: the [`Interval`] a node can take for any
//! coordinates and parameters (NaN and infinities included), memoised per node so that asking
//! about each new node costs only its own operation. The compiler uses it to resolve the
//! conditions and array indices no input can change: `i <= n` with `n = max(3, min(12, ..))`
//! is false for every input once `i` is 13, so a loop bounded by it stops unrolling there.

use frep::interval::Interval;
use frep::ir::{Context, Node, NodeId};

#[derive(Clone, Debug, Default)]
pub struct Ranges {
    memo: Vec<Option<Interval>>,
}

impl Ranges {
    pub fn new() -> Ranges {
        Ranges::default()
    }

    /// The values `node` takes over every input (the nodes are those of `ctx`, which may
    /// have grown since the last call but not changed: IR nodes are immutable).
    pub fn of(&mut self, ctx: &Context, node: NodeId) -> Interval {
        if self.memo.len() < ctx.len() {
            self.memo.resize(ctx.len(), None);
        }
        // Depth first without recursion: the DAG may be deeper than the stack.
        let mut stack = vec![node];
        while let Some(&n) = stack.last() {
            if self.memo[n.0 as usize].is_some() {
                stack.pop();
                continue;
            }
            let known = |m: NodeId| self.memo[m.0 as usize];
            let missing =
                |operands: &[NodeId]| operands.iter().copied().filter(|&m| known(m).is_none()).collect::<Vec<_>>();
            let (value, pending) = match ctx.node(n) {
                Node::Var(_) | Node::Param(_) | Node::CallOutput(..) => (Some(Interval::UNKNOWN), Vec::new()),
                Node::Const(v) => (Some(Interval::point(v)), Vec::new()),
                Node::Unary(op, a) => (known(a).map(|a| a.unary(op)), missing(&[a])),
                Node::Binary(op, a, b) => match (known(a), known(b)) {
                    (Some(a), Some(b)) => (Some(a.binary(op, b)), Vec::new()),
                    _ => (None, missing(&[a, b])),
                },
                Node::Select(c, a, b) => match (known(c), known(a), known(b)) {
                    (Some(c), Some(a), Some(b)) => (Some(Interval::select(c, a, b).0), Vec::new()),
                    _ => (None, missing(&[c, a, b])),
                },
            };
            match value {
                Some(v) => {
                    self.memo[n.0 as usize] = Some(v);
                    stack.pop();
                }
                None => stack.extend(pending),
            }
        }
        self.memo[node.0 as usize].expect("computed above")
    }

    /// Whether `c` is non-zero for every input (`Some(true)`: a select on it takes its first
    /// operand everywhere), zero for every input (`Some(false)`), or either.
    pub fn decided(&mut self, ctx: &Context, c: NodeId) -> Option<bool> {
        if let Some(v) = ctx.constant_value(c) {
            return Some(v != 0.0);
        }
        let range = self.of(ctx, c);
        if range.maybe_nan {
            None
        } else if range.lo > 0.0 || range.hi < 0.0 {
            Some(true)
        } else if range.lo == 0.0 && range.hi == 0.0 {
            Some(false)
        } else {
            None
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use frep::ir::{BinaryOp, UnaryOp};

    /// `max(3, min(12, floor(a + 0.5)))`, the caterpillar's segment count.
    fn clamped_count(ctx: &mut Context) -> NodeId {
        let a = ctx.param(0);
        let half = ctx.constant(0.5);
        let sum = ctx.binary(BinaryOp::Add, a, half);
        let floor = ctx.unary(UnaryOp::Floor, sum);
        let twelve = ctx.constant(12.0);
        let three = ctx.constant(3.0);
        let low = ctx.binary(BinaryOp::Min, twelve, floor);
        ctx.binary(BinaryOp::Max, three, low)
    }

    #[test]
    fn a_clamped_parameter_is_bounded_even_where_it_is_nan() {
        let mut ctx = Context::new();
        let n = clamped_count(&mut ctx);
        let mut ranges = Ranges::new();
        let range = ranges.of(&ctx, n);
        assert_eq!((range.lo, range.hi, range.maybe_nan), (3.0, 12.0, false));
        // min and max take the operand that is not NaN, as the range says.
        for a in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY, -1e300, 7.4, 1e300] {
            let v = ctx.eval(&[n], &[], &[a])[0];
            assert!(range.contains(v), "{a} gives {v}");
        }
        let thirteen = ctx.constant(13.0);
        let twelve = ctx.constant(12.0);
        let past = ctx.binary(BinaryOp::Le, thirteen, n);
        let last = ctx.binary(BinaryOp::Le, twelve, n);
        let two = ctx.constant(2.0);
        let first = ctx.binary(BinaryOp::Le, two, n);
        assert_eq!(ranges.decided(&ctx, past), Some(false));
        assert_eq!(ranges.decided(&ctx, last), None);
        assert_eq!(ranges.decided(&ctx, first), Some(true));
    }

    #[test]
    fn a_nan_able_bound_decides_nothing() {
        let mut ctx = Context::new();
        let a = ctx.param(0);
        let n = ctx.unary(UnaryOp::Floor, a);
        let mut ranges = Ranges::new();
        assert!(ranges.of(&ctx, n).maybe_nan, "floor keeps NaN");
        for i in [-1e30, 1.0, 1e30] {
            let i = ctx.constant(i);
            let le = ctx.binary(BinaryOp::Le, i, n);
            let lt = ctx.binary(BinaryOp::Lt, n, i);
            let eq = ctx.binary(BinaryOp::Eq, n, i);
            for c in [le, lt, eq] {
                assert_eq!(ranges.decided(&ctx, c), None, "{:?}", ctx.node(c));
            }
        }
        // A comparison with NaN is false, so `n <= n` is not always true.
        let reflexive = ctx.binary(BinaryOp::Le, n, n);
        assert_eq!(ranges.decided(&ctx, reflexive), None);
        assert_eq!(ctx.eval(&[reflexive], &[], &[f64::NAN])[0], 0.0);
        // Neither is the NaN test of a clamped value's operand.
        let nan = ctx.unary(UnaryOp::IsNan, n);
        assert_eq!(ranges.decided(&ctx, nan), None);
    }

    #[test]
    fn selects_and_deep_chains_are_bounded() {
        let mut ctx = Context::new();
        let x = ctx.var(0);
        let zero = ctx.constant(0.0);
        let positive = ctx.binary(BinaryOp::Lt, zero, x);
        let (one, two) = (ctx.constant(1.0), ctx.constant(2.0));
        let mut v = ctx.select(positive, one, two);
        // A chain far deeper than a recursive walk could take.
        for _ in 0..200_000 {
            let w = ctx.binary(BinaryOp::Min, v, two);
            v = ctx.binary(BinaryOp::Max, w, one);
        }
        let mut ranges = Ranges::new();
        let range = ranges.of(&ctx, v);
        assert_eq!((range.lo, range.hi, range.maybe_nan), (1.0, 2.0, false));
        let three = ctx.constant(3.0);
        let below = ctx.binary(BinaryOp::Lt, v, three);
        assert_eq!(ranges.decided(&ctx, below), Some(true));
    }
}
