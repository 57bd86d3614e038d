//! Fayolle's distance functions and SARDF set operations (LANGUAGE.md §7.5): signed distances
//! to cones, a cylinder, an ellipsoid and tori (positive inside), the signed approximate real
//! distance function operations hfDUni, hfDInt and hfDSub with the quartic solver they use,
//! the rolling-ball blends hfDBlendUni and hfDBlendInt, and hfSawtooth.

use super::convolution::point;
use super::sizes::exactly;
use super::{any_sizes, Args, Eval, Fault, Function, Param, EPS, SENTINEL};

type V3 = [f64; 3];

fn v3(a: &[f64]) -> V3 {
    [a[0], a[1], a[2]]
}

/// x − centre split into the coordinate along `axis` and the distance from that axis.
fn along_and_radial(args: &Args, axis: usize) -> (f64, f64) {
    let (x, c) = (args.array(0), args.array(1));
    let d = [x[0] - c[0], x[1] - c[1], x[2] - c[2]];
    let (b, c) = (d[(axis + 1) % 3], d[(axis + 2) % 3]);
    (d[axis], (b * b + c * c).sqrt())
}

/// hfDConeX/Y/Z(x, center, R): minus the distance to the double cone of slope R about the axis.
fn d_cone(args: &mut Args, axis: usize) -> Eval {
    let (along, radial) = along_and_radial(args, axis);
    let t = args.real(2).atan();
    Ok(-(radial * t.cos() - along.abs() * t.sin()))
}

/// hfDTorusX/Y/Z(x, center, R, r0): r0 minus the distance to the circle of radius R about the axis.
fn d_torus(args: &mut Args, axis: usize) -> Eval {
    let (along, radial) = along_and_radial(args, axis);
    let off = radial - args.real(2);
    Ok(-((off * off + along * along).sqrt() - args.real(3)))
}

/// hfDCylinder(x, center, u, R): R minus the distance to the line through `center` along `u`.
fn d_cylinder(args: &mut Args) -> Eval {
    let (x0, x1, u) = (v3(args.array(0)), v3(args.array(1)), v3(args.array(2)));
    let x2 = [x1[0] + u[0], x1[1] + u[1], x1[2] + u[2]];
    let x21 = [x2[0] - x1[0], x2[1] - x1[1], x2[2] - x1[2]];
    let x10 = [x1[0] - x0[0], x1[1] - x0[1], x1[2] - x0[2]];
    let cp = [x21[1] * x10[2] - x10[1] * x21[2], x21[2] * x10[0] - x21[0] * x10[2], x21[0] * x10[1] - x21[1] * x10[0]];
    let d1 = cp[0] * cp[0] + cp[1] * cp[1] + cp[2] * cp[2];
    let d2 = x21[0] * x21[0] + x21[1] * x21[1] + x21[2] * x21[2];
    if d2 == 0.0 {
        return Err(Fault::domain("hfDCylinder", "the direction u is zero"));
    }
    Ok(args.real(3) - (d1 / d2).sqrt())
}

/// hfDEllipsoid(x, center, a, b, c): the distance to the ellipsoid surface, positive inside;
/// the sentinel if a half-axis is below EPS. The nearest point has coordinates
/// (a²·x + t·x0)/(t + a²) (and likewise for y, z), where t is a root of
/// Σ a²(x − x0)²/(t + a²)² = 1 (multiplied out), found by at most 128 Newton steps.
fn d_ellipsoid(args: &mut Args) -> Eval {
    let (x, centre) = (v3(args.array(0)), v3(args.array(1)));
    let (a, b, c) = (args.real(2), args.real(3), args.real(4));
    if a.abs() < EPS || b.abs() < EPS || c.abs() < EPS {
        return Ok(SENTINEL);
    }
    let (xx, yy, zz) = (x[0] - centre[0], x[1] - centre[1], x[2] - centre[2]);
    let (a2, b2, c2) = (a * a, b * b, c * c);
    let (a2u2, b2v2, c2w2) = (a2 * (xx * xx), b2 * (yy * yy), c2 * (zz * zz));
    let (ur, vr, wr) = (xx / a, yy / b, zz / c);
    let length = (xx * xx + yy * yy + zz * zz).sqrt();
    let inside = ur * ur + vr * vr + wr * wr < 1.0;
    let mut t = if inside {
        0.0
    } else {
        let mut max = a;
        if b > max {
            max = b;
        }
        if c > max {
            max = c;
        }
        max * length
    };
    for _ in 0..128 {
        let (p, q, r) = (t + a2, t + b2, t + c2);
        let (p2, q2, r2) = (p * p, q * q, r * r);
        let s = p2 * q2 * r2 - a2u2 * q2 * r2 - b2v2 * p2 * r2 - c2w2 * p2 * q2;
        if s.abs() < 1e-6 {
            break;
        }
        let (pq, pr, qr) = (p * q, p * r, q * r);
        let pqr = p * q * r;
        let ds = 2.0 * (pqr * (qr + pr + pq) - a2u2 * qr * (q + r) - b2v2 * pr * (p + r) - c2w2 * pq * (p + q));
        t -= s / ds;
    }
    let closest = [
        (a2 * x[0] + t * centre[0]) / (t + a2),
        (b2 * x[1] + t * centre[1]) / (t + b2),
        (c2 * x[2] + t * centre[2]) / (t + c2),
    ];
    let diff = [closest[0] - x[0], closest[1] - x[1], closest[2] - x[2]];
    let distance = (diff[0] * diff[0] + diff[1] * diff[1] + diff[2] * diff[2]).sqrt();
    Ok(if inside { distance } else { -distance })
}

// ---- the real roots of polynomials up to degree 4 (Fayolle's quartic.c) ------------------

/// What the solver's `fdiv` substitutes for an overflowing quotient.
const LARGE_VAL: f64 = 1e10;

/// Up to four real roots, in the order the solver finds them.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
struct Roots {
    count: usize,
    value: [f64; 4],
}

impl Roots {
    fn of(values: &[f64]) -> Roots {
        let mut roots = Roots::default();
        values.iter().for_each(|&v| roots.push(v));
        roots
    }

    fn push(&mut self, v: f64) {
        self.value[self.count] = v;
        self.count += 1;
    }

    fn get(&self, i: usize) -> Option<f64> {
        (i < self.count).then(|| self.value[i])
    }

    fn iter(&self) -> impl Iterator<Item = f64> + '_ {
        self.value[..self.count].iter().copied()
    }
}

fn signum(x: f64) -> f64 {
    if x == 0.0 {
        0.0
    } else if x < 0.0 {
        -1.0
    } else {
        1.0
    }
}

/// a / b, with 0/0 = 0 and "overflow" (b negligible next to a, or 0) giving ±LARGE_VAL.
fn fdiv(a: f64, b: f64) -> f64 {
    if b == 0.0 {
        if a == 0.0 {
            0.0
        } else {
            LARGE_VAL * signum(a)
        }
    } else if a == 0.0 {
        0.0
    } else if a + b == a {
        LARGE_VAL * signum(a) * signum(b)
    } else {
        a / b
    }
}

fn quadratic(c2: f64, c1: f64, c0: f64) -> Roots {
    if c2 == 0.0 {
        return if c1 == 0.0 { Roots::default() } else { Roots::of(&[fdiv(-c0, c1)]) };
    }
    let d = c1 * c1 - 4.0 * c2 * c0;
    if d == 0.0 {
        Roots::of(&[fdiv(-c1, 2.0 * c2)])
    } else if d > 0.0 {
        Roots::of(&[fdiv(-c1 + d.sqrt(), 2.0 * c2), fdiv(-c1 - d.sqrt(), 2.0 * c2)])
    } else {
        Roots::default()
    }
}

fn cubic(c3: f64, c2: f64, c1: f64, c0: f64) -> Roots {
    if c3 == 0.0 {
        return quadratic(c2, c1, c0);
    }
    if c2 == 0.0 && c1 == 0.0 {
        return Roots::of(&[fdiv(-c0, c3).cbrt()]);
    }
    if c0 == 0.0 {
        let mut roots = Roots::of(&[0.0]);
        quadratic(c3, c2, c1).iter().filter(|&r| r != 0.0).for_each(|r| roots.push(r));
        return roots;
    }
    let (k, p, q) = if c2 != 0.0 {
        (
            fdiv(-c2, 3.0 * c3),
            fdiv(3.0 * c3 * c1 - c2 * c2, -3.0 * c3 * c3),
            fdiv(2.0 * c2 * c2 * c2 - 9.0 * c3 * c2 * c1 + 27.0 * c3 * c3 * c0, -27.0 * c3 * c3 * c3),
        )
    } else {
        (0.0, fdiv(-c1, c3), fdiv(-c0, c3))
    };
    let p_d3_e3 = p * p / 27.0 * p;
    let w = q / 4.0 * q - p_d3_e3;
    if w < 0.0 {
        // Three real roots, by the trigonometric method.
        let a = fdiv(q, 2.0 * p_d3_e3.sqrt()).acos() / 3.0;
        let t = (p * 1.33333333333333).sqrt();
        let (rad_120, rad_240) = (2.0 * std::f64::consts::PI / 3.0, 4.0 * std::f64::consts::PI / 3.0);
        Roots::of(&[t * a.cos() + k, t * (a + rad_120).cos() + k, t * (a + rad_240).cos() + k])
    } else if w == 0.0 {
        Roots::of(&[2.0 * (q / 2.0).cbrt() + k])
    } else {
        Roots::of(&[(q / 2.0 + w.sqrt()).cbrt() + (q / 2.0 - w.sqrt()).cbrt() + k])
    }
}

/// The real roots of c4·x⁴ + c3·x³ + c2·x² + c1·x + c0 by Ferrari's method: two quadratic
/// factors from the largest root of the resolvent cubic.
fn quartic(c4: f64, c3: f64, c2: f64, c1: f64, c0: f64) -> Roots {
    if c0 == 0.0 {
        let mut roots = Roots::of(&[0.0]);
        cubic(c4, c3, c2, c1).iter().filter(|&r| r != 0.0).for_each(|r| roots.push(r));
        return roots;
    }
    let (a3, a2, a1, a0) = (fdiv(c3, c4), fdiv(c2, c4), fdiv(c1, c4), fdiv(c0, c4));
    let resolvent = cubic(-8.0, 4.0 * a2, 8.0 * a0 - 2.0 * a1 * a3, a1 * a1 - a0 * (4.0 * a2 - a3 * a3));
    let v = resolvent.value;
    let mut hi = v[0];
    if resolvent.count == 2 {
        if v[1] > hi {
            hi = v[1];
        }
    } else if resolvent.count == 3 {
        let larger = if v[1] > v[2] { v[1] } else { v[2] };
        if larger > hi {
            hi = larger;
        }
    }
    let mut roots = Roots::default();
    if hi * hi > a0 {
        let b = (hi * hi - a0).sqrt();
        let m = fdiv(a3 * hi - a1, 2.0 * b);
        for factor in [quadratic(1.0, a3 / 2.0 + m, hi + b), quadratic(1.0, a3 / 2.0 - m, hi - b)] {
            factor.iter().for_each(|r| roots.push(r));
        }
    }
    roots
}

/// Root `index` of the quartic, which the original reads whether or not the solver found it.
fn quartic_root(name: &str, index: usize, c: [f64; 5]) -> Result<f64, Fault> {
    quartic(c[0], c[1], c[2], c[3], c[4]).get(index).ok_or_else(|| {
        Fault::domain(
            name,
            format_args!("the quartic has no real root number {} (the original reads an unset value)", index + 1),
        )
    })
}

// ---- SARDF operations and rolling-ball blends --------------------------------------------

/// Below this magnitude the SARDF operations treat a function value as 0.
const ZERO: f64 = 1e-7;

/// hfDBlendUni(f1, f2, r): within |f1 − f2| ≤ r the level sets of max(f1, f2) are rounded by
/// circles of radius r: (f1 − d + r)² + (f2 − d + r)² = r². Also the third-quadrant strip of
/// hfDUni's union.
fn blend_union(xt: f64, yt: f64, r: f64) -> f64 {
    if yt <= xt + r && yt >= xt - r {
        let aa = 2.0;
        let b = -2.0 * xt - 4.0 * r - 2.0 * yt;
        let c = xt * xt + yt * yt + r * r + 2.0 * xt * r + 2.0 * yt * r;
        let ds = b * b - 4.0 * aa * c;
        if ds >= 0.0 {
            return (-b - ds.sqrt()) / (2.0 * aa);
        }
    } else {
        if yt < xt - r {
            return xt;
        }
        if yt > xt + r {
            return yt;
        }
    }
    0.0
}

/// hfDBlendInt(f1, f2, r): min(f1, f2) rounded by (f1 − d − r)² + (f2 − d − r)² = r² within
/// |f1 − f2| ≤ r. Also the first-quadrant strip of hfDInt's intersection.
fn blend_intersection(xt: f64, yt: f64, r: f64) -> f64 {
    if yt <= xt + r && yt >= xt - r {
        let aa = 2.0;
        let b = -2.0 * xt + 4.0 * r - 2.0 * yt;
        let c = xt * xt + yt * yt + r * r - 2.0 * xt * r - 2.0 * yt * r;
        let ds = b * b - 4.0 * aa * c;
        if ds >= 0.0 {
            return (-b + ds.sqrt()) / (2.0 * aa);
        }
    } else {
        if yt < xt - r {
            return yt;
        }
        if yt > xt + r {
            return xt;
        }
    }
    0.0
}

fn degenerate_alpha(name: &str, alpha: f64) -> Fault {
    Fault::domain(name, format_args!("alpha = {alpha} has tan(alpha) = √2 − 1, where the blend divides by 0"))
}

/// `uni_sardef_1`: the union, unbounded with angle alpha where both are positive, bounded by
/// radius R where both are negative.
fn sardf_union(name: &str, xt: f64, yt: f64, r: f64, alpha: f64) -> Eval {
    if xt.abs() < ZERO && yt.abs() < ZERO {
        return Ok(0.0);
    }
    if xt.abs() < ZERO {
        if yt > 0.0 {
            return Ok(yt);
        }
        if yt < 0.0 {
            return Ok(0.0);
        }
    }
    if yt.abs() < ZERO {
        if xt > 0.0 {
            return Ok(xt);
        }
        if xt < 0.0 {
            return Ok(0.0);
        }
    }
    if !(yt.abs() > ZERO && xt.abs() > ZERO) {
        return Ok(0.0);
    }
    if yt > 0.0 && xt < 0.0 {
        return Ok(yt);
    }
    if xt > 0.0 && yt < 0.0 {
        return Ok(xt);
    }
    if xt > 0.0 && yt > 0.0 {
        let (g, g2, gt) = (1.0 / alpha.tan(), alpha.tan(), xt / yt);
        if gt < g && gt > g2 {
            let t = alpha.tan();
            let aa = t * t + 2.0 * t - 1.0;
            if aa == 0.0 {
                return Err(degenerate_alpha(name, alpha));
            }
            let b = -2.0 * t * (xt + yt);
            let c = xt * xt + yt * yt;
            return Ok((-b - (b * b - 4.0 * aa * c).sqrt()) / (2.0 * aa));
        } else if gt >= g {
            return Ok(xt);
        } else if gt <= g2 {
            return Ok(yt);
        }
    }
    if xt < 0.0 && yt < 0.0 {
        let lim2 = (xt + 2.0 * r) * (xt + 2.0 * r) + (yt + 2.0 * r) * (yt + 2.0 * r);
        if xt >= -r || yt >= -r || (xt >= -2.0 * r && yt >= -2.0 * r && lim2 >= r * r) {
            let xx = -(xt * xt) / (4.0 * r);
            let yy = -(yt * yt) / (4.0 * r);
            if xt <= yy && yt <= xx {
                let sr = r.sqrt();
                let c = [1.0, -4.0 * sr, -4.0 * r, -4.0 * sr * (xt + yt), -(xt * xt + yt * yt)];
                let m = quartic_root(name, 1, c)?;
                return Ok(-(m * m));
            }
            if yt > xx {
                return Ok(yt);
            }
            if yy < xt {
                return Ok(xt);
            }
        } else {
            return Ok(blend_union(xt, yt, r));
        }
    }
    Ok(0.0)
}

/// `int_sardef_1`: the intersection, bounded by radius R where both are positive, unbounded
/// with angle alpha where both are negative.
fn sardf_intersection(name: &str, xt: f64, yt: f64, r: f64, alpha: f64) -> Eval {
    if xt.abs() < ZERO && yt.abs() < ZERO {
        return Ok(0.0);
    }
    if yt.abs() < ZERO {
        if xt > 0.0 {
            return Ok(0.0);
        }
        if xt < 0.0 {
            return Ok(xt);
        }
    }
    if xt.abs() < ZERO {
        if yt > 0.0 {
            return Ok(0.0);
        }
        if yt < 0.0 {
            return Ok(yt);
        }
    }
    if !(yt.abs() > ZERO && xt.abs() > ZERO) {
        return Ok(0.0);
    }
    if xt < 0.0 && yt > 0.0 {
        return Ok(xt);
    }
    if yt < 0.0 && xt > 0.0 {
        return Ok(yt);
    }
    if xt > 0.0 && yt > 0.0 {
        let lim = (xt - 2.0 * r) * (xt - 2.0 * r) + (yt - 2.0 * r) * (yt - 2.0 * r);
        if xt <= r || yt <= r || (xt <= 2.0 * r && yt <= 2.0 * r && lim >= r * r) {
            let xx = xt * xt / (4.0 * r);
            let yy = yt * yt / (4.0 * r);
            if xx <= yt && yy <= xt {
                let sr = r.sqrt();
                let c = [1.0, -4.0 * sr, -4.0 * r, 4.0 * (xt + yt) * sr, -(xt * xt + yt * yt)];
                let m = quartic_root(name, 1, c)?;
                return Ok(m * m);
            }
            if xx > yt {
                return Ok(yt);
            }
            if yy > xt {
                return Ok(xt);
            }
        } else {
            return Ok(blend_intersection(xt, yt, r));
        }
    }
    if xt < 0.0 && yt < 0.0 {
        let (g, g2, gt) = (1.0 / alpha.tan(), alpha.tan(), xt / yt);
        if gt < g && gt > g2 {
            let t = alpha.tan();
            let aa = 1.0 - t * t - 2.0 * t;
            if aa == 0.0 {
                return Err(degenerate_alpha(name, alpha));
            }
            let b = 2.0 * t * (xt + yt);
            let c = -xt * xt - yt * yt;
            return Ok((-b - (b * b - 4.0 * aa * c).sqrt()) / (2.0 * aa));
        } else if gt >= g {
            return Ok(xt);
        } else if gt <= g2 {
            return Ok(yt);
        }
    }
    Ok(0.0)
}

// ---- hfSawtooth --------------------------------------------------------------------------

/// More terms than this are a fault rather than a long loop.
const MAX_SAWTOOTH_TERMS: f64 = 100_000.0;

/// hfSawtooth(t, n, a, freq): the first n − 1 terms of the Fourier series of a sawtooth,
/// (2/(aπ))·(1/2 − Σ sin(2πk·freq·t)/k); 0 if n (truncated) is at most 1.
fn sawtooth(args: &mut Args) -> Eval {
    let (t, n, a, freq) = (args.real(0), args.real(1).trunc(), args.real(2), args.real(3));
    if n.is_nan() || n <= 1.0 {
        return Ok(0.0);
    }
    if n > MAX_SAWTOOTH_TERMS {
        return Err(Fault::domain("hfSawtooth", format_args!("n = {n}: at most {MAX_SAWTOOTH_TERMS} terms")));
    }
    if a == 0.0 {
        return Err(Fault::domain("hfSawtooth", "the amplitude divisor a is 0"));
    }
    let mut res = 0.5;
    for k in 1..n as u32 {
        let k = f64::from(k);
        res -= (2.0 * std::f64::consts::PI * k * freq * t).sin() / k;
    }
    Ok(res * (2.0 / (a * std::f64::consts::PI)))
}

// ---- the table ---------------------------------------------------------------------------

use Param::{Array as A, Real as R};

fn point_and_centre(sizes: &[usize]) -> Result<(), String> {
    point(sizes)?;
    exactly(sizes, 1, "center", 3)
}

/// One of the X/Y/Z variants of a function of (x, center, ...), which differ only in the axis.
macro_rules! about_axis {
    ($name:literal, $f:ident, $axis:literal, $params:expr) => {
        Function { name: $name, params: $params, check_sizes: point_and_centre, eval: |a| $f(a, $axis) }
    };
}

const RRRR: &[Param] = &[R, R, R, R];
const RRR: &[Param] = &[R, R, R];

pub(super) const FUNCTIONS: &[Function] = &[
    about_axis!("hfDConeX", d_cone, 0, &[A, A, R]),
    about_axis!("hfDConeY", d_cone, 1, &[A, A, R]),
    about_axis!("hfDConeZ", d_cone, 2, &[A, A, R]),
    Function {
        name: "hfDCylinder",
        params: &[A, A, A, R],
        check_sizes: |sizes| {
            point_and_centre(sizes)?;
            exactly(sizes, 2, "u", 3)
        },
        eval: d_cylinder,
    },
    Function { name: "hfDEllipsoid", params: &[A, A, R, R, R], check_sizes: point_and_centre, eval: d_ellipsoid },
    about_axis!("hfDTorusX", d_torus, 0, &[A, A, R, R]),
    about_axis!("hfDTorusY", d_torus, 1, &[A, A, R, R]),
    about_axis!("hfDTorusZ", d_torus, 2, &[A, A, R, R]),
    Function {
        name: "hfDUni",
        params: RRRR,
        check_sizes: any_sizes,
        eval: |a| sardf_union("hfDUni", a.real(0), a.real(1), a.real(2), a.real(3)),
    },
    Function {
        name: "hfDInt",
        params: RRRR,
        check_sizes: any_sizes,
        eval: |a| sardf_intersection("hfDInt", a.real(0), a.real(1), a.real(2), a.real(3)),
    },
    Function {
        name: "hfDSub",
        params: RRRR,
        check_sizes: any_sizes,
        eval: |a| sardf_intersection("hfDSub", a.real(0), -a.real(1), a.real(2), a.real(3)),
    },
    Function {
        name: "hfDBlendUni",
        params: RRR,
        check_sizes: any_sizes,
        eval: |a| Ok(blend_union(a.real(0), a.real(1), a.real(2))),
    },
    Function {
        name: "hfDBlendInt",
        params: RRR,
        check_sizes: any_sizes,
        eval: |a| Ok(blend_intersection(a.real(0), a.real(1), a.real(2))),
    },
    Function { name: "hfSawtooth", params: RRRR, check_sizes: any_sizes, eval: sawtooth },
];

#[cfg(test)]
mod tests {
    use super::super::{call, call_reals, Arg, FaultKind};
    use super::*;

    fn arr(v: &[f64]) -> Arg {
        Arg::Array(v.to_vec())
    }

    fn geometric(name: &str, x: V3, centre: V3, reals: &[f64]) -> f64 {
        let mut args = vec![arr(&x), arr(&centre)];
        args.extend(reals.iter().map(|&r| Arg::Real(r)));
        call(name, &mut args).unwrap_or_else(|e| panic!("{name}: {e}"))
    }

    fn real(name: &str, args: &[f64]) -> f64 {
        call_reals(name, args).unwrap_or_else(|e| panic!("{name}{args:?}: {e}"))
    }

    fn close(got: f64, want: f64, tol: f64) {
        assert!((got - want).abs() <= tol, "got {got}, want {want}");
    }

    /// centre + along·(unit `axis`) + radial·(a unit vector perpendicular to it).
    fn at(centre: V3, axis: usize, along: f64, radial: f64) -> V3 {
        let mut p = centre;
        p[axis] += along;
        p[(axis + 1) % 3] += 0.6 * radial;
        p[(axis + 2) % 3] += 0.8 * radial;
        p
    }

    #[test]
    fn cones_measure_the_distance_to_their_surface() {
        let centre = [1.0, 2.0, 3.0];
        let slope: f64 = 0.5;
        let t = slope.atan();
        for (axis, name) in ["hfDConeX", "hfDConeY", "hfDConeZ"].iter().enumerate() {
            // On the surface radial = slope·|along|; off it by δ along the outward normal.
            for along in [2.0, -1.5] {
                let on = at(centre, axis, along, slope * along.abs());
                close(geometric(name, on, centre, &[slope]), 0.0, 1e-15);
                let delta = 0.3;
                let (a, r) = (along - along.signum() * delta * t.sin(), slope * along.abs() + delta * t.cos());
                close(geometric(name, at(centre, axis, a, r), centre, &[slope]), -delta, 1e-15);
            }
            // On the axis the distance is |along|·sin t, inside.
            close(geometric(name, at(centre, axis, 2.0, 0.0), centre, &[slope]), 2.0 * t.sin(), 1e-15);
        }
    }

    #[test]
    fn tori_measure_the_distance_to_their_tube() {
        let centre = [-1.0, 0.5, 2.0];
        for (axis, name) in ["hfDTorusX", "hfDTorusY", "hfDTorusZ"].iter().enumerate() {
            close(geometric(name, at(centre, axis, 0.0, 4.5), centre, &[3.0, 1.0]), -0.5, 1e-14);
            close(geometric(name, at(centre, axis, 0.25, 3.0), centre, &[3.0, 1.0]), 0.75, 1e-14);
            close(geometric(name, at(centre, axis, 1.2, 3.0 - 1.6), centre, &[3.0, 1.0]), -1.0, 1e-14);
            // At the centre, the distance to the circle minus r0.
            close(geometric(name, centre, centre, &[3.0, 1.0]), -2.0, 1e-15);
        }
    }

    #[test]
    fn the_cylinder_measures_the_distance_to_its_axis() {
        let (centre, u) = ([1.0, 2.0, 3.0], [1.0, 1.0, 0.0]);
        let s = 5.0 / 2f64.sqrt();
        // 5 along u, then 2 along (0, 0, 1), which is perpendicular to u.
        let x = [1.0 + s, 2.0 + s, 3.0 + 2.0];
        let mut args = [arr(&x), arr(&centre), arr(&u), Arg::Real(0.5)];
        close(call("hfDCylinder", &mut args).unwrap(), 0.5 - 2.0, 1e-14);
        let mut args = [arr(&x), arr(&centre), arr(&[0.0; 3]), Arg::Real(0.5)];
        assert_eq!(call("hfDCylinder", &mut args).unwrap_err().kind, FaultKind::Domain);
    }

    #[test]
    fn a_spherical_ellipsoid_gives_the_distance_to_the_sphere() {
        let centre = [1.0, 1.0, 1.0];
        for (d, dir) in [(3.5, [0.0, 0.6, 0.8]), (0.5, [1.0, 0.0, 0.0]), (1.9, [0.48, 0.6, 0.64])] {
            let x = [0, 1, 2].map(|i| centre[i] + d * dir[i]);
            close(geometric("hfDEllipsoid", x, centre, &[2.0, 2.0, 2.0]), 2.0 - d, 1e-6);
        }
    }

    /// The distance from x to the ellipsoid surface by search over its parametrisation.
    fn brute_force_distance(x: V3, (a, b, c): (f64, f64, f64)) -> f64 {
        let dist = |th: f64, ph: f64| {
            let p = [a * th.sin() * ph.cos(), b * th.sin() * ph.sin(), c * th.cos()];
            ((p[0] - x[0]).powi(2) + (p[1] - x[1]).powi(2) + (p[2] - x[2]).powi(2)).sqrt()
        };
        let pi = std::f64::consts::PI;
        let mut best = (f64::INFINITY, 0.0, 0.0);
        for i in 0..=200 {
            for j in 0..400 {
                let (th, ph) = (pi * i as f64 / 200.0, 2.0 * pi * j as f64 / 400.0);
                let d = dist(th, ph);
                if d < best.0 {
                    best = (d, th, ph);
                }
            }
        }
        let mut step = pi / 200.0;
        while step > 1e-13 {
            let mut moved = false;
            for (di, dj) in
                [(1.0, 0.0), (-1.0, 0.0), (0.0, 1.0), (0.0, -1.0), (1.0, 1.0), (-1.0, -1.0), (1.0, -1.0), (-1.0, 1.0)]
            {
                let (th, ph) = (best.1 + di * step, best.2 + dj * step);
                let d = dist(th, ph);
                if d < best.0 {
                    best = (d, th, ph);
                    moved = true;
                }
            }
            if !moved {
                step /= 2.0;
            }
        }
        best.0
    }

    #[test]
    fn the_ellipsoid_distance_matches_a_brute_force_search() {
        let axes = (3.0, 2.0, 1.0);
        let centre = [0.5, -1.0, 2.0];
        for (local, sign) in
            [([4.0, 1.0, 0.5], -1.0), ([0.5, 0.3, 0.2], 1.0), ([-1.0, 2.5, -1.5], -1.0), ([2.0, -1.0, 0.3], 1.0)]
        {
            let x = [0, 1, 2].map(|i| centre[i] + local[i]);
            let want = sign * brute_force_distance(local, axes);
            close(geometric("hfDEllipsoid", x, centre, &[axes.0, axes.1, axes.2]), want, 1e-6);
        }
    }

    #[test]
    fn a_flat_ellipsoid_gives_the_sentinel() {
        let c = [0.0; 3];
        assert_eq!(geometric("hfDEllipsoid", [1.0, 0.0, 0.0], c, &[1.0, 9e-7, 1.0]), SENTINEL);
        assert_eq!(geometric("hfDEllipsoid", [1.0, 0.0, 0.0], c, &[-1e-7, 1.0, 1.0]), SENTINEL);
    }

    fn sorted(roots: Roots) -> Vec<f64> {
        let mut v: Vec<f64> = roots.iter().collect();
        v.sort_by(f64::total_cmp);
        v
    }

    fn all_close(got: &[f64], want: &[f64]) {
        assert_eq!(got.len(), want.len(), "{got:?} vs {want:?}");
        got.iter().zip(want).for_each(|(&g, &w)| close(g, w, 1e-9));
    }

    #[test]
    fn the_solver_finds_the_real_roots() {
        // (x−1)(x−2)(x−3)(x−4), (x+1)(x−0.5)(x²+1), x⁴ + 1, and x(x−1)(x+2)(x−3).
        all_close(&sorted(quartic(1.0, -10.0, 35.0, -50.0, 24.0)), &[1.0, 2.0, 3.0, 4.0]);
        all_close(&sorted(quartic(2.0, 1.0, 1.0, 1.0, -1.0)), &[-1.0, 0.5]);
        assert_eq!(quartic(1.0, 0.0, 0.0, 0.0, 1.0).count, 0);
        all_close(&sorted(quartic(1.0, -2.0, -5.0, 6.0, 0.0)), &[-2.0, 0.0, 1.0, 3.0]);
        // (x−1)(x−2)(x−3), (x+1)(x²−x+2), 2x³ = 16, and x(x−1)(x+1).
        all_close(&sorted(cubic(1.0, -6.0, 11.0, -6.0)), &[1.0, 2.0, 3.0]);
        all_close(&sorted(cubic(1.0, 0.0, 1.0, 2.0)), &[-1.0]);
        all_close(&sorted(cubic(2.0, 0.0, 0.0, -16.0)), &[2.0]);
        all_close(&sorted(cubic(1.0, 0.0, -1.0, 0.0)), &[-1.0, 0.0, 1.0]);
        all_close(&sorted(quadratic(0.0, 2.0, -1.0)), &[0.5]);
        assert_eq!(quadratic(1.0, 0.0, 1.0).count, 0);
        all_close(&sorted(quadratic(1.0, -2.0, 1.0)), &[1.0]);
    }

    #[test]
    fn a_missing_root_is_a_fault() {
        let root = quartic_root("hfDUni", 1, [1.0, -10.0, 35.0, -50.0, 24.0]).unwrap();
        assert!((root - root.round()).abs() < 1e-9 && (1.0..=4.0).contains(&root), "{root}");
        let fault = quartic_root("hfDUni", 1, [1.0, 0.0, 0.0, 0.0, 1.0]).unwrap_err();
        assert!(fault.detail.starts_with("hfDUni: the quartic has no real root number 2"), "{fault}");
    }

    #[test]
    fn fdiv_saturates() {
        assert_eq!(fdiv(0.0, 0.0), 0.0);
        assert_eq!(fdiv(-3.0, 0.0), -LARGE_VAL);
        assert_eq!(fdiv(1e20, -1.0), -LARGE_VAL);
        assert_eq!(fdiv(6.0, 3.0), 2.0);
    }

    #[test]
    fn sardf_operations_near_zero_and_in_the_mixed_quadrants() {
        for (f1, f2, uni, int) in [
            (0.0, 0.0, 0.0, 0.0),
            (5e-8, -5e-8, 0.0, 0.0),
            (0.0, 5.0, 5.0, 0.0),
            (0.0, -5.0, 0.0, -5.0),
            (5.0, 0.0, 5.0, 0.0),
            (-5.0, 0.0, 0.0, -5.0),
            (-1.0, 2.0, 2.0, -1.0),
            (2.0, -1.0, 2.0, -1.0),
            (f64::NAN, 1.0, 0.0, 0.0),
        ] {
            assert_eq!(real("hfDUni", &[f1, f2, 1.0, 0.3]), uni, "hfDUni({f1}, {f2})");
            assert_eq!(real("hfDInt", &[f1, f2, 1.0, 0.3]), int, "hfDInt({f1}, {f2})");
            assert_eq!(real("hfDSub", &[f1, -f2, 1.0, 0.3]), int, "hfDSub({f1}, {})", -f2);
        }
    }

    #[test]
    fn the_unbounded_parts_are_circles_tangent_to_the_max_or_min() {
        // Level d lies on the circle about (t·d, t·d) of radius (1 − t)·d, t = tan alpha, which
        // touches the lines f1 = d and f2 = d; alpha = 0 gives the Euclidean norm, π/4 max/min.
        assert_eq!(real("hfDUni", &[3.0, 4.0, 1.0, 0.0]), 5.0);
        assert_eq!(real("hfDInt", &[-3.0, -4.0, 1.0, 0.0]), -5.0);
        assert_eq!(real("hfDUni", &[3.0, 4.0, 1.0, std::f64::consts::FRAC_PI_4]), 4.0);
        assert_eq!(real("hfDInt", &[-3.0, -4.0, 1.0, std::f64::consts::FRAC_PI_4]), -4.0);
        let alpha: f64 = 0.2;
        let t = alpha.tan();
        for (x, y) in [(1.0, 1.0), (1.0, 2.0), (2.5, 0.8)] {
            let d = real("hfDUni", &[x, y, 1.0, alpha]);
            close((x - t * d).powi(2) + (y - t * d).powi(2), ((1.0 - t) * d).powi(2), 1e-12);
            assert!(d > x.max(y));
            let d = real("hfDInt", &[-x, -y, 1.0, alpha]);
            close((-x - t * d).powi(2) + (-y - t * d).powi(2), ((1.0 - t) * d).powi(2), 1e-12);
            assert!(d < (-x).min(-y));
        }
        // tan(π/8) = √2 − 1 makes the quadratic's leading coefficient 0.
        let eighth = std::f64::consts::FRAC_PI_8;
        assert_eq!(call_reals("hfDUni", &[1.0, 1.0, 1.0, eighth]).unwrap_err().kind, FaultKind::Domain);
        assert_eq!(call_reals("hfDInt", &[-1.0, -1.0, 1.0, eighth]).unwrap_err().kind, FaultKind::Domain);
        assert_eq!(call_reals("hfDSub", &[-1.0, 1.0, 1.0, eighth]).unwrap_err().kind, FaultKind::Domain);
        // Outside the angle the operations are max and min.
        assert_eq!(real("hfDUni", &[1.0, 10.0, 1.0, alpha]), 10.0);
        assert_eq!(real("hfDInt", &[-10.0, -1.0, 1.0, alpha]), -10.0);
    }

    #[test]
    fn rolling_ball_blends_are_circles_of_radius_r() {
        let r = 1.0;
        for (x, y) in [(-5.0, -5.5), (0.3, 0.2), (2.0, 2.9)] {
            let d = real("hfDBlendUni", &[x, y, r]);
            close((x - d + r).powi(2) + (y - d + r).powi(2), r * r, 1e-12);
            assert!(d >= x.max(y));
            let d = real("hfDBlendInt", &[x, y, r]);
            close((x - d - r).powi(2) + (y - d - r).powi(2), r * r, 1e-12);
            assert!(d <= x.min(y));
        }
        assert_eq!(real("hfDBlendUni", &[1.0, 3.0, r]), 3.0);
        assert_eq!(real("hfDBlendUni", &[3.0, 1.0, r]), 3.0);
        assert_eq!(real("hfDBlendInt", &[1.0, 3.0, r]), 1.0);
        assert_eq!(real("hfDBlendInt", &[3.0, 1.0, r]), 1.0);
        // At the edge of the strip the blend meets max/min.
        close(real("hfDBlendUni", &[1.0, 2.0, r]), 2.0, 1e-12);
        close(real("hfDBlendInt", &[1.0, 2.0, r]), 1.0, 1e-12);
    }

    #[test]
    fn far_from_zero_the_bounded_parts_are_the_rolling_ball_blends() {
        // hfDUni in the third quadrant and hfDInt (and hfDSub) in the first, beyond 2R.
        let (x, y) = (-5.0, -5.5);
        assert_eq!(real("hfDUni", &[x, y, 1.0, 0.3]), real("hfDBlendUni", &[x, y, 1.0]));
        assert_eq!(real("hfDInt", &[-x, -y, 1.0, 0.3]), real("hfDBlendInt", &[-x, -y, 1.0]));
        assert_eq!(real("hfDSub", &[-x, y, 1.0, 0.3]), real("hfDBlendInt", &[-x, -y, 1.0]));
        let d = real("hfDInt", &[3.0, 3.5, 1.0, 0.0]);
        close((3.0 - d - 1.0).powi(2) + (3.5 - d - 1.0).powi(2), 1.0, 1e-12);
    }

    /// d·m⁴-style residual of the quartics: m⁴ − 4√R m³ − 4R m² + sign·4√R(x+y)m − (x²+y²).
    fn quartic_residual(m: f64, x: f64, y: f64, r: f64, sign: f64) -> f64 {
        let sr = r.sqrt();
        m.powi(4) - 4.0 * sr * m.powi(3) - 4.0 * r * m * m + sign * 4.0 * sr * (x + y) * m - (x * x + y * y)
    }

    #[test]
    fn near_zero_the_bounded_parts_solve_their_quartics_and_are_continuous() {
        let r = 1.0;
        for (x, y) in [(0.5, 0.6), (0.3, 0.5), (1.0, 1.0)] {
            let d = real("hfDInt", &[x, y, r, 0.0]);
            assert!(d > 0.0 && d < x.min(y), "hfDInt({x}, {y}) = {d}");
            assert!(quartic_residual(d.sqrt(), x, y, r, 1.0).abs() < 1e-12);
            let d = real("hfDUni", &[-x, -y, r, 0.0]);
            assert!(d < 0.0 && d > (-x).max(-y), "hfDUni({}, {}) = {d}", -x, -y);
            let m = (-d).sqrt();
            let residual = quartic_residual(m, -x, -y, r, -1.0).abs().min(quartic_residual(-m, -x, -y, r, -1.0).abs());
            assert!(residual < 1e-12);
        }
        // Where f2 = f1²/(4R) the quartic branch meets min(f1, f2) (and max for the union).
        let (x, y) = (1.0, 0.25);
        for eps in [1e-9, -1e-9] {
            close(real("hfDInt", &[x, y + eps, r, 0.0]), y, 1e-8);
            close(real("hfDUni", &[-x, -y - eps, r, 0.0]), -y, 1e-8);
        }
    }

    #[test]
    fn sawtooth_sums_its_fourier_series() {
        let pi = std::f64::consts::PI;
        let s = std::f64::consts::FRAC_1_SQRT_2;
        close(real("hfSawtooth", &[0.125, 2.0, 1.0, 1.0]), (0.5 - s) * 2.0 / pi, 1e-15);
        close(real("hfSawtooth", &[0.125, 3.9, 2.0, 1.0]), (0.5 - s - 0.5) / pi, 1e-15);
        // Σ sin(2πkx)/k = π(1/2 − x) on (0, 1).
        let x = 0.3;
        close(real("hfSawtooth", &[0.15, 20001.0, 0.5, 2.0]), (0.5 - pi * (0.5 - x)) * 4.0 / pi, 1e-3);
        assert_eq!(real("hfSawtooth", &[0.3, 1.9, 0.0, 1.0]), 0.0);
        assert_eq!(real("hfSawtooth", &[0.3, f64::NAN, 1.0, 1.0]), 0.0);
        assert_eq!(call_reals("hfSawtooth", &[0.3, 5.0, 0.0, 1.0]).unwrap_err().kind, FaultKind::Domain);
        assert_eq!(call_reals("hfSawtooth", &[0.3, 1e9, 1.0, 1.0]).unwrap_err().kind, FaultKind::Domain);
    }

    #[test]
    fn sizes_are_checked() {
        let check = |name: &str, sizes: &[usize]| (super::super::lookup(name).unwrap().check_sizes)(sizes);
        assert!(check("hfDConeY", &[3, 3, 0]).is_ok());
        assert_eq!(check("hfDTorusZ", &[3, 2, 0, 0]), Err("center (argument 2) must have 3 items, not 2".into()));
        assert_eq!(check("hfDCylinder", &[3, 3, 4, 0]), Err("u (argument 3) must have 3 items, not 4".into()));
        assert_eq!(check("hfDEllipsoid", &[1, 3, 0, 0, 0]), Err("x (argument 1) must have 3 items, not 1".into()));
    }

    fn value() -> impl proptest::strategy::Strategy<Value = f64> {
        use proptest::prelude::*;
        prop_oneof![proptest::num::f64::ANY, -10.0..10.0, Just(0.0), Just(1e-7)]
    }

    proptest::proptest! {
        #[test]
        fn no_argument_values_make_them_panic(v in proptest::collection::vec(value(), 12)) {
            for name in ["hfDUni", "hfDInt", "hfDSub", "hfSawtooth"] {
                let _ = call_reals(name, &v[..4]);
            }
            let _ = call_reals("hfDBlendUni", &v[..3]);
            let _ = call_reals("hfDBlendInt", &v[..3]);
            let _ = quartic(v[0], v[1], v[2], v[3], v[4]);
            let (x, c) = ([v[5], v[6], v[7]], [v[8], v[9], v[10]]);
            for name in ["hfDConeX", "hfDConeY", "hfDConeZ"] {
                let _ = call(name, &mut [arr(&x), arr(&c), Arg::Real(v[0])]);
            }
            for name in ["hfDTorusX", "hfDTorusY", "hfDTorusZ"] {
                let _ = call(name, &mut [arr(&x), arr(&c), Arg::Real(v[0]), Arg::Real(v[1])]);
            }
            let _ = call("hfDCylinder", &mut [arr(&x), arr(&c), arr(&v[..3]), Arg::Real(v[11])]);
            let _ = call("hfDEllipsoid", &mut [arr(&x), arr(&c), Arg::Real(v[0]), Arg::Real(v[1]), Arg::Real(v[11])]);
        }
    }
}
