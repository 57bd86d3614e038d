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

#[cfg(test)]
mod tests {
    use super::super::{call_reals, FaultKind};

    fn ok(name: &str, args: &[f64]) -> f64 {
        call_reals(name, args).unwrap_or_else(|e| panic!("{name}{args:?}: {e}"))
    }

    #[test]
    fn blends_add_a_sum_form_displacement() {
        // f1 = 3, f2 = 4: the R-union is 3 + 4 + 5, the R-intersection 3 + 4 − 5; the
        // displacement is 1 / (1 + (3/1)² + (4/2)²) = 1/14 (the product form would give 1/37).
        assert_eq!(ok("hfBlendUni", &[3.0, 4.0, 1.0, 1.0, 2.0]), 12.0 + 1.0 / 14.0);
        assert_eq!(ok("hfBlendInt", &[3.0, 4.0, 1.0, 1.0, 2.0]), 2.0 + 1.0 / 14.0);
        // On both surfaces the displacement is a0 itself; a negative a0 removes material.
        assert_eq!(ok("hfBlendUni", &[0.0, 0.0, 0.5, 1.0, 1.0]), 0.5);
        assert_eq!(ok("hfBlendInt", &[0.0, 0.0, -0.5, 1.0, 1.0]), -0.5);
        // Far from the surfaces the blend is the plain R-function.
        let far = ok("hfBlendUni", &[-1e6, 2e6, 1.0, 1.0, 1.0]);
        assert!((far - (1e6 + 5e12_f64.sqrt())).abs() < 1e-6, "{far}");
    }

    #[test]
    fn a_zero_blend_width_is_a_fault() {
        for name in ["hfBlendUni", "hfBlendInt"] {
            for (args, arg) in
                [([1.0, 2.0, 1.0, 0.0, 1.0], "a1 (argument 4)"), ([1.0, 2.0, 1.0, 1.0, -0.0], "a2 (argument 5)")]
            {
                let fault = call_reals(name, &args).expect_err(name);
                assert_eq!(fault.kind, FaultKind::Domain);
                assert!(fault.detail.starts_with(name) && fault.detail.contains(arg), "{fault}");
            }
        }
    }
}
