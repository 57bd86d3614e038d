//! Server-side images: what `/api/render`, `/api/slides` and `/api/live` share. The scene a
//! request names (its [`ModelChoice`] and a cross-section), the
//! camera (explicit, or a view on the orbit around the origin), the size limits, and a render
//! on the image threads within a job's deadline.

use std::ops::RangeInclusive;
use std::sync::OnceLock;

use rayon::ThreadPool;
use render::camera::{default_distance, Camera, DEFAULT_FOV};
use frep::Cancel;
use render::{Cut, Frame, Settings};
use serde::Deserialize;

use crate::analysis::{ModelRequest, Prepared};
use crate::error::ApiError;
use crate::model_choice::ModelChoice;
use crate::pool::Deadline;
use crate::state::SharedState;

/// Pixels along each side of a rendered image or live frame.
pub const SIDES: RangeInclusive<usize> = 16..=2048;
/// Pixels along each side of a slide.
pub const SLIDE_SIDES: RangeInclusive<usize> = 16..=1024;

/// The model part of an image request: the model as every evaluation names it and the plane
/// of a cross-section.
#[derive(Clone, Debug, Default, Deserialize, PartialEq)]
pub struct SceneRequest {
    #[serde(flatten)]
    pub model: ModelChoice,
    #[serde(default)]
    pub plane: Option<PlaneRequest>,
}

/// A cross-section as `/api/slice` takes it (`extent` and `resolution` are not needed here):
/// the part on the side the normal points to is cut away.
#[derive(Clone, Copy, Debug, Deserialize, PartialEq)]
pub struct PlaneRequest {
    #[serde(default)]
    pub point: [f64; 3],
    #[serde(default = "z_axis")]
    pub normal: [f64; 3],
}

fn z_axis() -> [f64; 3] {
    [0.0, 0.0, 1.0]
}

/// A scene ready to compile: the model request and the cut.
pub struct Scene {
    pub model: ModelRequest,
    pub cut: Option<Cut>,
}

impl SceneRequest {
    /// The model to draw ([`ModelChoice::resolve`]) and the cut.
    pub async fn resolve(&self, state: &SharedState) -> Result<Scene, ApiError> {
        let model = self.model.resolve(state).await?;
        Ok(Scene { model, cut: self.plane.map(|p| Cut { point: p.point, normal: p.normal }) })
    }
}

/// An explicit camera: three.js's `position`, `target` (default the origin), `up` (default
/// z) and vertical `fov` in degrees (default 35).
#[derive(Clone, Copy, Debug, Deserialize)]
pub struct CameraRequest {
    pub eye: [f64; 3],
    #[serde(default)]
    pub target: [f64; 3],
    #[serde(default = "z_axis")]
    pub up: [f64; 3],
    #[serde(default = "default_fov")]
    pub fov: f64,
}

fn default_fov() -> f64 {
    DEFAULT_FOV
}

/// A camera on the orbit around the origin, in degrees (`Camera::orbit`).
#[derive(Clone, Copy, Debug, Deserialize)]
pub struct ViewRequest {
    pub azimuth: f64,
    pub elevation: f64,
    #[serde(default)]
    pub distance: Option<f64>,
}

/// The camera asked for (the viewer's default without one); 422 if it cannot be used.
pub fn camera(explicit: Option<CameraRequest>, view: Option<ViewRequest>) -> Result<Camera, ApiError> {
    let camera = match (explicit, view) {
        (Some(_), Some(_)) => return Err(ApiError::invalid("give `camera` or `view`, not both")),
        (Some(c), None) => Camera { eye: c.eye, target: c.target, up: c.up, fov: c.fov },
        (None, Some(v)) => {
            let distance = v.distance.unwrap_or_else(default_distance);
            if !(v.azimuth.is_finite() && v.elevation.is_finite() && distance.is_finite() && distance > 0.0) {
                return Err(ApiError::invalid("the view's azimuth and elevation must be finite and its distance positive"));
            }
            Camera::orbit(v.azimuth, v.elevation, distance)
        }
        (None, None) => Camera::default(),
    };
    camera.view(1, 1).map_err(ApiError::invalid)?;
    Ok(camera)
}

/// 422 unless both sides are within `sides`.
pub fn check_size(width: usize, height: usize, sides: &RangeInclusive<usize>) -> Result<(), ApiError> {
    if sides.contains(&width) && sides.contains(&height) {
        Ok(())
    } else {
        Err(ApiError::invalid(format!(
            "images are {} to {} pixels on each side, not {width} x {height}",
            sides.start(),
            sides.end()
        )))
    }
}

/// The threads images are rendered on, one per core, shared by every render: a render's
/// tiles are small tasks, so renders running at once share the threads fairly.
fn threads() -> Result<&'static ThreadPool, ApiError> {
    static POOL: OnceLock<Result<ThreadPool, String>> = OnceLock::new();
    let pool = POOL.get_or_init(|| {
        let threads = std::thread::available_parallelism().map_or(2, |n| n.get());
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .thread_name(|i| format!("wrmr-render-{i}"))
            .build()
            .map_err(|e| e.to_string())
    });
    pool.as_ref().map_err(ApiError::internal)
}

/// The image of a prepared model (its parameters are compiled in); 504 once the deadline
/// passes, 422 for settings that cannot be drawn.
pub fn draw(prepared: &Prepared, settings: &Settings, deadline: &Deadline) -> Result<Frame, ApiError> {
    let threads = threads()?;
    with_cancel(deadline, |cancel| threads.install(|| render::render(&prepared.model, settings, cancel))).map_err(|e| match e {
        render::Error::Stopped => deadline.check().err().unwrap_or_else(|| ApiError::internal("a render stopped early")),
        render::Error::Invalid(message) => ApiError::invalid(message),
    })
}

/// How often the token of [`with_cancel`] looks at the deadline.
const DEADLINE_POLL: std::time::Duration = std::time::Duration::from_millis(5);

/// Runs `work` with a [`Cancel`] that a watcher cancels once `deadline` expires.
fn with_cancel<T>(deadline: &Deadline, work: impl FnOnce(&Cancel) -> T) -> T {
    let cancel = Cancel::new();
    let (done, finished) = std::sync::mpsc::channel::<()>();
    std::thread::scope(|scope| {
        let watched = &cancel;
        scope.spawn(move || {
            while let Err(std::sync::mpsc::RecvTimeoutError::Timeout) = finished.recv_timeout(DEADLINE_POLL) {
                if deadline.expired() {
                    watched.cancel();
                    return;
                }
            }
        });
        let outcome = work(&cancel);
        drop(done);
        outcome
    })
}
