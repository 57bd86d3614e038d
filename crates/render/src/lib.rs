//! Server-side images of compiled FRep models (`frep::model::Model`), for clients that
//! cannot draw 3-D themselves: a CPU ray caster ([`cast`]) through a perspective [`camera`]
//! that matches the web viewer's, lit as the viewer lights ([`shade`]), with the model's
//! attribute colours, its bounding box and an optional cross-section plane, written as PNG or
//! JPEG ([`encode`]); [`slides`] names the views of an image matrix around the model.
//! [`sign_image`] draws 2-D sign images of tapes (the Prospero task).
//!
//! A render is bounded: the caster polls a [`frep::Cancel`] (a flag someone else raises, and an
//! optional deadline) tile by tile.

pub mod camera;
pub mod cast;
pub mod encode;
pub mod shade;
pub mod sign_image;
pub mod slides;

pub use camera::Camera;
pub use cast::{render, render_dense, Frame};

/// The box models are drawn in unless they say otherwise (that of every example).
pub const DEFAULT_BOUNDS: [[f64; 3]; 2] = [[-10.0; 3], [10.0; 3]];
/// Samples along the box's diagonal for a full-quality image.
pub const FULL_STEPS: usize = 512;
/// Samples along the box's diagonal for a draft (a live view's frame while dragging).
pub const DRAFT_STEPS: usize = 160;
/// The pixel colour of models without RGB attributes `s[1..3]` (the viewer's).
pub const DEFAULT_COLOUR: [u8; 3] = [50, 200, 80];
/// The background behind the model: the middle of the viewer's dark gradient.
pub const DEFAULT_BACKGROUND: [u8; 3] = [30, 33, 40];

/// A cross-section: the part of the model on the side `normal` points to from `point` is cut
/// away, and the cut face shows the colours inside.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Cut {
    pub point: [f64; 3],
    pub normal: [f64; 3],
}

/// What to draw and how.
#[derive(Clone, Debug)]
pub struct Settings {
    pub width: usize,
    pub height: usize,
    pub camera: Camera,
    /// The model's values of `a[1..]` (for models whose parameters are tape inputs; missing
    /// ones read 0).
    pub params: Vec<f64>,
    /// `[lo, hi]` corners of the box that clips every ray.
    pub bounds: [[f64; 3]; 2],
    pub cut: Option<Cut>,
    pub background: [u8; 3],
    /// Ray samples along the box's diagonal; thinner features than the spacing may be missed.
    pub steps: usize,
    /// Prune every tile, even where a thread finds that pruning does not pay (for tests and
    /// measurements of the pruning itself).
    pub always_prune: bool,
}

impl Settings {
    pub fn new(width: usize, height: usize, camera: Camera) -> Settings {
        Settings {
            width,
            height,
            camera,
            params: Vec::new(),
            bounds: DEFAULT_BOUNDS,
            cut: None,
            background: DEFAULT_BACKGROUND,
            steps: FULL_STEPS,
            always_prune: false,
        }
    }
}

/// Why a render gave no image.
#[derive(Clone, Debug, PartialEq)]
pub enum Error {
    /// The settings cannot be drawn (a bad camera, box, plane or size); a sentence.
    Invalid(String),
    /// The render's token was cancelled or its deadline passed.
    Stopped,
}

impl std::fmt::Display for Error {
    fn fmt(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
        match self {
            Error::Invalid(message) => f.write_str(message),
            Error::Stopped => f.write_str("the render was stopped"),
        }
    }
}

impl std::error::Error for Error {}
