//! The space transformations (`hyperfun::library` transforms.rs) as IR: each outputs its value
//! 1 and the new items of the point array, whose first three items it moves.

use super::{expansion, others, Args, Build, Expansion};
use frep::ir::{BinaryOp, Context, NodeId, UnaryOp};

/// The point array (argument 0) and its first three items.
fn point<'a>(args: &Args<'a>) -> Option<(&'a [NodeId], [NodeId; 3])> {
    Some((args.array(0)?, args.point(0)?))
}

/// The outputs of a transformation of `xt` that moves its first three items to `p`, faulting
/// where `fault` is 1.
fn moved(ctx: &mut Context, xt: &[NodeId], p: [NodeId; 3], fault: NodeId) -> Option<Expansion> {
    let mut outputs = vec![ctx.num(1.0)];
    outputs.extend(p);
    outputs.extend_from_slice(&xt[3..]);
    Some(expansion(ctx, outputs, fault))
}

/// The factors sx, sy, sz from argument `first` on, and whether any is exactly 0.
fn factors(ctx: &mut Context, args: &Args, first: usize) -> Option<([NodeId; 3], NodeId)> {
    let s = args.reals::<3>(first)?;
    let zero = s.map(|v| ctx.is_zero(v));
    Some((s, ctx.any(&zero)))
}

pub(super) fn scale(ctx: &mut Context, args: &Args) -> Option<Expansion> {
    let (xt, p) = point(args)?;
    let (s, fault) = factors(ctx, args, 1)?;
    let q = [0, 1, 2].map(|k| ctx.div(p[k], s[k]));
    moved(ctx, xt, q, fault)
}

pub(super) fn shift(ctx: &mut Context, args: &Args) -> Option<Expansion> {
    let (xt, p) = point(args)?;
    let offset = args.reals::<3>(1)?;
    let q = [0, 1, 2].map(|k| ctx.sub(p[k], offset[k]));
    let never = ctx.num(0.0);
    moved(ctx, xt, q, never)
}

/// `xt ← x0 + (xt − x0) / s` per axis.
pub(super) fn stretch(ctx: &mut Context, args: &Args) -> Option<Expansion> {
    let (xt, p) = point(args)?;
    let x0 = args.point(1)?;
    let (s, fault) = factors(ctx, args, 2)?;
    let q = [0, 1, 2].map(|k| {
        let d = ctx.sub(p[k], x0[k]);
        let d = ctx.div(d, s[k]);
        ctx.add(x0[k], d)
    });
    moved(ctx, xt, q, fault)
}

/// Rotates `p` about `axis` by `theta`: the coordinates (u, v) of its plane, ordered as the
/// reference orders them, become `(u cos θ + v sin θ, −u sin θ + v cos θ)`.
fn rotate_point(ctx: &mut Context, mut p: [NodeId; 3], axis: usize, theta: NodeId) -> [NodeId; 3] {
    let (i, j) = match axis {
        0 => (1, 2),
        1 => (2, 0),
        _ => (0, 1),
    };
    let (c, s) = (ctx.un(UnaryOp::Cos, theta), ctx.un(UnaryOp::Sin, theta));
    let (u, v) = (p[i], p[j]);
    let (uc, vs) = (ctx.mul(u, c), ctx.mul(v, s));
    p[i] = ctx.add(uc, vs);
    let minus_u = ctx.un(UnaryOp::Neg, u);
    let (us, vc) = (ctx.mul(minus_u, s), ctx.mul(v, c));
    p[j] = ctx.add(us, vc);
    p
}

pub(super) fn rotate(ctx: &mut Context, args: &Args, axis: usize) -> Option<Expansion> {
    let (xt, p) = point(args)?;
    let q = rotate_point(ctx, p, axis, args.real(1)?);
    let never = ctx.num(0.0);
    moved(ctx, xt, q, never)
}

/// `(1 − t) y1 + t y2` for `t = (v − a1) / length`.
fn interpolate(ctx: &mut Context, v: NodeId, a1: NodeId, length: NodeId, [y1, y2]: [NodeId; 2]) -> NodeId {
    let t = ctx.sub(v, a1);
    let t = ctx.div(t, length);
    ctx.lerp(t, y1, y2)
}

/// Rotation about `axis` by the angle interpolated (not clamped) from θ1 at a1 to θ2 at a2;
/// an empty interval faults.
pub(super) fn twist(ctx: &mut Context, args: &Args, axis: usize) -> Option<Expansion> {
    let (xt, p) = point(args)?;
    let [a1, a2] = args.reals(1)?;
    let length = ctx.sub(a2, a1);
    let theta = interpolate(ctx, p[axis], a1, length, args.reals(3)?);
    let q = rotate_point(ctx, p, axis, theta);
    let fault = ctx.is_zero(length);
    moved(ctx, xt, q, fault)
}

/// Divides the other two coordinates by the scale s1 below a1, s2 above a2, interpolated
/// between (where an empty interval faults), and 1 where that is below EPS in magnitude.
pub(super) fn taper(ctx: &mut Context, args: &Args, axis: usize) -> Option<Expansion> {
    let (xt, mut p) = point(args)?;
    let [a1, a2, s1, s2] = args.reals(1)?;
    let length = ctx.sub(a2, a1);
    let v = p[axis];
    let (below, above) = (ctx.lt(v, a1), ctx.lt(a2, v));
    let between = interpolate(ctx, v, a1, length, [s1, s2]);
    let scale = ctx.when(above, s2, between);
    let scale = ctx.when(below, s1, scale);
    let tiny = ctx.is_tiny(scale);
    let one = ctx.num(1.0);
    let scale = ctx.when(tiny, one, scale);
    let (i, j) = others(axis);
    p[i] = ctx.div(p[i], scale);
    p[j] = ctx.div(p[j], scale);
    let inside = [ctx.not(below), ctx.not(above), ctx.is_zero(length)];
    let fault = ctx.all(&inside);
    moved(ctx, xt, p, fault)
}

/// The weight of a space map at `|u|²`, and the condition under which it applies.
pub(super) type Weight = fn(&mut Context, NodeId) -> (NodeId, NodeId);

/// `(1 − ρ)³ / (1 + ρ)` where `ρ = |u| <= 1`.
pub(super) fn cubic_weight(ctx: &mut Context, u2: NodeId) -> (NodeId, NodeId) {
    let rho = ctx.sqrt(u2);
    let one = ctx.num(1.0);
    let rest = ctx.sub(one, rho);
    let cube = ctx.mul(rest, rest);
    let cube = ctx.mul(cube, rest);
    let denominator = ctx.add(one, rho);
    (ctx.le(rho, one), ctx.div(cube, denominator))
}

/// `exp(−|u|²)` everywhere.
pub(super) fn exp_weight(ctx: &mut Context, u2: NodeId) -> (NodeId, NodeId) {
    let minus_u2 = ctx.un(UnaryOp::Neg, u2);
    (ctx.num(1.0), ctx.un(UnaryOp::Exp, minus_u2))
}

/// Moves the point by `−w · (target − source)` for each control triple in turn, `w` the
/// weight at the offset from the target scaled per component by `b (1 + |target − source|)`;
/// an item of b exactly 0 faults.
pub(super) fn space_map(ctx: &mut Context, args: &Args, weight: Weight) -> Option<Expansion> {
    let (xt, mut p) = point(args)?;
    let n = args.array(1)?.len();
    let arrays = [args.items(1, n)?, args.items(2, n)?, args.items(3, n)?];
    let [source, target, b] = arrays.map(|a| a.chunks_exact(3));
    let one = ctx.num(1.0);
    let zero = ctx.num(0.0);
    for ((from, to), b) in source.zip(target).zip(b) {
        let dt: [NodeId; 3] = std::array::from_fn(|c| ctx.sub(to[c], from[c]));
        let u = [0, 1, 2].map(|c| {
            let offset = ctx.sub(p[c], to[c]);
            let dt2 = ctx.square(dt[c]);
            let length = ctx.sqrt(dt2);
            let reach = ctx.add(one, length);
            let reach = ctx.mul(b[c], reach);
            ctx.div(offset, reach)
        });
        let u2 = ctx.fold_squares(zero, BinaryOp::Add, &u);
        let (applies, w) = weight(ctx, u2);
        p = [0, 1, 2].map(|c| {
            let step = ctx.mul(w, dt[c]);
            let q = ctx.sub(p[c], step);
            ctx.when(applies, q, p[c])
        });
    }
    let zero_b: Vec<NodeId> = arrays[2].iter().map(|&v| ctx.is_zero(v)).collect();
    let fault = ctx.any(&zero_b);
    moved(ctx, xt, p, fault)
}
