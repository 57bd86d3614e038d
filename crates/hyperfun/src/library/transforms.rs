//! The space transformations of LANGUAGE.md §7.3: scaling, shifting, rotation, twisting,
//! stretching, tapering and the two space maps. Each is an inverse mapping: it moves the
//! point in its first array argument in place (so a shape evaluated at the moved point is
//! transformed the other way) and returns 1.

use super::primitives::{at_least, exactly, same_size, Axis};
use super::{Args, Eval, Fault, Function, Param, EPS};

/// The point array: the original reads and writes its first 3 items and leaves the rest.
fn point(sizes: &[usize]) -> Result<(), String> {
    at_least(sizes, 0, "the point xt", 3)
}

/// The first three items of the point, to be moved and written back with [`store`].
fn load(args: &Args) -> [f64; 3] {
    let x = args.array(0);
    [x[0], x[1], x[2]]
}

fn store(args: &mut Args, p: [f64; 3]) -> Eval {
    args.array_mut(0)[..3].copy_from_slice(&p);
    Ok(1.0)
}

/// The three factors sx, sy, sz starting at argument `first` (0-based). The original divides
/// by them unchecked; a zero one is a fault here.
fn factors(args: &Args, name: &str, first: usize) -> Result<[f64; 3], Fault> {
    let s = [args.real(first), args.real(first + 1), args.real(first + 2)];
    for (k, (v, axis)) in s.iter().zip(["x", "y", "z"]).enumerate() {
        if *v == 0.0 {
            return Err(Fault::domain(name, format_args!("the factor s{axis} (argument {}) is 0", first + k + 1)));
        }
    }
    Ok(s)
}

fn scale(args: &mut Args) -> Eval {
    let s = factors(args, "hfScale3D", 1)?;
    let p = load(args);
    store(args, [p[0] / s[0], p[1] / s[1], p[2] / s[2]])
}

fn shift(args: &mut Args) -> Eval {
    let p = load(args);
    store(args, [p[0] - args.real(1), p[1] - args.real(2), p[2] - args.real(3)])
}

/// `xt ← x0 + (xt − x0) / s` per axis, for the reference point x0 (argument 2).
fn stretch(args: &mut Args) -> Eval {
    let s = factors(args, "hfStretch3D", 2)?;
    let x0 = args.array(1);
    let x0 = [x0[0], x0[1], x0[2]];
    let p = load(args);
    store(args, [0, 1, 2].map(|k| x0[k] + (p[k] - x0[k]) / s[k]))
}

/// The coordinates (p, q) a rotation about `axis` mixes, ordered so that it maps them to
/// `(p cos θ + q sin θ, −p sin θ + q cos θ)`.
fn rotation_plane(axis: Axis) -> (usize, usize) {
    match axis {
        Axis::X => (1, 2),
        Axis::Y => (2, 0),
        Axis::Z => (0, 1),
    }
}

fn rotate_point(p: &mut [f64; 3], axis: Axis, theta: f64) {
    let (i, j) = rotation_plane(axis);
    let (c, s) = (theta.cos(), theta.sin());
    let (u, v) = (p[i], p[j]);
    p[i] = u * c + v * s;
    p[j] = -u * s + v * c;
}

fn rotate(args: &mut Args, axis: Axis) -> Eval {
    let mut p = load(args);
    rotate_point(&mut p, axis, args.real(1));
    store(args, p)
}

/// The interval `[a1, a2]` (arguments 2 and 3) of a twist or taper, as `(a1, a2 − a1)`: the
/// original divides by its length unchecked, so an empty one is a fault here.
fn interval(args: &Args, name: &str) -> Result<(f64, f64), Fault> {
    let (a1, a2) = (args.real(1), args.real(2));
    let length = a2 - a1;
    if length == 0.0 {
        Err(Fault::domain(name, format_args!("the interval from {a1} to {a2} (arguments 2 and 3) has length 0")))
    } else {
        Ok((a1, length))
    }
}

/// Rotation about `axis` by an angle interpolated linearly, and not clamped, from θ1 at a1 to
/// θ2 at a2 along that axis.
fn twist(args: &mut Args, axis: Axis) -> Eval {
    let (a1, length) = interval(args, &axis.name("hfTwist"))?;
    let (theta1, theta2) = (args.real(3), args.real(4));
    let mut p = load(args);
    let t = (p[axis.index()] - a1) / length;
    rotate_point(&mut p, axis, (1.0 - t) * theta1 + t * theta2);
    store(args, p)
}

/// Divides the other two coordinates by a scale interpolated from s1 at a1 to s2 at a2 along
/// `axis` and constant beyond; a scale below EPS in magnitude is replaced by 1.
fn taper(args: &mut Args, axis: Axis) -> Eval {
    let (a1, a2, s1, s2) = (args.real(1), args.real(2), args.real(3), args.real(4));
    let mut p = load(args);
    let v = p[axis.index()];
    let mut scale = if v < a1 {
        s1
    } else if v > a2 {
        s2
    } else {
        // Only here does the original divide by the length of the interval.
        let (a1, length) = interval(args, &axis.name("hfTaper"))?;
        let t = (v - a1) / length;
        (1.0 - t) * s1 + t * s2
    };
    if scale.abs() < EPS {
        scale = 1.0;
    }
    let (i, j) = axis.others();
    p[i] /= scale;
    p[j] /= scale;
    store(args, p)
}

/// The sizes of a space map: the point, and source, target and influence arrays of one
/// length, a multiple of 3 (one triple per control point).
fn space_map_sizes(sizes: &[usize]) -> Result<(), String> {
    point(sizes)?;
    let n = sizes.get(1).copied().unwrap_or(0);
    if n % 3 != 0 {
        return Err(format!("the source points (argument 2) must have a multiple of 3 items, not {n}"));
    }
    same_size(sizes, 2, "the target points", 1, "the source points")?;
    same_size(sizes, 3, "the influence b", 1, "the source points")
}

/// Moves the point by `−w · (target − source)` for each control triple in turn, where `w` is
/// `weight(|u|²)` and `u` is the offset from the target scaled per component by
/// `b (1 + |target − source|)` (that component's absolute value, not the vector's length).
/// `weight` returns `None` where the map has no effect. A zero item of b is a fault (the
/// original divides by it).
fn space_map(args: &mut Args, name: &str, weight: fn(f64) -> Option<f64>) -> Eval {
    let mut p = load(args);
    let (source, target, b) = (args.array(1), args.array(2), args.array(3));
    let triples = source.chunks_exact(3).zip(target.chunks_exact(3)).zip(b.chunks_exact(3));
    for (j, ((from, to), b)) in triples.enumerate() {
        if let Some(k) = b.iter().position(|&v| v == 0.0) {
            return Err(Fault::domain(name, format_args!("the influence b[{}] (argument 4) is 0", 3 * j + k + 1)));
        }
        let dt = [to[0] - from[0], to[1] - from[1], to[2] - from[2]];
        let u = [0, 1, 2].map(|c| (p[c] - to[c]) / (b[c] * (1.0 + (dt[c] * dt[c]).sqrt())));
        if let Some(w) = weight(u[0] * u[0] + u[1] * u[1] + u[2] * u[2]) {
            p = [0, 1, 2].map(|c| p[c] - w * dt[c]);
        }
    }
    store(args, p)
}

/// The cubic map's weight `(1 − ρ)³ / (1 + ρ)`, which vanishes beyond `ρ = |u| = 1`.
fn cubic_weight(u2: f64) -> Option<f64> {
    let rho = u2.sqrt();
    (rho <= 1.0).then(|| (1.0 - rho) * (1.0 - rho) * (1.0 - rho) / (1.0 + rho))
}

fn exp_weight(u2: f64) -> Option<f64> {
    Some((-u2).exp())
}

const IO: Param = Param::ArrayInOut;
const A: Param = Param::Array;
const R: Param = Param::Real;

pub(super) const FUNCTIONS: &[Function] = &[
    Function { name: "hfScale3D", params: &[IO, R, R, R], check_sizes: point, eval: scale },
    Function { name: "hfShift3D", params: &[IO, R, R, R], check_sizes: point, eval: shift },
    Function { name: "hfRotate3DZ", params: &[IO, R], check_sizes: point, eval: |a| rotate(a, Axis::Z) },
    Function { name: "hfRotate3DY", params: &[IO, R], check_sizes: point, eval: |a| rotate(a, Axis::Y) },
    Function { name: "hfRotate3DX", params: &[IO, R], check_sizes: point, eval: |a| rotate(a, Axis::X) },
    Function { name: "hfTwistZ", params: &[IO, R, R, R, R], check_sizes: point, eval: |a| twist(a, Axis::Z) },
    Function { name: "hfTwistY", params: &[IO, R, R, R, R], check_sizes: point, eval: |a| twist(a, Axis::Y) },
    Function { name: "hfTwistX", params: &[IO, R, R, R, R], check_sizes: point, eval: |a| twist(a, Axis::X) },
    Function {
        name: "hfStretch3D",
        params: &[IO, A, R, R, R],
        check_sizes: |s| point(s).and_then(|()| exactly(s, 1, "the reference point x0", 3)),
        eval: stretch,
    },
    Function { name: "hfTaperZ", params: &[IO, R, R, R, R], check_sizes: point, eval: |a| taper(a, Axis::Z) },
    Function { name: "hfTaperY", params: &[IO, R, R, R, R], check_sizes: point, eval: |a| taper(a, Axis::Y) },
    Function { name: "hfTaperX", params: &[IO, R, R, R, R], check_sizes: point, eval: |a| taper(a, Axis::X) },
    Function {
        name: "hfSpaceMapCubic",
        params: &[IO, A, A, A],
        check_sizes: space_map_sizes,
        eval: |a| space_map(a, "hfSpaceMapCubic", cubic_weight),
    },
    Function {
        name: "hfSpaceMapExp",
        params: &[IO, A, A, A],
        check_sizes: space_map_sizes,
        eval: |a| space_map(a, "hfSpaceMapExp", exp_weight),
    },
];
