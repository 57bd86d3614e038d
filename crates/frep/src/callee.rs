//! The library calls the IR does not expand, as opaque [`Callee`]s: the kernel knows a called
//! function only by what this trait says (its name, the arguments it writes, its reference
//! evaluation and, optionally, interval bounds of its value); a language's lowering implements
//! it for its library.

use std::fmt;

use crate::interval::Interval;

/// The shape of one argument of a call.
#[derive(Clone, Debug, PartialEq)]
pub enum ArgLayout {
    Real,
    Array(usize),
    Str(String),
}

impl ArgLayout {
    /// How many inputs the argument takes: a real one, an array its items, a string none.
    pub fn inputs(&self) -> usize {
        match self {
            ArgLayout::Real => 1,
            ArgLayout::Array(n) => *n,
            ArgLayout::Str(_) => 0,
        }
    }
}

/// A function the IR calls without knowing what it computes. A call's inputs are the reals and
/// array items of its arguments, in argument order; its outputs are its value, then the items
/// of the arrays it writes, in argument order.
pub trait Callee: Send + Sync {
    /// The function's name. Callees of one name are one function: identical calls of it are
    /// shared, and code generators call it by this name.
    fn name(&self) -> &str;

    /// Whether argument `arg` is an array the function writes (its items are outputs).
    fn writes(&self, arg: usize) -> bool;

    /// Runs the reference implementation on arguments shaped `layout` whose inputs are
    /// `input(0..)`: every output, or `None` where the function faults.
    fn eval(&self, layout: &[ArgLayout], input: &dyn Fn(usize) -> f64) -> Option<Vec<f64>>;

    /// Bounds of the call's value where its inputs lie in the intervals `input(0..)`, or
    /// `None` where the function has none (the value is then unknown).
    fn bound(&self, _layout: &[ArgLayout], _input: &dyn Fn(usize) -> Interval) -> Option<Interval> {
        None
    }
}

impl fmt::Debug for dyn Callee {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// Small callees for the kernel's own tests, shaped like HyperFun's library functions of the
/// same names (the lowering's tests run the real ones).
#[cfg(test)]
pub(crate) mod testing {
    use super::*;

    pub(crate) enum TestCallee {
        /// `hfSphere(x[3], centre[3], r)`: `r² - |x - centre|²`.
        Sphere,
        /// `hfShift3D(x[3], dx, dy, dz)`: moves `x` by `-d` (its value is 1).
        Shift,
        /// `hfConeZ(x[3], centre[3], r)`: `(z - cz)² - ((x - cx)/r)² - ((y - cy)/r)²`, a fault
        /// where `r` is 0.
        Cone,
        /// `hfTorusZ(x[3], centre[3], R, r)`: `r² - |x - centre|² - R² + 2R√((x - cx)² + (y - cy)²)`.
        Torus,
    }

    pub(crate) use TestCallee::*;

    impl Callee for TestCallee {
        fn name(&self) -> &str {
            match self {
                Sphere => "hfSphere",
                Shift => "hfShift3D",
                Cone => "hfConeZ",
                Torus => "hfTorusZ",
            }
        }

        fn writes(&self, arg: usize) -> bool {
            matches!(self, Shift) && arg == 0
        }

        fn eval(&self, layout: &[ArgLayout], input: &dyn Fn(usize) -> f64) -> Option<Vec<f64>> {
            let v: Vec<f64> = (0..layout.iter().map(ArgLayout::inputs).sum()).map(input).collect();
            let d = |i: usize| v[i] - v[i + 3];
            Some(match self {
                Sphere => vec![v[6] * v[6] - d(0) * d(0) - d(1) * d(1) - d(2) * d(2)],
                Shift => vec![1.0, v[0] - v[3], v[1] - v[4], v[2] - v[5]],
                Cone if v[6] == 0.0 => return None,
                Cone => {
                    let (u, w) = (d(0) / v[6], d(1) / v[6]);
                    vec![d(2) * d(2) - u * u - w * w]
                }
                Torus => {
                    let (big, small) = (v[6], v[7]);
                    let squares = [d(0) * d(0), d(1) * d(1), d(2) * d(2)];
                    vec![
                        small * small - squares[0] - squares[1] - squares[2] - big * big
                            + 2.0 * big * (squares[0] + squares[1]).sqrt(),
                    ]
                }
            })
        }
    }
}
