//! The application's state, composed of what each part owns: the model store, the
//! [`Evaluation`] layer (its pool and compiled models), the [`Slides`] layer (its cache and
//! the decks rendered ahead) and the bounds on requests. Handlers get it as [`SharedState`].

use std::path::PathBuf;
use std::sync::Arc;

use crate::activity::ActivityLog;
use crate::auth::Auth;
use crate::eval::Evaluation;
use crate::limits::ServerLimits;
use crate::slides::Slides;
use crate::sockets::Sockets;
use crate::store::{OpenError, SharedStore, Store};

pub(crate) type SharedState = Arc<AppState>;

/// Where the server keeps its data and how it limits requests.
#[derive(Clone, Debug)]
pub struct ServerSettings {
    /// The folder of the database, created if missing.
    pub data_dir: PathBuf,
    pub limits: ServerLimits,
    /// The server is behind a proxy that serves it over TLS: the session cookie is `Secure`,
    /// and there is no local mode (the proxy's requests come from loopback).
    pub behind_tls: bool,
}

impl ServerSettings {
    /// The data in `data_dir`, the default limits, not behind TLS.
    pub fn new(data_dir: PathBuf) -> ServerSettings {
        ServerSettings { data_dir, limits: ServerLimits::default(), behind_tls: false }
    }
}

pub struct AppState {
    pub(crate) store: SharedStore,
    pub(crate) eval: Arc<Evaluation>,
    pub(crate) slides: Slides,
    /// The queue to the activity log's writer.
    pub(crate) activity: ActivityLog,
    pub(crate) auth: Auth,
    /// The largest request body.
    pub(crate) body_bytes: usize,
    /// The largest model source, saved or evaluated.
    pub(crate) source_bytes: usize,
    /// Every bound, as set up (the connections and sockets read theirs from it).
    pub(crate) limits: ServerLimits,
    /// The WebSockets open.
    pub(crate) sockets: Sockets,
}

impl AppState {
    /// Opens the store in `settings.data_dir` and sets every part up within the limits.
    pub fn open(settings: &ServerSettings) -> Result<AppState, OpenError> {
        let store = Store::open(&settings.data_dir)?;
        let limits = &settings.limits;
        let eval = Arc::new(Evaluation::new(limits));
        let slides = Slides::new(limits, eval.clone());
        let activity = ActivityLog::start(&store, limits.activity_retention_days);
        let auth = Auth::new(&limits.auth, settings.behind_tls);
        Ok(AppState {
            store,
            eval,
            slides,
            activity,
            auth,
            body_bytes: limits.body_bytes,
            source_bytes: limits.source_bytes,
            limits: limits.clone(),
            sockets: Sockets::new(limits),
        })
    }
}
