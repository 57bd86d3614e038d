//! Convolution surfaces (LANGUAGE.md §7.1): the Cauchy kernel 1/(1+S²r²)² summed over points,
//! or integrated in closed form along segments, polylines and arcs and over triangles and
//! meshes. Also the array-size checks that the distance and Bézier modules share.

use super::sizes::{exactly, items};
use super::{Args, Eval, Fault, FaultKind, Function, Param, EPS};

type V3 = [f64; 3];

/// `PI` as the original's arc code defines it; its angles are all scaled by this value.
#[allow(clippy::approx_constant)]
const ARC_PI: f64 = 3.141592;

/// Checks that argument `index` has `per` items for each item of argument `counted.0` (named
/// `counted.1`), plus `extra`.
fn per_item(
    sizes: &[usize],
    index: usize,
    what: &str,
    per: usize,
    extra: usize,
    counted: (usize, &str),
) -> Result<(), String> {
    let expected = per * sizes[counted.0] + extra;
    if sizes[index] == expected {
        return Ok(());
    }
    let rule = match (per, extra) {
        (1, 0) => format!("one per item of {}", counted.1),
        (_, 0) => format!("{per} per item of {}", counted.1),
        _ => format!("{per} per item of {} plus {extra}", counted.1),
    };
    Err(format!("{what} (argument {}) must have {} ({rule}), not {}", index + 1, items(expected), sizes[index]))
}

/// The first argument of every function here is the point `x`.
pub(super) fn point(sizes: &[usize]) -> Result<(), String> {
    exactly(sizes, 0, "x", 3)
}

fn v3(a: &[f64], i: usize) -> V3 {
    [a[i], a[i + 1], a[i + 2]]
}

fn sub(a: V3, b: V3) -> V3 {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

fn dot(a: V3, b: V3) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

fn norm(a: V3) -> f64 {
    dot(a, a).sqrt()
}

fn zero_length(function: &str, n: usize) -> Fault {
    Fault::domain(function, format_args!("segment {} has zero length", n + 1))
}

fn zero_width(function: &str, n: usize) -> Fault {
    Fault::domain(function, format_args!("S[{}] is 0, so the kernel has no width", n + 1))
}

// ---- points ------------------------------------------------------------------------------

fn conv_point(args: &mut Args) -> Eval {
    let (x, vect, s) = (v3(args.array(0), 0), args.array(1), args.array(2));
    let mut f = 0.0;
    for (n, sn) in s.iter().enumerate() {
        let d = sub(v3(vect, 3 * n), x);
        let k = 1.0 + sn * sn * dot(d, d);
        f += 1.0 / (k * k);
    }
    Ok(f - args.real(3))
}

// ---- segments ----------------------------------------------------------------------------

/// A point seen from a segment: its length `l`, the point's coordinate `xx` along the segment
/// from its start, and the squared distance `d2` from the start.
struct Segment {
    l: f64,
    xx: f64,
    d2: f64,
}

/// `None` for a zero-length segment, which the original reports and then exits on.
fn segment(begin: V3, end: V3, x: V3) -> Option<Segment> {
    let l = norm(sub(end, begin));
    if l == 0.0 {
        return None;
    }
    let e = sub(end, begin);
    let a = [e[0] / l, e[1] / l, e[2] / l];
    let d = sub(x, begin);
    Some(Segment { l, xx: dot(d, a), d2: dot(d, d) })
}

impl Segment {
    /// 1 + S²·(squared distance from the end). hfConvLine and hfConvCurve use the square of
    /// its square root instead, as the original does, so [`Segment::integral`] takes it.
    fn q2(&self, s: f64) -> f64 {
        1.0 + s * s * (self.d2 + self.l * self.l - 2.0 * self.l * self.xx)
    }

    /// The integral of the kernel along the segment, given `q2` from [`Segment::q2`].
    fn integral(&self, s: f64, q2: f64) -> f64 {
        let (l, xx) = (self.l, self.xx);
        let p = (1.0 + s * s * (self.d2 - xx * xx)).sqrt();
        xx / (2.0 * p * p * (p * p + s * s * xx * xx))
            + (l - xx) / (2.0 * p * p * q2)
            + ((s * xx / p).atan() + (s * (l - xx) / p).atan()) / (2.0 * s * p * p * p)
    }
}

/// Sums the segment integrals of hfConvLine and hfConvCurve; `ends(n)` gives segment n.
fn sum_segments(name: &str, x: V3, s: &[f64], ends: impl Fn(usize) -> (V3, V3)) -> Result<f64, Fault> {
    let mut f = 0.0;
    for (n, &sn) in s.iter().enumerate() {
        let (begin, end) = ends(n);
        let seg = segment(begin, end, x).ok_or_else(|| zero_length(name, n))?;
        if sn == 0.0 {
            return Err(zero_width(name, n));
        }
        let q = seg.q2(sn).sqrt();
        f += seg.integral(sn, q * q);
    }
    Ok(f)
}

fn conv_line(args: &mut Args) -> Eval {
    let (x, begin, end, s) = (v3(args.array(0), 0), args.array(1), args.array(2), args.array(3));
    let f = sum_segments("hfConvLine", x, s, |n| (v3(begin, 3 * n), v3(end, 3 * n)))?;
    Ok(f - args.real(4))
}

fn conv_curve(args: &mut Args) -> Eval {
    let (x, vect, s) = (v3(args.array(0), 0), args.array(1), args.array(2));
    let f = sum_segments("hfConvCurve", x, s, |n| (v3(vect, 3 * n), v3(vect, 3 * n + 3)))?;
    Ok(f - args.real(3))
}

/// hfConvLineR: S is 1 (or 1/R when R < 1), the sum is clamped at 1, and the threshold is the
/// integral of the last segment seen from distance R off its start.
fn conv_line_r(args: &mut Args) -> Eval {
    let (x, begin, end, r) = (v3(args.array(0), 0), args.array(1), args.array(2), args.real(3));
    if r == 0.0 {
        return Err(Fault::domain("hfConvLineR", "R is 0, so S = 1/R is infinite"));
    }
    let s = if r < 1.0 { 1.0 / r } else { 1.0 };
    let (mut f, mut t) = (0.0, 0.0);
    for n in 0..end.len() / 3 {
        let (b, e) = (v3(begin, 3 * n), v3(end, 3 * n));
        let l = norm(sub(e, b));
        let pt = (1.0 + s * s * (r * r)).sqrt();
        let qt2 = 1.0 + s * s * (r * r + l * l);
        t = l / (2.0 * (pt * pt) * qt2) + (s * l / pt).atan() / (2.0 * s * (pt * pt) * pt);
        // Once the sum reaches 1 the original ignores the remaining segments, so a
        // zero-length one there does no harm.
        if f < 1.0 {
            let seg = segment(b, e, x).ok_or_else(|| zero_length("hfConvLineR", n))?;
            f += seg.integral(s, seg.q2(s));
            if f > 1.0 {
                f = 1.0;
            }
        }
    }
    Ok(f - t)
}

// ---- arcs --------------------------------------------------------------------------------

/// The rotation by the angle with cosine `c` and sine `s` about the unit axis `u`.
fn rotation(u: V3, c: f64, s: f64) -> [V3; 3] {
    let [i, j, k] = u;
    let oc = 1.0 - c;
    [
        [c + i * i * oc, -(k * s) + i * j * oc, j * s + k * i * oc],
        [k * s + i * j * oc, c + j * j * oc, -(i * s) + j * k * oc],
        [-(j * s) + k * i * oc, i * s + j * k * oc, c + k * k * oc],
    ]
}

fn rotate(m: &[V3; 3], v: V3) -> V3 {
    [dot(m[0], v), dot(m[1], v), dot(m[2], v)]
}

/// The original's `atanh`, `log((1+z)·sqrt(1/(1−z²)))`.
fn atanh(z: f64) -> f64 {
    ((1.0 + z) * (1.0 / (1.0 - z * z)).sqrt()).ln()
}

/// The integral of the kernel over the angle t in [0, th] (by angle, not by arc length) along
/// the circle of radius r about the origin in the z = 0 plane, at the point p = (x, y, z).
fn arc_integral(p: V3, r: f64, s: f64, th: f64) -> f64 {
    let [x, y, z] = p;
    let (s2, r2) = (s * s, r * r);
    let a = 2.0 * r * s * s;
    let d2 = dot(p, p);
    let b = 1.0 + r2 * s2 + s2 * d2;
    let w = 1.0 + s2 * d2;
    // p2 = a²(x²+y²) − b², which is at most −1; only rounding can make it non-negative.
    let p2 = -((r2 * r2) * (s2 * s2)) + 2.0 * r2 * s2 * (s2 * (d2 - 2.0 * (z * z)) - 1.0) - w * w;
    let p1 = p2.abs().sqrt();
    let p3 = p1 * p2;
    let (sin, cos, tan) = (th.sin(), th.cos(), (th / 2.0).tan());
    let f1 = (b * y) / (x * p2 * (a * x - b))
        + (a * (x * x + y * y) * sin - b * y) / (x * p2 * (a * (x * cos + y * sin) - b));
    let f2 = if p2 < 0.0 {
        2.0 * b * ((-a * y / p1).atan() + ((a * y - (a * x + b) * tan) / p1).atan()) / p3
    } else {
        2.0 * b * (atanh(a * y / p1) + atanh(((a * x + b) * tan - a * y) / p1)) / p3
    };
    f1 + f2
}

/// hfConvArc: arc n has its centre, radius and angle theta[n] (degrees) in the plane rotated
/// by angle[n] degrees about axis n. As in the original, every call adds EPS to angle[n] and
/// clamps theta[n] to 180 (after splitting off the part beyond 180, itself clamped at 360).
fn conv_arc(args: &mut Args) -> Eval {
    let rd = ARC_PI / 180.0;
    let x = v3(args.array(0), 0);
    let mut f = 0.0;
    for n in 0..args.array(6).len() {
        let centre = v3(args.array(1), 3 * n);
        let r = args.array(2)[n];
        let axis = v3(args.array(4), 3 * n);
        let s = args.array(6)[n];
        let angle = {
            let angle = &mut args.array_mut(5)[n];
            *angle += EPS;
            *angle
        };
        let u = [axis[0] + EPS, axis[1] + EPS, axis[2] + EPS];
        let mut length = norm(u);
        if length < EPS {
            length = EPS;
        }
        let u = [u[0] / length, u[1] / length, u[2] / length];
        let m = rotation(u, (rd * -angle).cos(), (rd * -angle).sin());
        let local = rotate(&m, sub(x, centre));

        let theta = &mut args.array_mut(3)[n];
        if *theta > 360.0 {
            *theta = 360.0;
        }
        if *theta > 180.0 {
            let over_th = (*theta - 180.0) * rd;
            *theta = 180.0;
            let half_turn = rotation([0.0, 0.0, 1.0], (rd * -180.0).cos(), (rd * -180.0).sin());
            f += arc_integral(rotate(&half_turn, local), r, s, over_th);
        }
        f += arc_integral(local, r, s, *theta * rd);
    }
    Ok(f - args.real(7))
}

// ---- triangles ---------------------------------------------------------------------------

/// S³ times the integral of the kernel over the triangle (a1, a2, a3) at x (the original's
/// scaling), or `None` if the triangle is degenerate (collinear or coincident vertices) or S is
/// 0, where the original divides by 0.
fn triangle_integral(a1: V3, a2: V3, a3: V3, s: f64, x: V3) -> Option<f64> {
    let (l0, l1, l2) = (norm(sub(a2, a1)), norm(sub(a3, a2)), norm(sub(a1, a3)));
    // Make a1-a2 the longest side, so that the foot b of the height from a3 lies on it.
    let (a1, a2, a3) = if l1 >= l2 && l1 > l0 {
        (a2, a3, a1)
    } else if l2 >= l1 && l2 > l0 {
        (a3, a1, a2)
    } else {
        (a1, a2, a3)
    };
    let len0 = norm(sub(a2, a1));
    let (a21, a13) = (sub(a2, a1), sub(a1, a3));
    let len0_sq = len0 * len0;
    if len0_sq == 0.0 || s == 0.0 {
        return None;
    }
    let t = -dot(a21, a13) / len0_sq;
    let b = [a1[0] + t * a21[0], a1[1] + t * a21[1], a1[2] + t * a21[2]];
    let d = sub(x, b);
    let (ue, ve) = (sub(a2, b), sub(a3, b));
    let (ul, vl) = (norm(ue), norm(ve));
    if ul == 0.0 || vl == 0.0 {
        return None;
    }
    let ue = [ue[0] / ul, ue[1] / ul, ue[2] / ul];
    let ve = [ve[0] / vl, ve[1] / vl, ve[2] / vl];

    let d2 = dot(d, d);
    let (u, v) = (dot(d, ue), dot(d, ve));
    let h = vl;
    let a1 = norm(sub(a1, b));
    let a2 = ul;

    let g = v - h;
    let m = a2 * g + u * h;
    let k = u * h - a1 * g;
    let c2 = 1.0 / (s * s) + d2 - u * u;
    let c = c2.sqrt();
    let q = c2 - v * v;
    let w = c2 - 2.0 * v * h + h * h;
    let a = (a1 * a1 * w + h * h * (q + u * u) - 2.0 * a1 * h * u * g).sqrt();
    let bb = (a2 * a2 * w + h * h * (q + u * u) + 2.0 * a2 * h * u * g).sqrt();

    let n1 = a1 + u;
    let n2 = a2 - u;
    let n3 = a1 * n1 + v * h;
    let n4 = -a1 * u - g * h;
    let n5 = -a2 * n2 - v * h;
    let n6 = -a2 * u + g * h;

    let arc1 = k * ((n3 / a).atan() + (n4 / a).atan()) / a;
    let arc2 = m * ((n5 / bb).atan() + (n6 / bb).atan()) / bb;
    let arc3 = v * ((n1 / c).atan() + (n2 / c).atan()) / c;
    Some((arc1 + arc2 + arc3) / (2.0 * q * s))
}

fn conv_triangle(args: &mut Args) -> Eval {
    let (x, vect, s) = (v3(args.array(0), 0), args.array(1), args.array(2));
    let mut f = 0.0;
    for (n, &sn) in s.iter().enumerate() {
        let [a1, a2, a3] = [0, 3, 6].map(|o| v3(vect, 9 * n + o));
        f += triangle_integral(a1, a2, a3, sn, x).ok_or_else(|| triangle_fault("hfConvTriangle", n, sn))?;
    }
    Ok(f - args.real(3))
}

fn triangle_fault(name: &str, n: usize, s: f64) -> Fault {
    if s == 0.0 {
        zero_width(name, n)
    } else {
        Fault::domain(name, format_args!("triangle {} is degenerate (its vertices are collinear)", n + 1))
    }
}

/// hfConvMesh: triangle n has the 1-based vertex numbers tri[3n+1..3n+3] (truncated).
fn conv_mesh(args: &mut Args) -> Eval {
    let (x, vect, tri, s) = (v3(args.array(0), 0), args.array(1), args.array(2), args.array(3));
    let vertices = vect.len() / 3;
    let vertex = |i: usize| -> Result<V3, Fault> {
        let number = tri[i].trunc();
        if number >= 1.0 && number <= vertices as f64 {
            Ok(v3(vect, 3 * (number as usize - 1)))
        } else {
            Err(Fault::new(
                FaultKind::IndexOutOfRange,
                format!("hfConvMesh: tri[{}] = {} is not a vertex number in 1..{vertices}", i + 1, tri[i]),
            ))
        }
    };
    let mut f = 0.0;
    for (n, &sn) in s.iter().enumerate() {
        let (a1, a2, a3) = (vertex(3 * n)?, vertex(3 * n + 1)?, vertex(3 * n + 2)?);
        f += triangle_integral(a1, a2, a3, sn, x).ok_or_else(|| triangle_fault("hfConvMesh", n, sn))?;
    }
    Ok(f - args.real(4))
}

// ---- the table ---------------------------------------------------------------------------

use Param::{Array as A, ArrayInOut as W, Real as R};

pub(super) const FUNCTIONS: &[Function] = &[
    Function {
        name: "hfConvPoint",
        params: &[A, A, A, R],
        check_sizes: |sz| {
            point(sz)?;
            per_item(sz, 1, "vect", 3, 0, (2, "S"))
        },
        eval: conv_point,
    },
    Function {
        name: "hfConvLine",
        params: &[A, A, A, A, R],
        check_sizes: |sz| {
            point(sz)?;
            per_item(sz, 1, "begin", 3, 0, (3, "S"))?;
            per_item(sz, 2, "end", 3, 0, (3, "S"))
        },
        eval: conv_line,
    },
    Function {
        name: "hfConvArc",
        params: &[A, A, A, W, A, W, A, R],
        check_sizes: |sz| {
            point(sz)?;
            per_item(sz, 1, "center", 3, 0, (6, "S"))?;
            per_item(sz, 2, "radius", 1, 0, (6, "S"))?;
            per_item(sz, 3, "theta", 1, 0, (6, "S"))?;
            per_item(sz, 4, "axis", 3, 0, (6, "S"))?;
            per_item(sz, 5, "angle", 1, 0, (6, "S"))
        },
        eval: conv_arc,
    },
    Function {
        name: "hfConvTriangle",
        params: &[A, A, A, R],
        check_sizes: |sz| {
            point(sz)?;
            per_item(sz, 1, "vect", 9, 0, (2, "S"))
        },
        eval: conv_triangle,
    },
    Function {
        name: "hfConvLineR",
        params: &[A, A, A, R],
        check_sizes: |sz| {
            point(sz)?;
            if sz[2] == 0 || sz[2] % 3 != 0 {
                return Err(format!("end (argument 3) must have 3 items per segment, not {}", sz[2]));
            }
            exactly(sz, 1, "begin", sz[2])
        },
        eval: conv_line_r,
    },
    Function {
        name: "hfConvCurve",
        params: &[A, A, A, R],
        check_sizes: |sz| {
            point(sz)?;
            per_item(sz, 1, "vect", 3, 3, (2, "S"))
        },
        eval: conv_curve,
    },
    Function {
        name: "hfConvMesh",
        params: &[A, A, A, A, R],
        check_sizes: |sz| {
            point(sz)?;
            if sz[1] == 0 || sz[1] % 3 != 0 {
                return Err(format!("vect (argument 2) must have 3 items per vertex, not {}", sz[1]));
            }
            per_item(sz, 2, "tri", 3, 0, (3, "S"))
        },
        eval: conv_mesh,
    },
];

#[cfg(test)]
mod tests {
    use super::super::{call, Arg, FaultKind};
    use super::*;

    fn arr(v: &[f64]) -> Arg {
        Arg::Array(v.to_vec())
    }

    fn ok(name: &str, args: &mut [Arg]) -> f64 {
        call(name, args).unwrap_or_else(|e| panic!("{name}: {e}"))
    }

    fn fault(name: &str, args: &mut [Arg]) -> Fault {
        call(name, args).expect_err(name)
    }

    fn sizes_error(name: &str, sizes: &[usize]) -> String {
        let f = super::super::lookup(name).unwrap();
        (f.check_sizes)(sizes).expect_err(name)
    }

    fn kernel(s: f64, x: V3, p: V3) -> f64 {
        let r2 = (x[0] - p[0]).powi(2) + (x[1] - p[1]).powi(2) + (x[2] - p[2]).powi(2);
        (1.0 + s * s * r2).powi(-2)
    }

    /// Composite Simpson rule with `n` (even) intervals.
    fn simpson(f: impl Fn(f64) -> f64, a: f64, b: f64, n: usize) -> f64 {
        let h = (b - a) / n as f64;
        let inner: f64 = (1..n).map(|i| f(a + i as f64 * h) * if i % 2 == 1 { 4.0 } else { 2.0 }).sum();
        (f(a) + f(b) + inner) * h / 3.0
    }

    /// The kernel integrated along the straight segment from `b` to `e` (by arc length).
    fn line_quadrature(s: f64, x: V3, b: V3, e: V3) -> f64 {
        let l = ((e[0] - b[0]).powi(2) + (e[1] - b[1]).powi(2) + (e[2] - b[2]).powi(2)).sqrt();
        let at = |t: f64| [0, 1, 2].map(|i| b[i] + (e[i] - b[i]) * t / l);
        simpson(|t| kernel(s, x, at(t)), 0.0, l, 4000)
    }

    /// The kernel integrated over the triangle (by area), with nested Simpson rules. The
    /// closed form of the original is S³ times this.
    fn triangle_quadrature(s: f64, x: V3, a: V3, b: V3, c: V3) -> f64 {
        let (e1, e2) = (sub(b, a), sub(c, a));
        let cross = [e1[1] * e2[2] - e1[2] * e2[1], e1[2] * e2[0] - e1[0] * e2[2], e1[0] * e2[1] - e1[1] * e2[0]];
        let jacobian = norm(cross);
        let at = |u: f64, v: f64| [0, 1, 2].map(|i| a[i] + u * e1[i] + v * e2[i]);
        let inner = |u: f64| simpson(|v| kernel(s, x, at(u, v)), 0.0, 1.0 - u, 600);
        jacobian * simpson(inner, 0.0, 1.0, 600)
    }

    fn close(got: f64, want: f64, rel: f64) {
        assert!((got - want).abs() <= rel * want.abs(), "got {got}, want {want} (relative {rel})");
    }

    #[test]
    fn conv_point_sums_the_kernel() {
        // r = 0.5 with S = 2 gives 1/(1+1)^2; r = 2 with S = 1 gives 1/(1+4)^2.
        let mut args = [arr(&[1.0, 2.0, 3.0]), arr(&[1.0, 2.0, 3.5, 1.0, 0.0, 3.0]), arr(&[2.0, 1.0]), Arg::Real(0.1)];
        close(ok("hfConvPoint", &mut args), 0.25 + 0.04 - 0.1, 1e-15);
    }

    #[test]
    fn conv_line_matches_quadrature() {
        let (b1, e1, b2, e2) = ([0.0, 0.0, 0.0], [2.0, 1.0, -1.0], [1.0, 1.0, 1.0], [1.0, 3.0, 1.0]);
        for x in [[0.5, 1.0, 0.7], [1.0, 0.5, -0.5], [3.0, -1.0, 2.0], [1.0, 2.0, 1.0]] {
            let want = line_quadrature(1.3, x, b1, e1) + line_quadrature(0.7, x, b2, e2);
            let mut args =
                [arr(&x), arr(&[b1, b2].concat()), arr(&[e1, e2].concat()), arr(&[1.3, 0.7]), Arg::Real(0.25)];
            close(ok("hfConvLine", &mut args) + 0.25, want, 1e-9);
        }
    }

    #[test]
    fn conv_line_faults_on_a_zero_length_segment_or_zero_width() {
        let x = arr(&[0.0, 0.0, 0.0]);
        let mut args = [x.clone(), arr(&[1.0, 1.0, 1.0]), arr(&[1.0, 1.0, 1.0]), arr(&[1.0]), Arg::Real(0.0)];
        assert!(fault("hfConvLine", &mut args).detail.contains("segment 1 has zero length"));
        let mut args = [x, arr(&[0.0, 0.0, 0.0]), arr(&[1.0, 1.0, 1.0]), arr(&[0.0]), Arg::Real(0.0)];
        assert_eq!(fault("hfConvLine", &mut args).kind, FaultKind::Domain);
    }

    #[test]
    fn conv_curve_matches_quadrature_along_the_polyline() {
        let p = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [1.0, 2.0, 0.5], [-1.0, 2.0, 1.0]];
        let s = [1.0, 2.0, 0.5];
        let x = [0.4, 0.8, 0.3];
        let want: f64 = (0..3).map(|n| line_quadrature(s[n], x, p[n], p[n + 1])).sum();
        let mut args = [arr(&x), arr(&p.concat()), arr(&s), Arg::Real(1.0)];
        close(ok("hfConvCurve", &mut args) + 1.0, want, 1e-9);
        let mut args = [arr(&x), arr(&[p[0], p[1], p[1]].concat()), arr(&s[..2]), Arg::Real(1.0)];
        assert!(fault("hfConvCurve", &mut args).detail.contains("segment 2 has zero length"));
    }

    #[test]
    fn conv_line_r_subtracts_the_integral_at_distance_r() {
        let (b, e) = ([1.0, 0.0, 0.0], [1.0, 3.0, 0.0]);
        for r in [0.5, 2.0] {
            let s = if r < 1.0 { 1.0 / r } else { 1.0 };
            // Seen from distance R off the start, perpendicular to the segment, f = T.
            let at_r = [1.0, 0.0, r];
            let mut args = [arr(&at_r), arr(&b), arr(&e), Arg::Real(r)];
            assert!(ok("hfConvLineR", &mut args).abs() < 1e-15);
            let x = [1.3, 1.0, 1.2];
            let want = line_quadrature(s, x, b, e) - line_quadrature(s, at_r, b, e);
            let mut args = [arr(&x), arr(&b), arr(&e), Arg::Real(r)];
            close(ok("hfConvLineR", &mut args), want, 1e-9);
        }
    }

    #[test]
    fn conv_line_r_clamps_the_sum_at_one_and_uses_the_last_threshold() {
        // Five copies of a long segment at x sum above 1; the last segment is short.
        let long = [[0.0, 0.0, 0.0], [0.0, 0.0, 4.0]];
        let (b, e): (Vec<f64>, Vec<f64>) = {
            let mut b = [long[0]; 5].concat();
            let mut e = [long[1]; 5].concat();
            b.extend([5.0, 5.0, 5.0]);
            e.extend([5.0, 5.0, 6.0]);
            (b, e)
        };
        let x = [0.1, 0.0, 2.0];
        assert!(line_quadrature(1.0, x, long[0], long[1]) > 0.25);
        let t = line_quadrature(1.0, [5.0, 7.0, 5.0], [5.0, 5.0, 5.0], [5.0, 5.0, 6.0]);
        let mut args = [arr(&x), arr(&b), arr(&e), Arg::Real(2.0)];
        close(ok("hfConvLineR", &mut args), 1.0 - t, 1e-9);
        // A zero-length segment after the sum reached 1 is skipped, before it is a fault.
        let (mut b2, mut e2) = (b.clone(), e.clone());
        b2.extend([9.0, 9.0, 9.0]);
        e2.extend([9.0, 9.0, 9.0]);
        let mut args = [arr(&x), arr(&b2), arr(&e2), Arg::Real(2.0)];
        assert_eq!(ok("hfConvLineR", &mut args), 1.0);
        let mut args = [arr(&x), arr(&b2[15..]), arr(&e2[15..]), Arg::Real(2.0)];
        assert!(fault("hfConvLineR", &mut args).detail.contains("segment 2 has zero length"));
        let mut args = [arr(&x), arr(&b), arr(&e), Arg::Real(0.0)];
        assert_eq!(fault("hfConvLineR", &mut args).kind, FaultKind::Domain);
    }

    /// Rodrigues' rotation of v by phi radians about the unit axis u.
    fn rodrigues(v: V3, u: V3, phi: f64) -> V3 {
        let cross = [u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0]];
        let ud = dot(u, v) * (1.0 - phi.cos());
        [0, 1, 2].map(|i| v[i] * phi.cos() + cross[i] * phi.sin() + u[i] * ud)
    }

    /// The kernel integrated over the arc's angle parameter, with the original's conventions:
    /// PI = 3.141592, angle + EPS, and axis + EPS.
    fn arc_quadrature(s: f64, x: V3, centre: V3, r: f64, theta: f64, axis: V3, angle: f64) -> f64 {
        let rd = ARC_PI / 180.0;
        let u = [axis[0] + 1e-6, axis[1] + 1e-6, axis[2] + 1e-6];
        let u = [u[0] / norm(u), u[1] / norm(u), u[2] / norm(u)];
        let at = |t: f64| {
            let p = rodrigues([r * t.cos(), r * t.sin(), 0.0], u, (angle + 1e-6) * rd);
            [centre[0] + p[0], centre[1] + p[1], centre[2] + p[2]]
        };
        simpson(|t| kernel(s, x, at(t)), 0.0, theta.min(360.0) * rd, 20000)
    }

    #[test]
    fn conv_arc_matches_quadrature_and_updates_its_arrays() {
        let centre = [0.5, -0.2, 0.3];
        let axis = [1.0, 2.0, 2.0];
        let x = [1.1, 0.7, -0.4];
        for (theta, s, r) in [(90.0, 1.2, 1.5), (270.0, 0.8, 2.0), (400.0, 1.0, 1.0)] {
            let want = arc_quadrature(s, x, centre, r, theta, axis, 30.0);
            let mut args =
                [arr(&x), arr(&centre), arr(&[r]), arr(&[theta]), arr(&axis), arr(&[30.0]), arr(&[s]), Arg::Real(0.5)];
            close(ok("hfConvArc", &mut args) + 0.5, want, 1e-9);
            assert_eq!(args[3], arr(&[if theta > 180.0 { 180.0 } else { theta }]));
            assert_eq!(args[5], arr(&[30.0 + EPS]));
        }
    }

    #[test]
    fn the_originals_atanh_is_the_inverse_hyperbolic_tangent() {
        for z in [-0.9, -0.3, 0.0, 0.5, 0.99] {
            assert!((atanh(z).tanh() - z).abs() < 1e-14, "{z}");
        }
        assert!(atanh(1.5).is_nan());
    }

    #[test]
    fn conv_arc_sums_several_arcs() {
        let x = [0.3, 0.2, 0.1];
        let (c1, c2) = ([0.0, 0.0, 0.0], [1.0, 1.0, 0.0]);
        let (a1, a2) = ([0.0, 0.0, 1.0], [1.0, 0.0, 0.0]);
        let want = arc_quadrature(1.0, x, c1, 1.0, 120.0, a1, 0.0) + arc_quadrature(2.0, x, c2, 0.5, 200.0, a2, 45.0);
        let mut args = [
            arr(&x),
            arr(&[c1, c2].concat()),
            arr(&[1.0, 0.5]),
            arr(&[120.0, 200.0]),
            arr(&[a1, a2].concat()),
            arr(&[0.0, 45.0]),
            arr(&[1.0, 2.0]),
            Arg::Real(0.0),
        ];
        close(ok("hfConvArc", &mut args), want, 1e-9);
        assert_eq!(args[3], arr(&[120.0, 180.0]));
        assert_eq!(args[5], arr(&[EPS, 45.0 + EPS]));
    }

    #[test]
    fn conv_triangle_matches_quadrature_whichever_side_is_longest() {
        let (p, q, r) = ([0.0, 0.0, 0.0], [3.0, 0.0, 0.0], [1.0, 1.5, 0.5]);
        for x in [[1.0, 0.5, 0.8], [2.5, -1.0, 0.0], [1.2, 0.6, 0.2]] {
            for (a, b, c) in [(p, q, r), (q, r, p), (r, p, q), (p, r, q)] {
                for s in [0.7, 1.5] {
                    let want = triangle_quadrature(s, x, a, b, c);
                    let mut args = [arr(&x), arr(&[a, b, c].concat()), arr(&[s]), Arg::Real(0.0)];
                    close(ok("hfConvTriangle", &mut args), s * s * s * want, 1e-9);
                }
            }
        }
    }

    #[test]
    fn conv_triangle_faults_on_degenerate_triangles_and_zero_width() {
        let x = arr(&[0.0, 0.0, 1.0]);
        let collinear = arr(&[0.0, 0.0, 0.0, 2.0, 0.0, 0.0, 1.0, 0.0, 0.0]);
        let mut args = [x.clone(), collinear, arr(&[1.0]), Arg::Real(0.0)];
        assert!(fault("hfConvTriangle", &mut args).detail.contains("triangle 1 is degenerate"));
        let mut args = [x.clone(), arr(&[1.0; 9]), arr(&[1.0]), Arg::Real(0.0)];
        assert_eq!(fault("hfConvTriangle", &mut args).kind, FaultKind::Domain);
        let good = arr(&[0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0]);
        let mut args = [x, good, arr(&[0.0]), Arg::Real(0.0)];
        assert!(fault("hfConvTriangle", &mut args).detail.contains("S[1] is 0"));
    }

    #[test]
    fn conv_mesh_matches_quadrature_over_its_triangles() {
        let v = [[0.0, 0.0, 0.0], [2.0, 0.0, 0.0], [2.0, 1.0, 0.0], [0.0, 1.0, 0.3]];
        let x = [1.0, 0.4, 0.5];
        let want = triangle_quadrature(1.0, x, v[0], v[1], v[2]) + 8.0 * triangle_quadrature(2.0, x, v[0], v[2], v[3]);
        // Vertex numbers are 1-based and truncated.
        let mut args =
            [arr(&x), arr(&v.concat()), arr(&[1.0, 2.0, 3.9, 1.0, 3.0, 4.0]), arr(&[1.0, 2.0]), Arg::Real(0.0)];
        close(ok("hfConvMesh", &mut args), want, 1e-9);
        for bad in [0.9, 5.0, -1.0, f64::NAN] {
            let mut args = [arr(&x), arr(&v.concat()), arr(&[1.0, 2.0, bad]), arr(&[1.0]), Arg::Real(0.0)];
            assert_eq!(fault("hfConvMesh", &mut args).kind, FaultKind::IndexOutOfRange, "{bad}");
        }
    }

    #[test]
    fn sizes_are_checked() {
        assert_eq!(sizes_error("hfConvPoint", &[2, 3, 1, 0]), "x (argument 1) must have 3 items, not 2");
        assert_eq!(
            sizes_error("hfConvPoint", &[3, 4, 1, 0]),
            "vect (argument 2) must have 3 items (3 per item of S), not 4"
        );
        assert!(sizes_error("hfConvLine", &[3, 6, 3, 2, 0]).starts_with("end (argument 3) must have 6 items"));
        assert!(sizes_error("hfConvArc", &[3, 3, 1, 2, 3, 1, 1, 0])
            .starts_with("theta (argument 4) must have 1 item (one per item of S), not 2"));
        assert!(sizes_error("hfConvTriangle", &[3, 9, 2, 0]).starts_with("vect (argument 2) must have 18 items"));
        assert_eq!(
            sizes_error("hfConvCurve", &[3, 6, 2, 0]),
            "vect (argument 2) must have 9 items (3 per item of S plus 3), not 6"
        );
        assert!(sizes_error("hfConvLineR", &[3, 3, 4, 0]).starts_with("end (argument 3)"));
        assert!(sizes_error("hfConvLineR", &[3, 3, 6, 0]).starts_with("begin (argument 2) must have 6 items"));
        assert!(sizes_error("hfConvMesh", &[3, 7, 3, 1, 0]).starts_with("vect (argument 2)"));
        assert!(sizes_error("hfConvMesh", &[3, 9, 4, 1, 0]).starts_with("tri (argument 3) must have 3 items"));
    }

    fn value() -> impl proptest::strategy::Strategy<Value = f64> {
        use proptest::prelude::*;
        prop_oneof![proptest::num::f64::ANY, -3.0..3.0, Just(0.0), Just(1.0), Just(2.0)]
    }

    proptest::proptest! {
        #[test]
        fn no_argument_values_make_them_panic(v in proptest::collection::vec(value(), 24)) {
            let x = arr(&v[..3]);
            let (s, t) = (arr(&v[3..5]), Arg::Real(v[5]));
            let _ = call("hfConvPoint", &mut [x.clone(), arr(&v[6..12]), s.clone(), t.clone()]);
            let _ = call("hfConvLine", &mut [x.clone(), arr(&v[6..12]), arr(&v[12..18]), s.clone(), t.clone()]);
            let _ = call("hfConvLineR", &mut [x.clone(), arr(&v[6..12]), arr(&v[12..18]), t.clone()]);
            let _ = call("hfConvCurve", &mut [x.clone(), arr(&v[6..15]), s.clone(), t.clone()]);
            let _ = call("hfConvTriangle", &mut [x.clone(), arr(&v[6..24]), s.clone(), t.clone()]);
            let _ = call("hfConvMesh", &mut [x.clone(), arr(&v[6..18]), arr(&v[18..24]), s.clone(), t.clone()]);
            let mut args = [
                x, arr(&v[6..12]), arr(&v[12..14]), arr(&v[14..16]), arr(&v[16..22]), arr(&v[22..24]), s, t,
            ];
            let _ = call("hfConvArc", &mut args);
        }
    }
}
