//! `/api/health`: whether the server answers, and its version.

use axum::routing::get;
use axum::{Json, Router};
use serde_json::{json, Value};

use crate::app::SharedState;

pub(crate) fn router() -> Router<SharedState> {
    Router::new().route("/api/health", get(health))
}

async fn health() -> Json<Value> {
    Json(json!({ "ok": true, "version": env!("CARGO_PKG_VERSION") }))
}
