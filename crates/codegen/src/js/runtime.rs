//! The hand-written JavaScript runtime: ports of the reference implementations in
//! `hyperfun::library` of the library functions the IR leaves as calls, and the helpers the
//! IR operations need, as [`crate::pieces`].
//!
//! A piece named after a library function defines a JavaScript function of that name taking
//! the arguments in HyperFun order (reals as numbers, arrays as JavaScript arrays, written in
//! place) and returning the value, or `null` where the reference implementation faults.

use crate::pieces::{self, Piece};

const SOURCES: &[&str] = &[
    include_str!("runtime/ops.js"),
    include_str!("runtime/patterns.js"),
    include_str!("runtime/perlin.js"),
    include_str!("runtime/colourmaps.js"),
    include_str!("runtime/convolution.js"),
    include_str!("runtime/distance.js"),
    include_str!("runtime/bezier.js"),
];

fn all() -> Vec<Piece> {
    pieces::parse(SOURCES)
}

/// Whether the runtime has a port of the library function `name`.
pub fn has(name: &str) -> bool {
    all().iter().any(|p| p.name == name)
}

/// The names of every library function the runtime ports.
pub fn functions() -> Vec<&'static str> {
    all()
        .into_iter()
        .map(|p| p.name)
        .filter(|name| hyperfun::library::lookup(name).is_some_and(|f| f.name == *name))
        .collect()
}

/// The code of the pieces `names` and everything they need; `compact` drops comment lines
/// and indentation.
pub fn code(names: &[&str], compact: bool) -> String {
    let all = all();
    let code: String = pieces::closure(&all, names).iter().map(|p| p.code).collect();
    if compact {
        pieces::compact(&code)
    } else {
        code
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pieces_are_well_formed() {
        pieces::check(&all());
    }

    #[test]
    fn code_includes_what_is_needed_and_nothing_else() {
        let code = code(&["hfA_Turbulence"], false);
        assert!(code.contains("function hfA_Turbulence(") && code.contains("function noise3("));
        assert!(!code.contains("function gardner("));
        let compact = super::code(&["hfA_Turbulence"], true);
        assert!(compact.len() < code.len() && !compact.contains("\n//") && !compact.contains("\n "));
    }

    #[test]
    fn every_library_function_left_as_a_call_is_ported() {
        // The 33 functions `lower::expand` does not expand (convolution, Bézier, distance and
        // the attribute patterns and colour maps).
        assert_eq!(functions().len(), 33, "{:?}", functions());
    }
}
