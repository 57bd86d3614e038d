//! The 23 built-in maths functions (LANGUAGE.md §6), the operator semantics that need more than
//! IEEE arithmetic (division, power, the R-functions of §5), and `HF_round`.

use super::{any_sizes, Args, Eval, Fault, FaultKind, Function, Param, EPS};

/// `HF_round`: rounds half up (`2.5 -> 3`, `-2.5 -> -2`), as array indices and sizes are.
pub fn hf_round(v: f64) -> f64 {
    let c = v.ceil();
    if c - v > 0.5 {
        c - 1.0
    } else {
        c
    }
}

/// `f1 / f2`: a divisor below [`EPS`] in magnitude is a fault, not only zero.
pub fn divide(f1: f64, f2: f64) -> Eval {
    if f2.abs() < EPS {
        Err(Fault::division(f2))
    } else {
        Ok(f1 / f2)
    }
}

/// Repetitions above this use `powf`: the result then differs from the original's repeated
/// multiplication only in the last bits, and a hostile `x^1e9` cannot stall an evaluation.
const MAX_REPEATED_PRODUCT: f64 = 1024.0;

/// `b ^ e` as the original computes it (§5): an "integer" exponent multiplies `b` by itself,
/// a real one needs a non-negative base.
pub fn power(b: f64, e: f64) -> Eval {
    if b.abs() < EPS {
        return if e <= EPS {
            Err(Fault::domain("^", format_args!("{b} ^ {e}: a base of 0 needs a positive exponent")))
        } else {
            Ok(0.0)
        };
    }
    if e - e.floor() < EPS {
        let n = hf_round(e.abs());
        let product = if n <= MAX_REPEATED_PRODUCT { (0..n as u32).fold(1.0, |p, _| p * b) } else { b.powf(n) };
        return Ok(if e < 0.0 { 1.0 / product } else { product });
    }
    if b < 0.0 {
        return Err(Fault::domain("^", format_args!("{b} ^ {e}: a negative base needs an integer exponent")));
    }
    Ok((e * b.ln()).exp())
}

/// `f1 | f2`: R-union with α = 0.
pub fn r_union(f1: f64, f2: f64) -> f64 {
    f1 + f2 + (f1 * f1 + f2 * f2).sqrt()
}

/// `f1 & f2` (and `@`): R-intersection with α = 0.
pub fn r_intersection(f1: f64, f2: f64) -> f64 {
    f1 + f2 - (f1 * f1 + f2 * f2).sqrt()
}

/// `f1 \ f2`: the intersection of f1 with the complement of f2.
pub fn r_difference(f1: f64, f2: f64) -> f64 {
    f1 - f2 - (f1 * f1 + f2 * f2).sqrt()
}

/// HyperFun truth: a value is true when its magnitude is at least [`EPS`].
pub fn truth(v: f64) -> bool {
    v.abs() >= EPS
}

/// 1 for true, 0 for false, as comparisons return.
pub fn bool_value(b: bool) -> f64 {
    if b {
        1.0
    } else {
        0.0
    }
}

/// `sign`: the documented -1, 0, 1 (the original's always returns 1; docs/COMPATIBILITY.md).
pub fn sign(v: f64) -> f64 {
    if v > 0.0 {
        1.0
    } else if v < 0.0 {
        -1.0
    } else {
        0.0
    }
}

fn unary(args: &mut Args, f: fn(f64) -> Eval) -> Eval {
    f(args.real(0))
}

fn sqrt(v: f64) -> Eval {
    if v < 0.0 {
        Err(Fault::domain("sqrt", format_args!("of the negative number {v}")))
    } else {
        Ok(v.sqrt())
    }
}

fn log(v: f64) -> Eval {
    if v <= 0.0 {
        Err(Fault::domain("log", format_args!("of {v}, which is not positive")))
    } else {
        Ok(v.ln())
    }
}

fn logd(v: f64) -> Eval {
    if v <= 0.0 {
        Err(Fault::domain("logd", format_args!("of {v}, which is not positive")))
    } else {
        Ok(v.log10())
    }
}

fn tan(v: f64) -> Eval {
    if v.cos().abs() < EPS {
        Err(Fault::domain("tan", format_args!("of {v}, where the cosine is 0")))
    } else {
        Ok(v.tan())
    }
}

fn asin(v: f64) -> Eval {
    if v.abs() > 1.0 {
        Err(Fault::domain("asin", format_args!("of {v}, outside -1..1")))
    } else {
        Ok(v.asin())
    }
}

fn acos(v: f64) -> Eval {
    if v.abs() > 1.0 {
        Err(Fault::domain("acos", format_args!("of {v}, outside -1..1")))
    } else {
        Ok(v.acos())
    }
}

/// `mod(a, b)`: `fmod` of the rounded arguments. A divisor that rounds to 0 is a fault (the
/// original returns NaN).
fn modulo(args: &mut Args) -> Eval {
    let (a, b) = (hf_round(args.real(0)), hf_round(args.real(1)));
    if b == 0.0 {
        Err(Fault::new(FaultKind::DivisionByZero, format!("mod: the divisor {} rounds to 0", args.real(1))))
    } else {
        Ok(a % b)
    }
}

const R: &[Param] = &[Param::Real];
const RR: &[Param] = &[Param::Real, Param::Real];

macro_rules! unary_fn {
    ($name:literal, $f:expr) => {
        Function { name: $name, params: R, check_sizes: any_sizes, eval: |args| unary(args, $f) }
    };
}

pub(super) const FUNCTIONS: &[Function] = &[
    unary_fn!("sqrt", sqrt),
    unary_fn!("exp", |v| Ok(v.exp())),
    unary_fn!("log", log),
    unary_fn!("logd", logd),
    unary_fn!("sin", |v| Ok(v.sin())),
    unary_fn!("cos", |v| Ok(v.cos())),
    unary_fn!("tan", tan),
    unary_fn!("asin", asin),
    unary_fn!("acos", acos),
    unary_fn!("atan", |v| Ok(v.atan())),
    unary_fn!("abs", |v| Ok(v.abs())),
    unary_fn!("sinh", |v| Ok(v.sinh())),
    unary_fn!("cosh", |v| Ok(v.cosh())),
    unary_fn!("tanh", |v| Ok(v.tanh())),
    unary_fn!("sign", |v| Ok(sign(v))),
    Function { name: "mod", params: RR, check_sizes: any_sizes, eval: modulo },
    Function { name: "max", params: RR, check_sizes: any_sizes, eval: |a| Ok(a.real(0).max(a.real(1))) },
    Function { name: "min", params: RR, check_sizes: any_sizes, eval: |a| Ok(a.real(0).min(a.real(1))) },
    Function { name: "atan2", params: RR, check_sizes: any_sizes, eval: |a| Ok(a.real(0).atan2(a.real(1))) },
    unary_fn!("ceil", |v| Ok(v.ceil())),
    unary_fn!("floor", |v| Ok(v.floor())),
    unary_fn!("int", |v| Ok(v.trunc())),
    unary_fn!("frac", |v| Ok(v - v.trunc())),
];

#[cfg(test)]
mod tests {
    use super::super::call_reals;
    use super::*;

    fn ok(name: &str, args: &[f64]) -> f64 {
        call_reals(name, args).unwrap_or_else(|e| panic!("{name}{args:?}: {e}"))
    }

    fn fault(name: &str, args: &[f64]) -> FaultKind {
        call_reals(name, args).expect_err(name).kind
    }

    #[test]
    fn hf_round_rounds_half_up() {
        assert_eq!(hf_round(2.5), 3.0);
        assert_eq!(hf_round(-2.5), -2.0);
        assert_eq!(hf_round(2.4999), 2.0);
        assert_eq!(hf_round(-2.5001), -3.0);
        assert_eq!(hf_round(3.0), 3.0);
    }

    #[test]
    fn division_faults_below_eps() {
        assert_eq!(divide(1.0, 4.0), Ok(0.25));
        assert_eq!(divide(1.0, 2e-6), Ok(500000.0));
        assert_eq!(divide(1.0, 9e-7).unwrap_err().kind, FaultKind::DivisionByZero);
        assert_eq!(divide(1.0, -0.0).unwrap_err().kind, FaultKind::DivisionByZero);
    }

    #[test]
    fn power_follows_the_original() {
        assert_eq!(power(2.0, 3.0), Ok(8.0));
        assert_eq!(power(-2.0, 3.0), Ok(-8.0));
        assert_eq!(power(-2.0, 2.0), Ok(4.0));
        assert_eq!(power(2.0, -1.0), Ok(0.5));
        assert_eq!(power(5.0, 0.0), Ok(1.0));
        // Slightly above an integer takes the integer path ...
        assert_eq!(power(2.0, 2.0000004), Ok(4.0));
        // ... slightly below takes the real path.
        let below = power(2.0, 2.9999999).unwrap();
        assert!((below - 8.0).abs() < 1e-5 && below != 8.0);
        assert!((power(2.0, 0.5).unwrap() - std::f64::consts::SQRT_2).abs() < 1e-15);
        assert_eq!(power(0.0, 2.0), Ok(0.0));
        assert_eq!(power(1e-7, 0.5), Ok(0.0));
        assert_eq!(power(0.0, 0.0).unwrap_err().kind, FaultKind::Domain);
        assert_eq!(power(0.0, -1.0).unwrap_err().kind, FaultKind::Domain);
        assert_eq!(power(-2.0, 0.5).unwrap_err().kind, FaultKind::Domain);
        assert_eq!(power(1.0, 1e12), Ok(1.0));
        assert_eq!(power(2.0, 1e9), Ok(f64::INFINITY));
    }

    #[test]
    fn r_functions_match_min_max_signs() {
        // Union: positive when either is positive; intersection: when both are.
        assert_eq!(r_union(3.0, -4.0), 3.0 - 4.0 + 5.0);
        assert_eq!(r_intersection(3.0, 4.0), 3.0 + 4.0 - 5.0);
        assert_eq!(r_difference(3.0, -4.0), 3.0 + 4.0 - 5.0);
        assert!(r_union(-1.0, -2.0) < 0.0 && r_intersection(1.0, -0.5) < 0.0);
    }

    #[test]
    fn elementary_functions() {
        assert_eq!(ok("sqrt", &[9.0]), 3.0);
        assert_eq!(fault("sqrt", &[-1e-12]), FaultKind::Domain);
        assert_eq!(ok("exp", &[0.0]), 1.0);
        assert_eq!(ok("log", &[1.0]), 0.0);
        assert_eq!(fault("log", &[0.0]), FaultKind::Domain);
        assert_eq!(ok("logd", &[1000.0]), 3.0);
        assert_eq!(fault("logd", &[-1.0]), FaultKind::Domain);
        assert_eq!(ok("sin", &[0.0]), 0.0);
        assert_eq!(ok("cos", &[0.0]), 1.0);
        assert!((ok("tan", &[std::f64::consts::FRAC_PI_4]) - 1.0).abs() < 1e-15);
        assert_eq!(fault("tan", &[std::f64::consts::FRAC_PI_2]), FaultKind::Domain);
        assert_eq!(ok("asin", &[1.0]), std::f64::consts::FRAC_PI_2);
        assert_eq!(fault("asin", &[1.0000001]), FaultKind::Domain);
        assert_eq!(ok("acos", &[1.0]), 0.0);
        assert_eq!(fault("acos", &[-1.5]), FaultKind::Domain);
        assert_eq!(ok("atan", &[1.0]), std::f64::consts::FRAC_PI_4);
        assert_eq!(ok("abs", &[-2.5]), 2.5);
        assert_eq!(ok("sinh", &[0.0]), 0.0);
        assert_eq!(ok("cosh", &[0.0]), 1.0);
        assert_eq!(ok("tanh", &[0.0]), 0.0);
        assert_eq!(ok("sign", &[-3.0]), -1.0);
        assert_eq!(ok("sign", &[0.0]), 0.0);
        assert_eq!(ok("sign", &[0.1]), 1.0);
    }

    #[test]
    fn two_argument_and_rounding_functions() {
        // mod rounds both arguments first: mod(7.6, 2.4) = fmod(8, 2).
        assert_eq!(ok("mod", &[7.6, 2.4]), 0.0);
        assert_eq!(ok("mod", &[7.0, 3.0]), 1.0);
        assert_eq!(ok("mod", &[-7.0, 3.0]), -1.0);
        assert_eq!(fault("mod", &[7.0, 0.4]), FaultKind::DivisionByZero);
        assert_eq!(ok("max", &[1.0, 2.0]), 2.0);
        assert_eq!(ok("min", &[1.0, 2.0]), 1.0);
        assert_eq!(ok("atan2", &[1.0, 0.0]), std::f64::consts::FRAC_PI_2);
        assert_eq!(ok("atan2", &[0.0, -1.0]), std::f64::consts::PI);
        assert_eq!(ok("ceil", &[1.2]), 2.0);
        assert_eq!(ok("floor", &[-1.2]), -2.0);
        assert_eq!(ok("int", &[-1.7]), -1.0);
        assert_eq!(ok("int", &[1.7]), 1.0);
        assert!((ok("frac", &[-1.75]) + 0.75).abs() < 1e-15);
        assert!((ok("frac", &[1.75]) - 0.75).abs() < 1e-15);
    }
}
