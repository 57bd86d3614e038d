//! Interval bounds of the library calls whose value a box's bounds determine in closed form:
//! the convolution surfaces of points and segments (`hfConvPoint`, `hfConvLine`,
//! `hfConvCurve`). Their kernel 1/(1+S²r²)² is positive and falls with the distance r, so
//! over a box a point contributes between the kernel at the box's farthest and nearest
//! distance from it, and a segment of length L between L times those (its integral by arc
//! length, bounded by the kernel's extremes along it). Without these bounds the calls are
//! unknown to interval arithmetic, and nothing near a convolution model can be pruned.

use frep::callee::ArgLayout;
use frep::interval::Interval;

/// Coordinates, widths and thresholds past these are left unbounded: the closed forms lose
/// their accuracy there (and can turn NaN), so the margin below would not cover them.
const MAX_COORDINATE: f64 = 1e4;
const WIDTH_RANGE: (f64, f64) = (1e-3, 1e3);
/// Absolute slack per item on top of the f32 rounding of the value: the closed forms' f64
/// error is below 1e-12 within the ranges above.
const ITEM_SLACK: f64 = 1e-9;

/// A box per axis, as f64 bounds.
type Box3 = [(f64, f64); 3];

/// The convolution surfaces bounded here: of points, of segments, of a polyline.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Convolution {
    Points,
    Line,
    Curve,
}

impl Convolution {
    fn of(function: &str) -> Option<Convolution> {
        match function {
            "hfConvPoint" => Some(Convolution::Points),
            "hfConvLine" => Some(Convolution::Line),
            "hfConvCurve" => Some(Convolution::Curve),
            _ => None,
        }
    }
}

/// Whether calls of the library function `function` have a bound here.
pub fn has_bound(function: &str) -> bool {
    Convolution::of(function).is_some()
}

/// The bound of a call's value over the boxes of its inputs (`input(i)`, in argument order:
/// reals and array items), or `None` where the function has no bound here or the inputs fall
/// outside what the bound covers.
pub(crate) fn bound(function: &str, layout: &[ArgLayout], input: impl Fn(usize) -> Interval) -> Option<Interval> {
    let convolution = Convolution::of(function)?;
    // The inputs an argument takes: a real one, an array its items, a string none.
    let sizes: Vec<usize> = layout
        .iter()
        .map(|a| match a {
            ArgLayout::Real => 1,
            ArgLayout::Array(n) => *n,
            ArgLayout::Str(_) => 0,
        })
        .collect();
    let start = |arg: usize| sizes[..arg].iter().sum::<usize>();
    let item = |arg: usize, i: usize| -> Option<(f64, f64)> {
        let v = input(start(arg) + i);
        let ok = !v.maybe_nan && v.lo as f64 >= -MAX_COORDINATE && v.hi as f64 <= MAX_COORDINATE;
        ok.then_some((v.lo as f64, v.hi as f64))
    };
    let point =
        |arg: usize, at: usize| -> Option<Box3> { Some([item(arg, at)?, item(arg, at + 1)?, item(arg, at + 2)?]) };
    let x = point(0, 0)?;
    let (sum_lo, sum_hi, items, threshold) = match convolution {
        Convolution::Points => {
            let widths = sizes[2];
            let mut sum = (0.0, 0.0);
            for n in 0..widths {
                let k = kernel_range(&x, &point(1, 3 * n)?, width(item(2, n)?)?);
                sum = (sum.0 + k.0, sum.1 + k.1);
            }
            (sum.0, sum.1, widths, item(3, 0)?)
        }
        Convolution::Line | Convolution::Curve => {
            let curve = convolution == Convolution::Curve;
            let (s_arg, t_arg) = if curve { (2, 3) } else { (3, 4) };
            let widths = sizes[s_arg];
            let mut sum = (0.0, 0.0);
            for n in 0..widths {
                let (begin, end) =
                    if curve { (point(1, 3 * n)?, point(1, 3 * n + 3)?) } else { (point(1, 3 * n)?, point(2, 3 * n)?) };
                let (k, length) = segment_range(&x, &begin, &end, width(item(s_arg, n)?)?)?;
                sum = (sum.0 + length.0 * k.0, sum.1 + length.1 * k.1);
            }
            (sum.0, sum.1, widths, item(t_arg, 0)?)
        }
    };
    let (lo, hi) = (sum_lo - threshold.1, sum_hi - threshold.0);
    // The evaluators round the f64 value to f32 (2^-24 of its size) after the closed forms'
    // own error.
    let slack = (sum_hi + threshold.0.abs().max(threshold.1.abs())) * 1e-7 + ITEM_SLACK * (items + 1) as f64;
    Some(Interval { lo: ((lo - slack) as f32).next_down(), hi: ((hi + slack) as f32).next_up(), maybe_nan: false })
}

/// The kernel's width S as its smallest and largest magnitude, if it cannot be 0.
fn width((lo, hi): (f64, f64)) -> Option<(f64, f64)> {
    let (a, b) = (lo.abs().min(hi.abs()), lo.abs().max(hi.abs()));
    (lo * hi > 0.0 && a >= WIDTH_RANGE.0 && b <= WIDTH_RANGE.1).then_some((a, b))
}

/// The least and greatest squared distance between points of two boxes.
fn distances2(a: &Box3, b: &Box3) -> (f64, f64) {
    let mut near = 0.0;
    let mut far = 0.0;
    for ((alo, ahi), (blo, bhi)) in a.iter().zip(b) {
        let gap = (blo - ahi).max(alo - bhi).max(0.0);
        let reach = (bhi - alo).abs().max((ahi - blo).abs());
        near += gap * gap;
        far += reach * reach;
    }
    (near, far)
}

/// 1/(1+S²r²)², falling in r² and in |S|.
fn kernel(s: f64, r2: f64) -> f64 {
    let k = 1.0 + s * s * r2;
    1.0 / (k * k)
}

/// The kernel's range over a box `x` seen from a point somewhere in the box `p`.
fn kernel_range(x: &Box3, p: &Box3, (s_lo, s_hi): (f64, f64)) -> (f64, f64) {
    let (near, far) = distances2(x, p);
    (kernel(s_hi, far), kernel(s_lo, near))
}

/// The kernel's range over `x` seen from any point of a segment whose ends lie in the boxes
/// `begin` and `end` (so the segment lies in their hull), and the segment's length range;
/// `None` if it may have no length (the function faults there).
fn segment_range(x: &Box3, begin: &Box3, end: &Box3, s: (f64, f64)) -> Option<((f64, f64), (f64, f64))> {
    let (shortest, longest) = distances2(begin, end);
    if shortest <= 0.0 {
        return None;
    }
    let hull: Box3 = std::array::from_fn(|i| (begin[i].0.min(end[i].0), begin[i].1.max(end[i].1)));
    Some((kernel_range(x, &hull, s), (shortest.sqrt(), longest.sqrt())))
}

#[cfg(test)]
mod tests {
    use super::*;
    use hyperfun::library::{lookup, Arg, Args};

    fn layout(sizes: &[usize]) -> Vec<ArgLayout> {
        sizes.iter().map(|&n| if n == 0 { ArgLayout::Real } else { ArgLayout::Array(n) }).collect()
    }

    /// The reference value of `function` at `x` with the other arguments fixed.
    fn reference(function: &str, x: [f64; 3], rest: &[Vec<f64>], t: f64) -> f64 {
        let f = lookup(function).unwrap();
        let mut args: Vec<Arg> =
            std::iter::once(Arg::Array(x.to_vec())).chain(rest.iter().map(|v| Arg::Array(v.clone()))).collect();
        args.push(Arg::Real(t));
        (f.eval)(&mut Args(&mut args)).unwrap()
    }

    /// Bounds `function` over random boxes and checks every sampled value lies within.
    fn check(function: &str, rest: &[Vec<f64>], t: f64) -> usize {
        let mut seed = 12345u64;
        let mut random = move || {
            seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            (seed >> 11) as f64 / (1u64 << 53) as f64
        };
        let sizes: Vec<usize> = std::iter::once(3).chain(rest.iter().map(Vec::len)).chain([0]).collect();
        let mut proven_outside = 0;
        for _ in 0..400 {
            let size = 0.01 + random() * random() * 8.0;
            let corner: [f64; 3] = std::array::from_fn(|_| -12.0 + random() * 24.0);
            let x: Box3 = corner.map(|c| (c, c + size));
            let values: Vec<f64> = rest.iter().flatten().copied().chain([t]).collect();
            let input = |i: usize| {
                if i < 3 {
                    Interval::new(x[i].0 as f32, x[i].1 as f32)
                } else {
                    Interval::point(values[i - 3])
                }
            };
            let b = bound(function, &layout(&sizes), input).expect("a bound");
            proven_outside += (b.hi < 0.0) as usize;
            for _ in 0..40 {
                let p: [f64; 3] = std::array::from_fn(|i| (x[i].0 + random() * (x[i].1 - x[i].0)) as f32 as f64);
                let v = reference(function, p, rest, t);
                assert!(b.contains(v as f32 as f64), "{function} at {p:?} = {v}, outside {b:?} over {x:?}");
            }
        }
        proven_outside
    }

    #[test]
    fn convolution_values_lie_within_their_bounds() {
        let points = vec![0.0, 2.2, 0.0, 3.1, -1.0, 0.5, -4.0, 0.0, 1.0];
        assert!(check("hfConvPoint", &[points, vec![1.5, 0.8, 2.0]], 0.5) > 100);
        let (begin, end) = (vec![0.0, 2.2, 0.0, -1.905, 1.1, 0.0], vec![0.0, 8.0, 0.0, -6.928, 4.0, 0.3]);
        assert!(check("hfConvLine", &[begin, end, vec![2.5, 1.2]], 0.6) > 100);
        let polyline = vec![0.0, 0.0, 0.0, 3.0, 0.0, 0.0, 3.0, 4.0, 1.0, -2.0, 4.0, 1.0];
        assert!(check("hfConvCurve", &[polyline, vec![1.0, 2.0, 0.7]], 0.4) > 100);
    }

    #[test]
    fn what_the_bound_does_not_cover_is_unknown() {
        let x = |i: usize| if i < 3 { Interval::new(0.0, 1.0) } else { Interval::point(1.0) };
        // A segment that may have no length, a width that may be 0, and other functions.
        let zero = |i: usize| if i < 3 { Interval::new(0.0, 1.0) } else { Interval::point(0.0) };
        assert!(bound("hfConvLine", &layout(&[3, 3, 3, 1, 0]), zero).is_none());
        assert!(bound("hfConvPoint", &layout(&[3, 3, 1, 0]), zero).is_none());
        assert!(bound("hfSphere", &layout(&[3, 3, 0]), x).is_none());
        let far = |i: usize| if i < 3 { Interval::new(0.0, 1e6) } else { Interval::point(1.0) };
        assert!(bound("hfConvPoint", &layout(&[3, 3, 1, 0]), far).is_none());
    }
}
