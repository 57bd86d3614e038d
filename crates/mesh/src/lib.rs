//! Triangle meshes of FRep models: the [`Mesh`] type, polygonisation, topology checks, and
//! import and export in the formats people load elsewhere.

pub mod field;
pub mod io;
mod types;
pub mod mc;
mod mc_tables;
pub mod topology;

pub use types::Mesh;
