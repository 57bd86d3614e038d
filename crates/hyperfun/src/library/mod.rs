//! The callable names of HyperFun: the built-in maths functions and the FRep library
//! (LANGUAGE.md §6, §7 and Appendix A), as f64 reference implementations.
//!
//! Every function is described by a [`Function`]: its canonical name, the kinds of its
//! parameters in HyperFun call order, a static check of the sizes of its array arguments,
//! and its evaluation. The checker uses the first three; the reference interpreter calls
//! `eval`. Faster evaluators compile the same functions differently and are tested against
//! these implementations.

mod attributes;
mod bezier;
mod blends;
mod colourmaps;
mod convolution;
mod distance;
mod maths;
mod patterns;
mod perlin;
mod primitives;
mod sizes;
mod transforms;

pub use maths::{bool_value, divide, hf_round, power, r_difference, r_intersection, r_union, sign, truth};
pub use perlin::tables as perlin_tables;

use std::fmt;

/// The truth threshold and the smallest divisor of the original interpreter.
pub const EPS: f64 = 1e-6;

/// The value the original library returns for a wrong array size or degenerate parameters.
pub const SENTINEL: f64 = -1111111111111.0;

/// The kind of one parameter, in HyperFun call order.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Param {
    /// A real expression.
    Real,
    /// A bare array name, only read: every item must be initialised.
    Array,
    /// A bare array name, read and modified in place (transformations, `hfA_SetColor`'s `s`).
    ArrayInOut,
    /// A bare array name, only written, and always written whole (e.g. `hfA_RGBToHSV`'s result):
    /// its items need not be initialised before the call.
    ArrayOut,
    /// A string literal (only implementation-specific extensions use these).
    Str,
}

impl Param {
    /// Whether the argument is a bare array name.
    pub fn is_array(self) -> bool {
        matches!(self, Param::Array | Param::ArrayInOut | Param::ArrayOut)
    }

    /// Whether the function may change the array, so the caller must copy it back.
    pub fn writes(self) -> bool {
        matches!(self, Param::ArrayInOut | Param::ArrayOut)
    }
}

/// One argument value passed to a library function.
#[derive(Clone, Debug, PartialEq)]
pub enum Arg {
    Real(f64),
    Array(Vec<f64>),
    Str(String),
}

/// The arguments of one call, in HyperFun call order, with typed accessors.
///
/// The checker guarantees that each argument has the kind its [`Param`] says, so an
/// accessor used on the wrong kind is a bug in the function's table entry and panics.
pub struct Args<'a>(pub &'a mut [Arg]);

impl Args<'_> {
    pub fn real(&self, i: usize) -> f64 {
        match &self.0[i] {
            Arg::Real(v) => *v,
            other => panic!("argument {i} is not a real: {other:?}"),
        }
    }

    pub fn array(&self, i: usize) -> &[f64] {
        match &self.0[i] {
            Arg::Array(v) => v,
            other => panic!("argument {i} is not an array: {other:?}"),
        }
    }

    pub fn array_mut(&mut self, i: usize) -> &mut [f64] {
        match &mut self.0[i] {
            Arg::Array(v) => v,
            other => panic!("argument {i} is not an array: {other:?}"),
        }
    }

    pub fn str(&self, i: usize) -> &str {
        match &self.0[i] {
            Arg::Str(v) => v,
            other => panic!("argument {i} is not a string: {other:?}"),
        }
    }
}

/// What went wrong while evaluating a point. The reference interpreter stops the point at
/// the first fault, as the original does, and reports it (docs/COMPATIBILITY.md).
#[derive(Clone, Debug, PartialEq)]
pub struct Fault {
    pub kind: FaultKind,
    pub detail: String,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum FaultKind {
    /// A divisor whose magnitude is below [`EPS`].
    DivisionByZero,
    /// An argument outside a function's domain (sqrt of a negative, log of 0, ...).
    Domain,
    /// An array index outside `1..=size`.
    IndexOutOfRange,
    /// A variable or array item read before it was written.
    Uninitialised,
    /// The evaluation ran longer than its step budget (a loop that does not end).
    StepLimit,
}

impl Fault {
    pub fn new(kind: FaultKind, detail: impl Into<String>) -> Fault {
        Fault { kind, detail: detail.into() }
    }

    /// A domain fault of the named function, e.g. `Fault::domain("sqrt", "of -1")`.
    pub fn domain(function: &str, detail: impl fmt::Display) -> Fault {
        Fault::new(FaultKind::Domain, format!("{function}: {detail}"))
    }

    pub fn division(divisor: f64) -> Fault {
        Fault::new(FaultKind::DivisionByZero, format!("division by {divisor} (the divisor's magnitude is below 1e-6)"))
    }
}

impl fmt::Display for FaultKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            FaultKind::DivisionByZero => "division by zero",
            FaultKind::Domain => "argument out of domain",
            FaultKind::IndexOutOfRange => "index out of range",
            FaultKind::Uninitialised => "uninitialised value",
            FaultKind::StepLimit => "step limit exceeded",
        })
    }
}

impl fmt::Display for Fault {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.detail)
    }
}

/// The result of a library function: its value, or the fault that stops the point.
pub type Eval = Result<f64, Fault>;

/// A callable name of HyperFun.
pub struct Function {
    /// The canonical spelling, e.g. `hfSphere`; lookups ignore case.
    pub name: &'static str,
    pub params: &'static [Param],
    /// Checks the sizes of the array arguments (`sizes[i]` is the size of argument `i`, 0 for a
    /// real or a string) and says what is wrong, e.g. "the centre must have 3 items, not 2".
    pub check_sizes: fn(&[usize]) -> Result<(), String>,
    pub eval: fn(&mut Args) -> Eval,
}

impl Function {
    /// How the editor shows the function, e.g. `hfSphere(array, array, real)`: each
    /// parameter an `array` or a `real` (a string argument counts as a real there).
    pub fn signature(&self) -> String {
        let kinds: Vec<&str> = self.params.iter().map(|p| if p.is_array() { "array" } else { "real" }).collect();
        format!("{}({})", self.name, kinds.join(", "))
    }
}

impl fmt::Debug for Function {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("Function").field("name", &self.name).field("params", &self.params).finish()
    }
}

/// A `check_sizes` for functions without array-size constraints.
pub fn any_sizes(_: &[usize]) -> Result<(), String> {
    Ok(())
}

/// Runs `function` and collects every output: its value, then the items of the arrays it
/// writes, in parameter order (how compiled evaluators see a call).
pub fn eval_outputs(function: &Function, args: &mut [Arg]) -> Result<Vec<f64>, Fault> {
    let value = (function.eval)(&mut Args(args))?;
    let mut outputs = vec![value];
    for (arg, param) in args.iter().zip(function.params) {
        if let (true, Arg::Array(items)) = (param.writes(), arg) {
            outputs.extend_from_slice(items);
        }
    }
    Ok(outputs)
}

/// Every group of functions, in the order of Appendix A.
const GROUPS: &[&[Function]] = &[
    maths::FUNCTIONS,
    primitives::FUNCTIONS,
    transforms::FUNCTIONS,
    blends::FUNCTIONS,
    convolution::FUNCTIONS,
    bezier::FUNCTIONS,
    distance::FUNCTIONS,
    attributes::FUNCTIONS,
    colourmaps::FUNCTIONS,
    patterns::FUNCTIONS,
];

/// All callable names.
pub fn functions() -> impl Iterator<Item = &'static Function> {
    GROUPS.iter().flat_map(|group| group.iter())
}

/// Finds a function by name, ignoring case.
pub fn lookup(name: &str) -> Option<&'static Function> {
    functions().find(|f| f.name.eq_ignore_ascii_case(name))
}

/// Calls a function by name on owned arguments; for tests of library functions.
#[cfg(test)]
pub(crate) fn call(name: &str, args: &mut [Arg]) -> Eval {
    let function = lookup(name).unwrap_or_else(|| panic!("no function {name}"));
    assert_eq!(function.params.len(), args.len(), "arity of {name}");
    let sizes: Vec<usize> = args
        .iter()
        .map(|a| match a {
            Arg::Array(v) => v.len(),
            _ => 0,
        })
        .collect();
    if let Err(message) = (function.check_sizes)(&sizes) {
        panic!("{name}: sizes rejected: {message}");
    }
    (function.eval)(&mut Args(args))
}

/// An array argument; for tests.
#[cfg(test)]
pub(crate) fn arr(v: &[f64]) -> Arg {
    Arg::Array(v.to_vec())
}

/// The items of an array argument after a call; for tests.
#[cfg(test)]
pub(crate) fn items_of(arg: &Arg) -> Vec<f64> {
    match arg {
        Arg::Array(v) => v.clone(),
        other => panic!("not an array: {other:?}"),
    }
}

/// A function's verdict on argument sizes; for tests.
#[cfg(test)]
pub(crate) fn sizes_ok(name: &str, sizes: &[usize]) -> Result<(), String> {
    (lookup(name).unwrap_or_else(|| panic!("no function {name}")).check_sizes)(sizes)
}

/// Calls a function whose arguments are all reals; for tests.
#[cfg(test)]
pub(crate) fn call_reals(name: &str, args: &[f64]) -> Eval {
    let mut args: Vec<Arg> = args.iter().map(|v| Arg::Real(*v)).collect();
    call(name, &mut args)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_signature_names_each_parameter_an_array_or_a_real() {
        assert_eq!(lookup("hfSphere").unwrap().signature(), "hfSphere(array, array, real)");
        assert_eq!(lookup("sqrt").unwrap().signature(), "sqrt(real)");
    }

    /// Appendix A of LANGUAGE.md: 23 built-ins and 84 library functions.
    const APPENDIX_A: &[(&str, usize)] = &[
        ("sqrt", 1),
        ("exp", 1),
        ("log", 1),
        ("logd", 1),
        ("sin", 1),
        ("cos", 1),
        ("tan", 1),
        ("asin", 1),
        ("acos", 1),
        ("atan", 1),
        ("abs", 1),
        ("sinh", 1),
        ("cosh", 1),
        ("tanh", 1),
        ("sign", 1),
        ("mod", 2),
        ("max", 2),
        ("min", 2),
        ("atan2", 2),
        ("ceil", 1),
        ("floor", 1),
        ("int", 1),
        ("frac", 1),
        ("hfsphere", 3),
        ("hfellipsoid", 5),
        ("hftorusz", 4),
        ("hftorusx", 4),
        ("hftorusy", 4),
        ("hfellcylx", 4),
        ("hfellcyly", 4),
        ("hfellcylz", 4),
        ("hfcylinderx", 3),
        ("hfcylindery", 3),
        ("hfcylinderz", 3),
        ("hfblock", 5),
        ("hfblobby", 7),
        ("hfmetaball", 7),
        ("hfsoft", 6),
        ("hfscale3d", 4),
        ("hfshift3d", 4),
        ("hfrotate3dz", 2),
        ("hfrotate3dy", 2),
        ("hfrotate3dx", 2),
        ("hfblenduni", 5),
        ("hfblendint", 5),
        ("hftwistz", 5),
        ("hftwisty", 5),
        ("hftwistx", 5),
        ("hfstretch3d", 5),
        ("hftaperz", 5),
        ("hftapery", 5),
        ("hftaperx", 5),
        ("hfconvpoint", 4),
        ("hfconvline", 5),
        ("hfconvarc", 8),
        ("hfconvtriangle", 4),
        ("hfbeziervolume", 6),
        ("hfconvliner", 4),
        ("hfconvcurve", 4),
        ("hfconvmesh", 5),
        ("hfnoiseg", 4),
        ("hfsuperell", 7),
        ("hfconex", 3),
        ("hfconey", 3),
        ("hfconez", 3),
        ("hfellconex", 4),
        ("hfellconey", 4),
        ("hfellconez", 4),
        ("hfspacemapcubic", 4),
        ("hfspacemapexp", 4),
        ("hfa_wave", 4),
        ("hfa_checkerboard", 6),
        ("hfa_union", 6),
        ("hfa_crackles", 5),
        ("hfa_circles", 4),
        ("hfa_noiseg", 3),
        ("hfa_noisep", 1),
        ("hfa_turbulence", 2),
        ("hfa_setcolor", 5),
        ("hfa_setattributes", 3),
        ("hfa_lerp", 6),
        ("hfa_cerp", 6),
        ("hfa_clamp", 3),
        ("hfa_floor", 1),
        ("hfa_pulse", 3),
        ("hfa_lookuptable", 4),
        ("hfa_smoothlookuptable", 4),
        ("hfa_step", 2),
        ("hfa_smoothstep", 6),
        ("hfa_modulo", 2),
        ("hfa_spline", 5),
        ("hfa_rgbtohsv", 2),
        ("hfa_hsvtorgb", 2),
        ("hfdconex", 3),
        ("hfdconey", 3),
        ("hfdconez", 3),
        ("hfdcylinder", 4),
        ("hfdellipsoid", 5),
        ("hfdtorusx", 4),
        ("hfdtorusy", 4),
        ("hfdtorusz", 4),
        ("hfduni", 4),
        ("hfdint", 4),
        ("hfdsub", 4),
        ("hfdblenduni", 3),
        ("hfdblendint", 3),
        ("hfsawtooth", 4),
    ];

    #[test]
    fn every_appendix_a_name_is_callable_with_its_arity() {
        assert_eq!(APPENDIX_A.len(), 107);
        for (name, arity) in APPENDIX_A {
            let f = lookup(name).unwrap_or_else(|| panic!("{name} is missing"));
            assert_eq!(f.params.len(), *arity, "arity of {name}");
        }
        assert_eq!(functions().count(), 107, "no names beyond Appendix A");
    }

    #[test]
    fn names_are_unique() {
        let mut names: Vec<String> = functions().map(|f| f.name.to_ascii_lowercase()).collect();
        names.sort();
        let before = names.len();
        names.dedup();
        assert_eq!(before, names.len());
    }
}
