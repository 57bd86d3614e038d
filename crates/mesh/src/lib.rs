//! Triangle meshes of FRep models: the [`Mesh`] type, polygonisation, topology checks, and
//! import and export in the formats people load elsewhere.

pub mod dc;
pub mod field;
pub mod io;
mod types;
pub mod mc;
mod mc_tables;
pub mod topology;
#[cfg(test)]
mod testing;

pub use types::Mesh;
