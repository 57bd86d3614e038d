//! FRep models compiled for speed: the SSA [`ir`] that HyperFun programs and Fidget `.vm`
//! files compile into (its operations generic over the [`float`] type), register [`tape`]s, and the evaluators that run them: [`point`] (f64,
//! one point), [`batch`] (f32 over slices), [`gradient`] (values with d/dx, d/dy, d/dz) and
//! [`interval`] (bounds over boxes, which [`simplify`] uses to shorten tapes, and [`ranges`]
//! over all inputs, which the [`compile`]r uses to resolve conditions); [`render2d`] draws 2-D
//! sign images with them.

pub mod batch;
pub mod cancel;
pub mod call_bounds;
pub mod compile;
pub mod expand;
pub mod float;
pub mod gradient;
pub mod interval;
pub mod ir;
pub mod point;
pub mod ranges;
pub mod render2d;
pub mod simplify;
pub mod tape;
pub mod vm;

pub use cancel::{Cancel, Cancelled};
