//! The language-neutral FRep kernel: the SSA [`ir`] that models are lowered into (its
//! operations generic over the [`float`] type, their meaning defined here), compiled
//! [`model`]s, register [`tape`]s, and the evaluators that run them, each kind behind a trait
//! of [`eval`]: point (f64, one point), batch (f32 over slices), gradient (values with d/dx,
//! d/dy, d/dz) and interval (bounds over boxes with the [`interval`] arithmetic, simplifying
//! the tape by a box through the [`ssa`] program). A [`shape`] bundles a model's tapes and
//! pooled evaluators for the mesher and the renderers. The IR calls what it does not expand
//! through an opaque [`callee::Callee`], so the kernel knows nothing of the languages lowered
//! into it (HyperFun's lowering is the `lower` crate; Fidget's `.vm` files are read by
//! [`vm`]).
//!
//! One set of names for what a model reads and writes, FRep's: the coordinates `x`
//! ([`ir::Node::Var`]) and the parameters `a` ([`ir::Node::Param`]) are its inputs, the
//! attributes `s` its outputs besides `f`; their sizes are `x_dim`, `a_dim` and `s_dim`
//! ([`model::Model`], and [`tape::Tape`] for the inputs a tape reads).

pub mod callee;
pub mod cancel;
pub mod eval;
pub mod float;
pub mod interval;
pub mod ir;
pub mod model;
pub mod shape;
pub mod ssa;
pub mod tape;
pub mod vm;

pub use cancel::{Cancel, Cancelled};
