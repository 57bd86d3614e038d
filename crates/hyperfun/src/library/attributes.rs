//! The attribute (colour) functions of LANGUAGE.md §7.4 that set, blend and map attribute
//! arrays: `hfA_SetColor`, `hfA_SetAttributes`, `hfA_Union`, `hfA_Lerp` (and `hfA_Cerp`, which
//! the original binds to it), the table and spline lookups, the RGB/HSV conversions, and the
//! scalar toolbox (`hfA_Clamp`, `hfA_Step`, `hfA_Wave`, ...). The spatial patterns are in
//! `patterns`; this module also holds the size-check and borrowing helpers both use.

use super::maths::r_union;
use super::{any_sizes, Arg, Args, Eval, Fault, FaultKind, Function, Param, EPS};

/// Checks that argument `arg` (0-based) has at least `n` items.
pub(super) fn at_least(sizes: &[usize], arg: usize, what: &str, n: usize) -> Result<(), String> {
    match sizes[arg] {
        found if found < n => Err(format!(
            "the {what} (argument {}) must have at least {n} items, not {found}",
            arg + 1
        )),
        _ => Ok(()),
    }
}

/// Checks that argument `arg` (0-based) has exactly `n` items.
fn exactly(sizes: &[usize], arg: usize, what: &str, n: usize) -> Result<(), String> {
    match sizes[arg] {
        found if found != n => {
            Err(format!("the {what} (argument {}) must have {n} items, not {found}", arg + 1))
        }
        _ => Ok(()),
    }
}

fn items(arg: &Arg) -> &[f64] {
    match arg {
        Arg::Array(v) => v,
        other => panic!("not an array: {other:?}"),
    }
}

/// Borrows the array argument `out` for writing and the array arguments `inputs` for reading
/// (all indices distinct), as the C code holds several runtime arrays at once.
pub(super) fn output_and_inputs<'a, const K: usize>(
    args: &'a mut Args,
    out: usize,
    inputs: [usize; K],
) -> (&'a mut [f64], [&'a [f64]; K]) {
    let mut output = None;
    let mut found: [&[f64]; K] = [&[]; K];
    for (i, arg) in args.0.iter_mut().enumerate() {
        if i == out {
            match arg {
                Arg::Array(v) => output = Some(v.as_mut_slice()),
                other => panic!("argument {i} is not an array: {other:?}"),
            }
        } else if let Some(k) = inputs.iter().position(|&j| j == i) {
            found[k] = items(arg);
        }
    }
    (output.expect("the output argument exists"), found)
}

/// `(v - lo) / (hi - lo)`; equal bounds are a fault (the original divides by zero).
fn normalise(function: &str, v: f64, lo: f64, hi: f64) -> Eval {
    let range = hi - lo;
    if range == 0.0 {
        Err(Fault::new(
            FaultKind::DivisionByZero,
            format!("{function}: the lower and upper bounds are both {lo}"),
        ))
    } else {
        Ok((v - lo) / range)
    }
}

/// `hfA_SetColor(f, s, r, g, b)`: where f >= 0, s[1..3] = (r, g, b).
fn set_color(args: &mut Args) -> Eval {
    let (f, r, g, b) = (args.real(0), args.real(2), args.real(3), args.real(4));
    if f >= 0.0 {
        args.array_mut(1)[..3].copy_from_slice(&[r, g, b]);
    }
    Ok(1.0)
}

/// `hfA_SetAttributes(f, s, s1)`: where f >= 0, copies s1 into s as far as both reach.
fn set_attributes(args: &mut Args) -> Eval {
    let f = args.real(0);
    let (s, [s1]) = output_and_inputs(args, 1, [2]);
    if f >= 0.0 {
        let n = s.len().min(s1.len());
        s[..n].copy_from_slice(&s1[..n]);
    }
    Ok(1.0)
}

/// How `hfA_Union` combines the two colours where both operands claim the point, by `op`.
const UNION_MIXES: [fn(f64, f64) -> f64; 5] = [
    |c1, _| c1,
    |_, c2| c2,
    |c1, c2| c1 + c2,
    |c1, c2| if c1 > c2 { c2 } else { c1 },
    |c1, c2| if c1 > c2 { c1 } else { c2 },
];

/// `hfA_Union(f1, f2, out, c1, c2, op)`: the R-union of f1 and f2; on or inside it, out takes
/// the colour of the operand that contains the point, or the `op` mix of both where both do
/// (or neither does, in the thin zone where the union is within EPS of 0).
fn union(args: &mut Args) -> Eval {
    let (f1, f2, op) = (args.real(0), args.real(1), args.real(5));
    let (out, [c1, c2]) = output_and_inputs(args, 2, [3, 4]);
    let u = r_union(f1, f2);
    if u > -EPS {
        // `(int)op`: truncation; NaN and other values choose no mix and leave out unchanged.
        let op = op.trunc();
        let mix: Option<fn(f64, f64) -> f64> = if f1 >= 0.0 && f2 < 0.0 {
            Some(UNION_MIXES[0])
        } else if f2 >= 0.0 && f1 < 0.0 {
            Some(UNION_MIXES[1])
        } else if (0.0..=4.0).contains(&op) {
            Some(UNION_MIXES[op as usize])
        } else {
            None
        };
        if let Some(mix) = mix {
            for (i, o) in out.iter_mut().enumerate() {
                *o = mix(c1[i], c2[i]);
            }
        }
    }
    Ok(u)
}

fn check_union(sizes: &[usize]) -> Result<(), String> {
    at_least(sizes, 3, "first colour", sizes[2])?;
    at_least(sizes, 4, "second colour", sizes[2])
}

/// `hfA_Lerp(s, s1, s2, f, fmin, fmax)`: t = (f - fmin)/(fmax - fmin); s is s1 below 0, s2
/// above 1, and the linear blend between; returns t. `hfA_Cerp` is bound to it.
fn lerp(args: &mut Args) -> Eval {
    let t = normalise("hfA_Lerp", args.real(3), args.real(4), args.real(5))?;
    let (s, [s1, s2]) = output_and_inputs(args, 0, [1, 2]);
    for (i, si) in s.iter_mut().enumerate() {
        *si = if t < 0.0 {
            s1[i]
        } else if t > 1.0 {
            s2[i]
        } else {
            (1.0 - t) * s1[i] + t * s2[i]
        };
    }
    Ok(t)
}

fn check_lerp(sizes: &[usize]) -> Result<(), String> {
    at_least(sizes, 1, "first array", sizes[0])?;
    at_least(sizes, 2, "second array", sizes[0])
}

/// The Catmull-Rom basis: row k gives the coefficient of t^(3-k) from four knots.
const CATMULL_ROM: [[f64; 4]; 4] = [
    [-0.5, 1.5, -1.5, 0.5],
    [1.0, -2.5, 2.0, -0.5],
    [-0.5, 0.0, 0.5, 0.0],
    [0.0, 1.0, 0.0, 0.0],
];

/// `hfA_Spline(s, knots, v, vmin, vmax)`: a Catmull-Rom spline through knots of size(s) items
/// each, at (v - vmin)/(vmax - vmin); the first or last knot outside 0..1.
fn spline(args: &mut Args) -> Eval {
    let x = normalise("hfA_Spline", args.real(2), args.real(3), args.real(4))?;
    let (s, [knots]) = output_and_inputs(args, 0, [1]);
    let n = s.len();
    let count = knots.len() / n;
    if x < 0.0 {
        s.copy_from_slice(&knots[..n]);
    } else if x > 1.0 {
        s.copy_from_slice(&knots[(count - 1) * n..count * n]);
    } else {
        let spans = count as i64 - 3;
        let x = x * spans as f64;
        let mut span = x as i64;
        // At x = 1 exactly the original steps back three spans, and extrapolates from there.
        if span >= spans {
            span = spans - 3;
        }
        if span < 0 {
            return Err(Fault::new(
                FaultKind::IndexOutOfRange,
                format!("hfA_Spline: at the upper bound, {count} knots make the original read before the first knot (6 or more work)"),
            ));
        }
        let x = x - span as f64;
        let first = span as usize * n;
        for (i, si) in s.iter_mut().enumerate() {
            let knot = |k: usize| knots[first + k * n + i];
            let c = CATMULL_ROM.map(|row| {
                row[0] * knot(0) + row[1] * knot(1) + row[2] * knot(2) + row[3] * knot(3)
            });
            *si = ((c[0] * x + c[1]) * x + c[2]) * x + c[3];
        }
    }
    Ok(1.0)
}

fn check_spline(sizes: &[usize]) -> Result<(), String> {
    at_least(sizes, 0, "output", 1)?;
    at_least(sizes, 1, "knot array", 4 * sizes[0])
}

/// `hfA_LookUpTable` and `hfA_SmoothLookUpTable` (t, out, colormap, entries): the colour of
/// the interval entries[i] <= t < entries[i+1], constant or blended towards colour i+1. As in
/// the original, t below the first entry, like t past the last, ends with the last colour:
/// the first colour it writes is then overwritten.
fn lookup_table(args: &mut Args, smooth: bool) -> Eval {
    let t = args.real(0);
    let (out, [colormap, entries]) = output_and_inputs(args, 1, [2, 3]);
    let dim = out.len();
    let colour = |i: usize| &colormap[dim * i..dim * (i + 1)];
    let mut filled = false;
    if t < entries[0] {
        out.copy_from_slice(colour(0));
    } else if let Some(i) = (0..entries.len() - 1).find(|&i| t >= entries[i] && t < entries[i + 1]) {
        filled = true;
        if smooth {
            let l = (t - entries[i]) / (entries[i + 1] - entries[i]);
            for (j, o) in out.iter_mut().enumerate() {
                *o = (1.0 - l) * colour(i)[j] + l * colour(i + 1)[j];
            }
        } else {
            out.copy_from_slice(colour(i));
        }
    }
    if !filled {
        out.copy_from_slice(colour(entries.len() - 1));
    }
    Ok(1.0)
}

fn check_lookup_table(sizes: &[usize]) -> Result<(), String> {
    at_least(sizes, 3, "entry table", 1)?;
    at_least(sizes, 2, "colour map", sizes[1] * sizes[3])
}

/// `hfA_RGBToHSV(rgb, hsv)`: hue in degrees 0..360, saturation and value as the inputs' scale.
fn rgb_to_hsv(args: &mut Args) -> Eval {
    let (hsv, [rgb]) = output_and_inputs(args, 1, [0]);
    let (r, g, b) = (rgb[0], rgb[1], rgb[2]);
    let min = |a: f64, b: f64| if a < b { a } else { b };
    let max = |a: f64, b: f64| if a > b { a } else { b };
    let (lo, hi) = (min(r, min(g, b)), max(r, max(g, b)));
    let delta = hi - lo;
    let s = if hi > 0.0 { delta / hi } else { 0.0 };
    let mut h = 0.0;
    if delta > 0.0 {
        if hi == r && hi != g {
            h += (g - b) / delta;
        }
        if hi == g && hi != b {
            h += 2.0 + (b - r) / delta;
        }
        if hi == b && hi != r {
            h += 4.0 + (r - g) / delta;
        }
        h *= 60.0;
    }
    hsv.copy_from_slice(&[h, s, hi]);
    Ok(1.0)
}

/// Hue turns up to which the original's one-turn-at-a-time wrap is followed step by step.
const MAX_HUE_TURNS: f64 = 1024.0;

/// Brings a hue into 0..360 as the original does, by adding or subtracting 360 repeatedly.
/// Beyond [`MAX_HUE_TURNS`] the remainder is taken at once (the original would spin for ever
/// where subtracting 360 no longer changes h); an infinite hue is a fault.
fn wrap_hue(h: f64) -> Eval {
    if h.is_infinite() {
        return Err(Fault::domain("hfA_HSVToRGB", format_args!("the hue is {h}")));
    }
    if h.abs() > 360.0 * MAX_HUE_TURNS {
        return Ok(h.rem_euclid(360.0));
    }
    let mut h = h;
    while h < 0.0 {
        h += 360.0;
    }
    while h > 360.0 {
        h -= 360.0;
    }
    Ok(h)
}

/// `hfA_HSVToRGB(hsv, rgb)`: the inverse of `hfA_RGBToHSV`, hue in degrees.
fn hsv_to_rgb(args: &mut Args) -> Eval {
    let (rgb, [hsv]) = output_and_inputs(args, 1, [0]);
    let (s, v) = (hsv[1], hsv[2]);
    let h = wrap_hue(hsv[0])?;
    let (r, g, b) = if h < 120.0 {
        ((120.0 - h) / 60.0, h / 60.0, 0.0)
    } else if h < 240.0 {
        (0.0, (240.0 - h) / 60.0, (h - 120.0) / 60.0)
    } else {
        ((h - 240.0) / 60.0, 0.0, (360.0 - h) / 60.0)
    };
    // `c < 1 ? c : 1`, so NaN becomes 1 as in the original.
    let cap = |c: f64| if c < 1.0 { c } else { 1.0 };
    let blend = |c: f64| (1.0 - s + s * cap(c)) * v;
    rgb.copy_from_slice(&[blend(r), blend(g), blend(b)]);
    Ok(1.0)
}

fn check_colour_conversion(sizes: &[usize]) -> Result<(), String> {
    at_least(sizes, 0, "input colour", 3)?;
    exactly(sizes, 1, "output colour", 3)
}

/// `hfA_Clamp(f, a, b)`.
fn clamp(args: &mut Args) -> Eval {
    let (f, a, b) = (args.real(0), args.real(1), args.real(2));
    Ok(if f < a {
        a
    } else if f > b {
        b
    } else {
        f
    })
}

/// `hfA_Floor(a)`: C's `(int)a`, which truncates toward zero.
fn floor(args: &mut Args) -> Eval {
    Ok(args.real(0).trunc())
}

/// `hfA_Pulse(f, hi, lo)`: 1 on lo..=hi, else 0.
fn pulse(args: &mut Args) -> Eval {
    let (f, hi, lo) = (args.real(0), args.real(1), args.real(2));
    Ok(if f < lo || f > hi { 0.0 } else { 1.0 })
}

/// `hfA_Step(f, a)`.
fn step(args: &mut Args) -> Eval {
    Ok(if args.real(0) < args.real(1) { 0.0 } else { 1.0 })
}

/// `hfA_SmoothStep(_, _, _, f, a, b)`: 0 below a, 1 above b, the cubic 3t² - 2t³ between.
/// The first three arguments are registered but unused.
fn smooth_step(args: &mut Args) -> Eval {
    let (f, a, b) = (args.real(3), args.real(4), args.real(5));
    if f > b {
        return Ok(1.0);
    }
    if f < a {
        return Ok(0.0);
    }
    let t = normalise("hfA_SmoothStep", f, a, b)?;
    Ok(t * t * (3.0 - 2.0 * t))
}

/// `hfA_Modulo(a, b)`: a - b·trunc(a/b), plus b if that is negative.
fn modulo(args: &mut Args) -> Eval {
    let (a, b) = (args.real(0), args.real(1));
    if b == 0.0 {
        return Err(Fault::new(FaultKind::DivisionByZero, "hfA_Modulo: the divisor is 0"));
    }
    let r = a - (a / b).trunc() * b;
    Ok(if r < 0.0 { r + b } else { r })
}

/// `hfA_Wave(v, c1, c2, freq)`: (1 + sin(freq·v))/2 mapped onto the interval between c1 and c2.
fn wave(args: &mut Args) -> Eval {
    let (v, c1, c2, freq) = (args.real(0), args.real(1), args.real(2), args.real(3));
    let c = (1.0 + (freq * v).sin()) / 2.0;
    Ok(if c1 > c2 { c * (c1 - c2) + c2 } else { c * (c2 - c1) + c1 })
}

use Param::{Array as A, ArrayInOut as InOut, ArrayOut as Out, Real as R};

const LERP_PARAMS: &[Param] = &[Out, A, A, R, R, R];
const LOOKUP_PARAMS: &[Param] = &[R, Out, A, A];

pub(super) const FUNCTIONS: &[Function] = &[
    Function { name: "hfA_Wave", params: &[R, R, R, R], check_sizes: any_sizes, eval: wave },
    Function { name: "hfA_Union", params: &[R, R, InOut, A, A, R], check_sizes: check_union, eval: union },
    Function {
        name: "hfA_SetColor",
        params: &[R, InOut, R, R, R],
        check_sizes: |sizes| at_least(sizes, 1, "attribute array", 3),
        eval: set_color,
    },
    Function { name: "hfA_SetAttributes", params: &[R, InOut, A], check_sizes: any_sizes, eval: set_attributes },
    Function { name: "hfA_Lerp", params: LERP_PARAMS, check_sizes: check_lerp, eval: lerp },
    Function { name: "hfA_Cerp", params: LERP_PARAMS, check_sizes: check_lerp, eval: lerp },
    Function { name: "hfA_Clamp", params: &[R, R, R], check_sizes: any_sizes, eval: clamp },
    Function { name: "hfA_Floor", params: &[R], check_sizes: any_sizes, eval: floor },
    Function { name: "hfA_Pulse", params: &[R, R, R], check_sizes: any_sizes, eval: pulse },
    Function {
        name: "hfA_LookUpTable",
        params: LOOKUP_PARAMS,
        check_sizes: check_lookup_table,
        eval: |args| lookup_table(args, false),
    },
    Function {
        name: "hfA_SmoothLookUpTable",
        params: LOOKUP_PARAMS,
        check_sizes: check_lookup_table,
        eval: |args| lookup_table(args, true),
    },
    Function { name: "hfA_Step", params: &[R, R], check_sizes: any_sizes, eval: step },
    Function { name: "hfA_SmoothStep", params: &[R, R, R, R, R, R], check_sizes: any_sizes, eval: smooth_step },
    Function { name: "hfA_Modulo", params: &[R, R], check_sizes: any_sizes, eval: modulo },
    Function { name: "hfA_Spline", params: &[Out, A, R, R, R], check_sizes: check_spline, eval: spline },
    Function { name: "hfA_RGBToHSV", params: &[A, Out], check_sizes: check_colour_conversion, eval: rgb_to_hsv },
    Function { name: "hfA_HSVToRGB", params: &[A, Out], check_sizes: check_colour_conversion, eval: hsv_to_rgb },
];
