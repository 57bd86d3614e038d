//! The routes, one module per feature, each with its own `router()`. A route only translates:
//! it parses the request, resolves its model ([`crate::model_choice`]), calls a layer
//! ([`crate::eval`], [`crate::slides`], the store) and maps the result to HTTP
//! ([`crate::error`]).

pub(crate) mod access;
pub(crate) mod activity;
pub(crate) mod adapt;
pub(crate) mod auth;
pub(crate) mod compile;
pub(crate) mod convert;
pub(crate) mod examples;
pub(crate) mod health;
pub(crate) mod live;
pub(crate) mod mesh;
pub(crate) mod models;
pub(crate) mod probe;
pub(crate) mod render;
mod scene;
pub(crate) mod session;
pub(crate) mod slice;
pub(crate) mod slides;
pub(crate) mod static_files;
