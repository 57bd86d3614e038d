//! The float types the IR's operations are computed in: f64 for their meaning
//! ([`crate::ir::Context::eval`], point evaluation) and f32 for batch evaluation. [`Float`] is
//! what `UnaryOp::apply` and `BinaryOp::apply` need of a float, so each operation's meaning is
//! written once, generically, and means the same thing in both precisions.

use std::ops::{Add, Div, Mul, Neg, Rem, Sub};

/// An IEEE binary float with the operations of the IR, each the standard library's method of
/// the same name.
pub trait Float:
    Copy
    + PartialOrd
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Div<Output = Self>
    + Rem<Output = Self>
    + Neg<Output = Self>
{
    const ZERO: Self;
    const ONE: Self;
    const HALF: Self;
    /// HyperFun's [`hyperfun::library::EPS`], rounded to this type.
    const EPS: Self;

    fn abs(self) -> Self;
    fn sqrt(self) -> Self;
    fn exp(self) -> Self;
    fn ln(self) -> Self;
    fn log10(self) -> Self;
    fn sin(self) -> Self;
    fn cos(self) -> Self;
    fn tan(self) -> Self;
    fn asin(self) -> Self;
    fn acos(self) -> Self;
    fn atan(self) -> Self;
    fn sinh(self) -> Self;
    fn cosh(self) -> Self;
    fn tanh(self) -> Self;
    fn floor(self) -> Self;
    fn ceil(self) -> Self;
    fn trunc(self) -> Self;
    fn is_nan(self) -> bool;
    /// The other operand where one is NaN.
    fn min(self, other: Self) -> Self;
    fn max(self, other: Self) -> Self;
    fn atan2(self, other: Self) -> Self;
    fn powf(self, other: Self) -> Self;
}

macro_rules! impl_float {
    ($t:ident) => {
        impl Float for $t {
            const ZERO: $t = 0.0;
            const ONE: $t = 1.0;
            const HALF: $t = 0.5;
            const EPS: $t = hyperfun::library::EPS as $t;

            impl_float!(@unary $t, abs sqrt exp ln log10 sin cos tan asin acos atan sinh cosh tanh floor ceil trunc);
            impl_float!(@binary $t, min max atan2 powf);

            #[inline(always)]
            fn is_nan(self) -> bool {
                $t::is_nan(self)
            }
        }
    };
    (@unary $t:ident, $($name:ident)*) => {
        $(
            #[inline(always)]
            fn $name(self) -> $t {
                $t::$name(self)
            }
        )*
    };
    (@binary $t:ident, $($name:ident)*) => {
        $(
            #[inline(always)]
            fn $name(self, other: $t) -> $t {
                $t::$name(self, other)
            }
        )*
    };
}

impl_float!(f32);
impl_float!(f64);

/// HyperFun truth: a magnitude of at least EPS (NaN is false).
#[inline(always)]
pub fn truth<F: Float>(v: F) -> bool {
    v.abs() >= F::EPS
}

/// 1 for true, 0 for false.
#[inline(always)]
pub fn bool_value<F: Float>(b: bool) -> F {
    if b {
        F::ONE
    } else {
        F::ZERO
    }
}

/// `HF_round`: half up, as [`hyperfun::library::hf_round`] computes it.
#[inline(always)]
pub fn hf_round<F: Float>(v: F) -> F {
    let c = v.ceil();
    if c - v > F::HALF {
        c - F::ONE
    } else {
        c
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_hyperfun_helpers_match_the_library() {
        for v in [-2.5, -2.4999, -0.5, -0.0, 0.0, 0.4999999, 0.5, 1.5, 2.5, 1e-6, 9.9e-7, -1e-6, f64::NAN, f64::INFINITY] {
            assert_eq!(hf_round(v).to_bits(), hyperfun::library::hf_round(v).to_bits(), "{v}");
            assert_eq!(truth(v), hyperfun::library::truth(v), "{v}");
            assert_eq!(bool_value::<f64>(truth(v)), hyperfun::library::bool_value(truth(v)));
        }
        assert_eq!(<f32 as Float>::EPS, 1e-6f32);
    }
}
