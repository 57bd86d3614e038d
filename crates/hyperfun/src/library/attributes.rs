//! The attribute (colour) functions of LANGUAGE.md §7.4 that set and blend attribute arrays
//! (`hfA_SetColor`, `hfA_SetAttributes`, `hfA_Union`, `hfA_Lerp` and `hfA_Cerp`, which the
//! original binds to it) and the scalar toolbox (`hfA_Clamp`, `hfA_Step`, `hfA_Wave`, ...).
//! Colour maps are in `colourmaps`, spatial patterns in `patterns`; this module also holds the
//! size-check and borrowing helpers all three use.

use super::maths::r_union;
use super::sizes::at_least;
use super::{any_sizes, Arg, Args, Eval, Fault, FaultKind, Function, Param, EPS};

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

/// C's `(int)v` as a double: truncated toward zero, and never -0 (an int has no sign of zero).
/// Beyond the range of an int, where C's result is undefined, the truncated value itself.
pub(super) fn c_int(v: f64) -> f64 {
    v.trunc() + 0.0
}

/// `(v - lo) / (hi - lo)`; equal bounds are a fault (the original divides by zero).
pub(super) fn normalise(function: &str, v: f64, lo: f64, hi: f64) -> Eval {
    let range = hi - lo;
    if range == 0.0 {
        Err(Fault::new(FaultKind::DivisionByZero, format!("{function}: the lower and upper bounds are both {lo}")))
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
    at_least(sizes, 3, "the first colour", sizes[2])?;
    at_least(sizes, 4, "the second colour", sizes[2])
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
    at_least(sizes, 1, "the first array", sizes[0])?;
    at_least(sizes, 2, "the second array", sizes[0])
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
    Ok(c_int(args.real(0)))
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
    let r = a - c_int(a / b) * b;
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

pub(super) const FUNCTIONS: &[Function] = &[
    Function { name: "hfA_Wave", params: &[R, R, R, R], check_sizes: any_sizes, eval: wave },
    Function { name: "hfA_Union", params: &[R, R, InOut, A, A, R], check_sizes: check_union, eval: union },
    Function {
        name: "hfA_SetColor",
        params: &[R, InOut, R, R, R],
        check_sizes: |sizes| at_least(sizes, 1, "the attribute array", 3),
        eval: set_color,
    },
    Function { name: "hfA_SetAttributes", params: &[R, InOut, A], check_sizes: any_sizes, eval: set_attributes },
    Function { name: "hfA_Lerp", params: LERP_PARAMS, check_sizes: check_lerp, eval: lerp },
    Function { name: "hfA_Cerp", params: LERP_PARAMS, check_sizes: check_lerp, eval: lerp },
    Function { name: "hfA_Clamp", params: &[R, R, R], check_sizes: any_sizes, eval: clamp },
    Function { name: "hfA_Floor", params: &[R], check_sizes: any_sizes, eval: floor },
    Function { name: "hfA_Pulse", params: &[R, R, R], check_sizes: any_sizes, eval: pulse },
    Function { name: "hfA_Step", params: &[R, R], check_sizes: any_sizes, eval: step },
    Function { name: "hfA_SmoothStep", params: &[R, R, R, R, R, R], check_sizes: any_sizes, eval: smooth_step },
    Function { name: "hfA_Modulo", params: &[R, R], check_sizes: any_sizes, eval: modulo },
];

#[cfg(test)]
mod tests {
    use super::super::{call, call_reals, lookup, Arg};
    use super::*;

    fn ok(name: &str, args: &[f64]) -> f64 {
        call_reals(name, args).unwrap_or_else(|e| panic!("{name}{args:?}: {e}"))
    }

    fn arr(v: &[f64]) -> Arg {
        Arg::Array(v.to_vec())
    }

    fn items_of(arg: &Arg) -> Vec<f64> {
        items(arg).to_vec()
    }

    fn sizes_ok(name: &str, sizes: &[usize]) -> Result<(), String> {
        (lookup(name).unwrap().check_sizes)(sizes)
    }

    #[test]
    fn set_color_writes_only_where_f_is_not_negative() {
        for (f, expected) in [
            (0.5, [0.1, 0.2, 0.3, 9.0]),
            (0.0, [0.1, 0.2, 0.3, 9.0]),
            (-0.5, [7.0, 8.0, 9.0, 9.0]),
            (f64::NAN, [7.0, 8.0, 9.0, 9.0]),
        ] {
            let s = arr(&[7.0, 8.0, 9.0, 9.0]);
            let mut args = [Arg::Real(f), s, Arg::Real(0.1), Arg::Real(0.2), Arg::Real(0.3)];
            assert_eq!(call("hfA_SetColor", &mut args), Ok(1.0));
            assert_eq!(items_of(&args[1]), expected, "f = {f}");
        }
        assert_eq!(
            sizes_ok("hfA_SetColor", &[0, 2, 0, 0, 0]),
            Err("the attribute array (argument 2) must have at least 3 items, not 2".into())
        );
    }

    #[test]
    fn set_attributes_copies_the_common_part() {
        let mut args = [Arg::Real(1.0), arr(&[0.0; 4]), arr(&[1.0, 2.0])];
        call("hfA_SetAttributes", &mut args).unwrap();
        assert_eq!(items_of(&args[1]), [1.0, 2.0, 0.0, 0.0]);
        let mut args = [Arg::Real(1.0), arr(&[0.0; 2]), arr(&[1.0, 2.0, 3.0])];
        call("hfA_SetAttributes", &mut args).unwrap();
        assert_eq!(items_of(&args[1]), [1.0, 2.0]);
        let mut args = [Arg::Real(-1e-9), arr(&[0.0; 2]), arr(&[1.0, 2.0])];
        call("hfA_SetAttributes", &mut args).unwrap();
        assert_eq!(items_of(&args[1]), [0.0, 0.0]);
    }

    /// hfA_Union(f1, f2, out, c1 = (1, 5, 3), c2 = (4, 2, 3), op) from out = (9, 9, 9).
    fn union_colour(f1: f64, f2: f64, op: f64) -> (f64, Vec<f64>) {
        let mut args =
            [Arg::Real(f1), Arg::Real(f2), arr(&[9.0; 3]), arr(&[1.0, 5.0, 3.0]), arr(&[4.0, 2.0, 3.0]), Arg::Real(op)];
        let u = call("hfA_Union", &mut args).unwrap();
        (u, items_of(&args[2]))
    }

    #[test]
    fn union_takes_the_colour_of_the_operand_that_contains_the_point() {
        let (c1, c2) = (vec![1.0, 5.0, 3.0], vec![4.0, 2.0, 3.0]);
        // Only f1 contains the point: c1 whatever op says (the union is 1 - 1 + √2).
        assert_eq!(union_colour(1.0, -1.0, 1.0), (2f64.sqrt(), c1.clone()));
        assert_eq!(union_colour(0.0, -1.0, 4.0).1, c1);
        // Only f2 does: c2.
        assert_eq!(union_colour(-1.0, 1.0, 0.0).1, c2);
        assert_eq!(union_colour(-2.0, 0.0, 3.0).1, c2);
        // Both do: op chooses c1, c2, the sum, the component-wise min or max.
        let (u, out) = union_colour(1.0, 2.0, 0.0);
        assert_eq!(u, 3.0 + 5f64.sqrt());
        assert_eq!(out, c1);
        assert_eq!(union_colour(1.0, 2.0, 1.0).1, c2);
        assert_eq!(union_colour(1.0, 2.0, 2.0).1, [5.0, 7.0, 6.0]);
        assert_eq!(union_colour(1.0, 2.0, 3.0).1, [1.0, 2.0, 3.0]);
        assert_eq!(union_colour(1.0, 2.0, 4.0).1, [4.0, 5.0, 3.0]);
        // op is truncated like C's (int); others, and NaN, leave out unchanged.
        assert_eq!(union_colour(1.0, 2.0, 2.9).1, [5.0, 7.0, 6.0]);
        assert_eq!(union_colour(1.0, 2.0, -0.5).1, c1);
        assert_eq!(union_colour(1.0, 2.0, 5.0).1, [9.0; 3]);
        assert_eq!(union_colour(1.0, 2.0, -1.0).1, [9.0; 3]);
        assert_eq!(union_colour(1.0, 2.0, f64::NAN).1, [9.0; 3]);
        // Neither contains it but the union is within EPS of 0: still op (here the max).
        let f = -1e-7;
        let (u, out) = union_colour(f, f, 4.0);
        assert!(u < 0.0 && u > -EPS);
        assert_eq!(out, [4.0, 5.0, 3.0]);
        // Clearly outside both: out unchanged, the union returned.
        assert_eq!(union_colour(-1.0, -1.0, 0.0), (-2.0 + 2f64.sqrt(), vec![9.0; 3]));
    }

    #[test]
    fn union_colours_must_cover_the_output() {
        assert_eq!(sizes_ok("hfA_Union", &[0, 0, 3, 3, 4, 0]), Ok(()));
        assert_eq!(
            sizes_ok("hfA_Union", &[0, 0, 3, 2, 3, 0]),
            Err("the first colour (argument 4) must have at least 3 items, not 2".into())
        );
        assert!(sizes_ok("hfA_Union", &[0, 0, 3, 3, 1, 0]).is_err());
    }

    fn lerp_call(name: &str, f: f64, fmin: f64, fmax: f64) -> (Eval, Vec<f64>) {
        let (s1, s2) = (arr(&[0.0, 10.0]), arr(&[1.0, 20.0]));
        let mut args = [arr(&[f64::NAN; 2]), s1, s2, Arg::Real(f), Arg::Real(fmin), Arg::Real(fmax)];
        let t = call(name, &mut args);
        (t, items_of(&args[0]))
    }

    #[test]
    fn lerp_blends_and_clamps_and_cerp_is_the_same() {
        for name in ["hfA_Lerp", "hfA_Cerp"] {
            assert_eq!(lerp_call(name, 2.5, 2.0, 3.0), (Ok(0.5), vec![0.5, 15.0]));
            // t = 1/4: a linear blend, not the smoothstep 0.15625 of the unused C hfA_Cerp.
            assert_eq!(lerp_call(name, 2.25, 2.0, 3.0), (Ok(0.25), vec![0.25, 12.5]));
            assert_eq!(lerp_call(name, 1.0, 2.0, 3.0), (Ok(-1.0), vec![0.0, 10.0]));
            assert_eq!(lerp_call(name, 4.0, 2.0, 3.0), (Ok(2.0), vec![1.0, 20.0]));
            // Reversed bounds: t = (2.75 - 3)/(2 - 3) = 0.25.
            assert_eq!(lerp_call(name, 2.75, 3.0, 2.0), (Ok(0.25), vec![0.25, 12.5]));
            let (t, _) = lerp_call(name, 2.0, 2.0, 2.0);
            assert_eq!(t.unwrap_err().kind, FaultKind::DivisionByZero);
        }
        assert_eq!(sizes_ok("hfA_Lerp", &[3, 3, 4, 0, 0, 0]), Ok(()));
        assert_eq!(
            sizes_ok("hfA_Lerp", &[3, 3, 2, 0, 0, 0]),
            Err("the second array (argument 3) must have at least 3 items, not 2".into())
        );
    }

    #[test]
    fn toolbox() {
        assert_eq!(ok("hfA_Clamp", &[5.0, 0.0, 1.0]), 1.0);
        assert_eq!(ok("hfA_Clamp", &[-1.0, 0.0, 1.0]), 0.0);
        assert_eq!(ok("hfA_Clamp", &[0.3, 0.0, 1.0]), 0.3);
        assert_eq!(ok("hfA_Floor", &[-1.7]), -1.0);
        assert_eq!(ok("hfA_Floor", &[2.9]), 2.0);
        // An int has no negative zero.
        assert!(ok("hfA_Floor", &[-0.5]).is_sign_positive());
        // hfA_Pulse(f, hi, lo), both bounds included.
        assert_eq!(ok("hfA_Pulse", &[0.5, 1.0, 0.0]), 1.0);
        assert_eq!(ok("hfA_Pulse", &[1.0, 1.0, 0.0]), 1.0);
        assert_eq!(ok("hfA_Pulse", &[0.0, 1.0, 0.0]), 1.0);
        assert_eq!(ok("hfA_Pulse", &[1.5, 1.0, 0.0]), 0.0);
        assert_eq!(ok("hfA_Pulse", &[-0.5, 1.0, 0.0]), 0.0);
        assert_eq!(ok("hfA_Pulse", &[0.5, 0.0, 1.0]), 0.0);
        assert_eq!(ok("hfA_Step", &[1.0, 1.0]), 1.0);
        assert_eq!(ok("hfA_Step", &[0.9, 1.0]), 0.0);
        assert_eq!(ok("hfA_Step", &[f64::NAN, 1.0]), 1.0);
    }

    #[test]
    fn smooth_step_uses_the_last_three_arguments() {
        assert_eq!(ok("hfA_SmoothStep", &[0.0, 0.0, 0.0, 0.5, 0.0, 1.0]), 0.5);
        // 3/16 - 2/64.
        assert_eq!(ok("hfA_SmoothStep", &[7.0, -3.0, 1e9, 0.25, 0.0, 1.0]), 0.15625);
        assert_eq!(ok("hfA_SmoothStep", &[0.0, 0.0, 0.0, 3.0, 2.0, 4.0]), 0.5);
        assert_eq!(ok("hfA_SmoothStep", &[0.0, 0.0, 0.0, 2.0, 0.0, 1.0]), 1.0);
        assert_eq!(ok("hfA_SmoothStep", &[0.0, 0.0, 0.0, -1.0, 0.0, 1.0]), 0.0);
        assert_eq!(ok("hfA_SmoothStep", &[0.0, 0.0, 0.0, 1.0, 0.0, 1.0]), 1.0);
        // Reversed bounds: every f is above b or below a.
        assert_eq!(ok("hfA_SmoothStep", &[0.0, 0.0, 0.0, 0.5, 1.0, 0.0]), 1.0);
        let fault = call_reals("hfA_SmoothStep", &[0.0, 0.0, 0.0, 1.0, 1.0, 1.0]).unwrap_err();
        assert_eq!(fault.kind, FaultKind::DivisionByZero);
    }

    #[test]
    fn modulo_is_floored_for_positive_divisors() {
        assert_eq!(ok("hfA_Modulo", &[7.0, 3.0]), 1.0);
        assert_eq!(ok("hfA_Modulo", &[-7.0, 3.0]), 2.0);
        assert_eq!(ok("hfA_Modulo", &[7.5, 2.0]), 1.5);
        assert_eq!(ok("hfA_Modulo", &[-6.0, 3.0]), 0.0);
        // C's n = (int)(a/b) is a plain 0 here, so a = -0 stays -0.
        assert!(ok("hfA_Modulo", &[-0.0, 3.0]).is_sign_negative());
        // Negative divisors: 5 - (-1)(-3) = 2; -5 - 1(-3) = -2, then + (-3).
        assert_eq!(ok("hfA_Modulo", &[5.0, -3.0]), 2.0);
        assert_eq!(ok("hfA_Modulo", &[-5.0, -3.0]), -5.0);
        assert_eq!(call_reals("hfA_Modulo", &[1.0, 0.0]).unwrap_err().kind, FaultKind::DivisionByZero);
    }

    #[test]
    fn wave_spans_the_interval_between_its_bounds() {
        use std::f64::consts::FRAC_PI_2;
        assert_eq!(ok("hfA_Wave", &[FRAC_PI_2, 2.0, 5.0, 1.0]), 5.0);
        assert_eq!(ok("hfA_Wave", &[FRAC_PI_2, 5.0, 2.0, 1.0]), 5.0);
        assert_eq!(ok("hfA_Wave", &[-FRAC_PI_2, 2.0, 5.0, 1.0]), 2.0);
        assert_eq!(ok("hfA_Wave", &[0.0, 2.0, 5.0, 1.0]), 3.5);
        // freq scales v: sin(3 · π/6) = 1.
        assert_eq!(ok("hfA_Wave", &[std::f64::consts::FRAC_PI_6, 0.0, 1.0, 3.0]), 1.0);
    }

    /// Every function of this group and of `patterns`, at sizes its check accepts and with
    /// extreme values everywhere, returns without panicking.
    #[test]
    fn no_function_panics_on_extreme_values() {
        let values = [f64::NAN, f64::INFINITY, f64::NEG_INFINITY, 0.0, -0.0, 1e308, -1e308, 0.5, 1.0];
        let size_choices = [1usize, 3, 6, 12];
        let groups = [FUNCTIONS, super::super::colourmaps::FUNCTIONS, super::super::patterns::FUNCTIONS];
        for function in groups.into_iter().flatten() {
            let arrays: Vec<usize> = (0..function.params.len()).filter(|&i| function.params[i].is_array()).collect();
            let combinations = size_choices.len().pow(arrays.len() as u32);
            let mut tried = 0;
            for combination in 0..combinations {
                let mut sizes = vec![0; function.params.len()];
                let mut rest = combination;
                for &i in &arrays {
                    sizes[i] = size_choices[rest % size_choices.len()];
                    rest /= size_choices.len();
                }
                if (function.check_sizes)(&sizes).is_err() {
                    continue;
                }
                tried += 1;
                for &v in &values {
                    for &w in &values {
                        // Reals get v; arrays are v except their first item, w.
                        let mut args: Vec<Arg> = sizes
                            .iter()
                            .zip(function.params)
                            .map(|(&n, p)| {
                                if p.is_array() {
                                    let mut a = vec![v; n];
                                    a[0] = w;
                                    Arg::Array(a)
                                } else {
                                    Arg::Real(v)
                                }
                            })
                            .collect();
                        let _ = (function.eval)(&mut Args(&mut args));
                    }
                }
            }
            assert!(tried > 0, "{}: no accepted sizes", function.name);
        }
    }
}
