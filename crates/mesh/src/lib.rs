//! Triangle meshes of FRep models: the [`Mesh`] type, polygonisation, topology checks, and
//! import and export in the formats people load elsewhere; every failure is an [`Error`].
//!
//! Polygonisation runs one way: [`mc`] is the entry ([`mc::polygonise`]) and marching cubes'
//! triangulation, [`dc`] builds the dual-contouring mesh, and both take the surface from the
//! pass over the sampled grid in `grid` (pruning, vertices on crossing edges, the cells'
//! surface loops), which knows neither. [`field`] is what they sample, [`topology`] checks and
//! measures the result, and [`io`] reads and writes it.

pub mod dc;
mod error;
pub mod field;
mod grid;
pub mod io;
pub mod mc;
#[cfg(test)]
mod testing;
pub mod topology;
mod types;
pub mod visible;

pub use error::{Defect, Error, Location};
pub use types::Mesh;
