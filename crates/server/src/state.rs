//! What every handler shares: the model store, the evaluation pool and the limits requests are
//! held to.

use std::path::PathBuf;
use std::sync::Arc;
use std::time::Duration;

use crate::error::ApiError;
use crate::pool::Pool;
use crate::slide_cache::SlideCache;
use crate::slides_ahead::SlidesAhead;
use crate::store::Store;

pub type SharedState = Arc<AppState>;

/// The bounds on what one request may ask for (docs/API.md, "Limits").
#[derive(Clone, Debug)]
pub struct Limits {
    /// The largest request body.
    pub body_bytes: usize,
    /// The largest model source, saved or evaluated.
    pub source_bytes: usize,
    /// The most register-tape operations a model may compile to before it is evaluated.
    pub operations: usize,
    /// The most triangles one mesh may have.
    pub triangles: usize,
    /// How long one evaluation (mesh, export, slice) may run, waiting for a worker included.
    pub time: Duration,
    /// Evaluations that run at once, each on its own blocking thread.
    pub workers: usize,
    /// Evaluations that may wait for a worker; past that a request is refused with 503.
    pub queue: usize,
    /// The memory the rendered slides may take, in bytes of JPEG.
    pub slide_cache_bytes: usize,
    /// How long one deck of slides may be rendered ahead, from its start.
    pub slides_ahead_time: Duration,
    /// The bytes of JPEG one deck rendered ahead may make; past them the rest waits to be asked for.
    pub slides_ahead_bytes: usize,
}

impl Default for Limits {
    fn default() -> Limits {
        let workers = std::thread::available_parallelism().map_or(2, |n| n.get());
        Limits {
            body_bytes: 2 << 20,
            source_bytes: 1 << 20,
            operations: 500_000,
            triangles: 8_000_000,
            time: Duration::from_secs(20),
            workers,
            queue: 4 * workers,
            slide_cache_bytes: 256 << 20,
            slides_ahead_time: Duration::from_secs(300),
            slides_ahead_bytes: 64 << 20,
        }
    }
}

impl Limits {
    /// Refuses a model source past the size limit.
    pub fn check_source(&self, source: &str) -> Result<(), ApiError> {
        let limit = self.source_bytes;
        if source.len() > limit {
            return Err(ApiError::too_large(format!(
                "the model source is {} bytes; the limit is {limit}",
                source.len()
            ))
            .with_detail(serde_json::json!({ "limit_bytes": limit })));
        }
        Ok(())
    }
}

/// Where the server keeps its data and how it limits requests.
#[derive(Clone, Debug)]
pub struct Settings {
    /// The folder of the database, created if missing.
    pub data_dir: PathBuf,
    pub limits: Limits,
}

pub struct AppState {
    pub store: Arc<Store>,
    pub pool: Pool,
    pub limits: Limits,
    pub slides: SlideCache,
    pub ahead: SlidesAhead,
}

impl AppState {
    pub fn open(settings: &Settings) -> Result<AppState, String> {
        let store = Store::open(&settings.data_dir)?;
        let limits = settings.limits.clone();
        let slides = SlideCache::new(limits.slide_cache_bytes);
        Ok(AppState { store: Arc::new(store), pool: Pool::new(&limits), limits, slides, ahead: SlidesAhead::default() })
    }

    /// Runs a storage operation off the async threads; SQLite calls block.
    pub async fn db<T: Send + 'static>(
        &self,
        work: impl FnOnce(&Store) -> Result<T, ApiError> + Send + 'static,
    ) -> Result<T, ApiError> {
        let store = self.store.clone();
        tokio::task::spawn_blocking(move || work(&store)).await.map_err(ApiError::internal)?
    }
}
