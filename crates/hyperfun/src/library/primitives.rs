//! The FRep primitives of LANGUAGE.md §7.1 other than the convolution surfaces: the quadrics
//! (sphere, ellipsoid, cylinders, cones, tori), the block, the superellipsoid, the three blob
//! sums (Blinn, Nishimura, Wyvill) and Gardner's noise. Each is `f >= 0` inside.
//!
//! Also the array-size checks and the [`Axis`] that the transformations share.

use super::maths::r_intersection;
use super::sizes::{at_least, exactly, same_size};
use super::{Args, Eval, Fault, Function, Param, EPS, SENTINEL};

/// A coordinate axis: that of a cylinder, cone or torus, or of a rotation, twist or taper.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum Axis {
    X,
    Y,
    Z,
}

impl Axis {
    /// The axis's index in a point array.
    pub(super) fn index(self) -> usize {
        self as usize
    }

    /// The indices of the other two axes, in increasing order (the order the original's
    /// formulas use them in).
    pub(super) fn others(self) -> (usize, usize) {
        match self {
            Axis::X => (1, 2),
            Axis::Y => (0, 2),
            Axis::Z => (0, 1),
        }
    }

    /// The library name of the variant along this axis, e.g. `hfConeX`.
    pub(super) fn name(self, stem: &str) -> String {
        let letter = match self {
            Axis::X => 'X',
            Axis::Y => 'Y',
            Axis::Z => 'Z',
        };
        format!("{stem}{letter}")
    }
}

/// The point and the centre (or vertex) of a primitive: the original returns its sentinel
/// unless the point has 3 items, and reads 3 items of the centre.
fn point_and(sizes: &[usize], centre: &str) -> Result<(), String> {
    exactly(sizes, 0, "the point x", 3)?;
    exactly(sizes, 1, centre, 3)
}

fn point_and_centre(sizes: &[usize]) -> Result<(), String> {
    point_and(sizes, "the centre")
}

/// `x - centre`, for the point (argument 1) and the centre (argument 2).
fn offset(args: &Args) -> [f64; 3] {
    let (x, c) = (args.array(0), args.array(1));
    [x[0] - c[0], x[1] - c[1], x[2] - c[2]]
}

fn sphere(args: &mut Args) -> Eval {
    let [dx, dy, dz] = offset(args);
    let r = args.real(2);
    Ok(r * r - dx * dx - dy * dy - dz * dz)
}

fn ellipsoid(args: &mut Args) -> Eval {
    let (a, b, c) = (args.real(2), args.real(3), args.real(4));
    if [a, b, c].iter().any(|v| v.abs() < EPS) {
        return Ok(SENTINEL);
    }
    let [dx, dy, dz] = offset(args);
    let (u, v, w) = (dx / a, dy / b, dz / c);
    Ok(1.0 - u * u - v * v - w * w)
}

fn torus(args: &mut Args, axis: Axis) -> Eval {
    let squares = offset(args).map(|d| d * d);
    let (big, small) = (args.real(2), args.real(3));
    let (i, j) = axis.others();
    Ok(small * small - squares[0] - squares[1] - squares[2] - big * big + 2.0 * big * (squares[i] + squares[j]).sqrt())
}

fn cylinder(args: &mut Args, axis: Axis) -> Eval {
    let d = offset(args);
    let r = args.real(2);
    let (i, j) = axis.others();
    Ok(r * r - d[i] * d[i] - d[j] * d[j])
}

fn elliptic_cylinder(args: &mut Args, axis: Axis) -> Eval {
    let (a, b) = (args.real(2), args.real(3));
    if a.abs() < EPS || b.abs() < EPS {
        return Ok(SENTINEL);
    }
    let d = offset(args);
    let (i, j) = axis.others();
    let (u, v) = (d[i] / a, d[j] / b);
    Ok(1.0 - u * u - v * v)
}

/// The double cone along `axis` whose cross-section at distance 1 from the apex has half-axes
/// `a` and `b`. The original divides by them unchecked; a zero one is a fault here.
fn cone_value(args: &Args, axis: Axis, stem: &str, half_axes: [(f64, &str); 2]) -> Eval {
    if let Some((_, what)) = half_axes.iter().find(|(v, _)| *v == 0.0) {
        return Err(Fault::domain(&axis.name(stem), format_args!("{what} is 0")));
    }
    let [(a, _), (b, _)] = half_axes;
    let d = offset(args);
    let (i, j) = axis.others();
    let (h, u, v) = (d[axis.index()], d[i] / a, d[j] / b);
    Ok(h * h - u * u - v * v)
}

fn cone(args: &mut Args, axis: Axis) -> Eval {
    let radius = (args.real(2), "the radius R (argument 3)");
    cone_value(args, axis, "hfCone", [radius, radius])
}

fn elliptic_cone(args: &mut Args, axis: Axis) -> Eval {
    let a = (args.real(2), "the half-axis a (argument 3)");
    let b = (args.real(3), "the half-axis b (argument 4)");
    cone_value(args, axis, "hfEllCone", [a, b])
}

/// The box spanning `[vertex, vertex + size]`: the R-intersection of three slabs.
fn block(args: &mut Args) -> Eval {
    let size = [args.real(2), args.real(3), args.real(4)];
    if size.iter().any(|&s| s < 0.0) {
        return Ok(SENTINEL);
    }
    let (x, v) = (args.array(0), args.array(1));
    let slab = |k: usize| (x[k] - v[k]) * (v[k] + size[k] - x[k]);
    Ok(r_intersection(r_intersection(slab(0), slab(1)), slab(2)))
}

fn superellipsoid(args: &mut Args) -> Eval {
    let (a, b, c, s1, s2) = (args.real(2), args.real(3), args.real(4), args.real(5), args.real(6));
    if [a, b, c, s1, s2].iter().any(|v| v.abs() < EPS) {
        return Ok(SENTINEL);
    }
    let [dx, dy, dz] = offset(args);
    let (u, v, w) = (dx / a, dy / b, dz / c);
    let p = 2.0 / s2;
    let horizontal = (u.abs().powf(p) + v.abs().powf(p)).powf(s2 / s1);
    Ok(1.0 - horizontal - w.abs().powf(2.0 / s1))
}

/// The sizes of a blob sum: the point, x0 (which sets the number of blobs; arrays are never
/// empty, so the original's sentinel for no blobs cannot occur), and the other per-blob
/// arrays, each as long as x0.
fn blob_sizes(sizes: &[usize], per_blob: &[(usize, &str)]) -> Result<(), String> {
    at_least(sizes, 0, "the point x", 3)?;
    per_blob.iter().try_for_each(|&(arg, what)| same_size(sizes, arg, what, 1, "x0"))
}

/// Folds `kernel(sum, blob index, squared distance)` over the blobs centred at the items of
/// x0, y0, z0 (arguments 2-4), then subtracts the threshold, argument `threshold`.
fn blob_sum(args: &Args, threshold: usize, kernel: impl Fn(f64, usize, f64) -> Eval) -> Eval {
    let x = args.array(0);
    let (x0, y0, z0) = (args.array(1), args.array(2), args.array(3));
    let mut sum = 0.0;
    for i in 0..x0.len() {
        let (dx, dy, dz) = (x[0] - x0[i], x[1] - y0[i], x[2] - z0[i]);
        sum = kernel(sum, i, dx * dx + dy * dy + dz * dz)?;
    }
    Ok(sum - args.real(threshold))
}

/// Blinn's blobby molecules: `b exp(-a r²)` per blob.
fn blobby(args: &mut Args) -> Eval {
    let (a, b) = (args.array(4), args.array(5));
    blob_sum(args, 6, |sum, i, r2| Ok(sum + b[i] * (-a[i] * r2).exp()))
}

/// Nishimura's metaballs: a piecewise quadratic of `r/d` per blob; blobs with `d <= 0` are
/// skipped.
fn metaball(args: &mut Args) -> Eval {
    let (b, d) = (args.array(4), args.array(5));
    blob_sum(args, 6, |sum, i, r2| {
        let (b, d) = (b[i], d[i]);
        if d > 0.0 {
            let r = r2.sqrt();
            let rd = r / d;
            if r <= d / 3.0 {
                return Ok(sum + b * (1.0 - 3.0 * rd * rd));
            }
            if r < d {
                return Ok(sum + 1.5 * b * (1.0 - rd) * (1.0 - rd));
            }
        }
        Ok(sum)
    })
}

/// Wyvill's soft objects: a polynomial in `(r/d)²` per blob within its radius `d`. At the
/// centre of a blob with `d = 0` (or so small that `d⁶` vanishes) the original divides 0 by 0.
fn soft(args: &mut Args) -> Eval {
    let d = args.array(4);
    blob_sum(args, 5, |sum, i, r2| {
        let d = d[i];
        // A NaN distance or radius leaves the blob out, as the original's comparison does.
        if r2.sqrt() <= d {
            let (r4, d2) = (r2 * r2, d * d);
            let d4 = d2 * d2;
            if 9.0 * d4 * d2 == 0.0 {
                return Err(Fault::domain(
                    "hfSoft",
                    format_args!("the radius of influence d[{}] (argument 5) is {d}, too small to divide by", i + 1),
                ));
            }
            return Ok(sum + 1.0 - 22.0 * r2 / (9.0 * d2) + 17.0 * r4 / (9.0 * d4) - 4.0 * r4 * r2 / (9.0 * d4 * d2));
        }
        Ok(sum)
    })
}

/// Gardner's noise: a product of one two-term sine series per axis, the second term of each
/// phase-shifted by the sine of the previous axis (z for x, x for y, y for z).
fn noise_g(args: &mut Args) -> Eval {
    let x = args.array(0);
    let (amp, freq, phase) = (args.real(1), args.real(2), args.real(3));
    let w = [freq * x[0], freq * x[1], freq * x[2]];
    let s = w.map(f64::sin);
    let amp2 = amp / 1.17;
    let series = |k: usize, previous: usize| amp * s[k] + amp2 * (w[k] / 1.35 + phase * s[previous]).sin();
    Ok(series(0, 2) * series(1, 0) * series(2, 1))
}

const A: Param = Param::Array;
const R: Param = Param::Real;

/// A primitive whose arguments are the point, the centre and reals.
macro_rules! centred {
    ($name:literal, $params:expr, $eval:expr) => {
        Function { name: $name, params: $params, check_sizes: point_and_centre, eval: $eval }
    };
}

pub(super) const FUNCTIONS: &[Function] = &[
    centred!("hfSphere", &[A, A, R], sphere),
    centred!("hfEllipsoid", &[A, A, R, R, R], ellipsoid),
    centred!("hfTorusZ", &[A, A, R, R], |a| torus(a, Axis::Z)),
    centred!("hfTorusX", &[A, A, R, R], |a| torus(a, Axis::X)),
    centred!("hfTorusY", &[A, A, R, R], |a| torus(a, Axis::Y)),
    centred!("hfEllCylX", &[A, A, R, R], |a| elliptic_cylinder(a, Axis::X)),
    centred!("hfEllCylY", &[A, A, R, R], |a| elliptic_cylinder(a, Axis::Y)),
    centred!("hfEllCylZ", &[A, A, R, R], |a| elliptic_cylinder(a, Axis::Z)),
    centred!("hfCylinderX", &[A, A, R], |a| cylinder(a, Axis::X)),
    centred!("hfCylinderY", &[A, A, R], |a| cylinder(a, Axis::Y)),
    centred!("hfCylinderZ", &[A, A, R], |a| cylinder(a, Axis::Z)),
    Function { name: "hfBlock", params: &[A, A, R, R, R], check_sizes: |s| point_and(s, "the vertex"), eval: block },
    Function {
        name: "hfBlobby",
        params: &[A, A, A, A, A, A, R],
        check_sizes: |s| blob_sizes(s, &[(2, "y0"), (3, "z0"), (4, "a"), (5, "b")]),
        eval: blobby,
    },
    Function {
        name: "hfMetaBall",
        params: &[A, A, A, A, A, A, R],
        check_sizes: |s| blob_sizes(s, &[(2, "y0"), (3, "z0"), (4, "b"), (5, "d")]),
        eval: metaball,
    },
    Function {
        name: "hfSoft",
        params: &[A, A, A, A, A, R],
        check_sizes: |s| blob_sizes(s, &[(2, "y0"), (3, "z0"), (4, "d")]),
        eval: soft,
    },
    Function {
        name: "hfNoiseG",
        params: &[A, R, R, R],
        check_sizes: |s| exactly(s, 0, "the point x", 3),
        eval: noise_g,
    },
    centred!("hfSuperell", &[A, A, R, R, R, R, R], superellipsoid),
    centred!("hfConeX", &[A, A, R], |a| cone(a, Axis::X)),
    centred!("hfConeY", &[A, A, R], |a| cone(a, Axis::Y)),
    centred!("hfConeZ", &[A, A, R], |a| cone(a, Axis::Z)),
    centred!("hfEllConeX", &[A, A, R, R], |a| elliptic_cone(a, Axis::X)),
    centred!("hfEllConeY", &[A, A, R, R], |a| elliptic_cone(a, Axis::Y)),
    centred!("hfEllConeZ", &[A, A, R, R], |a| elliptic_cone(a, Axis::Z)),
];

#[cfg(test)]
mod tests {
    use super::super::{call, lookup, Arg, FaultKind};
    use super::*;

    const AXES: [Axis; 3] = [Axis::X, Axis::Y, Axis::Z];

    fn array(v: &[f64]) -> Arg {
        Arg::Array(v.to_vec())
    }

    /// Calls a primitive of the form `(point, centre, reals...)`.
    fn eval(name: &str, x: [f64; 3], centre: [f64; 3], reals: &[f64]) -> Eval {
        let mut args = vec![array(&x), array(&centre)];
        args.extend(reals.iter().map(|&v| Arg::Real(v)));
        call(name, &mut args)
    }

    fn ok(name: &str, x: [f64; 3], centre: [f64; 3], reals: &[f64]) -> f64 {
        eval(name, x, centre, reals).unwrap_or_else(|e| panic!("{name}: {e}"))
    }

    /// `centre + offset`, with the offset given as (along the axis, first other, second other).
    fn around(centre: [f64; 3], axis: Axis, (h, u, v): (f64, f64, f64)) -> [f64; 3] {
        let mut p = centre;
        let (i, j) = axis.others();
        p[axis.index()] += h;
        p[i] += u;
        p[j] += v;
        p
    }

    fn assert_close(found: f64, expected: f64) {
        assert!((found - expected).abs() <= 1e-12 * expected.abs().max(1.0), "{found} is not {expected}");
    }

    fn size_error(name: &str, sizes: &[usize]) -> String {
        (lookup(name).unwrap().check_sizes)(sizes).expect_err(name)
    }

    #[test]
    fn sphere_is_r_squared_at_the_centre_and_zero_on_the_surface() {
        let c = [1.0, 2.0, 3.0];
        assert_eq!(ok("hfSphere", c, c, &[2.0]), 4.0);
        assert_eq!(ok("hfSphere", [1.0, 2.0, 5.0], c, &[2.0]), 0.0);
        assert_eq!(ok("hfSphere", [2.0, 3.0, 4.0], c, &[2.0]), 1.0);
        assert_eq!(ok("hfSphere", [1.0, 2.0, 6.0], c, &[-2.0]), -5.0);
    }

    #[test]
    fn ellipsoid_half_axes_and_sentinel() {
        let c = [1.0, 1.0, 1.0];
        for p in [[3.0, 1.0, 1.0], [1.0, -2.0, 1.0], [1.0, 1.0, 5.0]] {
            assert_eq!(ok("hfEllipsoid", p, c, &[2.0, 3.0, 4.0]), 0.0, "{p:?}");
        }
        assert_eq!(ok("hfEllipsoid", [2.0, 2.5, 3.0], c, &[2.0, 3.0, 4.0]), 0.25);
        assert_eq!(ok("hfEllipsoid", [2.0, 2.5, 3.0], c, &[-2.0, 3.0, -4.0]), 0.25);
        assert_eq!(ok("hfEllipsoid", c, c, &[2.0, 3.0, 4.0]), 1.0);
        for axes in [[9e-7, 1.0, 1.0], [1.0, -5e-7, 1.0], [1.0, 1.0, 0.0]] {
            assert_eq!(ok("hfEllipsoid", c, c, &axes), SENTINEL, "{axes:?}");
        }
    }

    #[test]
    fn torus_is_the_disc_radius_minus_the_distance_to_the_core_circle() {
        // r0² − dx² − dy² − dz² − R² + 2Rρ = r0² − (ρ − R)² − h², with ρ the distance from the
        // axis and h the height along it.
        let (c, big, small) = ([1.0, -1.0, 2.0], 3.0, 1.0);
        for (name, axis) in ["hfTorusX", "hfTorusY", "hfTorusZ"].into_iter().zip(AXES) {
            assert_eq!(ok(name, around(c, axis, (0.0, 3.0, 0.0)), c, &[big, small]), 1.0, "{name} core");
            assert_eq!(ok(name, around(c, axis, (0.0, 0.0, -4.0)), c, &[big, small]), 0.0, "{name} rim");
            assert_eq!(ok(name, c, c, &[big, small]), small * small - big * big, "{name} hole");
            let (h, u, v): (f64, f64, f64) = (0.7, -1.3, 2.1);
            let rho = (u * u + v * v).sqrt();
            let expected = small * small - (rho - big) * (rho - big) - h * h;
            assert_close(ok(name, around(c, axis, (h, u, v)), c, &[big, small]), expected);
        }
    }

    #[test]
    fn cylinders_ignore_the_coordinate_along_their_axis() {
        let c = [1.0, 2.0, 3.0];
        for (name, axis) in ["hfCylinderX", "hfCylinderY", "hfCylinderZ"].into_iter().zip(AXES) {
            assert_eq!(ok(name, around(c, axis, (100.0, 1.0, 1.0)), c, &[2.0]), 2.0, "{name}");
            assert_eq!(ok(name, around(c, axis, (-7.0, 0.0, 2.0)), c, &[2.0]), 0.0, "{name}");
        }
    }

    #[test]
    fn elliptic_cylinders_take_a_then_b_in_axis_order() {
        let c = [1.0, 2.0, 3.0];
        for (name, axis) in ["hfEllCylX", "hfEllCylY", "hfEllCylZ"].into_iter().zip(AXES) {
            assert_eq!(ok(name, around(c, axis, (50.0, 2.0, 0.0)), c, &[2.0, 3.0]), 0.0, "{name}");
            assert_eq!(ok(name, around(c, axis, (50.0, 0.0, 3.0)), c, &[2.0, 3.0]), 0.0, "{name}");
            assert_eq!(ok(name, around(c, axis, (-9.0, 1.0, 1.5)), c, &[2.0, 3.0]), 0.5, "{name}");
            assert_eq!(ok(name, c, c, &[5e-7, 3.0]), SENTINEL, "{name}");
            assert_eq!(ok(name, c, c, &[2.0, -1e-9]), SENTINEL, "{name}");
        }
    }

    #[test]
    fn cones_have_radius_r_at_distance_one_from_the_apex() {
        let c = [-1.0, 0.5, 2.0];
        for (name, axis) in ["hfConeX", "hfConeY", "hfConeZ"].into_iter().zip(AXES) {
            assert_eq!(ok(name, around(c, axis, (1.0, 2.0, 0.0)), c, &[2.0]), 0.0, "{name}");
            assert_eq!(ok(name, around(c, axis, (-2.0, 0.0, 4.0)), c, &[2.0]), 0.0, "{name} other nappe");
            assert_eq!(ok(name, around(c, axis, (3.0, 0.0, 0.0)), c, &[2.0]), 9.0, "{name}");
            assert_eq!(ok(name, around(c, axis, (0.0, 4.0, 0.0)), c, &[-2.0]), -4.0, "{name}");
            let fault = eval(name, c, c, &[0.0]).expect_err(name);
            assert_eq!(fault.kind, FaultKind::Domain);
            assert!(fault.detail.starts_with(name) && fault.detail.contains("R (argument 3)"), "{fault}");
        }
        for (name, axis) in ["hfEllConeX", "hfEllConeY", "hfEllConeZ"].into_iter().zip(AXES) {
            assert_eq!(ok(name, around(c, axis, (1.0, 2.0, 0.0)), c, &[2.0, 3.0]), 0.0, "{name}");
            assert_eq!(ok(name, around(c, axis, (-1.0, 0.0, 3.0)), c, &[2.0, 3.0]), 0.0, "{name}");
            assert_eq!(ok(name, around(c, axis, (2.0, 1.0, 1.5)), c, &[2.0, 3.0]), 3.5, "{name}");
            for (ab, arg) in [([0.0, 3.0], "a (argument 3)"), ([2.0, -0.0], "b (argument 4)")] {
                let fault = eval(name, c, c, &ab).expect_err(name);
                assert_eq!(fault.kind, FaultKind::Domain);
                assert!(fault.detail.contains(arg), "{fault}");
            }
        }
    }

    #[test]
    fn block_spans_vertex_to_vertex_plus_size() {
        let (v, size) = ([1.0, 1.0, 1.0], [2.0, 3.0, 4.0]);
        // Inside [1,3]×[1,4]×[1,5]; a centre-and-half-size box would not contain it.
        assert!(ok("hfBlock", [2.5, 3.5, 4.5], v, &size) > 0.0);
        // Inside a centre-and-half-size box, outside this one.
        assert!(ok("hfBlock", [0.5, 0.5, 0.5], v, &size) < 0.0);
        assert!(ok("hfBlock", [3.1, 2.0, 2.0], v, &size) < 0.0);
        // On a face, the R-intersection of 0 with positive slabs is exactly 0.
        assert_eq!(ok("hfBlock", [1.0, 2.0, 3.0], v, &size), 0.0);
        // At the centre of the cube [0,2]³ every slab is 1: with g = 2 − √2 (the first
        // R-intersection), f = g + 1 − √(g² + 1).
        assert_close(ok("hfBlock", [1.0, 1.0, 1.0], [0.0; 3], &[2.0, 2.0, 2.0]), 0.4268447865902274);
        assert_eq!(ok("hfBlock", v, v, &[2.0, 3.0, -1e-9]), SENTINEL);
        assert_eq!(ok("hfBlock", v, v, &[-1.0, 3.0, 4.0]), SENTINEL);
        // A zero size is allowed: a flat box, nowhere inside.
        assert!(ok("hfBlock", [1.5, 2.0, 2.0], v, &[0.0, 3.0, 4.0]) < 0.0);
    }

    #[test]
    fn superellipsoid_shapes_and_sentinels() {
        // s1 = s2 = 1 is the ellipsoid.
        let (c, axes) = ([0.5, -1.0, 2.0], [2.0, 3.0, 4.0]);
        for p in [[1.0, 0.0, 3.0], [-1.0, 1.0, 1.0], [4.0, 4.0, 4.0]] {
            let ellipsoid = ok("hfEllipsoid", p, c, &axes);
            assert_close(ok("hfSuperell", p, c, &[axes[0], axes[1], axes[2], 1.0, 1.0]), ellipsoid);
        }
        // s1 = s2 = 2 is the octahedron |x| + |y| + |z| <= 1.
        assert_eq!(ok("hfSuperell", [0.25, -0.25, 0.25], [0.0; 3], &[1.0, 1.0, 1.0, 2.0, 2.0]), 0.25);
        // s2 shapes the xy cross-section, s1 the profile in z: 1 − (|x| + |y|)² − z².
        assert_eq!(ok("hfSuperell", [0.25, 0.25, 0.5], [0.0; 3], &[1.0, 1.0, 1.0, 1.0, 2.0]), 0.5);
        for k in 0..5 {
            let mut params = [1.0; 5];
            params[k] = -9e-7;
            assert_eq!(ok("hfSuperell", c, c, &params), SENTINEL, "parameter {k}");
        }
    }

    /// Calls a blob sum with one array per column of `blobs` after the point, then `t`.
    fn blob_call(name: &str, x: [f64; 3], blobs: &[&[f64]], t: f64) -> Eval {
        let mut args = vec![array(&x)];
        let columns = blobs[0].len();
        args.extend((0..columns).map(|k| Arg::Array(blobs.iter().map(|b| b[k]).collect())));
        args.push(Arg::Real(t));
        call(name, &mut args)
    }

    fn blob(name: &str, x: [f64; 3], blobs: &[&[f64]], t: f64) -> f64 {
        blob_call(name, x, blobs, t).unwrap_or_else(|e| panic!("{name}: {e}"))
    }

    #[test]
    fn blobby_sums_gaussians() {
        // Each blob: x0, y0, z0, a, b.
        let one: &[f64] = &[1.0, 2.0, 3.0, 2.0, 3.0];
        assert_eq!(blob("hfBlobby", [1.0, 2.0, 3.0], &[one], 0.5), 2.5);
        assert_close(blob("hfBlobby", [1.0, 2.0, 4.0], &[one], 0.5), 3.0 / std::f64::consts::E.powi(2) - 0.5);
        let pair: [&[f64]; 2] = [&[-1.0, 0.0, 0.0, 1.0, 1.0], &[1.0, 0.0, 0.0, 1.0, 1.0]];
        assert_close(blob("hfBlobby", [0.0; 3], &pair, 0.25), 2.0 / std::f64::consts::E - 0.25);
    }

    #[test]
    fn metaball_pieces_meet_at_a_third_of_the_radius() {
        // Each blob: x0, y0, z0, b, d.
        let c = [1.0, -2.0, 0.5];
        let one: &[f64] = &[c[0], c[1], c[2], 2.0, 3.0];
        let at = |r: f64| blob("hfMetaBall", [c[0], c[1] + r, c[2]], &[one], 0.25);
        assert_eq!(at(0.0), 2.0 - 0.25);
        // At r = d/3 the inner piece gives b(1 − 1/3) and the outer 1.5b(2/3)²: both 4/3.
        assert_close(at(1.0), 4.0 / 3.0 - 0.25);
        assert!((at(1.0 + 1e-9) - at(1.0)).abs() < 1e-8, "continuous at d/3");
        assert_close(at(2.0), 1.5 * 2.0 / 9.0 - 0.25);
        assert_eq!(at(3.0), -0.25);
        assert_eq!(at(5.0), -0.25);
        // Blobs with d <= 0 (or NaN) contribute nothing.
        let skipped = |d: f64| [c[0], c[1], c[2], 100.0, d];
        let (zero, negative, nan) = (skipped(0.0), skipped(-1.0), skipped(f64::NAN));
        assert_eq!(blob("hfMetaBall", c, &[one, &zero, &negative, &nan], 0.25), 2.0 - 0.25);
    }

    #[test]
    fn soft_kernel_is_one_half_zero_at_centre_half_radius_and_radius() {
        // Each blob: x0, y0, z0, d. Wyvill's kernel is 1 at r = 0, 1/2 at r = d/2, 0 at r = d.
        let c = [0.5, 0.5, -3.0];
        let one: &[f64] = &[c[0], c[1], c[2], 2.0];
        let at = |r: f64| blob("hfSoft", [c[0] - r, c[1], c[2]], &[one], 0.1);
        assert_eq!(at(0.0), 1.0 - 0.1);
        assert_close(at(1.0), 0.5 - 0.1);
        assert_close(at(2.0), -0.1);
        assert_eq!(at(3.0), -0.1);
        // A zero radius is harmless away from the blob's centre, a fault at it.
        let zero: &[f64] = &[c[0], c[1], c[2], 0.0];
        assert_eq!(blob("hfSoft", [0.0; 3], &[zero], 0.1), -0.1);
        for d in [0.0, 1e-60] {
            let fault = blob_call("hfSoft", c, &[&[c[0], c[1], c[2], d]], 0.1).expect_err("d = 0");
            assert_eq!(fault.kind, FaultKind::Domain);
            assert!(fault.detail.contains("d[1]"), "{fault}");
        }
    }

    #[test]
    fn gardner_noise_values() {
        // Independently computed (Python): amp 1, freq 1, phase 0 at (π/2, π/2, π/2) gives
        // (1 + sin(π/2.7)/1.17)³; amp 2, freq 1, phase 0.7 at (0.3, −1.2, 2.5) couples the axes.
        let h = std::f64::consts::FRAC_PI_2;
        let noise = |x: [f64; 3], amp: f64, freq: f64, phase: f64| {
            call("hfNoiseG", &mut [array(&x), Arg::Real(amp), Arg::Real(freq), Arg::Real(phase)]).unwrap()
        };
        assert_close(noise([h, h, h], 1.0, 1.0, 0.0), 5.685500977187666);
        assert_close(noise([0.3, -1.2, 2.5], 2.0, 1.0, 0.7), -13.241080367986074);
        assert_eq!(noise([0.3, -1.2, 2.5], 0.0, 1.0, 0.7), 0.0);
    }

    #[test]
    fn sizes_are_checked_statically() {
        assert_eq!(size_error("hfSphere", &[4, 3, 0]), "the point x (argument 1) must have 3 items, not 4");
        assert_eq!(size_error("hfTorusY", &[3, 2, 0, 0]), "the centre (argument 2) must have 3 items, not 2");
        assert_eq!(size_error("hfBlock", &[3, 4, 0, 0, 0]), "the vertex (argument 2) must have 3 items, not 4");
        assert_eq!(size_error("hfNoiseG", &[2, 0, 0, 0]), "the point x (argument 1) must have 3 items, not 2");
        assert_eq!(size_error("hfBlobby", &[3, 2, 3, 2, 2, 2, 0]), "y0 (argument 3) must have 2 items like x0, not 3");
        assert_eq!(size_error("hfMetaBall", &[3, 2, 2, 2, 2, 1, 0]), "d (argument 6) must have 2 items like x0, not 1");
        assert_eq!(
            size_error("hfSoft", &[2, 1, 1, 1, 1, 0]),
            "the point x (argument 1) must have at least 3 items, not 2"
        );
        // The blob sums read only the first 3 coordinates and do not check for more.
        assert_eq!((lookup("hfSoft").unwrap().check_sizes)(&[4, 2, 2, 2, 2, 0]), Ok(()));
    }

    /// Covers the transformations and blends too: every array argument gets 3 items, which
    /// all their size checks accept.
    #[test]
    fn no_argument_values_panic() {
        let values = [f64::NAN, f64::INFINITY, f64::NEG_INFINITY, 0.0, -0.0, 1e308, -5e-324, 1.0];
        let functions =
            FUNCTIONS.iter().chain(super::super::transforms::FUNCTIONS).chain(super::super::blends::FUNCTIONS);
        for function in functions {
            for &v in &values {
                for &w in &values {
                    let mut args: Vec<Arg> = function
                        .params
                        .iter()
                        .enumerate()
                        .map(|(i, p)| match (p.is_array(), i % 2 == 0) {
                            (true, _) => Arg::Array(vec![v, w, v]),
                            (false, true) => Arg::Real(v),
                            (false, false) => Arg::Real(w),
                        })
                        .collect();
                    let _ = call(function.name, &mut args);
                }
            }
        }
    }
}
