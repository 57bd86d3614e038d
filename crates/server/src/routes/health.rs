//! `/api/health`: whether the server answers, its version, and enough of its state for a
//! probe to tell a wedged server from a busy one: the evaluation pool (workers, jobs busy and
//! queued, and jobs `stuck` past their deadline, which do not stop), the store (a quick query
//! within [`STORE_WAIT`]) and the bytes the caches hold. `ok` is false, with status 503, when
//! the store does not answer or every worker is stuck.

use std::time::{Duration, Instant};

use axum::http::StatusCode;
use axum::routing::get;
use axum::{Json, Router};
use serde_json::{json, Value};

use crate::app::SharedState;

/// How long the store's quick query may take before health says it does not answer.
const STORE_WAIT: Duration = Duration::from_millis(150);

pub(crate) fn router() -> Router<SharedState> {
    Router::new().route("/api/health", get(health))
}

async fn health(axum::extract::State(state): axum::extract::State<SharedState>) -> (StatusCode, Json<Value>) {
    let pool = state.eval.pool_state();
    let asked = Instant::now();
    let store = match tokio::time::timeout(STORE_WAIT, state.store.run(|store| store.ping())).await {
        Ok(Ok(_)) => json!({ "ok": true, "ms": asked.elapsed().as_secs_f64() * 1000.0 }),
        Ok(Err(e)) => json!({ "ok": false, "error": e.to_string() }),
        Err(_) => json!({ "ok": false, "error": format!("no answer within {} ms", STORE_WAIT.as_millis()) }),
    };
    let (compiled_models, compiled_bytes) = state.eval.compiled_usage();
    let (slide_bytes, decks) = state.slides.cache.held();
    let ok = store["ok"] == true && pool.stuck < pool.workers;
    let status = if ok { StatusCode::OK } else { StatusCode::SERVICE_UNAVAILABLE };
    let body = json!({
        "ok": ok,
        "version": env!("CARGO_PKG_VERSION"),
        "pool": pool,
        "store": store,
        "memory": {
            "compiled_models": compiled_models,
            "compiled_bytes": compiled_bytes,
            "decks": decks,
            "slide_bytes": slide_bytes,
        },
    });
    (status, Json(body))
}
