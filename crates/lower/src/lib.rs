//! HyperFun lowered to the kernel's IR (`frep`), the one place that knows both: the
//! [`compile`]r from a checked program to a [`frep::model::Model`] by symbolic execution of the
//! reference semantics, the [`ranges`] of IR nodes over all inputs it resolves conditions with,
//! the [`expand`]ed library functions written as IR, and the [`callee`]s of the library
//! functions left as calls (with the interval bounds, `call_bounds`, of the convolution surfaces).

mod call_bounds;
pub mod callee;
pub mod compile;
pub mod expand;
pub mod ranges;
