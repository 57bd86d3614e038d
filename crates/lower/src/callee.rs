//! HyperFun's library functions as the IR's callees: a [`LibraryCallee`] per function runs
//! its reference implementation and, for the convolution surfaces, bounds its value over
//! boxes (`call_bounds`).

use std::sync::OnceLock;

use hyperfun::library::{self, Arg, Function};

use frep::callee::{ArgLayout, Callee};
use frep::interval::Interval;

use crate::call_bounds;

/// A library function as a callee.
#[derive(Debug)]
pub struct LibraryCallee(&'static Function);

/// The callee of `function`: one per library function, so the same function is the same callee.
pub fn library_callee(function: &'static Function) -> &'static LibraryCallee {
    static CALLEES: OnceLock<Vec<LibraryCallee>> = OnceLock::new();
    let callees = CALLEES.get_or_init(|| library::functions().map(LibraryCallee).collect());
    callees.iter().find(|c| c.0.name == function.name).expect("every function is in the library")
}

impl Callee for LibraryCallee {
    fn name(&self) -> &str {
        self.0.name
    }

    fn writes(&self, arg: usize) -> bool {
        self.0.params.get(arg).is_some_and(|p| p.writes())
    }

    fn eval(&self, layout: &[ArgLayout], input: &dyn Fn(usize) -> f64) -> Option<Vec<f64>> {
        let mut next = 0;
        let mut take = || {
            let v = input(next);
            next += 1;
            v
        };
        let mut args: Vec<Arg> = layout
            .iter()
            .map(|l| match l {
                ArgLayout::Real => Arg::Real(take()),
                ArgLayout::Array(n) => Arg::Array((0..*n).map(|_| take()).collect()),
                ArgLayout::Str(s) => Arg::Str(s.clone()),
            })
            .collect();
        library::eval_outputs(self.0, &mut args).ok()
    }

    fn bound(&self, layout: &[ArgLayout], input: &dyn Fn(usize) -> Interval) -> Option<Interval> {
        call_bounds::bound(self.0.name, layout, input)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use frep::float::{bool_value, hf_round, truth, Float, EPS};

    #[test]
    fn the_kernel_means_what_hyperfun_means() {
        assert_eq!(EPS, library::EPS);
        assert_eq!(<f32 as Float>::EPS, 1e-6f32);
        for v in
            [-2.5, -2.4999, -0.5, -0.0, 0.0, 0.4999999, 0.5, 1.5, 2.5, 1e-6, 9.9e-7, -1e-6, f64::NAN, f64::INFINITY]
        {
            assert_eq!(hf_round(v).to_bits(), library::hf_round(v).to_bits(), "{v}");
            assert_eq!(truth(v), library::truth(v), "{v}");
            assert_eq!(bool_value::<f64>(truth(v)), library::bool_value(truth(v)));
        }
    }

    #[test]
    fn each_function_is_one_callee() {
        let sphere = library::lookup("hfSphere").unwrap();
        assert!(std::ptr::eq(library_callee(sphere), library_callee(library::lookup("HFSPHERE").unwrap())));
        assert_eq!(library_callee(sphere).name(), "hfSphere");
        let shift = library_callee(library::lookup("hfShift3D").unwrap());
        assert!(shift.writes(0) && !shift.writes(1) && !shift.writes(9));
    }
}
