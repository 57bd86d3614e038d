//! The primitives (`hyperfun::library` primitives.rs) and the two blends (blends.rs) as IR.

use super::{expansion, others, value, Args, Build, Expansion};
use frep::ir::{BinaryOp, Context, NodeId, UnaryOp};

/// `x - centre`, for the point (argument 0) and the centre (argument 1).
fn offset(ctx: &mut Context, args: &Args) -> Option<[NodeId; 3]> {
    let (x, c) = (args.point(0)?, args.point(1)?);
    Some([0, 1, 2].map(|k| ctx.sub(x[k], c[k])))
}

/// `start - t₁² - t₂² - ...`, left to right.
fn minus_squares(ctx: &mut Context, start: NodeId, terms: &[NodeId]) -> NodeId {
    ctx.fold_squares(start, BinaryOp::Sub, terms)
}

/// `[d₀/a₀, d₁/a₁, ...]`.
fn quotients<const N: usize>(ctx: &mut Context, d: [NodeId; N], a: [NodeId; N]) -> [NodeId; N] {
    std::array::from_fn(|k| ctx.div(d[k], a[k]))
}

/// The sentinel where any of `params` is below EPS in magnitude, else `f`.
fn unless_tiny(ctx: &mut Context, params: &[NodeId], f: NodeId) -> Option<Expansion> {
    let tiny: Vec<NodeId> = params.iter().map(|&p| ctx.is_tiny(p)).collect();
    let degenerate = ctx.any(&tiny);
    value(ctx.sentinel_where(degenerate, f))
}

pub(super) fn sphere(ctx: &mut Context, args: &Args) -> Option<Expansion> {
    let d = offset(ctx, args)?;
    let r2 = ctx.square(args.real(2)?);
    value(minus_squares(ctx, r2, &d))
}

pub(super) fn ellipsoid(ctx: &mut Context, args: &Args) -> Option<Expansion> {
    let axes = args.reals::<3>(2)?;
    let d = offset(ctx, args)?;
    let u = quotients(ctx, d, axes);
    let one = ctx.num(1.0);
    let f = minus_squares(ctx, one, &u);
    unless_tiny(ctx, &axes, f)
}

pub(super) fn torus(ctx: &mut Context, args: &Args, axis: usize) -> Option<Expansion> {
    let d = offset(ctx, args)?;
    let [big, small] = args.reals(2)?;
    let (i, j) = others(axis);
    let small2 = ctx.square(small);
    let f = minus_squares(ctx, small2, &d);
    let big2 = ctx.square(big);
    let f = ctx.sub(f, big2);
    let zero = ctx.num(0.0);
    let rho2 = ctx.fold_squares(zero, BinaryOp::Add, &[d[i], d[j]]);
    let rho = ctx.sqrt(rho2);
    let two = ctx.num(2.0);
    let two_big = ctx.mul(two, big);
    let ring = ctx.mul(two_big, rho);
    value(ctx.add(f, ring))
}

pub(super) fn cylinder(ctx: &mut Context, args: &Args, axis: usize) -> Option<Expansion> {
    let d = offset(ctx, args)?;
    let r2 = ctx.square(args.real(2)?);
    let (i, j) = others(axis);
    value(minus_squares(ctx, r2, &[d[i], d[j]]))
}

pub(super) fn elliptic_cylinder(ctx: &mut Context, args: &Args, axis: usize) -> Option<Expansion> {
    let axes = args.reals::<2>(2)?;
    let d = offset(ctx, args)?;
    let (i, j) = others(axis);
    let u = quotients(ctx, [d[i], d[j]], axes);
    let one = ctx.num(1.0);
    let f = minus_squares(ctx, one, &u);
    unless_tiny(ctx, &axes, f)
}

/// The double cone along `axis` with half-axes `a` and `b`, which fault where exactly 0.
fn cone_value(ctx: &mut Context, args: &Args, axis: usize, a: NodeId, b: NodeId) -> Option<Expansion> {
    let d = offset(ctx, args)?;
    let (i, j) = others(axis);
    let u = quotients(ctx, [d[i], d[j]], [a, b]);
    let h2 = ctx.square(d[axis]);
    let f = minus_squares(ctx, h2, &u);
    let zero = [ctx.is_zero(a), ctx.is_zero(b)];
    let fault = ctx.any(&zero);
    Some(expansion(ctx, vec![f], fault))
}

pub(super) fn cone(ctx: &mut Context, args: &Args, axis: usize) -> Option<Expansion> {
    let r = args.real(2)?;
    cone_value(ctx, args, axis, r, r)
}

pub(super) fn elliptic_cone(ctx: &mut Context, args: &Args, axis: usize) -> Option<Expansion> {
    let [a, b] = args.reals(2)?;
    cone_value(ctx, args, axis, a, b)
}

/// The R-intersection of the slabs `(x - v)(v + size - x)`; a negative size gives the sentinel.
pub(super) fn block(ctx: &mut Context, args: &Args) -> Option<Expansion> {
    let (x, v) = (args.point(0)?, args.point(1)?);
    let size = args.reals::<3>(2)?;
    let slabs = [0, 1, 2].map(|k| {
        let low = ctx.sub(x[k], v[k]);
        let top = ctx.add(v[k], size[k]);
        let high = ctx.sub(top, x[k]);
        ctx.mul(low, high)
    });
    let f = ctx.bin(BinaryOp::RIntersection, slabs[0], slabs[1]);
    let f = ctx.bin(BinaryOp::RIntersection, f, slabs[2]);
    let zero = ctx.num(0.0);
    let negative = size.map(|s| ctx.lt(s, zero));
    let degenerate = ctx.any(&negative);
    value(ctx.sentinel_where(degenerate, f))
}

pub(super) fn superellipsoid(ctx: &mut Context, args: &Args) -> Option<Expansion> {
    let params = args.reals::<5>(2)?;
    let [a, b, c, s1, s2] = params;
    let d = offset(ctx, args)?;
    let [u, v, w] = quotients(ctx, d, [a, b, c]).map(|q| ctx.un(UnaryOp::Abs, q));
    let two = ctx.num(2.0);
    let p = ctx.div(two, s2);
    let (up, vp) = (ctx.bin(BinaryOp::Pow, u, p), ctx.bin(BinaryOp::Pow, v, p));
    let base = ctx.add(up, vp);
    let e = ctx.div(s2, s1);
    let horizontal = ctx.bin(BinaryOp::Pow, base, e);
    let one = ctx.num(1.0);
    let f = ctx.sub(one, horizontal);
    let q = ctx.div(two, s1);
    let vertical = ctx.bin(BinaryOp::Pow, w, q);
    let f = ctx.sub(f, vertical);
    unless_tiny(ctx, &params, f)
}

/// Folds `kernel(ctx, sum, blob index, squared distance)` over the blobs centred at the items
/// of x0, y0, z0 (arguments 1-3), from a sum of 0, then subtracts the threshold, argument
/// `threshold`.
fn blob_sum(
    ctx: &mut Context,
    args: &Args,
    threshold: usize,
    mut kernel: impl FnMut(&mut Context, NodeId, usize, NodeId) -> NodeId,
) -> Option<NodeId> {
    let x = args.point(0)?;
    let n = args.array(1)?.len();
    let (x0, y0, z0) = (args.items(1, n)?, args.items(2, n)?, args.items(3, n)?);
    let zero = ctx.num(0.0);
    let mut sum = zero;
    for (i, ((&cx, &cy), &cz)) in x0.iter().zip(y0).zip(z0).enumerate() {
        let d = [ctx.sub(x[0], cx), ctx.sub(x[1], cy), ctx.sub(x[2], cz)];
        let r2 = ctx.fold_squares(zero, BinaryOp::Add, &d);
        sum = kernel(ctx, sum, i, r2);
    }
    let t = args.real(threshold)?;
    Some(ctx.sub(sum, t))
}

/// The per-blob array argument `i`, as long as x0.
fn per_blob<'a>(args: &Args<'a>, i: usize) -> Option<&'a [NodeId]> {
    args.items(i, args.array(1)?.len())
}

/// Blinn's blobby molecules: `b exp(-a r²)` per blob.
pub(super) fn blobby(ctx: &mut Context, args: &Args) -> Option<Expansion> {
    let (a, b) = (per_blob(args, 4)?, per_blob(args, 5)?);
    let f = blob_sum(ctx, args, 6, |ctx, sum, i, r2| {
        let minus_a = ctx.un(UnaryOp::Neg, a[i]);
        let exponent = ctx.mul(minus_a, r2);
        let gauss = ctx.un(UnaryOp::Exp, exponent);
        let term = ctx.mul(b[i], gauss);
        ctx.add(sum, term)
    })?;
    value(f)
}

/// Nishimura's metaballs: `b(1 - 3(r/d)²)` within d/3, `1.5b(1 - r/d)²` within d, nothing
/// beyond or where d <= 0.
pub(super) fn metaball(ctx: &mut Context, args: &Args) -> Option<Expansion> {
    let (b, d) = (per_blob(args, 4)?, per_blob(args, 5)?);
    let f = blob_sum(ctx, args, 6, |ctx, sum, i, r2| {
        let (b, d) = (b[i], d[i]);
        let [zero, one, three, one_half] = [0.0, 1.0, 3.0, 1.5].map(|v| ctx.num(v));
        let r = ctx.sqrt(r2);
        let rd = ctx.div(r, d);
        let three_rd = ctx.mul(three, rd);
        let three_rd2 = ctx.mul(three_rd, rd);
        let inner = ctx.sub(one, three_rd2);
        let inner = ctx.mul(b, inner);
        let rest = ctx.sub(one, rd);
        let outer = ctx.mul(one_half, b);
        let outer = ctx.mul(outer, rest);
        let outer = ctx.mul(outer, rest);
        let positive = ctx.lt(zero, d);
        let third = ctx.div(d, three);
        let near = ctx.le(r, third);
        let near = ctx.and(positive, near);
        let within = ctx.lt(r, d);
        let within = ctx.and(positive, within);
        let term = ctx.when(within, outer, zero);
        let term = ctx.when(near, inner, term);
        ctx.add(sum, term)
    })?;
    value(f)
}

/// Wyvill's soft objects: `1 - 22r²/9d² + 17r⁴/9d⁴ - 4r⁶/9d⁶` within d, added to the sum term
/// by term as the reference does; a blob whose `9d⁶` is 0 faults where the point is within it.
pub(super) fn soft(ctx: &mut Context, args: &Args) -> Option<Expansion> {
    let d = per_blob(args, 4)?;
    let mut faults = Vec::new();
    let f = blob_sum(ctx, args, 5, |ctx, sum, i, r2| {
        let d = d[i];
        let [one, four, nine, seventeen, twenty_two] = [1.0, 4.0, 9.0, 17.0, 22.0].map(|v| ctx.num(v));
        let r = ctx.sqrt(r2);
        let inside = ctx.le(r, d);
        let (r4, d2) = (ctx.square(r2), ctx.square(d));
        let d4 = ctx.square(d2);
        let nine_d2 = ctx.mul(nine, d2);
        let nine_d4 = ctx.mul(nine, d4);
        let nine_d6 = ctx.mul(nine_d4, d2);
        let zero_divisor = ctx.is_zero(nine_d6);
        faults.push(ctx.and(inside, zero_divisor));
        let t1 = ctx.mul(twenty_two, r2);
        let t1 = ctx.div(t1, nine_d2);
        let t2 = ctx.mul(seventeen, r4);
        let t2 = ctx.div(t2, nine_d4);
        let t3 = ctx.mul(four, r4);
        let t3 = ctx.mul(t3, r2);
        let t3 = ctx.div(t3, nine_d6);
        let next = ctx.add(sum, one);
        let next = ctx.sub(next, t1);
        let next = ctx.add(next, t2);
        let next = ctx.sub(next, t3);
        ctx.when(inside, next, sum)
    })?;
    let fault = ctx.any(&faults);
    Some(expansion(ctx, vec![f], fault))
}

/// Gardner's noise: a product of one two-term sine series per axis.
pub(super) fn noise_g(ctx: &mut Context, args: &Args) -> Option<Expansion> {
    let x = args.point(0)?;
    let [amp, freq, phase] = args.reals(1)?;
    let w = x.map(|v| ctx.mul(freq, v));
    let s = w.map(|v| ctx.un(UnaryOp::Sin, v));
    let amp2 = ctx.num(1.17);
    let amp2 = ctx.div(amp, amp2);
    let stretch = ctx.num(1.35);
    let mut series = |k: usize, previous: usize| {
        let first = ctx.mul(amp, s[k]);
        let angle = ctx.div(w[k], stretch);
        let shift = ctx.mul(phase, s[previous]);
        let angle = ctx.add(angle, shift);
        let second = ctx.un(UnaryOp::Sin, angle);
        let second = ctx.mul(amp2, second);
        ctx.add(first, second)
    };
    let (sx, sy, sz) = (series(0, 2), series(1, 0), series(2, 1));
    let f = ctx.mul(sx, sy);
    value(ctx.mul(f, sz))
}

/// `combine(f1, f2) + a0 / (1 + (f1/a1)² + (f2/a2)²)`, `combine` the R-union or the
/// R-intersection; a1 or a2 exactly 0 faults. Interval evaluation bounds the displacement
/// exactly as it stands: each of f1 and f2 occurs once in it and the denominator is at least 1,
/// so over a box it lies between 0 and a0.
pub(super) fn blend(ctx: &mut Context, args: &Args, combine: BinaryOp) -> Option<Expansion> {
    let [f1, f2, a0, a1, a2] = args.reals(0)?;
    let u = quotients(ctx, [f1, f2], [a1, a2]);
    let one = ctx.num(1.0);
    let denominator = ctx.fold_squares(one, BinaryOp::Add, &u);
    let displacement = ctx.div(a0, denominator);
    let combined = ctx.bin(combine, f1, f2);
    let f = ctx.add(combined, displacement);
    let zero = [ctx.is_zero(a1), ctx.is_zero(a2)];
    let fault = ctx.any(&zero);
    Some(expansion(ctx, vec![f], fault))
}
