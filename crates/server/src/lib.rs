//! The wrmr web environment's server: the JSON API of docs/API.md over axum, the model
//! [`store`] in SQLite, model evaluation on a bounded [`pool`], and the web client and example
//! models [`embedded`] in the binary. `wrmr serve` calls [`run`]; tests call [`serve`] with a
//! listener of their own and tighter [`Limits`].

pub mod analysis;
pub mod cost;
pub mod embedded;
pub mod error;
pub mod extract;
pub mod imaging;
pub mod meshing;
pub mod model_choice;
pub mod plane;
pub mod pool;
pub mod routes;
pub mod slide_cache;
pub mod slides_ahead;
pub mod state;
pub mod store;
pub mod wire;

use std::net::SocketAddr;
use std::path::PathBuf;
use std::sync::Arc;
use std::time::Duration;

use axum::http::StatusCode;
use axum::Router;

pub use state::{AppState, Limits, Settings, SharedState};

use error::ApiError;

/// The stack of every runtime thread: the compiler recurses over deeply nested sources.
const THREAD_STACK_BYTES: usize = 16 << 20;
/// How long shutting down waits for evaluations still running.
const SHUTDOWN_WAIT: Duration = Duration::from_secs(5);

/// The whole application: every route over the shared state.
pub fn app(state: SharedState) -> Router {
    Router::new()
        .merge(routes::health::router())
        .merge(routes::models::router())
        .merge(routes::examples::router())
        .merge(routes::compile::router())
        .merge(routes::convert::router())
        .merge(routes::mesh::router())
        .merge(routes::slice::router())
        .merge(routes::adapt::router())
        .merge(routes::probe::router())
        .merge(routes::session::router())
        .merge(routes::render::router())
        .merge(routes::slides::router())
        .merge(routes::live::router())
        .merge(routes::static_files::router())
        .method_not_allowed_fallback(|| async {
            ApiError::new(StatusCode::METHOD_NOT_ALLOWED, "this route does not take that method")
        })
        .with_state(state)
}

/// Serves on `listener` until Ctrl-C.
pub fn serve(listener: std::net::TcpListener, state: AppState) -> Result<(), String> {
    let state = Arc::new(state);
    let runtime = tokio::runtime::Builder::new_multi_thread()
        .enable_all()
        .thread_stack_size(THREAD_STACK_BYTES)
        .build()
        .map_err(|e| format!("cannot start the runtime: {e}"))?;
    let served = runtime.block_on(async {
        listener.set_nonblocking(true)?;
        let listener = tokio::net::TcpListener::from_std(listener)?;
        axum::serve(listener, app(state)).with_graceful_shutdown(ctrl_c()).await
    });
    runtime.shutdown_timeout(SHUTDOWN_WAIT);
    served.map_err(|e| format!("the server stopped: {e}"))
}

async fn ctrl_c() {
    // Without a signal handler the server runs until it is killed.
    if tokio::signal::ctrl_c().await.is_err() {
        std::future::pending::<()>().await;
    }
}

/// `wrmr serve`: binds `addr`, says where on stdout, and serves with the data in `data` (by
/// default the user's data folder, `.../wrmr`).
pub fn run(addr: SocketAddr, data: Option<PathBuf>) -> Result<(), String> {
    let _ = tracing_subscriber::fmt().with_writer(std::io::stderr).try_init();
    let data_dir = data
        .or_else(|| dirs::data_dir().map(|d| d.join("wrmr")))
        .ok_or("this system has no user data folder; pass --data DIR")?;
    let listener = std::net::TcpListener::bind(addr).map_err(|e| format!("cannot listen on {addr}: {e}"))?;
    let local = listener.local_addr().map_err(|e| e.to_string())?;
    let state = AppState::open(&Settings { data_dir: data_dir.clone(), limits: Limits::default() })?;
    println!("wrmr: serving on http://{local}/ (models in {})", data_dir.display());
    serve(listener, state)
}
