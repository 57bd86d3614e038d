//! The space transformations of LANGUAGE.md §7.3: scaling, shifting, rotation, twisting,
//! stretching, tapering and the two space maps. Each is an inverse mapping: it moves the
//! point in its first array argument in place (so a shape evaluated at the moved point is
//! transformed the other way) and returns 1.

use super::primitives::Axis;
use super::sizes::{at_least, exactly, same_size, size_of};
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

/// The interval `[a1, a2]` (arguments 2 and 3) of the twist or taper `stem` along `axis`, as
/// `(a1, a2 − a1)`: the original divides by its length unchecked, so an empty one is a fault.
fn interval(args: &Args, stem: &str, axis: Axis) -> Result<(f64, f64), Fault> {
    let (a1, a2) = (args.real(1), args.real(2));
    let length = a2 - a1;
    if length == 0.0 {
        let detail = format!("the interval from {a1} to {a2} (arguments 2 and 3) has length 0");
        Err(Fault::domain(&axis.name(stem), detail))
    } else {
        Ok((a1, length))
    }
}

/// Rotation about `axis` by an angle interpolated linearly, and not clamped, from θ1 at a1 to
/// θ2 at a2 along that axis.
fn twist(args: &mut Args, axis: Axis) -> Eval {
    let (a1, length) = interval(args, "hfTwist", axis)?;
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
        let (a1, length) = interval(args, "hfTaper", axis)?;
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
    let n = size_of(sizes, 1);
    if !n.is_multiple_of(3) {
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

/// A transformation whose arguments are the point and reals.
macro_rules! moving {
    ($name:literal, $params:expr, $eval:expr) => {
        Function { name: $name, params: $params, check_sizes: point, eval: $eval }
    };
}

pub(super) const FUNCTIONS: &[Function] = &[
    moving!("hfScale3D", &[IO, R, R, R], scale),
    moving!("hfShift3D", &[IO, R, R, R], shift),
    moving!("hfRotate3DZ", &[IO, R], |a| rotate(a, Axis::Z)),
    moving!("hfRotate3DY", &[IO, R], |a| rotate(a, Axis::Y)),
    moving!("hfRotate3DX", &[IO, R], |a| rotate(a, Axis::X)),
    moving!("hfTwistZ", &[IO, R, R, R, R], |a| twist(a, Axis::Z)),
    moving!("hfTwistY", &[IO, R, R, R, R], |a| twist(a, Axis::Y)),
    moving!("hfTwistX", &[IO, R, R, R, R], |a| twist(a, Axis::X)),
    Function {
        name: "hfStretch3D",
        params: &[IO, A, R, R, R],
        check_sizes: |s| point(s).and_then(|()| exactly(s, 1, "the reference point x0", 3)),
        eval: stretch,
    },
    moving!("hfTaperZ", &[IO, R, R, R, R], |a| taper(a, Axis::Z)),
    moving!("hfTaperY", &[IO, R, R, R, R], |a| taper(a, Axis::Y)),
    moving!("hfTaperX", &[IO, R, R, R, R], |a| taper(a, Axis::X)),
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

#[cfg(test)]
mod tests {
    use super::super::{call, lookup, Arg, FaultKind};
    use super::*;
    use std::f64::consts::{FRAC_1_SQRT_2, FRAC_PI_2, FRAC_PI_4, PI};

    const AXES: [Axis; 3] = [Axis::X, Axis::Y, Axis::Z];

    /// Applies a transformation to `xt` and returns the moved point.
    fn apply(name: &str, xt: &[f64], rest: Vec<Arg>) -> Result<Vec<f64>, Fault> {
        let mut args = vec![Arg::Array(xt.to_vec())];
        args.extend(rest);
        assert_eq!(call(name, &mut args)?, 1.0, "{name} returns 1");
        match &args[0] {
            Arg::Array(moved) => Ok(moved.clone()),
            other => panic!("{other:?}"),
        }
    }

    fn reals(values: &[f64]) -> Vec<Arg> {
        values.iter().map(|&v| Arg::Real(v)).collect()
    }

    fn moved(name: &str, xt: &[f64], params: &[f64]) -> Vec<f64> {
        apply(name, xt, reals(params)).unwrap_or_else(|e| panic!("{name}: {e}"))
    }

    fn fault(name: &str, xt: &[f64], rest: Vec<Arg>) -> Fault {
        let fault = apply(name, xt, rest).expect_err(name);
        assert_eq!(fault.kind, FaultKind::Domain);
        assert!(fault.detail.starts_with(name), "{fault}");
        fault
    }

    fn assert_near(found: &[f64], expected: &[f64]) {
        assert_eq!(found.len(), expected.len());
        for (f, e) in found.iter().zip(expected) {
            assert!((f - e).abs() < 1e-12, "{found:?} is not {expected:?}");
        }
    }

    /// A primitive of the form `(point, centre, reals...)` evaluated at the first 3 items of `x`.
    fn shape(name: &str, x: &[f64], centre: [f64; 3], params: &[f64]) -> f64 {
        let mut args = vec![Arg::Array(x[..3].to_vec()), Arg::Array(centre.to_vec())];
        args.extend(reals(params));
        call(name, &mut args).unwrap()
    }

    const SAMPLES: [[f64; 3]; 4] = [[0.3, -1.2, 2.5], [2.0, 0.0, 0.0], [-1.0, 1.5, 0.5], [0.0, 0.0, 0.0]];

    #[test]
    fn scale_divides_and_maps_the_unit_sphere_to_an_ellipsoid() {
        assert_eq!(moved("hfScale3D", &[2.0, 6.0, -8.0, 7.0], &[2.0, 3.0, 4.0]), [1.0, 2.0, -2.0, 7.0]);
        for p in SAMPLES {
            let scaled = moved("hfScale3D", &p, &[2.0, 3.0, 4.0]);
            let ellipsoid = shape("hfEllipsoid", &p, [0.0; 3], &[2.0, 3.0, 4.0]);
            assert!((shape("hfSphere", &scaled, [0.0; 3], &[1.0]) - ellipsoid).abs() < 1e-12);
        }
        let f = fault("hfScale3D", &[1.0; 3], reals(&[2.0, 0.0, 4.0]));
        assert!(f.detail.contains("sy (argument 3)"), "{f}");
    }

    #[test]
    fn shift_moves_the_shape_by_the_offset() {
        assert_eq!(moved("hfShift3D", &[1.0, 2.0, 3.0], &[1.0, 1.0, -1.0]), [0.0, 1.0, 4.0]);
        for p in SAMPLES {
            let shifted = moved("hfShift3D", &p, &[1.0, -2.0, 0.5]);
            let expected = shape("hfSphere", &p, [1.0, -2.0, 0.5], &[1.5]);
            assert!((shape("hfSphere", &shifted, [0.0; 3], &[1.5]) - expected).abs() < 1e-12);
        }
    }

    /// The centre of a shape rotated by θ about `axis`, the right-handed way.
    fn rotated_centre(c: [f64; 3], axis: Axis, theta: f64) -> [f64; 3] {
        let (s, co) = theta.sin_cos();
        match axis {
            Axis::X => [c[0], c[1] * co - c[2] * s, c[1] * s + c[2] * co],
            Axis::Y => [c[0] * co + c[2] * s, c[1], -c[0] * s + c[2] * co],
            Axis::Z => [c[0] * co - c[1] * s, c[0] * s + c[1] * co, c[2]],
        }
    }

    #[test]
    fn rotations_move_points_by_minus_theta_and_shapes_by_theta() {
        assert_near(&moved("hfRotate3DZ", &[1.0, 0.0, 0.0], &[FRAC_PI_2]), &[0.0, -1.0, 0.0]);
        assert_near(&moved("hfRotate3DX", &[0.0, 1.0, 0.0, 9.0], &[FRAC_PI_2]), &[0.0, 0.0, -1.0, 9.0]);
        assert_near(&moved("hfRotate3DY", &[0.0, 0.0, 1.0], &[FRAC_PI_2]), &[-1.0, 0.0, 0.0]);
        let c = [2.0, -0.5, 1.0];
        for (name, axis) in ["hfRotate3DX", "hfRotate3DY", "hfRotate3DZ"].into_iter().zip(AXES) {
            for p in SAMPLES {
                let q = moved(name, &p, &[0.3]);
                assert_eq!(q[axis.index()], p[axis.index()], "{name} keeps its axis");
                let expected = shape("hfSphere", &p, rotated_centre(c, axis, 0.3), &[1.0]);
                assert!((shape("hfSphere", &q, c, &[1.0]) - expected).abs() < 1e-12, "{name} at {p:?}");
            }
        }
    }

    #[test]
    fn twist_interpolates_the_angle_without_clamping() {
        let twist = [0.0, 1.0, 0.0, FRAC_PI_2];
        assert_eq!(moved("hfTwistZ", &[1.0, 0.0, 0.0], &twist), [1.0, 0.0, 0.0]);
        assert_near(&moved("hfTwistZ", &[1.0, 0.0, 1.0], &twist), &[0.0, -1.0, 1.0]);
        assert_near(&moved("hfTwistZ", &[1.0, 0.0, 0.5], &twist), &[FRAC_1_SQRT_2, -FRAC_1_SQRT_2, 0.5]);
        assert_near(&moved("hfTwistZ", &[1.0, 0.0, 2.0], &twist), &[-1.0, 0.0, 2.0]);
        assert_near(&moved("hfTwistX", &[1.0, 1.0, 0.0], &[0.0, 2.0, 0.0, PI]), &[1.0, 0.0, -1.0]);
        assert_near(&moved("hfTwistY", &[0.0, 1.0, 1.0], &[0.0, 2.0, 0.0, PI]), &[-1.0, 1.0, 0.0]);
        // With equal end angles a twist is a rotation.
        for (axis, name) in AXES.into_iter().zip(["X", "Y", "Z"]) {
            for p in SAMPLES {
                let twisted = moved(&format!("hfTwist{name}"), &p, &[-1.0, 3.0, FRAC_PI_4, FRAC_PI_4]);
                assert_near(&twisted, &moved(&format!("hfRotate3D{name}"), &p, &[FRAC_PI_4]));
            }
            let f = fault(&axis.name("hfTwist"), &[1.0; 3], reals(&[2.0, 2.0, 0.0, 1.0]));
            assert!(f.detail.contains("length 0"), "{f}");
        }
    }

    #[test]
    fn stretch_scales_about_the_reference_point() {
        let mut args = vec![Arg::Array(vec![3.0, 5.0, 2.0]), Arg::Array(vec![1.0, 1.0, 1.0])];
        args.extend(reals(&[2.0, 4.0, -1.0]));
        assert_eq!(call("hfStretch3D", &mut args), Ok(1.0));
        assert_eq!(args[0], Arg::Array(vec![2.0, 2.0, 0.0]));
        assert_eq!(args[1], Arg::Array(vec![1.0, 1.0, 1.0]), "x0 is only read");
        let x0 = [0.5, -1.0, 2.0];
        for p in SAMPLES {
            let mut rest = vec![Arg::Array(x0.to_vec())];
            rest.extend(reals(&[2.0, 3.0, 0.5]));
            let stretched = apply("hfStretch3D", &p, rest).unwrap();
            let expected = shape("hfEllipsoid", &p, x0, &[2.0, 3.0, 0.5]);
            assert!((shape("hfSphere", &stretched, x0, &[1.0]) - expected).abs() < 1e-12);
        }
        let mut rest = vec![Arg::Array(x0.to_vec())];
        rest.extend(reals(&[2.0, 3.0, 0.0]));
        assert!(fault("hfStretch3D", &[1.0; 3], rest).detail.contains("sz (argument 5)"));
    }

    #[test]
    fn taper_scales_the_cross_section_along_the_axis() {
        // Scale 1 below a1 = 0, 3 above a2 = 2, linear in between.
        let taper = [0.0, 2.0, 1.0, 3.0];
        for (name, axis) in ["hfTaperX", "hfTaperY", "hfTaperZ"].into_iter().zip(AXES) {
            let at = |h: f64| {
                let mut p = [6.0; 3];
                p[axis.index()] = h;
                p
            };
            let expect = |h: f64, v: f64| {
                let mut p = [v; 3];
                p[axis.index()] = h;
                p
            };
            assert_eq!(moved(name, &at(-1.0), &taper), expect(-1.0, 6.0), "{name}");
            assert_eq!(moved(name, &at(3.0), &taper), expect(3.0, 2.0), "{name}");
            assert_eq!(moved(name, &at(1.0), &taper), expect(1.0, 3.0), "{name}");
            assert_eq!(moved(name, &at(0.5), &taper), expect(0.5, 4.0), "{name}");
            // A scale below EPS is replaced by 1.
            assert_eq!(moved(name, &at(-1.0), &[0.0, 2.0, 5e-7, 3.0]), expect(-1.0, 6.0), "{name}");
            // An empty interval divides by 0 only at its own position.
            assert_eq!(moved(name, &at(5.0), &[1.0, 1.0, 1.0, 3.0]), expect(5.0, 2.0), "{name}");
            let f = fault(name, &at(1.0), reals(&[1.0, 1.0, 1.0, 3.0]));
            assert!(f.detail.contains("length 0"), "{f}");
        }
        // A tapered cylinder of radius 1 has radius 2 where the scale is 2.
        let p = moved("hfTaperZ", &[2.0, 0.0, 1.0], &taper);
        assert_eq!(shape("hfCylinderZ", &p, [0.0; 3], &[1.0]), 0.0);
    }

    /// One control triple of a space map: (source, target, b).
    type Triple = ([f64; 3], [f64; 3], [f64; 3]);

    fn map(name: &str, xt: &[f64], triples: &[Triple]) -> Result<Vec<f64>, Fault> {
        let column = |k: usize| Arg::Array(triples.iter().flat_map(|t| [t.0, t.1, t.2][k]).collect());
        apply(name, xt, vec![column(0), column(1), column(2)])
    }

    #[test]
    fn cubic_space_map_pulls_the_target_to_the_source_within_its_reach() {
        let m = |xt: &[f64], triples: &[Triple]| map("hfSpaceMapCubic", xt, triples).unwrap();
        let one = ([0.0; 3], [1.0, 0.0, 0.0], [1.0; 3]);
        assert_eq!(m(&[1.0, 0.0, 0.0, 4.0], &[one]), [0.0, 0.0, 0.0, 4.0]);
        // u = 0.5 / (1 · (1 + 1)) = 0.25, so the weight is 0.75³ / 1.25 = 0.3375.
        assert_near(&m(&[1.5, 0.0, 0.0], &[one]), &[1.1625, 0.0, 0.0]);
        assert_eq!(m(&[5.0, 0.0, 0.0], &[one]), [5.0, 0.0, 0.0]);
        // Each component is scaled by its own |Δ|: here u = (0, 0.5, 0), weight 0.125 / 1.5.
        let far = ([0.0; 3], [2.0, 0.0, 0.0], [1.0; 3]);
        assert_near(&m(&[2.0, 0.5, 0.0], &[far]), &[2.0 - 2.0 / 12.0, 0.5, 0.0]);
        // The second triple sees the point the first one moved: u = (0, −0.5, 0).
        let up = ([0.0; 3], [0.0, 1.0, 0.0], [1.0; 3]);
        assert_near(&m(&[1.0, 0.0, 0.0], &[one, up]), &[0.0, -1.0 / 12.0, 0.0]);
        let zero_b = ([0.0; 3], [0.0, 1.0, 0.0], [1.0, 0.0, 1.0]);
        let f = map("hfSpaceMapCubic", &[1.0, 0.0, 0.0], &[one, zero_b]).expect_err("b = 0");
        assert!(f.detail.contains("b[5] (argument 4)"), "{f}");
    }

    #[test]
    fn exponential_space_map_weights_by_a_gaussian() {
        let m = |xt: &[f64], triples: &[Triple]| map("hfSpaceMapExp", xt, triples).unwrap();
        let one = ([0.0; 3], [1.0, 0.0, 0.0], [1.0; 3]);
        assert_eq!(m(&[1.0, 0.0, 0.0], &[one]), [0.0, 0.0, 0.0]);
        // u = 0.25, so the weight is exp(−0.0625) = 0.9394130628134758.
        assert_near(&m(&[1.5, 0.0, 0.0], &[one]), &[1.5 - 0.9394130628134758, 0.0, 0.0]);
        assert_eq!(m(&[1.0, 40.0, 0.0], &[one]), [1.0, 40.0, 0.0]);
        let f = map("hfSpaceMapExp", &[1.0; 3], &[([0.0; 3], [1.0; 3], [0.0, 1.0, 1.0])]).expect_err("b = 0");
        assert_eq!(f.kind, FaultKind::Domain);
        assert!(f.detail.contains("b[1]"), "{f}");
    }

    #[test]
    fn sizes_are_checked_statically() {
        let error = |name: &str, sizes: &[usize]| (lookup(name).unwrap().check_sizes)(sizes);
        assert_eq!(
            error("hfRotate3DZ", &[2, 0]),
            Err("the point xt (argument 1) must have at least 3 items, not 2".into())
        );
        assert_eq!(error("hfTaperX", &[4, 0, 0, 0, 0]), Ok(()));
        assert_eq!(
            error("hfStretch3D", &[3, 2, 0, 0, 0]),
            Err("the reference point x0 (argument 2) must have 3 items, not 2".into())
        );
        assert_eq!(
            error("hfSpaceMapExp", &[3, 4, 4, 4]),
            Err("the source points (argument 2) must have a multiple of 3 items, not 4".into())
        );
        assert_eq!(
            error("hfSpaceMapCubic", &[3, 6, 3, 6]),
            Err("the target points (argument 3) must have 6 items like the source points, not 3".into())
        );
        assert_eq!(
            error("hfSpaceMapCubic", &[3, 6, 6, 9]),
            Err("the influence b (argument 4) must have 6 items like the source points, not 9".into())
        );
        assert_eq!(error("hfSpaceMapCubic", &[3, 6, 6, 6]), Ok(()));
    }
}
