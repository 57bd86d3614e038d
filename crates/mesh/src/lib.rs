//! Triangle meshes of FRep models: the [`Mesh`] type, polygonisation, topology checks, and
//! import and export in the formats people load elsewhere.

pub mod io;
mod types;

pub use types::Mesh;
