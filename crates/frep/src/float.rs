//! The float types the IR's operations are computed in: f64 for their meaning
//! ([`crate::ir::Context::eval`], point evaluation) and f32 for batch evaluation. [`Float`] is
//! what `UnaryOp::apply` and `BinaryOp::apply` need of a float, so each operation's meaning is
//! written once, generically, and means the same thing in both precisions.

use std::ops::{Add, Div, Mul, Neg, Rem, Sub};

/// The IR's tolerance: a value of smaller magnitude is false, and `a == b` holds where
/// `|a - b|` is smaller (HyperFun's, which the `lower` crate's tests check).
pub const EPS: f64 = 1e-6;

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
    /// [`EPS`], rounded to this type.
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
            const EPS: $t = EPS as $t;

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

/// The IR's truth: a magnitude of at least EPS (NaN is false).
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

/// `HF_round`: half up (the ceiling, less 1 where that is more than half above).
#[inline(always)]
pub fn hf_round<F: Float>(v: F) -> F {
    let c = v.ceil();
    if c - v > F::HALF {
        c - F::ONE
    } else {
        c
    }
}
