//! The routes, one module per feature, each with its own `router()`.

pub mod adapt;
pub mod compile;
pub mod convert;
pub mod examples;
pub mod health;
pub mod live;
pub mod mesh;
pub mod models;
pub mod probe;
pub mod render;
pub mod session;
pub mod slice;
pub mod slides;
pub mod static_files;
