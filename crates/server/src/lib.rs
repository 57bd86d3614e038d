//! The wrmr web environment's server: the JSON API of docs/API.md over axum, and the web
//! client and example models built into the binary (`embedded`). `wrmr serve` calls [`run`];
//! tests call [`serve`] with a listener of their own and tighter [`ServerLimits`].
//!
//! It is built in layers, each depending only on those below it:
//!
//! - `routes`, one module per feature, only translate: they parse a request (`extract`),
//!   resolve the model it names (`model_choice`, the one resolver every route uses), call a
//!   layer and map its answer to HTTP (`error`: `ApiError`, with the one mapping of the
//!   evaluation layer's errors to statuses and the JSON error body).
//! - `slides`: decks of views around a model, their image cache and the decks rendered ahead.
//! - `eval`, the evaluation layer: compile reports, meshes, images, slices, code and delivery
//!   costs, with its own error type (`EvalError`), on a bounded worker pool whose jobs hold a
//!   `frep::Cancel` (the time limit, and the request going away), over a cache of compiled
//!   models that a burst of requests for one model compiles once.
//! - `auth` (who is calling: the `Caller` of every request), `access` (what a caller may do
//!   with a model, and what its protection lets a viewer receive) and `activity` (the log of
//!   who did what).
//! - `store`: the saved models in SQLite, with their history.
//!
//! [`AppState`] composes the state each part owns (`app`); `limits` holds the bounds they are
//! set up with and `wire` the binary formats the viewer reads.
//!
//! Around the routes: `connections` (the accept loop: caps on connections in all and per
//! client, time limits on request heads, idle keep-alive and bodies), `headers` (the security
//! headers of every response), `fair` (which client a request's evaluations count for, so the
//! pool serves clients in turn) and `sockets` (the caps, pings and idle time of WebSockets).

mod access;
pub mod accounts;
pub mod activity;
mod app;
mod auth;
mod connections;
mod embedded;
mod error;
mod eval;
mod extract;
mod fair;
mod headers;
mod limits;
pub mod log_limit;
mod model_choice;
mod routes;
mod slides;
mod sockets;
mod store;
mod wire;

use std::net::SocketAddr;
use std::path::PathBuf;
use std::sync::Arc;
use std::time::Duration;

use axum::http::StatusCode;
use axum::Router;

pub use app::{AppState, ServerSettings};
pub use auth::{AuthLimits, NoAccounts};
pub use limits::ServerLimits;
pub use store::OpenError;

use app::SharedState;
use error::ApiError;

/// The stack of every runtime thread: the compiler recurses over deeply nested sources.
const THREAD_STACK_BYTES: usize = 16 << 20;
/// How long shutting down waits for evaluations still running.
const SHUTDOWN_WAIT: Duration = Duration::from_secs(5);

/// The whole application: every route over the shared state.
fn app(state: SharedState) -> Router {
    Router::new()
        .merge(routes::health::router())
        .merge(routes::auth::router())
        .merge(routes::models::router())
        .merge(routes::access::router())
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
        .merge(routes::activity::router())
        .merge(routes::static_files::router())
        .method_not_allowed_fallback(|| async {
            ApiError::new(StatusCode::METHOD_NOT_ALLOWED, "this route does not take that method")
        })
        .layer(axum::middleware::from_fn_with_state(state.clone(), fair::scope))
        .layer(axum::middleware::from_fn_with_state(state.clone(), auth::guard))
        .layer(axum::middleware::from_fn(headers::secure))
        .with_state(state)
}

/// Why the server could not start or stopped.
#[derive(Debug)]
pub enum ServerError {
    /// No `--data` folder was given and the system has no user data folder.
    NoDataFolder,
    /// The address cannot be listened on.
    Listen { addr: SocketAddr, cause: std::io::Error },
    /// The store cannot be opened.
    Store(OpenError),
    /// The address is reachable from elsewhere and no account exists.
    NoAccounts(NoAccounts),
    /// The async runtime cannot be started.
    Runtime(std::io::Error),
    /// Serving failed.
    Stopped(std::io::Error),
}

impl std::fmt::Display for ServerError {
    fn fmt(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
        match self {
            ServerError::NoDataFolder => f.write_str("this system has no user data folder; pass --data DIR"),
            ServerError::Listen { addr, cause } => write!(f, "cannot listen on {addr}: {cause}"),
            ServerError::Store(e) => e.fmt(f),
            ServerError::NoAccounts(e) => e.fmt(f),
            ServerError::Runtime(cause) => write!(f, "cannot start the runtime: {cause}"),
            ServerError::Stopped(cause) => write!(f, "the server stopped: {cause}"),
        }
    }
}

impl std::error::Error for ServerError {}

/// Serves on `listener` until Ctrl-C.
pub fn serve(listener: std::net::TcpListener, state: AppState) -> Result<(), ServerError> {
    // Local mode needs a loopback address; an address that cannot be read is not one.
    if let Ok(addr) = listener.local_addr() {
        state.auth.mode.listening_on(addr);
    }
    let limits = connections::ConnectionLimits::new(&state.limits);
    let state = Arc::new(state);
    let runtime = tokio::runtime::Builder::new_multi_thread()
        .enable_all()
        .thread_stack_size(THREAD_STACK_BYTES)
        .build()
        .map_err(ServerError::Runtime)?;
    let served = runtime.block_on(async {
        listener.set_nonblocking(true)?;
        let listener = tokio::net::TcpListener::from_std(listener)?;
        // The peer's address reaches handlers as `ConnectInfo` (the activity log, rate limits).
        connections::serve(listener, app(state), limits, ctrl_c(), SHUTDOWN_WAIT).await;
        Ok(())
    });
    runtime.shutdown_timeout(SHUTDOWN_WAIT);
    served.map_err(ServerError::Stopped)
}

async fn ctrl_c() {
    // Without a signal handler the server runs until it is killed.
    if tokio::signal::ctrl_c().await.is_err() {
        std::future::pending::<()>().await;
    }
}

/// The data folder `wrmr` uses when given none: the user's data folder, `.../wrmr`.
pub fn default_data_dir() -> Option<PathBuf> {
    dirs::data_dir().map(|d| d.join("wrmr"))
}

/// `wrmr serve`: binds `addr`, says where on stdout, and serves with the data in `data` (by
/// default [`default_data_dir`]) within `limits`. With no account, it refuses an address
/// reachable from elsewhere, and `behind_tls` (a proxy brings everyone in through loopback).
pub fn run(addr: SocketAddr, data: Option<PathBuf>, behind_tls: bool, limits: ServerLimits) -> Result<(), ServerError> {
    let _ = tracing_subscriber::fmt().with_writer(std::io::stderr).try_init();
    let data_dir = data.or_else(default_data_dir).ok_or(ServerError::NoDataFolder)?;
    let settings = ServerSettings { behind_tls, limits, ..ServerSettings::new(data_dir.clone()) };
    let state = AppState::open(&settings).map_err(ServerError::Store)?;
    let accounts = state
        .store
        .blocking()
        .has_users()
        .map_err(|cause| ServerError::Store(OpenError::Database { path: data_dir.clone(), cause }))?;
    auth::check_exposure(addr, behind_tls, accounts).map_err(ServerError::NoAccounts)?;
    let listen = |cause| ServerError::Listen { addr, cause };
    let listener = std::net::TcpListener::bind(addr).map_err(listen)?;
    let local = listener.local_addr().map_err(listen)?;
    println!("wrmr: serving on http://{local}/ (models in {})", data_dir.display());
    serve(listener, state)
}
