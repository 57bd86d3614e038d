//! FRep models compiled for speed: the SSA [`ir`] that HyperFun programs and Fidget `.vm`
//! files compile into, register [`tape`]s, and the evaluators that run them: [`point`] (f64,
//! one point), [`batch`] (f32 over slices) and [`gradient`] (values with d/dx, d/dy, d/dz).

pub mod batch;
pub mod compile;
pub mod expand;
pub mod gradient;
pub mod ir;
pub mod point;
pub mod tape;
pub mod vm;
