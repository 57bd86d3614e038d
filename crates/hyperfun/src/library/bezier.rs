//! hfBezierVolume (LANGUAGE.md §7.1): a trivariate Bernstein polynomial over a box, clipped
//! to the box by R-intersection.

use super::convolution::point;
use super::maths::r_intersection;
use super::sizes::exactly;
use super::{Args, Eval, Fault, FaultKind, Function, Param};

/// The original's table of binomial coefficients stops at degree 20.
const MAX_POINTS: usize = 21;

/// C(n, i), exact in f64 for n ≤ 20.
fn binomial(n: usize, i: usize) -> f64 {
    (0..i).fold(1.0, |c, k| c * (n - k) as f64 / (k + 1) as f64)
}

/// The Bernstein polynomials of degree `count - 1` at t, with C's `pow`.
fn bernstein(count: usize, t: f64) -> [f64; MAX_POINTS] {
    let mut b = [0.0; MAX_POINTS];
    if count > 0 {
        let n = count - 1;
        for (i, bi) in b.iter_mut().enumerate().take(count) {
            *bi = binomial(n, i) * (1.0 - t).powf((n - i) as f64) * t.powf(i as f64);
        }
    }
    b
}

/// The number of control points along one axis: the argument truncated, as C's `(int)`.
fn points(v: f64, what: &str) -> Result<usize, Fault> {
    let k = v.trunc();
    if k.is_nan() || k > MAX_POINTS as f64 {
        Err(Fault::domain("hfBezierVolume", format_args!("{what} = {v}: at most {MAX_POINTS} control points per axis")))
    } else {
        Ok(k.max(0.0) as usize)
    }
}

/// hfBezierVolume(x, l, m, n, bbox, w): l, m and n are the numbers of control points along x,
/// z and y respectively (the original pairs m with z and n with y), and control point (i, j, k)
/// is w[i·m·n + j·n + k + 1].
fn bezier_volume(args: &mut Args) -> Eval {
    let (x, bbox, w) = (args.array(0), args.array(4), args.array(5));
    let (l, m, n) = (points(args.real(1), "l")?, points(args.real(2), "m")?, points(args.real(3), "n")?);
    if l * m * n > w.len() {
        return Err(Fault::new(
            FaultKind::IndexOutOfRange,
            format!("hfBezierVolume: {l}·{m}·{n} control points need {} items of w, not {}", l * m * n, w.len()),
        ));
    }
    let mut t = [0.0; 3];
    for axis in 0..3 {
        let width = bbox[axis + 3] - bbox[axis];
        if width == 0.0 {
            return Err(Fault::domain("hfBezierVolume", format_args!("the box has no width along axis {}", axis + 1)));
        }
        t[axis] = (x[axis] - bbox[axis]) / width;
    }
    let (bu, bv, bw) = (bernstein(l, t[0]), bernstein(m, t[2]), bernstein(n, t[1]));
    let mut value = 0.0;
    for i in 0..l {
        for j in 0..m {
            for k in 0..n {
                value += bu[i] * bv[j] * bw[k] * w[i * m * n + j * n + k];
            }
        }
    }
    let inside = |axis: usize| (bbox[axis + 3] - x[axis]) * (x[axis] - bbox[axis]);
    let cube = r_intersection(r_intersection(inside(0), inside(1)), inside(2));
    Ok(r_intersection(cube, value))
}

pub(super) const FUNCTIONS: &[Function] = &[Function {
    name: "hfBezierVolume",
    params: &[Param::Array, Param::Real, Param::Real, Param::Real, Param::Array, Param::Array],
    check_sizes: |sizes| {
        point(sizes)?;
        exactly(sizes, 4, "bbox", 6)
    },
    eval: bezier_volume,
}];

#[cfg(test)]
mod tests {
    use super::super::{call, Arg};
    use super::*;

    const BOX: [f64; 6] = [0.0, 0.0, 0.0, 2.0, 4.0, 8.0];

    fn bezier(x: [f64; 3], l: f64, m: f64, n: f64, bbox: &[f64], w: &[f64]) -> Eval {
        let mut args = [
            Arg::Array(x.to_vec()),
            Arg::Real(l),
            Arg::Real(m),
            Arg::Real(n),
            Arg::Array(bbox.to_vec()),
            Arg::Array(w.to_vec()),
        ];
        call("hfBezierVolume", &mut args)
    }

    /// The R-intersection of the box's slabs, written out for BOX.
    fn cube(x: [f64; 3]) -> f64 {
        let (a, b, c) = ((2.0 - x[0]) * x[0], (4.0 - x[1]) * x[1], (8.0 - x[2]) * x[2]);
        let ab = a + b - (a * a + b * b).sqrt();
        ab + c - (ab * ab + c * c).sqrt()
    }

    fn clipped(x: [f64; 3], value: f64) -> f64 {
        let c = cube(x);
        c + value - (c * c + value * value).sqrt()
    }

    fn close(got: f64, want: f64) {
        assert!((got - want).abs() < 1e-12 * want.abs().max(1.0), "got {got}, want {want}");
    }

    #[test]
    fn binomials_are_pascals_triangle() {
        assert_eq!(binomial(20, 10), 184756.0);
        assert_eq!(binomial(4, 2), 6.0);
        assert_eq!(binomial(7, 0), 1.0);
        assert_eq!(binomial(7, 7), 1.0);
    }

    #[test]
    fn equal_control_values_give_that_value() {
        let x = [0.3, 1.7, 5.1];
        for (l, m, n, c) in [(3.0, 4.0, 2.0, 0.7), (21.0, 1.0, 5.0, -2.5), (2.9, 2.0, 3.0, 3.0)] {
            let count = l as usize * m as usize * n as usize;
            close(bezier(x, l, m, n, &BOX, &vec![c; count]).unwrap(), clipped(x, c));
        }
    }

    #[test]
    fn linear_volumes_by_hand() {
        let x = [0.5, 1.0, 2.0]; // t = (0.25, 0.25, 0.25) in BOX
        close(bezier(x, 2.0, 1.0, 1.0, &BOX, &[4.0, 8.0]).unwrap(), clipped(x, 0.75 * 4.0 + 0.25 * 8.0));
        // With control values i + 2j + 4k the volume is t_x + 2 t_z + 4 t_y: m runs along z.
        let x = [1.0, 3.0, 2.0]; // t = (0.5, 0.75, 0.25)
        let w: Vec<f64> = (0..8).map(|p| (p / 4 + 2 * (p / 2 % 2) + 4 * (p % 2)) as f64).collect();
        close(bezier(x, 2.0, 2.0, 2.0, &BOX, &w).unwrap(), clipped(x, 0.5 + 2.0 * 0.25 + 4.0 * 0.75));
        // A quadratic along x: B(t) = (1-t)² w0 + 2t(1-t) w1 + t² w2 at t = 0.25.
        let x = [0.5, 2.0, 4.0];
        let want = 0.5625 * 1.0 + 0.375 * -2.0 + 0.0625 * 5.0;
        close(bezier(x, 3.0, 1.0, 1.0, &BOX, &[1.0, -2.0, 5.0]).unwrap(), clipped(x, want));
    }

    #[test]
    fn outside_the_box_the_volume_is_negative() {
        assert!(bezier([2.5, 1.0, 1.0], 1.0, 1.0, 1.0, &BOX, &[10.0]).unwrap() < 0.0);
        assert!(bezier([1.0, 1.0, 1.0], 1.0, 1.0, 1.0, &BOX, &[10.0]).unwrap() > 0.0);
    }

    #[test]
    fn no_control_points_give_zero_before_clipping() {
        let x = [1.0, 1.0, 1.0];
        assert_eq!(bezier(x, 0.0, 3.0, 3.0, &BOX, &[1.0]).unwrap(), clipped(x, 0.0));
        assert_eq!(bezier(x, 2.0, -1.0, 3.0, &BOX, &[1.0]).unwrap(), clipped(x, 0.0));
    }

    #[test]
    fn faults() {
        let x = [1.0, 1.0, 1.0];
        assert_eq!(bezier(x, 2.0, 2.0, 2.0, &BOX, &[1.0; 7]).unwrap_err().kind, FaultKind::IndexOutOfRange);
        assert_eq!(bezier(x, 22.0, 1.0, 1.0, &BOX, &[1.0; 22]).unwrap_err().kind, FaultKind::Domain);
        assert_eq!(bezier(x, f64::NAN, 1.0, 1.0, &BOX, &[1.0]).unwrap_err().kind, FaultKind::Domain);
        let flat = [0.0, 0.0, 0.0, 2.0, 0.0, 8.0];
        let fault = bezier(x, 1.0, 1.0, 1.0, &flat, &[1.0]).unwrap_err();
        assert!(fault.detail.contains("no width along axis 2"), "{fault}");
    }

    #[test]
    fn sizes_are_checked() {
        let f = super::super::lookup("hfBezierVolume").unwrap();
        assert!((f.check_sizes)(&[3, 0, 0, 0, 6, 1]).is_ok());
        assert_eq!((f.check_sizes)(&[3, 0, 0, 0, 5, 1]), Err("bbox (argument 5) must have 6 items, not 5".into()));
        assert!((f.check_sizes)(&[4, 0, 0, 0, 6, 1]).is_err());
    }

    proptest::proptest! {
        #[test]
        fn no_argument_values_make_it_panic(
            v in proptest::collection::vec(proptest::num::f64::ANY, 9),
            counts in proptest::collection::vec(-3.0..25.0f64, 3),
            w in proptest::collection::vec(-5.0..5.0f64, 0..400),
        ) {
            let _ = bezier([v[0], v[1], v[2]], counts[0], counts[1], counts[2], &v[3..9], &w);
            let _ = bezier([v[0], v[1], v[2]], v[3], v[4], v[5], &BOX, &w);
        }
    }
}
