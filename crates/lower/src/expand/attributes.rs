//! The attribute functions (`hyperfun::library` attributes.rs) that set and blend attribute
//! arrays, and its scalar toolbox, as IR.

use super::{expansion, infallible, value, Args, Build, Expansion};
use frep::ir::{BinaryOp, Context, NodeId, UnaryOp};
use hyperfun::library::EPS;

/// The outputs of a function returning 1 that sets the first items of the attribute array
/// `old` to `new` where `condition` is 1 and leaves the rest.
fn set_where(ctx: &mut Context, condition: NodeId, old: &[NodeId], new: &[NodeId]) -> Option<Expansion> {
    let mut outputs = vec![ctx.num(1.0)];
    outputs.extend(old.iter().enumerate().map(|(k, &o)| match new.get(k) {
        Some(&n) => ctx.when(condition, n, o),
        None => o,
    }));
    infallible(outputs)
}

/// Whether `f >= 0`: the point is in the shape.
fn inside(ctx: &mut Context, f: NodeId) -> NodeId {
    let zero = ctx.num(0.0);
    ctx.le(zero, f)
}

/// `hfA_SetColor(f, s, r, g, b)`: where f >= 0, s[1..3] = (r, g, b).
pub(super) fn set_color(ctx: &mut Context, args: &Args) -> Option<Expansion> {
    let f = args.real(0)?;
    let s = args.array(1).filter(|s| s.len() >= 3)?;
    let rgb = args.reals::<3>(2)?;
    let condition = inside(ctx, f);
    set_where(ctx, condition, s, &rgb)
}

/// `hfA_SetAttributes(f, s, s1)`: where f >= 0, s1 copied into s as far as both reach.
pub(super) fn set_attributes(ctx: &mut Context, args: &Args) -> Option<Expansion> {
    let f = args.real(0)?;
    let (s, s1) = (args.array(1)?, args.array(2)?);
    let condition = inside(ctx, f);
    set_where(ctx, condition, s, &s1[..s.len().min(s1.len())])
}

/// `hfA_Union(f1, f2, out, c1, c2, op)`: the R-union; on or inside it (above −EPS), out takes
/// c1 where only f1 contains the point, c2 where only f2 does, else the mix that `trunc(op)`
/// chooses (c1, c2, the sum, the smaller, the larger), else stays.
pub(super) fn union(ctx: &mut Context, args: &Args) -> Option<Expansion> {
    let [f1, f2] = args.reals(0)?;
    let op = args.real(5)?;
    let out = args.array(2)?;
    let (c1, c2) = (args.items(3, out.len())?, args.items(4, out.len())?);
    let u = ctx.bin(BinaryOp::RUnion, f1, f2);
    let minus_eps = ctx.num(-EPS);
    let claimed = ctx.lt(minus_eps, u);
    let zero = ctx.num(0.0);
    let (in1, in2) = (ctx.le(zero, f1), ctx.le(zero, f2));
    let (out1, out2) = (ctx.lt(f1, zero), ctx.lt(f2, zero));
    let (only1, only2) = (ctx.and(in1, out2), ctx.and(in2, out1));
    // `trunc(op)` is an integer (or not finite), so `Eq` tests it exactly.
    let op = ctx.un(UnaryOp::Trunc, op);
    let chooses: [NodeId; 5] = std::array::from_fn(|k| {
        let k = ctx.num(k as f64);
        ctx.bin(BinaryOp::Eq, op, k)
    });
    let mut outputs = vec![u];
    for ((&old, &a), &b) in out.iter().zip(c1).zip(c2) {
        let b_smaller = ctx.lt(b, a);
        let mixes = [a, b, ctx.add(a, b), ctx.when(b_smaller, b, a), ctx.when(b_smaller, a, b)];
        let mixed = chooses.iter().zip(mixes).rev().fold(old, |rest, (&chosen, mix)| ctx.when(chosen, mix, rest));
        let colour = ctx.when(only2, b, mixed);
        let colour = ctx.when(only1, a, colour);
        outputs.push(ctx.when(claimed, colour, old));
    }
    infallible(outputs)
}

/// `hfA_Lerp(s, s1, s2, f, fmin, fmax)` (and `hfA_Cerp`): t = (f − fmin)/(fmax − fmin); s is
/// s1 below 0, s2 above 1, the linear blend between; returns t. Equal bounds fault.
pub(super) fn lerp(ctx: &mut Context, args: &Args) -> Option<Expansion> {
    let n = args.array(0)?.len();
    let (s1, s2) = (args.items(1, n)?, args.items(2, n)?);
    let [f, lo, hi] = args.reals(3)?;
    let range = ctx.sub(hi, lo);
    let t = ctx.sub(f, lo);
    let t = ctx.div(t, range);
    let (zero, one) = (ctx.num(0.0), ctx.num(1.0));
    let (below, above) = (ctx.lt(t, zero), ctx.lt(one, t));
    let mut outputs = vec![t];
    for (&a, &b) in s1.iter().zip(s2) {
        let blend = ctx.lerp(t, a, b);
        let v = ctx.when(above, b, blend);
        outputs.push(ctx.when(below, a, v));
    }
    let fault = ctx.is_zero(range);
    Some(expansion(ctx, outputs, fault))
}

/// `hfA_Clamp(f, a, b)`.
pub(super) fn clamp(ctx: &mut Context, args: &Args) -> Option<Expansion> {
    let [f, a, b] = args.reals(0)?;
    let (below, above) = (ctx.lt(f, a), ctx.lt(b, f));
    let v = ctx.when(above, b, f);
    value(ctx.when(below, a, v))
}

/// C's `(int)v` as a double: truncated, plus 0 so that it has no negative zero (as far as
/// the IR's folding of `x + 0` keeps that).
fn c_int(ctx: &mut Context, v: NodeId) -> NodeId {
    let t = ctx.un(UnaryOp::Trunc, v);
    let zero = ctx.num(0.0);
    ctx.add(t, zero)
}

/// `hfA_Floor(a)`: C's `(int)a`.
pub(super) fn floor(ctx: &mut Context, args: &Args) -> Option<Expansion> {
    value(c_int(ctx, args.real(0)?))
}

/// `hfA_Pulse(f, hi, lo)`: 1 on lo..=hi (and for NaN), else 0.
pub(super) fn pulse(ctx: &mut Context, args: &Args) -> Option<Expansion> {
    let [f, hi, lo] = args.reals(0)?;
    let outside = [ctx.lt(f, lo), ctx.lt(hi, f)];
    let outside = ctx.any(&outside);
    value(ctx.not(outside))
}

/// `hfA_Step(f, a)`: 0 below a, else 1.
pub(super) fn step(ctx: &mut Context, args: &Args) -> Option<Expansion> {
    let [f, a] = args.reals(0)?;
    let below = ctx.lt(f, a);
    value(ctx.not(below))
}

/// `hfA_SmoothStep(_, _, _, f, a, b)`: 1 above b, 0 below a, `3t² − 2t³` between, where equal
/// bounds fault.
pub(super) fn smooth_step(ctx: &mut Context, args: &Args) -> Option<Expansion> {
    let [f, a, b] = args.reals(3)?;
    let (above, below) = (ctx.lt(b, f), ctx.lt(f, a));
    let range = ctx.sub(b, a);
    let t = ctx.sub(f, a);
    let t = ctx.div(t, range);
    let [zero, one, two, three] = [0.0, 1.0, 2.0, 3.0].map(|v| ctx.num(v));
    let t2 = ctx.square(t);
    let two_t = ctx.mul(two, t);
    let rest = ctx.sub(three, two_t);
    let cubic = ctx.mul(t2, rest);
    let v = ctx.when(below, zero, cubic);
    let v = ctx.when(above, one, v);
    let between = [ctx.not(above), ctx.not(below), ctx.is_zero(range)];
    let fault = ctx.all(&between);
    Some(expansion(ctx, vec![v], fault))
}

/// `hfA_Modulo(a, b)`: `a − b·(int)(a/b)`, plus b if that is negative; b = 0 faults.
pub(super) fn modulo(ctx: &mut Context, args: &Args) -> Option<Expansion> {
    let [a, b] = args.reals(0)?;
    let q = ctx.div(a, b);
    let q = c_int(ctx, q);
    let qb = ctx.mul(q, b);
    let r = ctx.sub(a, qb);
    let zero = ctx.num(0.0);
    let negative = ctx.lt(r, zero);
    let wrapped = ctx.add(r, b);
    let v = ctx.when(negative, wrapped, r);
    let fault = ctx.is_zero(b);
    Some(expansion(ctx, vec![v], fault))
}

/// `hfA_Wave(v, c1, c2, freq)`: `(1 + sin(freq·v))/2` mapped onto the interval between c1
/// and c2.
pub(super) fn wave(ctx: &mut Context, args: &Args) -> Option<Expansion> {
    let [v, c1, c2, freq] = args.reals(0)?;
    let [one, two] = [1.0, 2.0].map(|x| ctx.num(x));
    let angle = ctx.mul(freq, v);
    let c = ctx.un(UnaryOp::Sin, angle);
    let c = ctx.add(one, c);
    let c = ctx.div(c, two);
    let mut onto = |from: NodeId, to: NodeId| {
        let width = ctx.sub(to, from);
        let scaled = ctx.mul(c, width);
        ctx.add(scaled, from)
    };
    let (down, up) = (onto(c2, c1), onto(c1, c2));
    let decreasing = ctx.lt(c2, c1);
    value(ctx.when(decreasing, down, up))
}
