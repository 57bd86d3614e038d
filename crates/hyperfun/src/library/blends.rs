//! The blending set operations of LANGUAGE.md §7.2: the R-union and R-intersection plus a
//! displacement `a0 / (1 + (f1/a1)² + (f2/a2)²)` that adds material near both surfaces (or
//! removes it, for a negative a0). The displacement is the sum form the original's code
//! computes, not the product its header comments describe.

use super::maths::{r_intersection, r_union};
use super::{any_sizes, Args, Eval, Fault, Function, Param};

/// `combine(f1, f2)` plus the displacement. The original divides by a1 and a2 unchecked (its
/// check of them is not registered); a zero one is a fault here.
fn blend(args: &mut Args, name: &str, combine: fn(f64, f64) -> f64) -> Eval {
    let (f1, f2, a0, a1, a2) = (args.real(0), args.real(1), args.real(2), args.real(3), args.real(4));
    for (v, what) in [(a1, "a1 (argument 4)"), (a2, "a2 (argument 5)")] {
        if v == 0.0 {
            return Err(Fault::domain(name, format_args!("the blend parameter {what} is 0")));
        }
    }
    let (u, v) = (f1 / a1, f2 / a2);
    Ok(combine(f1, f2) + a0 / (1.0 + u * u + v * v))
}

const REALS: &[Param] = &[Param::Real; 5];

pub(super) const FUNCTIONS: &[Function] = &[
    Function { name: "hfBlendUni", params: REALS, check_sizes: any_sizes, eval: |a| blend(a, "hfBlendUni", r_union) },
    Function {
        name: "hfBlendInt",
        params: REALS,
        check_sizes: any_sizes,
        eval: |a| blend(a, "hfBlendInt", r_intersection),
    },
];
