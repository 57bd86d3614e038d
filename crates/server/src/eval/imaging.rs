//! Server-side images: what `/api/render`, `/api/slides` and `/api/live` share. The camera
//! (explicit, or a view on the orbit around the origin), the size limits, and a render on the
//! image threads until the job's token stops it.

use std::ops::RangeInclusive;
use std::sync::OnceLock;

use frep::Cancel;
use rayon::ThreadPool;
use render::camera::{default_distance, Camera, DEFAULT_FOV};
use render::{Frame, Settings};
use serde::Deserialize;

use crate::eval::error::EvalError;
use crate::eval::model::Prepared;

/// Pixels along each side of a rendered image or live frame.
pub(crate) const SIDES: RangeInclusive<usize> = 16..=2048;
/// Pixels along each side of a slide.
pub(crate) const SLIDE_SIDES: RangeInclusive<usize> = 16..=1024;

/// The farthest a view's eye may be from the origin (the default is about 47.2).
pub(crate) const MAX_VIEW_DISTANCE: f64 = 1e6;

/// A number as a request would write it, short even when huge (`1e308`, not 309 digits).
struct Shown(f64);

impl std::fmt::Display for Shown {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let x = self.0;
        if x.is_finite() && (x.abs() >= 1e9 || (x != 0.0 && x.abs() < 1e-6)) {
            write!(f, "{x:e}")
        } else {
            write!(f, "{x}")
        }
    }
}

pub(crate) fn z_axis() -> [f64; 3] {
    [0.0, 0.0, 1.0]
}

/// An explicit camera: three.js's `position`, `target` (default the origin), `up` (default
/// z) and vertical `fov` in degrees (default 35).
#[derive(Clone, Copy, Debug, Deserialize)]
pub(crate) struct CameraRequest {
    pub(crate) eye: [f64; 3],
    #[serde(default)]
    pub(crate) target: [f64; 3],
    #[serde(default = "z_axis")]
    pub(crate) up: [f64; 3],
    #[serde(default = "default_fov")]
    pub(crate) fov: f64,
}

fn default_fov() -> f64 {
    DEFAULT_FOV
}

/// A camera on the orbit around the origin, in degrees (`Camera::orbit`).
#[derive(Clone, Copy, Debug, Deserialize)]
pub(crate) struct ViewRequest {
    pub(crate) azimuth: f64,
    pub(crate) elevation: f64,
    #[serde(default)]
    pub(crate) distance: Option<f64>,
}

/// The camera asked for (the viewer's default without one); invalid if it cannot be used.
pub(crate) fn camera(explicit: Option<CameraRequest>, view: Option<ViewRequest>) -> Result<Camera, EvalError> {
    let camera = match (explicit, view) {
        (Some(_), Some(_)) => return Err(EvalError::Invalid("give `camera` or `view`, not both".into())),
        (Some(c), None) => Camera { eye: c.eye, target: c.target, up: c.up, fov: c.fov },
        (None, Some(v)) => {
            let distance = v.distance.unwrap_or_else(default_distance);
            if !(v.azimuth.is_finite() && v.elevation.is_finite()) {
                return Err(EvalError::Invalid("the view's azimuth and elevation must be finite".into()));
            }
            // Past the bound the eye's coordinates overflow when squared, and the camera
            // would be refused for something else (its eye and target "must differ").
            if !(distance > 0.0 && distance <= MAX_VIEW_DISTANCE) {
                return Err(EvalError::Invalid(format!(
                    "the view's distance must be more than 0 and at most {MAX_VIEW_DISTANCE}, not {}",
                    Shown(distance)
                )));
            }
            Camera::orbit(v.azimuth, v.elevation, distance)
        }
        (None, None) => Camera::default(),
    };
    camera.view(1, 1).map_err(EvalError::Invalid)?;
    Ok(camera)
}

/// Invalid unless both sides are within `sides`.
pub(crate) fn check_size(width: usize, height: usize, sides: &RangeInclusive<usize>) -> Result<(), EvalError> {
    if sides.contains(&width) && sides.contains(&height) {
        Ok(())
    } else {
        Err(EvalError::Invalid(format!(
            "images are {} to {} pixels on each side, not {width} x {height}",
            sides.start(),
            sides.end()
        )))
    }
}

/// The threads images are rendered on, one per core, shared by every render: a render's
/// tiles are small tasks, so renders running at once share the threads fairly.
fn threads() -> Result<&'static ThreadPool, EvalError> {
    static POOL: OnceLock<Result<ThreadPool, String>> = OnceLock::new();
    let pool = POOL.get_or_init(|| {
        let threads = std::thread::available_parallelism().map_or(2, |n| n.get());
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .thread_name(|i| format!("wrmr-render-{i}"))
            .build()
            .map_err(|e| e.to_string())
    });
    pool.as_ref().map_err(EvalError::internal)
}

/// The image of a prepared model (its parameters are compiled in); cancelled once the token
/// stops, invalid for settings that cannot be drawn.
pub(crate) fn draw(prepared: &Prepared, settings: &Settings, cancel: &Cancel) -> Result<Frame, EvalError> {
    let threads = threads()?;
    threads.install(|| render::render(&prepared.model, settings, cancel)).map_err(|e| match e {
        render::Error::Stopped => EvalError::Cancelled,
        render::Error::Invalid(message) => EvalError::Invalid(message),
    })
}
