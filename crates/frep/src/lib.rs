//! FRep models compiled for speed: the SSA [`ir`] that HyperFun programs and Fidget `.vm`
//! files compile into (its operations generic over the [`float`] type), register [`tape`]s,
//! and the evaluators that run them, each kind behind a trait of [`eval`]: point (f64, one
//! point), batch (f32 over slices), gradient (values with d/dx, d/dy, d/dz) and interval
//! (bounds over boxes with the [`interval`] arithmetic, simplifying the tape by a box through
//! the [`ssa`] program). A [`shape`] bundles a model's tapes and pooled evaluators for the
//! mesher and the renderers. [`ranges`] bounds values over all inputs, which the [`compile`]r
//! uses to resolve conditions; [`render2d`] draws 2-D sign images.

mod call_bounds;
pub mod cancel;
pub mod compile;
pub mod eval;
pub mod expand;
pub mod float;
pub mod interval;
pub mod ir;
pub mod ranges;
pub mod render2d;
pub mod shape;
pub mod ssa;
pub mod tape;
pub mod vm;

pub use cancel::{Cancel, Cancelled};
