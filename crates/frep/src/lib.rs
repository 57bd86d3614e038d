//! FRep models compiled for speed: the SSA [`ir`] that HyperFun programs and Fidget `.vm`
//! files compile into, and register [`tape`]s that the evaluators run.

pub mod expand;
pub mod interval;
pub mod ir;
pub mod render2d;
pub mod simplify;
pub mod tape;
pub mod vm;
