//! Interval arithmetic: the [`Interval`] type, conservative bounds of every IR operation over
//! intervals, the [`Choice`] a `min`, `max` or `select` is known to make over them, and the
//! lane form that bounds [`LANES`] boxes at once in vector registers. The interval evaluator
//! ([`crate::eval::interval`]) runs tapes with it.
//!
//! Bounds are f32 and sound both for the f64 meaning of the IR (`UnaryOp::apply`,
//! `BinaryOp::apply`) and for the f32 batch evaluator, which computes the same operations in
//! f32: the IEEE operations (`+ - * / sqrt`) are computed in f32 with round-to-nearest, which is
//! monotonic, and then stepped one f32 outward, which also covers the exact and the f64 results;
//! library functions (`sin`, `exp`, `pow`, ...) are bounded in f64 from the f32 ends, rounded
//! outward and widened by two more f32 steps, for f32 implementations within an ulp or two.
//! The R-functions (HyperFun's `|`, `&`, `\`) are monotone, so they are bounded by their
//! values at two corners, widened by a rounding analysis (see `Interval::r_union`).
//! Constants and parameters are bounded by both their f64 value and its f32 rounding.
//!
//! NaN is tracked by a flag: [`Interval::maybe_nan`] says the value may be NaN, and
//! `[lo, hi]` bounds the values that are not. A library call's outputs are unknown
//! ([`Interval::UNKNOWN`]).

use std::f64::consts::{FRAC_PI_2, PI};

use crate::float::{hf_round, EPS};
use crate::ir::{BinaryOp, UnaryOp};

/// The values an expression may take over a box: every value that is not NaN lies in
/// `[lo, hi]` (`lo <= hi`, neither NaN, infinities allowed), and NaN is possible only where
/// `maybe_nan`. Where the value can only be NaN, the range means nothing.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Interval {
    pub lo: f32,
    pub hi: f32,
    pub maybe_nan: bool,
}

/// Which operand a `min`, `max` or `select` takes everywhere in a box: `Left` is the first
/// operand of `min`/`max` and the "true" operand of `select`, `Right` the other one.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Choice {
    Both,
    Left,
    Right,
}

/// The truth value of a condition over a box.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Truth {
    True,
    False,
    Unknown,
}

/// One f32 step toward -inf, except at zero: a sum, difference or square root that rounds to
/// zero is exactly zero, so zero needs no widening (which keeps `sqrt(x*x + y*y)` NaN-free).
/// Branch-free: it runs for every bound of every sum.
#[inline(always)]
fn down(x: f32) -> f32 {
    let bits = x.to_bits() as i32;
    // A positive value's bits step down, a negative one's up (away from zero).
    let stepped = f32::from_bits(bits.wrapping_sub(1).wrapping_sub((bits >> 31) << 1) as u32);
    if x == 0.0 || x == f32::NEG_INFINITY {
        x
    } else {
        stepped
    }
}

/// One f32 step toward +inf, except at zero (see [`down`]).
#[inline(always)]
fn up(x: f32) -> f32 {
    let bits = x.to_bits() as i32;
    let stepped = f32::from_bits(bits.wrapping_add(1).wrapping_add((bits >> 31) << 1) as u32);
    if x == 0.0 || x == f32::INFINITY {
        x
    } else {
        stepped
    }
}

/// The largest f32 at or below `v` (NaN stays NaN).
#[inline(always)]
fn f32_below(v: f64) -> f32 {
    let f = v as f32;
    if f as f64 > v {
        f.next_down()
    } else {
        f
    }
}

/// The smallest f32 at or above `v`.
#[inline(always)]
fn f32_above(v: f64) -> f32 {
    let f = v as f32;
    if (f as f64) < v {
        f.next_up()
    } else {
        f
    }
}

/// The R-union of two f32 values, in f64.
#[inline(always)]
fn r_union_exact(x: f32, y: f32) -> f64 {
    let (x, y) = (x as f64, y as f64);
    x + y + (x * x + y * y).sqrt()
}

/// [`Interval::r_union`]'s bounds where neither operand reaches [`R_OVERFLOW`] in magnitude:
/// the corners, widened for rounding.
#[inline(always)]
fn r_union_bounds(a: Interval, b: Interval) -> (f32, f32) {
    let widen = R_ROUNDING * (a.magnitude() + b.magnitude()) + R_UNDERFLOW;
    (f32_below(r_union_exact(a.lo, b.lo) - widen), f32_above(r_union_exact(a.hi, b.hi) + widen))
}

/// The bounds of the squares of `[lo, hi]`: never negative, and stepped up from zero where a
/// tiny square may have underflowed.
#[inline(always)]
fn square_bounds(lo: f32, hi: f32) -> (f32, f32) {
    let (small, large) = if lo >= 0.0 {
        (lo, hi)
    } else if hi <= 0.0 {
        (-hi, -lo)
    } else {
        (0.0, greater(-lo, hi))
    };
    let top = large * large;
    (down(small * small), if top == 0.0 { f32::from_bits(1) } else { up(top) })
}

/// The smaller of two numbers that are not NaN (one instruction, unlike `f32::min`).
#[inline(always)]
fn lesser(a: f32, b: f32) -> f32 {
    if a < b {
        a
    } else {
        b
    }
}

#[inline(always)]
fn greater(a: f32, b: f32) -> f32 {
    if a > b {
        a
    } else {
        b
    }
}

/// The choice a comparison of operands made, from "the left is taken" and "the right is".
#[inline(always)]
fn choice_of(left: bool, right: bool) -> Choice {
    match (left, right) {
        (true, _) => Choice::Left,
        (false, true) => Choice::Right,
        (false, false) => Choice::Both,
    }
}

fn contains_zero(lo: f32, hi: f32) -> bool {
    lo <= 0.0 && hi >= 0.0
}

fn min4(a: f32, b: f32, c: f32, d: f32) -> f32 {
    a.min(b).min(c.min(d))
}

fn max4(a: f32, b: f32, c: f32, d: f32) -> f32 {
    a.max(b).max(c.max(d))
}

impl Interval {
    /// Any value, NaN included.
    pub const UNKNOWN: Interval = Interval { lo: f32::NEG_INFINITY, hi: f32::INFINITY, maybe_nan: true };

    /// The values between `a` and `b` (in either order); a NaN end makes the interval unknown.
    pub fn new(a: f32, b: f32) -> Interval {
        if a.is_nan() || b.is_nan() {
            return Interval::UNKNOWN;
        }
        Interval { lo: a.min(b), hi: a.max(b), maybe_nan: false }
    }

    /// The value `v` as the f64 meaning and the f32 evaluator see it: the f32 values either
    /// side of `v` (one value where `v` is an f32).
    pub fn point(v: f64) -> Interval {
        if v.is_nan() {
            return Interval::UNKNOWN;
        }
        let f = v as f32;
        let (lo, hi) = match (f as f64).partial_cmp(&v) {
            Some(std::cmp::Ordering::Greater) => (f.next_down(), f),
            Some(std::cmp::Ordering::Less) => (f, f.next_up()),
            _ => (f, f),
        };
        Interval { lo, hi, maybe_nan: false }
    }

    /// Whether `v` is one of the values the interval allows.
    pub fn contains(&self, v: f64) -> bool {
        if v.is_nan() {
            self.maybe_nan
        } else {
            self.lo as f64 <= v && v <= self.hi as f64
        }
    }

    /// The bounds `lo..hi` and NaN flag, where a NaN bound (say from `inf - inf`) is replaced
    /// by the infinity on its side and makes NaN possible.
    #[inline(always)]
    fn checked(lo: f32, hi: f32, maybe_nan: bool) -> Interval {
        let nan = maybe_nan || lo.is_nan() || hi.is_nan();
        let lo = if lo.is_nan() { f32::NEG_INFINITY } else { lo };
        let hi = if hi.is_nan() { f32::INFINITY } else { hi };
        Interval { lo, hi, maybe_nan: nan }
    }

    /// Bounds computed in f64 from the f32 ends by a library function, rounded outward to f32
    /// and widened by two f32 steps for the error of an f32 implementation (in either order:
    /// a library function need not be exactly monotonic between close ends).
    fn from_f64(lo: f64, hi: f64, maybe_nan: bool) -> Interval {
        let (lo, hi) = if lo > hi { (hi, lo) } else { (lo, hi) };
        Interval::checked(f32_below(lo).next_down().next_down(), f32_above(hi).next_up().next_up(), maybe_nan)
    }

    /// The same values limited to `[min, max]`, a range the function never leaves.
    fn clamped(self, min: f32, max: f32) -> Interval {
        Interval { lo: self.lo.clamp(min, max), hi: self.hi.clamp(min, max), maybe_nan: self.maybe_nan }
    }

    /// A monotonically increasing library function of the ends.
    fn increasing(self, f: impl Fn(f64) -> f64) -> Interval {
        let (a, b) = (f(self.lo as f64), f(self.hi as f64));
        Interval::from_f64(a, b, self.maybe_nan || a.is_nan() || b.is_nan())
    }

    fn decreasing(self, f: impl Fn(f64) -> f64) -> Interval {
        let (a, b) = (f(self.hi as f64), f(self.lo as f64));
        Interval::from_f64(a, b, self.maybe_nan || a.is_nan() || b.is_nan())
    }

    /// The part of the interval inside `[min, max]` (a function's domain), and whether some of
    /// it lies outside (where the function gives NaN).
    #[inline(always)]
    fn domain(self, min: f32, max: f32) -> (Interval, bool) {
        let outside = self.lo < min || self.hi > max;
        (Interval { lo: self.lo.clamp(min, max), hi: self.hi.clamp(min, max), maybe_nan: self.maybe_nan }, outside)
    }

    fn has_infinite_end(self) -> bool {
        self.lo == f32::NEG_INFINITY || self.hi == f32::INFINITY
    }

    pub(crate) fn constant(v: f32) -> Interval {
        Interval { lo: v, hi: v, maybe_nan: false }
    }

    fn truth(self) -> Truth {
        let eps = Interval::point(EPS);
        let magnitude = self.abs();
        if !self.maybe_nan && magnitude.lo >= eps.hi {
            Truth::True
        } else if magnitude.hi < eps.lo {
            // NaN is false too.
            Truth::False
        } else {
            Truth::Unknown
        }
    }

    fn from_truth(t: Truth) -> Interval {
        match t {
            Truth::True => Interval::constant(1.0),
            Truth::False => Interval::constant(0.0),
            Truth::Unknown => Interval { lo: 0.0, hi: 1.0, maybe_nan: false },
        }
    }

    /// The interval of `op` applied to every value of `self`.
    pub fn unary(self, op: UnaryOp) -> Interval {
        let nan = self.maybe_nan;
        match op {
            UnaryOp::Neg => self.neg(),
            UnaryOp::Abs => self.abs(),
            UnaryOp::Square => self.square(),
            UnaryOp::Sqrt => self.sqrt(),
            UnaryOp::Exp => self.increasing(f64::exp).clamped(0.0, f32::INFINITY),
            UnaryOp::Ln | UnaryOp::Log10 => {
                let (d, outside) = self.domain(0.0, f32::INFINITY);
                let f = if op == UnaryOp::Ln { f64::ln } else { f64::log10 };
                let r = d.increasing(f);
                Interval { maybe_nan: r.maybe_nan || outside, ..r }
            }
            UnaryOp::Sin => self.periodic(f64::sin, -FRAC_PI_2),
            UnaryOp::Cos => self.periodic(f64::cos, PI),
            UnaryOp::Tan => self.tan(),
            UnaryOp::Asin | UnaryOp::Acos => {
                let (d, outside) = self.domain(-1.0, 1.0);
                let r = if op == UnaryOp::Asin { d.increasing(f64::asin) } else { d.decreasing(f64::acos) };
                Interval { maybe_nan: r.maybe_nan || outside, ..r }
            }
            UnaryOp::Atan => {
                let half_pi = Interval::point(FRAC_PI_2).hi;
                self.increasing(f64::atan).clamped(-half_pi, half_pi)
            }
            UnaryOp::Sinh => self.increasing(f64::sinh),
            UnaryOp::Cosh => {
                let a = self.abs();
                a.increasing(f64::cosh).clamped(1.0, f32::INFINITY)
            }
            UnaryOp::Tanh => self.increasing(f64::tanh).clamped(-1.0, 1.0),
            // Exact in f32 and f64, and monotonic.
            UnaryOp::Floor => Interval { lo: self.lo.floor(), hi: self.hi.floor(), maybe_nan: nan },
            UnaryOp::Ceil => Interval { lo: self.lo.ceil(), hi: self.hi.ceil(), maybe_nan: nan },
            UnaryOp::Trunc => Interval { lo: self.lo.trunc(), hi: self.hi.trunc(), maybe_nan: nan },
            UnaryOp::Round => {
                // f32 `hf_round` compares a rounded `ceil(v) - v` with 0.5, so near a half it
                // may round the other way: bound it by the f64 rounding of values an f32
                // rounding error of |v| + 1 further out.
                let margin = |v: f32| (v.abs() as f64 + 1.0) * f32::EPSILON as f64;
                let lo = hf_round(self.lo as f64 - margin(self.lo));
                let hi = hf_round(self.hi as f64 + margin(self.hi));
                Interval::from_f64(lo, hi, nan)
            }
            UnaryOp::Not => Interval::from_truth(match self.truth() {
                Truth::True => Truth::False,
                Truth::False => Truth::True,
                Truth::Unknown => Truth::Unknown,
            }),
            UnaryOp::IsNan => Interval::from_truth(if nan { Truth::Unknown } else { Truth::False }),
        }
    }

    #[inline(always)]
    fn abs(self) -> Interval {
        let nan = self.maybe_nan;
        if self.lo >= 0.0 {
            self
        } else if self.hi <= 0.0 {
            Interval { lo: -self.hi, hi: -self.lo, maybe_nan: nan }
        } else {
            Interval { lo: 0.0, hi: self.hi.max(-self.lo), maybe_nan: nan }
        }
    }

    #[inline(always)]
    fn square(self) -> Interval {
        let (lo, hi) = square_bounds(self.lo, self.hi);
        Interval { lo, hi, maybe_nan: self.maybe_nan }
    }

    /// `sin` or `cos` (`f`), whose minima are at `min_at + 2k pi`, maxima half a turn later.
    fn periodic(self, f: fn(f64) -> f64, min_at: f64) -> Interval {
        if self.has_infinite_end() {
            return Interval { lo: -1.0, hi: 1.0, maybe_nan: true };
        }
        let (lo, hi) = (self.lo as f64, self.hi as f64);
        // Whether some `at + 2k pi` lies in [lo, hi].
        let reaches = |at: f64| ((hi - at) / (2.0 * PI)).floor() >= ((lo - at) / (2.0 * PI)).ceil();
        let (a, b) = (f(lo), f(hi));
        let min = if reaches(min_at) { -1.0 } else { a.min(b) };
        let max = if reaches(min_at + PI) { 1.0 } else { a.max(b) };
        Interval::from_f64(min, max, self.maybe_nan).clamped(-1.0, 1.0)
    }

    fn tan(self) -> Interval {
        if self.has_infinite_end() {
            return Interval::UNKNOWN;
        }
        // Between two poles (pi/2 + k pi), tan increases.
        let pole_index = |v: f32| ((v as f64 - FRAC_PI_2) / PI).floor();
        if pole_index(self.lo) != pole_index(self.hi) {
            return Interval { maybe_nan: self.maybe_nan, ..Interval::UNKNOWN };
        }
        self.increasing(f64::tan)
    }

    /// The interval of `op` applied to every pair of values of `self` and `other`.
    pub fn binary(self, op: BinaryOp, other: Interval) -> Interval {
        let (a, b) = (self, other);
        let nan = a.maybe_nan || b.maybe_nan;
        match op {
            BinaryOp::Add => a.add(b),
            BinaryOp::Sub => a.sub(b),
            BinaryOp::Mul => a.mul(b),
            BinaryOp::Div => a.div(b),
            BinaryOp::Min => a.min(b).0,
            BinaryOp::Max => a.max(b).0,
            BinaryOp::Atan2 => a.atan2(b),
            BinaryOp::Pow => a.pow(b),
            BinaryOp::Mod => a.fmod(b),
            BinaryOp::Lt => Interval::from_truth(if !nan && a.hi < b.lo {
                Truth::True
            } else if a.lo >= b.hi {
                Truth::False
            } else {
                Truth::Unknown
            }),
            BinaryOp::Le => Interval::from_truth(if !nan && a.hi <= b.lo {
                Truth::True
            } else if a.lo > b.hi {
                Truth::False
            } else {
                Truth::Unknown
            }),
            BinaryOp::Eq => {
                // |a - b| < EPS, with the difference rounded as either evaluator rounds it.
                let d = a.binary(BinaryOp::Sub, b).abs();
                let eps = Interval::point(EPS);
                Interval::from_truth(if !d.maybe_nan && d.hi < eps.lo {
                    Truth::True
                } else if d.lo >= eps.hi {
                    Truth::False
                } else {
                    Truth::Unknown
                })
            }
            BinaryOp::And => Interval::from_truth(match (a.truth(), b.truth()) {
                (Truth::False, _) | (_, Truth::False) => Truth::False,
                (Truth::True, Truth::True) => Truth::True,
                _ => Truth::Unknown,
            }),
            BinaryOp::Or => Interval::from_truth(match (a.truth(), b.truth()) {
                (Truth::True, _) | (_, Truth::True) => Truth::True,
                (Truth::False, Truth::False) => Truth::False,
                _ => Truth::Unknown,
            }),
            BinaryOp::RUnion => a.r_union(b),
            // a + b - r(a, b) = -((-a) + (-b) + r(-a, -b)), with the same roundings.
            BinaryOp::RIntersection => a.neg().r_union(b.neg()).neg(),
        }
    }

    /// The R-union `a + b + sqrt(a² + b²)`. Its slopes 1 + a/r and 1 + b/r lie in [0, 2], so
    /// it is non-decreasing in each operand and its exact range over the box is
    /// `[u(a.lo, b.lo), u(a.hi, b.hi)]` (this is what makes HyperFun's set operations prune:
    /// bounded term by term, `a + b` and the root would cancel nothing).
    ///
    /// Rounding: while no f32 square overflows, a value computed in f32 (or f64) is within
    /// 6.2 u (|a| + |b|) of the exact one (u = 2^-24; two roundings of the sum, two of the
    /// root's argument, halved by the root, one of the root and one of the result), plus
    /// 2^-74 for squares that underflow; the corners are computed in f64 and widened by
    /// [`R_ROUNDING`] times the operands' largest magnitudes plus [`R_UNDERFLOW`]. Where
    /// magnitudes reach [`R_OVERFLOW`], f32 squares may overflow and the value be +inf; it is
    /// NaN where an operand is -inf or the sum `a + b` overflows to it (-inf + inf).
    fn r_union(self, b: Interval) -> Interval {
        let a = self;
        let lowest_sum = a.lo + b.lo;
        let nan = a.maybe_nan || b.maybe_nan || lowest_sum.is_nan() || lowest_sum == f32::NEG_INFINITY;
        let (ma, mb) = (a.magnitude(), b.magnitude());
        if ma.max(mb) < R_OVERFLOW as f64 {
            let (lo, hi) = r_union_bounds(a, b);
            return Interval { lo, hi, maybe_nan: nan };
        }
        let widen = R_ROUNDING * (ma + mb) + R_UNDERFLOW;
        let lo = if widen.is_finite() { r_union_exact(a.lo, b.lo) - widen } else { f64::NEG_INFINITY };
        Interval { lo: f32_below(lo), hi: f32::INFINITY, maybe_nan: nan }
    }

    /// The largest magnitude of the values, in f64.
    #[inline(always)]
    fn magnitude(self) -> f64 {
        self.lo.abs().max(self.hi.abs()) as f64
    }

    #[inline(always)]
    fn add(self, b: Interval) -> Interval {
        let a = self;
        let (lo, hi) = (a.lo + b.lo, a.hi + b.hi);
        let nan = a.maybe_nan | b.maybe_nan;
        // inf - inf needs an infinite bound on each side, which leaves a bound infinite.
        if lo.is_finite() & hi.is_finite() {
            return Interval { lo: down(lo), hi: up(hi), maybe_nan: nan };
        }
        let inf_minus_inf = (a.hi == f32::INFINITY && b.lo == f32::NEG_INFINITY)
            || (a.lo == f32::NEG_INFINITY && b.hi == f32::INFINITY);
        Interval::checked(down(lo), up(hi), nan || inf_minus_inf)
    }

    #[inline(always)]
    fn sub(self, b: Interval) -> Interval {
        let a = self;
        let (lo, hi) = (a.lo - b.hi, a.hi - b.lo);
        let nan = a.maybe_nan | b.maybe_nan;
        if lo.is_finite() & hi.is_finite() {
            return Interval { lo: down(lo), hi: up(hi), maybe_nan: nan };
        }
        let inf_minus_inf = (a.hi == f32::INFINITY && b.hi == f32::INFINITY)
            || (a.lo == f32::NEG_INFINITY && b.lo == f32::NEG_INFINITY);
        Interval::checked(down(lo), up(hi), nan || inf_minus_inf)
    }

    #[inline(always)]
    fn neg(self) -> Interval {
        Interval { lo: -self.hi, hi: -self.lo, maybe_nan: self.maybe_nan }
    }

    #[inline(always)]
    fn sqrt(self) -> Interval {
        let (d, outside) = self.domain(0.0, f32::INFINITY);
        Interval { lo: down(d.lo.sqrt()), hi: up(d.hi.sqrt()), maybe_nan: self.maybe_nan || outside }
    }

    /// Whether the product's sign is known from the factors' signs: Some(true) for >= 0.
    fn product_sign(a: Interval, b: Interval) -> Option<bool> {
        let (a_pos, a_neg, b_pos, b_neg) = (a.lo >= 0.0, a.hi <= 0.0, b.lo >= 0.0, b.hi <= 0.0);
        if (a_pos && b_pos) || (a_neg && b_neg) {
            Some(true)
        } else if (a_pos && b_neg) || (a_neg && b_pos) {
            Some(false)
        } else {
            None
        }
    }

    /// Corner bounds of `a op b` (for `*` and `/`, monotonic in each operand on each sign),
    /// stepped outward (a product may underflow to zero), kept on the side of zero the
    /// operands' signs force.
    #[inline(always)]
    fn corners(a: Interval, b: Interval, op: fn(f32, f32) -> f32, nan: bool) -> Interval {
        let (p, q, r, s) = (op(a.lo, b.lo), op(a.lo, b.hi), op(a.hi, b.lo), op(a.hi, b.hi));
        // f32::min and max skip NaN corners (0 * inf, inf / inf); `nan` covers them.
        let mut v = Interval::checked(min4(p, q, r, s).next_down(), max4(p, q, r, s).next_up(), nan);
        match Interval::product_sign(a, b) {
            Some(true) => v.lo = v.lo.max(0.0),
            Some(false) => v.hi = v.hi.min(0.0),
            None => {}
        }
        v
    }

    #[inline(always)]
    pub(crate) fn mul(self, b: Interval) -> Interval {
        let a = self;
        let zero_times_inf =
            (contains_zero(a.lo, a.hi) && b.has_infinite_end()) || (contains_zero(b.lo, b.hi) && a.has_infinite_end());
        Interval::corners(a, b, |x, y| x * y, a.maybe_nan || b.maybe_nan || zero_times_inf)
    }

    fn div(self, b: Interval) -> Interval {
        let a = self;
        let nan = a.maybe_nan || b.maybe_nan;
        if contains_zero(b.lo, b.hi) {
            // Division by (either signed) zero: infinities of either sign, NaN for 0 / 0.
            let zero_by_zero = contains_zero(a.lo, a.hi);
            let inf_by_inf = a.has_infinite_end() && b.has_infinite_end();
            return Interval { lo: f32::NEG_INFINITY, hi: f32::INFINITY, maybe_nan: nan || zero_by_zero || inf_by_inf };
        }
        let inf_by_inf = a.has_infinite_end() && b.has_infinite_end();
        Interval::corners(a, b, |x, y| x / y, nan || inf_by_inf)
    }

    /// `min` and the operand it takes everywhere, if one. `f32::min` and `f64::min` return
    /// the other operand where one is NaN, so an operand that may be NaN is never chosen.
    #[inline(always)]
    pub fn min(self, b: Interval) -> (Interval, Choice) {
        let a = self;
        if !(a.maybe_nan | b.maybe_nan) {
            // Where one operand is taken the hull below is that operand.
            let v = Interval { lo: lesser(a.lo, b.lo), hi: lesser(a.hi, b.hi), maybe_nan: false };
            return (v, choice_of(a.hi < b.lo, b.hi < a.lo));
        }
        if !a.maybe_nan && a.hi < b.lo {
            return (a, Choice::Left);
        }
        if !b.maybe_nan && b.hi < a.lo {
            return (b, Choice::Right);
        }
        // Where one is NaN the result is the other, so its whole range is possible.
        let hi = match (a.maybe_nan, b.maybe_nan) {
            (true, false) => b.hi,
            (false, true) => a.hi,
            _ => a.hi.max(b.hi),
        };
        (Interval { lo: a.lo.min(b.lo), hi, maybe_nan: a.maybe_nan && b.maybe_nan }, Choice::Both)
    }

    #[inline(always)]
    pub fn max(self, b: Interval) -> (Interval, Choice) {
        let a = self;
        if !(a.maybe_nan | b.maybe_nan) {
            let v = Interval { lo: greater(a.lo, b.lo), hi: greater(a.hi, b.hi), maybe_nan: false };
            return (v, choice_of(a.lo > b.hi, b.lo > a.hi));
        }
        if !a.maybe_nan && a.lo > b.hi {
            return (a, Choice::Left);
        }
        if !b.maybe_nan && b.lo > a.hi {
            return (b, Choice::Right);
        }
        let lo = match (a.maybe_nan, b.maybe_nan) {
            (true, false) => b.lo,
            (false, true) => a.lo,
            _ => a.lo.min(b.lo),
        };
        (Interval { lo, hi: a.hi.max(b.hi), maybe_nan: a.maybe_nan && b.maybe_nan }, Choice::Both)
    }

    /// `select(c, a, b)`: `a` where `c` is not 0 (NaN included), else `b`.
    pub fn select(c: Interval, a: Interval, b: Interval) -> (Interval, Choice) {
        if c.lo > 0.0 || c.hi < 0.0 {
            (a, Choice::Left)
        } else if c.lo == 0.0 && c.hi == 0.0 && !c.maybe_nan {
            (b, Choice::Right)
        } else {
            let hull = Interval { lo: a.lo.min(b.lo), hi: a.hi.max(b.hi), maybe_nan: a.maybe_nan || b.maybe_nan };
            (hull, Choice::Both)
        }
    }

    /// `atan2(self, x)`: the angle of the point (x, self).
    fn atan2(self, x: Interval) -> Interval {
        let y = self;
        let nan = y.maybe_nan || x.maybe_nan;
        let pi = Interval::point(PI).hi;
        // Around the origin, or across the cut along the negative x axis (where signed zeros
        // give +-pi), every angle is possible; elsewhere the extremes are at corners.
        if contains_zero(y.lo, y.hi) && x.lo <= 0.0 {
            return Interval { lo: -pi, hi: pi, maybe_nan: nan };
        }
        let corners = [(y.lo, x.lo), (y.lo, x.hi), (y.hi, x.lo), (y.hi, x.hi)].map(|(y, x)| (y as f64).atan2(x as f64));
        let min = corners.iter().copied().fold(f64::INFINITY, f64::min);
        let max = corners.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        Interval::from_f64(min, max, nan).clamped(-pi, pi)
    }

    /// IEEE `powf`: for a base >= 0, monotonic in each operand, so the extremes are at
    /// corners; a negative base gives +-|base|^y for integer y, NaN for the others.
    fn pow(self, y: Interval) -> Interval {
        let x = self;
        let mut nan = x.maybe_nan || y.maybe_nan;
        let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
        let mut include = |a: f64, b: f64| {
            lo = lo.min(a);
            hi = hi.max(b);
        };
        if nan {
            // pow(NaN, 0) and pow(1, NaN) are 1.
            include(1.0, 1.0);
        }
        // Corner powers of the magnitudes [m0, m1].
        let magnitude_powers = |m0: f32, m1: f32| {
            let c = [(m0, y.lo), (m0, y.hi), (m1, y.lo), (m1, y.hi)].map(|(m, e)| (m as f64).powf(e as f64));
            (c.iter().copied().fold(f64::INFINITY, f64::min), c.iter().copied().fold(f64::NEG_INFINITY, f64::max))
        };
        if x.hi >= 0.0 {
            let (a, b) = magnitude_powers(x.lo.max(0.0), x.hi);
            include(a, b);
        }
        // Zero counts as negative too: pow(-0, -1) is -inf.
        if x.lo <= 0.0 {
            let (a, b) = magnitude_powers((-x.hi).max(0.0), -x.lo);
            let integer = y.lo == y.hi && y.lo.is_finite() && y.lo.fract() == 0.0;
            if integer && (y.lo as f64) % 2.0 == 0.0 {
                include(a, b);
            } else if integer {
                include(-b, -a);
            } else {
                nan = true;
                include(-b, b);
            }
        }
        Interval::from_f64(lo, hi, nan)
    }

    /// C `fmod`: the sign of the dividend, smaller in magnitude than the divisor and than
    /// the dividend; exact, so within one period of a constant divisor it is `a - k d`.
    fn fmod(self, b: Interval) -> Interval {
        let a = self;
        let nan = a.maybe_nan || b.maybe_nan || contains_zero(b.lo, b.hi) || a.has_infinite_end();
        if b.lo == b.hi && b.lo != 0.0 && b.lo.is_finite() && !a.has_infinite_end() && !contains_zero(a.lo, a.hi) {
            let (r0, r1) = (a.lo % b.lo, a.hi % b.lo);
            if r1 as f64 - r0 as f64 == a.hi as f64 - a.lo as f64 {
                return Interval { lo: r0, hi: r1, maybe_nan: nan };
            }
        }
        let m = b.lo.abs().max(b.hi.abs());
        let lo = if a.lo >= 0.0 { 0.0 } else { a.lo.max(-m) };
        let hi = if a.hi <= 0.0 { 0.0 } else { a.hi.min(m) };
        Interval { lo, hi, maybe_nan: nan }
    }
}

/// The rounding margin of [`Interval::r_union`] per unit of operand magnitude: 8 u, over the
/// 6.2 u an f32 evaluation may be off and the f64 corner's own error.
const R_ROUNDING: f64 = 4.0 * f32::EPSILON as f64;
/// What squares underflowing to zero may take from an f32 root (at most 2^-74).
const R_UNDERFLOW: f64 = 1e-21;
/// Below this magnitude neither f32 square nor their sum overflows (2 * 1.3e19² < f32::MAX).
const R_OVERFLOW: f32 = 1.3e19;

/// How many boxes [`Lanes`] bound at once: the quarters of a tile.
pub const LANES: usize = 4;

const ALL_LANES: u8 = (1 << LANES) - 1;

/// An interval per box, lane by lane, so a step runs on every box at once in vector
/// registers; bit `i` of `nan` is lane `i`'s [`Interval::maybe_nan`]. The common operations
/// have lane-wise fast paths; everything else, and the rare cases (infinities, NaN), runs
/// the [`Interval`] operation lane by lane.
#[derive(Clone, Copy, Debug, Default)]
pub(crate) struct Lanes {
    lo: [f32; LANES],
    hi: [f32; LANES],
    nan: u8,
}

fn lanewise(f: impl Fn(usize) -> f32) -> [f32; LANES] {
    std::array::from_fn(f)
}

fn all_finite(a: &[f32; LANES], b: &[f32; LANES]) -> bool {
    a.iter().zip(b).fold(true, |ok, (x, y)| ok & x.is_finite() & y.is_finite())
}

impl Lanes {
    pub(crate) fn splat(v: Interval) -> Lanes {
        Lanes { lo: [v.lo; LANES], hi: [v.hi; LANES], nan: if v.maybe_nan { ALL_LANES } else { 0 } }
    }

    pub(crate) fn lane(&self, i: usize) -> Interval {
        Interval { lo: self.lo[i], hi: self.hi[i], maybe_nan: self.nan >> i & 1 != 0 }
    }

    pub(crate) fn from_fn(f: impl Fn(usize) -> Interval) -> Lanes {
        let mut v = Lanes::default();
        for i in 0..LANES {
            let x = f(i);
            v.lo[i] = x.lo;
            v.hi[i] = x.hi;
            v.nan |= (x.maybe_nan as u8) << i;
        }
        v
    }

    pub(crate) fn map(self, f: impl Fn(Interval) -> Interval) -> Lanes {
        Lanes::from_fn(|i| f(self.lane(i)))
    }

    pub(crate) fn zip(self, b: Lanes, f: impl Fn(Interval, Interval) -> Interval) -> Lanes {
        Lanes::from_fn(|i| f(self.lane(i), b.lane(i)))
    }

    #[inline(always)]
    pub(crate) fn add(self, b: Lanes) -> Lanes {
        let (lo, hi) = (lanewise(|i| self.lo[i] + b.lo[i]), lanewise(|i| self.hi[i] + b.hi[i]));
        if !all_finite(&lo, &hi) {
            return self.zip(b, Interval::add);
        }
        Lanes { lo: lo.map(down), hi: hi.map(up), nan: self.nan | b.nan }
    }

    #[inline(always)]
    pub(crate) fn sub(self, b: Lanes) -> Lanes {
        let (lo, hi) = (lanewise(|i| self.lo[i] - b.hi[i]), lanewise(|i| self.hi[i] - b.lo[i]));
        if !all_finite(&lo, &hi) {
            return self.zip(b, Interval::sub);
        }
        Lanes { lo: lo.map(down), hi: hi.map(up), nan: self.nan | b.nan }
    }

    /// [`Interval::r_union`], lane-wise where no operand reaches [`R_OVERFLOW`] in magnitude.
    #[inline(always)]
    pub(crate) fn r_union(self, b: Lanes) -> Lanes {
        let small = (0..LANES).fold(true, |ok, i| {
            ok & (self.lo[i].abs() < R_OVERFLOW)
                & (self.hi[i].abs() < R_OVERFLOW)
                & (b.lo[i].abs() < R_OVERFLOW)
                & (b.hi[i].abs() < R_OVERFLOW)
        });
        if !small {
            return self.zip(b, Interval::r_union);
        }
        let bounds: [(f32, f32); LANES] = std::array::from_fn(|i| r_union_bounds(self.lane(i), b.lane(i)));
        Lanes { lo: bounds.map(|(lo, _)| lo), hi: bounds.map(|(_, hi)| hi), nan: self.nan | b.nan }
    }

    #[inline(always)]
    pub(crate) fn neg(self) -> Lanes {
        Lanes { lo: self.hi.map(|v| -v), hi: self.lo.map(|v| -v), nan: self.nan }
    }

    #[inline(always)]
    pub(crate) fn square(self) -> Lanes {
        let mut v = self;
        for i in 0..LANES {
            (v.lo[i], v.hi[i]) = square_bounds(self.lo[i], self.hi[i]);
        }
        v
    }

    #[inline(always)]
    pub(crate) fn sqrt(self) -> Lanes {
        if self.lo.iter().any(|&v| v < 0.0) {
            return self.map(Interval::sqrt);
        }
        Lanes { lo: self.lo.map(|v| down(v.sqrt())), hi: self.hi.map(|v| up(v.sqrt())), nan: self.nan }
    }

    /// `min` and each lane's choice.
    #[inline(always)]
    pub(crate) fn min(self, b: Lanes) -> (Lanes, [Choice; LANES]) {
        if self.nan | b.nan != 0 {
            return Lanes::choose(|i| self.lane(i).min(b.lane(i)));
        }
        // Where one operand is taken, the hull below is that operand.
        let v = Lanes {
            lo: lanewise(|i| lesser(self.lo[i], b.lo[i])),
            hi: lanewise(|i| lesser(self.hi[i], b.hi[i])),
            nan: 0,
        };
        (v, std::array::from_fn(|i| choice_of(self.hi[i] < b.lo[i], b.hi[i] < self.lo[i])))
    }

    #[inline(always)]
    pub(crate) fn max(self, b: Lanes) -> (Lanes, [Choice; LANES]) {
        if self.nan | b.nan != 0 {
            return Lanes::choose(|i| self.lane(i).max(b.lane(i)));
        }
        let v = Lanes {
            lo: lanewise(|i| greater(self.lo[i], b.lo[i])),
            hi: lanewise(|i| greater(self.hi[i], b.hi[i])),
            nan: 0,
        };
        (v, std::array::from_fn(|i| choice_of(self.lo[i] > b.hi[i], b.lo[i] > self.hi[i])))
    }

    /// A choosing operation, lane by lane.
    pub(crate) fn choose(f: impl Fn(usize) -> (Interval, Choice)) -> (Lanes, [Choice; LANES]) {
        let results: [(Interval, Choice); LANES] = std::array::from_fn(f);
        (Lanes::from_fn(|i| results[i].0), results.map(|(_, c)| c))
    }
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use crate::ir::{Context, NodeId};
    use crate::vm::{self, VmModel};

    /// A small deterministic generator (SplitMix64), so failures reproduce.
    pub(crate) struct Rng(pub u64);

    impl Rng {
        pub(crate) fn next(&mut self) -> u64 {
            self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
            let mut z = self.0;
            z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
            z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
            z ^ (z >> 31)
        }

        /// Uniform in [0, 1).
        pub(crate) fn unit(&mut self) -> f64 {
            (self.next() >> 11) as f64 / (1u64 << 53) as f64
        }

        pub(crate) fn range(&mut self, lo: f64, hi: f64) -> f64 {
            lo + (hi - lo) * self.unit()
        }

        pub(crate) fn pick<T: Copy>(&mut self, items: &[T]) -> T {
            items[(self.next() % items.len() as u64) as usize]
        }
    }

    /// A Fidget benchmark model from shared/, or `None` (with a note) where it is absent.
    pub(crate) fn load_vm(name: &str) -> Option<VmModel> {
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../../shared/models/prospero").join(name);
        match std::fs::read_to_string(&path) {
            Ok(text) => Some(vm::parse(&text).unwrap()),
            Err(_) => {
                eprintln!("skipping: {} is absent", path.display());
                None
            }
        }
    }

    /// Ends that exercise the singular places of the operations.
    const SPECIAL_ENDS: [f64; 28] = [
        // The f32 below 0.5, where f32 `hf_round` rounds up (1 - v rounds to 0.5).
        0.5 - 1.0 / (1u64 << 25) as f64,
        f64::NEG_INFINITY,
        -1e30,
        -1e6,
        -4.0,
        -3.5,
        -PI,
        -2.0,
        -1.0,
        -0.5,
        -1e-6,
        -1e-30,
        -0.0,
        0.0,
        1e-30,
        1e-6,
        0.5,
        1.0,
        FRAC_PI_2,
        2.0,
        2.5,
        PI,
        3.0,
        10.0,
        1e6,
        1e30,
        f64::INFINITY,
        1.0 - 1e-7,
    ];

    /// An interval, with ends from the special list, random or narrow around a special end.
    fn random_interval(rng: &mut Rng) -> Interval {
        let end = |rng: &mut Rng| -> f32 {
            match rng.next() % 4 {
                0 => rng.pick(&SPECIAL_ENDS) as f32,
                1 => rng.range(-5.0, 5.0) as f32,
                2 => (rng.range(-1.0, 1.0) * 10f64.powf(rng.range(-8.0, 8.0))) as f32,
                _ => (rng.pick(&SPECIAL_ENDS) + rng.range(-1e-3, 1e-3)) as f32,
            }
        };
        let mut v = Interval::new(end(rng), end(rng));
        if rng.next().is_multiple_of(6) {
            v.lo = v.hi;
        }
        v.maybe_nan = rng.next().is_multiple_of(8);
        v
    }

    /// Points of an interval: its ends, random f64 and f32 values inside, integers, halves and
    /// zeros inside, and NaN where allowed.
    fn points_in(v: Interval, rng: &mut Rng) -> Vec<f64> {
        let (lo, hi) = (v.lo as f64, v.hi as f64);
        let mut points = vec![lo, hi];
        let (a, b) = (lo.max(f32::MIN as f64), hi.min(f32::MAX as f64));
        for _ in 0..if a <= b { 6 } else { 0 } {
            let x = rng.range(a, b);
            points.push(x);
            points.push((x as f32).clamp(v.lo, v.hi) as f64);
        }
        let half = (a.ceil() + 0.5) as f32;
        for candidate in [
            0.0,
            -0.0,
            a.ceil(),
            half as f64,
            half.next_down() as f64,
            half.next_up() as f64,
            b.floor() - 0.5,
            FRAC_PI_2,
            -FRAC_PI_2,
            1.0,
            -1.0,
        ] {
            if lo <= candidate && candidate <= hi {
                points.push(candidate);
            }
        }
        if v.maybe_nan {
            points.push(f64::NAN);
        }
        points
    }

    pub(crate) fn check(v: Interval) {
        assert!(!v.lo.is_nan() && !v.hi.is_nan() && v.lo <= v.hi, "malformed {v:?}");
    }

    const UNARY: [UnaryOp; 22] = UnaryOp::ALL;

    const BINARY: [BinaryOp; 16] = BinaryOp::ALL;

    #[test]
    fn every_unary_op_bounds_its_values() {
        let mut rng = Rng(1);
        for op in UNARY {
            for _ in 0..3000 {
                let a = random_interval(&mut rng);
                let r = a.unary(op);
                check(r);
                for x in points_in(a, &mut rng) {
                    let exact = op.apply(x);
                    assert!(r.contains(exact), "{op:?} {a:?} at {x}: {exact} outside {r:?}");
                    if x.is_nan() || (x as f32 as f64) == x {
                        let single = op.apply(x as f32) as f64;
                        assert!(r.contains(single), "{op:?} {a:?} at {x} in f32: {single} outside {r:?}");
                    }
                }
            }
        }
    }

    #[test]
    fn every_binary_op_bounds_its_values() {
        let mut rng = Rng(2);
        for op in BINARY {
            for _ in 0..3000 {
                let (a, b) = (random_interval(&mut rng), random_interval(&mut rng));
                let b =
                    if rng.next().is_multiple_of(5) { Interval { lo: b.lo.round(), hi: b.lo.round(), ..b } } else { b };
                let r = a.binary(op, b);
                check(r);
                let (xs, ys) = (points_in(a, &mut rng), points_in(b, &mut rng));
                for &x in &xs {
                    for &y in &ys {
                        let exact = op.apply(x, y);
                        assert!(r.contains(exact), "{op:?} {a:?} {b:?} at {x}, {y}: {exact} outside {r:?}");
                        let (x32, y32) = (x as f32, y as f32);
                        if (x.is_nan() || x32 as f64 == x) && (y.is_nan() || y32 as f64 == y) {
                            let single = op.apply(x32, y32) as f64;
                            assert!(
                                r.contains(single),
                                "{op:?} {a:?} {b:?} at {x}, {y} in f32: {single} outside {r:?}"
                            );
                        }
                    }
                }
            }
        }
    }

    #[test]
    fn choices_pick_the_value_the_operation_takes() {
        let mut rng = Rng(3);
        for _ in 0..20000 {
            let (a, b, c) = (random_interval(&mut rng), random_interval(&mut rng), random_interval(&mut rng));
            let (xs, ys, cs) = (points_in(a, &mut rng), points_in(b, &mut rng), points_in(c, &mut rng));
            for (op, (_, choice)) in [(BinaryOp::Min, a.min(b)), (BinaryOp::Max, a.max(b))] {
                for &x in &xs {
                    for &y in &ys {
                        let v = op.apply(x, y);
                        let ok = match choice {
                            Choice::Both => true,
                            Choice::Left => v.to_bits() == x.to_bits(),
                            Choice::Right => v.to_bits() == y.to_bits(),
                        };
                        assert!(ok, "{op:?} {a:?} {b:?} chose {choice:?} at {x}, {y}");
                    }
                }
            }
            let (_, choice) = Interval::select(c, a, b);
            for &k in &cs {
                match choice {
                    Choice::Left => assert!(k != 0.0, "select {c:?} chose the true side at {k}"),
                    Choice::Right => assert!(k == 0.0, "select {c:?} chose the false side at {k}"),
                    Choice::Both => {}
                }
            }
        }
    }

    #[test]
    fn bounds_are_tight_where_they_can_be() {
        let v = Interval::new(-1.0, 2.0);
        assert_eq!(v.unary(UnaryOp::Square), Interval { lo: 0.0, hi: 4.0f32.next_up(), maybe_nan: false });
        let s = Interval::new(3.0, 4.0).binary(BinaryOp::Add, Interval::new(0.0, 1.0)).unary(UnaryOp::Sqrt);
        assert!(!s.maybe_nan && s.lo <= 3f32.sqrt() && s.hi >= 5f32.sqrt() && s.hi < 2.24);
        // A sum of squares stays a valid argument of sqrt.
        let r = v.unary(UnaryOp::Square).binary(BinaryOp::Add, v.unary(UnaryOp::Square)).unary(UnaryOp::Sqrt);
        assert!(!r.maybe_nan && r.lo == 0.0);
        assert!(Interval::new(-1.0, 0.0).unary(UnaryOp::Sqrt).maybe_nan);
        let sin = Interval::new(0.1, 0.2).unary(UnaryOp::Sin);
        assert!(sin.lo < 0.1f32.sin() && sin.lo > 0.1f32.sin() - 1e-7 && !sin.maybe_nan);
        assert_eq!(Interval::new(0.0, 7.0).unary(UnaryOp::Sin), Interval { lo: -1.0, hi: 1.0, maybe_nan: false });
        assert_eq!(Interval::new(1.0, 2.0).binary(BinaryOp::Lt, Interval::new(3.0, 4.0)), Interval::point(1.0));
        // Within one period of a constant divisor fmod is exact; across a multiple it wraps.
        let within = Interval::new(4.5, 5.5).binary(BinaryOp::Mod, Interval::point(2.0));
        assert_eq!(within, Interval::new(0.5, 1.5));
        let across = Interval::new(5.5, 6.5).binary(BinaryOp::Mod, Interval::point(2.0));
        assert_eq!(across, Interval::new(0.0, 2.0));
        assert_eq!(
            Interval::new(2.0, 3.0).binary(BinaryOp::Pow, Interval::point(2.0)).lo,
            4f32.next_down().next_down()
        );
        assert!(!Interval::new(-2.0, 3.0).binary(BinaryOp::Pow, Interval::point(2.0)).maybe_nan);
        assert!(Interval::new(-2.0, 3.0).binary(BinaryOp::Pow, Interval::point(0.5)).maybe_nan);
        assert_eq!(Interval::point(0.1), Interval { lo: 0.1f32.next_down(), hi: 0.1, maybe_nan: false });
    }

    /// The R-functions over random boxes of every scale: every value computed in f64 or f32
    /// lies inside the bounds, and the bounds are the exact values at the (lo, lo) and
    /// (hi, hi) corners within the rounding margin.
    #[test]
    fn r_functions_are_bounded_by_their_corners() {
        let mut rng = Rng(6);
        for op in [BinaryOp::RUnion, BinaryOp::RIntersection] {
            for _ in 0..20000 {
                let scale = 10f64.powf(rng.range(-6.0, 6.0));
                let mut end = || (rng.range(-1.0, 1.0) * scale) as f32;
                let (a, b) = (Interval::new(end(), end()), Interval::new(end(), end()));
                let r = a.binary(op, b);
                assert!(!r.maybe_nan, "{op:?} {a:?} {b:?}: {r:?}");
                let exact = |x: f32, y: f32| op.apply(x as f64, y as f64);
                let magnitudes = a.lo.abs().max(a.hi.abs()) as f64 + b.lo.abs().max(b.hi.abs()) as f64;
                let slack = 1e-6 * magnitudes + 1e-20;
                let (low, high) = (exact(a.lo, b.lo), exact(a.hi, b.hi));
                assert!((r.lo as f64) <= low && low - r.lo as f64 <= slack, "{op:?} {a:?} {b:?}: {r:?}, corner {low}");
                assert!(
                    (r.hi as f64) >= high && r.hi as f64 - high <= slack,
                    "{op:?} {a:?} {b:?}: {r:?}, corner {high}"
                );
                for _ in 0..20 {
                    let (x, y) = (rng.range(a.lo as f64, a.hi as f64), rng.range(b.lo as f64, b.hi as f64));
                    assert!(r.contains(op.apply(x, y)), "{op:?} {a:?} {b:?} at {x}, {y}: outside {r:?}");
                    let (x32, y32) = ((x as f32).clamp(a.lo, a.hi), (y as f32).clamp(b.lo, b.hi));
                    let single = op.apply(x32, y32) as f64;
                    assert!(r.contains(single), "{op:?} {a:?} {b:?} at {x32}, {y32} in f32: {single} outside {r:?}");
                }
            }
        }
    }

    #[test]
    fn r_functions_are_tighter_than_their_terms() {
        // Over [1, 2] x [-3, -2] the union runs from u(1, -3) = -2 + sqrt(10) to u(2, -2) =
        // sqrt(8); bounded term by term, [-2, 0] + [sqrt(5), sqrt(8)] reaches down to 0.24.
        let (a, b) = (Interval::new(1.0, 2.0), Interval::new(-3.0, -2.0));
        let u = a.binary(BinaryOp::RUnion, b);
        assert!((u.lo as f64 - (10f64.sqrt() - 2.0)).abs() < 1e-5 && (u.hi as f64 - 8f64.sqrt()).abs() < 1e-5, "{u:?}");
        let root = a.square().add(b.square()).sqrt();
        let terms = a.add(b).add(root);
        assert!(terms.lo < 0.25 && terms.lo < u.lo - 0.9, "{terms:?}");
        // The intersection of two negative ranges stays negative, its exact range.
        let i = Interval::new(-2.0, -1.0).binary(BinaryOp::RIntersection, Interval::new(-4.0, -3.0));
        assert!(
            (i.lo as f64 - (-6.0 - 20f64.sqrt())).abs() < 1e-5 && (i.hi as f64 - (-4.0 - 10f64.sqrt())).abs() < 1e-5,
            "{i:?}"
        );
        // Infinite and huge ends: sound, NaN where -inf + inf can happen.
        let huge = Interval::new(-1e30, 1e30).binary(BinaryOp::RUnion, Interval::new(0.0, 1.0));
        assert!(huge.hi == f32::INFINITY && !huge.maybe_nan, "{huge:?}");
        assert!(Interval::new(f32::NEG_INFINITY, 0.0).binary(BinaryOp::RUnion, Interval::new(0.0, 1.0)).maybe_nan);
        assert!(Interval::new(0.0, f32::INFINITY).binary(BinaryOp::RIntersection, Interval::new(0.0, 1.0)).maybe_nan);
    }

    /// A random DAG over x, y, z using every operation, with its interval and point tests.
    pub(crate) fn random_dag(rng: &mut Rng, size: usize) -> (Context, NodeId) {
        let mut ctx = Context::new();
        let mut nodes: Vec<NodeId> = (0..3).map(|i| ctx.var(i)).collect();
        for c in [0.5, -1.0, 2.0, 0.0, 1.0] {
            nodes.push(ctx.constant(c));
        }
        for _ in 0..size {
            let pick = |rng: &mut Rng, nodes: &[NodeId]| {
                // Prefer recent nodes, so the DAG is deep.
                let k = nodes.len();
                nodes[k - 1 - (rng.next() as usize % k.min(8))]
            };
            let n = match rng.next() % 4 {
                0 => {
                    let a = pick(rng, &nodes);
                    ctx.unary(rng.pick(&UNARY), a)
                }
                1 => {
                    let (a, b) = (pick(rng, &nodes), pick(rng, &nodes));
                    let op = rng.pick(&[BinaryOp::Min, BinaryOp::Max]);
                    ctx.binary(op, a, b)
                }
                2 => {
                    let (c, a, b) = (pick(rng, &nodes), pick(rng, &nodes), pick(rng, &nodes));
                    let cond = ctx.binary(rng.pick(&[BinaryOp::Lt, BinaryOp::Le, BinaryOp::Eq]), c, a);
                    ctx.select(cond, a, b)
                }
                _ => {
                    let (a, b) = (pick(rng, &nodes), pick(rng, &nodes));
                    ctx.binary(rng.pick(&BINARY), a, b)
                }
            };
            nodes.push(n);
        }
        let root = *nodes.last().unwrap();
        (ctx, root)
    }

    /// A random box: 3 coordinates around a centre in [-2, 2]^3, of widths from 1e-4 to 4.
    pub(crate) fn random_box(rng: &mut Rng, dims: usize) -> Vec<Interval> {
        let width = 10f64.powf(rng.range(-4.0, 0.6));
        (0..dims)
            .map(|_| {
                let c = rng.range(-2.0, 2.0);
                Interval::new((c - width / 2.0) as f32, (c + width / 2.0) as f32)
            })
            .collect()
    }

    /// Random points of a box, corners included.
    pub(crate) fn points_in_box(rng: &mut Rng, area: &[Interval], count: usize) -> Vec<Vec<f64>> {
        let mut points: Vec<Vec<f64>> =
            vec![area.iter().map(|v| v.lo as f64).collect(), area.iter().map(|v| v.hi as f64).collect()];
        for _ in 0..count {
            points.push(area.iter().map(|v| rng.range(v.lo as f64, v.hi as f64)).collect());
        }
        points
    }
}
