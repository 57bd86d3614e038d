//! Which implementations each of HyperFun's library functions has, asked of the code that has
//! them: the reference (`hyperfun::library`), the IR (`lower::compile`'s operations for the
//! built-in maths, `lower::expand`'s expansions for the rest, else an opaque call of the
//! reference), interval bounds (from the IR, or the closed forms of `lower::call_bounds`), and
//! the JavaScript and GLSL back ends (from the IR, or a hand-written port in [`crate::js::runtime`]
//! or `glsl/library.glsl`). docs/CODEGEN.md prints [`markdown`]; a test keeps the two equal.

use std::fmt::Write as _;

use hyperfun::library::Function;

/// How calls of a function reach the IR.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Lowering {
    /// IR operations (the built-in maths functions).
    Operations,
    /// An expansion into IR operations.
    Expansion,
    /// An opaque call of the reference implementation.
    Call,
}

/// Where interval arithmetic gets a bound of a call from.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Bounds {
    /// The IR's operations.
    Ir,
    /// A closed form over the boxes of the call's inputs.
    ClosedForm,
    /// Nowhere: the call is unknown (any value) over every box.
    Unknown,
}

/// What a back end runs a function with: the IR's operations, its own port of the reference
/// implementation (for calls the IR leaves, or an expansion declines), both, or neither.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Support {
    pub ir: bool,
    pub port: bool,
}

/// The implementations of one library function.
#[derive(Clone, Copy, Debug)]
pub struct Implementations {
    pub function: &'static Function,
    pub lowering: Lowering,
    pub bounds: Bounds,
    pub javascript: Support,
    pub glsl: Support,
}

/// The implementations of `function`.
pub fn of(function: &'static Function) -> Implementations {
    let name = function.name;
    let lowering = if lower::compile::is_operation(name) {
        Lowering::Operations
    } else if lower::expand::expands(name) {
        Lowering::Expansion
    } else {
        Lowering::Call
    };
    let ir = lowering != Lowering::Call;
    let bounds = if ir {
        Bounds::Ir
    } else if lower::call_bounds::has_bound(name) {
        Bounds::ClosedForm
    } else {
        Bounds::Unknown
    };
    Implementations {
        function,
        lowering,
        bounds,
        javascript: Support { ir, port: crate::js::runtime::has(name) },
        glsl: Support { ir, port: crate::glsl::has(name) },
    }
}

/// Every library function's implementations, in the order of LANGUAGE.md's Appendix A.
pub fn all() -> Vec<Implementations> {
    hyperfun::library::functions().map(of).collect()
}

impl Lowering {
    fn describe(self) -> &'static str {
        match self {
            Lowering::Operations => "operations",
            Lowering::Expansion => "expansion",
            Lowering::Call => "call",
        }
    }
}

impl Bounds {
    fn describe(self) -> &'static str {
        match self {
            Bounds::Ir => "IR",
            Bounds::ClosedForm => "closed form",
            Bounds::Unknown => "none",
        }
    }
}

impl Support {
    fn describe(self) -> &'static str {
        match (self.ir, self.port) {
            (true, true) => "IR and port",
            (true, false) => "IR",
            (false, true) => "port",
            (false, false) => "none",
        }
    }
}

/// The table as docs/CODEGEN.md prints it: a count of each kind, then one row per function.
pub fn markdown() -> String {
    let all = all();
    let count = |lowering: Lowering| all.iter().filter(|i| i.lowering == lowering).count();
    let closed = all.iter().filter(|i| i.bounds == Bounds::ClosedForm).count();
    let mut out = format!(
        "{} functions: {} compile to IR operations, {} are expanded into IR, {} stay calls of \
         their reference implementation ({} of those with closed-form interval bounds).\n\n",
        all.len(),
        count(Lowering::Operations),
        count(Lowering::Expansion),
        count(Lowering::Call),
        closed,
    );
    out.push_str("| Function | Reference | IR | Interval bounds | JavaScript | GLSL |\n");
    out.push_str("|---|---|---|---|---|---|\n");
    for i in &all {
        let _ = writeln!(
            out,
            "| `{}` | yes | {} | {} | {} | {} |",
            i.function.name,
            i.lowering.describe(),
            i.bounds.describe(),
            i.javascript.describe(),
            i.glsl.describe(),
        );
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_function_runs_in_both_back_ends() {
        for i in all() {
            let runs = |s: Support| s.ir || s.port;
            assert!(runs(i.javascript) && runs(i.glsl), "{} has no way into a back end: {i:?}", i.function.name);
        }
    }

    #[test]
    fn the_kinds_are_answered_by_the_code_that_has_them() {
        let find = |name| of(hyperfun::library::lookup(name).expect("a library function"));
        assert_eq!(find("sqrt").lowering, Lowering::Operations);
        assert_eq!(find("hfSphere").lowering, Lowering::Expansion);
        let conv = find("hfConvPoint");
        assert_eq!((conv.lowering, conv.bounds), (Lowering::Call, Bounds::ClosedForm));
        assert_eq!(conv.javascript, Support { ir: false, port: true });
        assert_eq!(find("hfA_NoiseP").bounds, Bounds::Unknown);
    }
}
