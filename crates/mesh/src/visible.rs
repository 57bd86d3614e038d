//! The part of a mesh a camera sees: [`visible_part`] keeps the triangles that face a
//! [`View`]'s eye, lie in its frustum and are not hidden behind others, with a margin so that
//! small camera moves show no holes. It is what a viewer of a "partial" model receives: sent
//! anew as the camera moves, no single answer holds the whole model.
//!
//! Occlusion is decided by a small z-buffer of the mesh's own depth (256 pixels high, as wide
//! as the view's aspect makes it): a triangle stays if any of its covered pixels, its vertices
//! or its centroid lies within the depth tolerance of the nearest surface there.

use std::fmt;

use crate::Mesh;

/// A perspective camera: where it is, what it looks at, which way is up, its vertical field
/// of view in radians and its width over height.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct View {
    pub eye: [f64; 3],
    pub target: [f64; 3],
    pub up: [f64; 3],
    pub fov_y: f64,
    pub aspect: f64,
}

/// The margin [`visible_part`] is usually given: a tenth of the view.
pub const DEFAULT_MARGIN: f64 = 0.1;

/// The largest margin [`visible_part`] accepts; beyond it the part is no longer a part.
pub const MAX_MARGIN: f64 = 1.0;

/// The z-buffer's height in pixels; its width is this times the view's aspect.
const BUFFER_HEIGHT: usize = 256;

/// The widest z-buffer, whatever the aspect.
const MAX_BUFFER_WIDTH: usize = 4 * BUFFER_HEIGHT;

/// Why a view cannot be used.
#[derive(Clone, Debug, PartialEq)]
pub enum ViewError {
    /// A coordinate, the field of view, the aspect or the margin is NaN or infinite.
    NotFinite(&'static str),
    /// The eye is at the target, so there is no direction to look in.
    EyeAtTarget,
    /// `up` is zero or along the viewing direction, so the camera has no roll.
    UpAlongView,
    /// The vertical field of view is not strictly between 0 and pi radians.
    FieldOfView(f64),
    /// The aspect is not positive.
    Aspect(f64),
    /// The margin is negative or above [`MAX_MARGIN`].
    Margin(f64),
}

impl fmt::Display for ViewError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            ViewError::NotFinite(what) => write!(f, "the view's {what} is not a finite number"),
            ViewError::EyeAtTarget => write!(f, "the view's eye is at its target, so it looks nowhere"),
            ViewError::UpAlongView => write!(f, "the view's up vector is zero or along the viewing direction"),
            ViewError::FieldOfView(v) => {
                write!(f, "the view's vertical field of view {v} is not strictly between 0 and pi radians")
            }
            ViewError::Aspect(v) => write!(f, "the view's aspect {v} is not positive"),
            ViewError::Margin(v) => write!(f, "the margin {v} is not between 0 and {MAX_MARGIN}"),
        }
    }
}

impl std::error::Error for ViewError {}

/// The camera's frame: `right`, `up` and `forward` unit vectors from the eye, and the
/// half-extents of the widened view at unit depth.
struct Camera {
    eye: [f64; 3],
    right: [f64; 3],
    up: [f64; 3],
    forward: [f64; 3],
    half_w: f64,
    half_h: f64,
}

impl Camera {
    fn new(view: &View, margin: f64) -> Result<Camera, ViewError> {
        let finite =
            |v: &[f64], what| if v.iter().all(|c| c.is_finite()) { Ok(()) } else { Err(ViewError::NotFinite(what)) };
        finite(&view.eye, "eye")?;
        finite(&view.target, "target")?;
        finite(&view.up, "up")?;
        finite(&[view.fov_y], "field of view")?;
        finite(&[view.aspect], "aspect")?;
        finite(&[margin], "margin")?;
        if !(view.fov_y > 0.0 && view.fov_y < std::f64::consts::PI) {
            return Err(ViewError::FieldOfView(view.fov_y));
        }
        if view.aspect <= 0.0 {
            return Err(ViewError::Aspect(view.aspect));
        }
        if !(0.0..=MAX_MARGIN).contains(&margin) {
            return Err(ViewError::Margin(margin));
        }
        let forward = normalise(sub(view.target, view.eye)).ok_or(ViewError::EyeAtTarget)?;
        let right = normalise(cross(forward, view.up)).ok_or(ViewError::UpAlongView)?;
        let up = cross(right, forward);
        let half_h = (view.fov_y / 2.0).tan() * (1.0 + margin);
        Ok(Camera { eye: view.eye, right, up, forward, half_w: half_h * view.aspect, half_h })
    }

    /// The point in camera space: right, up, and depth in front of the eye.
    fn to_camera(&self, p: [f64; 3]) -> [f64; 3] {
        let d = sub(p, self.eye);
        [dot(d, self.right), dot(d, self.up), dot(d, self.forward)]
    }
}

/// A vertex in front of the eye: where it falls on the z-buffer (in pixels, y down) and its
/// depth along the viewing direction.
#[derive(Clone, Copy)]
struct Projected {
    x: f64,
    y: f64,
    depth: f64,
}

/// The size of the z-buffer over the widened view.
#[derive(Clone, Copy)]
struct Screen {
    width: usize,
    height: usize,
}

impl Screen {
    fn new(aspect: f64) -> Screen {
        let width = ((BUFFER_HEIGHT as f64 * aspect).round() as usize).clamp(1, MAX_BUFFER_WIDTH);
        Screen { width, height: BUFFER_HEIGHT }
    }

    /// The pixel holding the point, if it is on the screen.
    fn pixel(self, x: f64, y: f64) -> Option<usize> {
        if x >= 0.0 && y >= 0.0 && x < self.width as f64 && y < self.height as f64 {
            Some(y as usize * self.width + x as usize)
        } else {
            None
        }
    }

    /// Calls `visit(pixel, depth)` for every pixel whose centre the triangle covers, with the
    /// triangle's perspective-correct depth there; stops early when `visit` returns true, and
    /// says whether it did.
    fn raster(self, t: &[Projected; 3], mut visit: impl FnMut(usize, f64) -> bool) -> bool {
        let [a, b, c] = t;
        let area = (b.x - a.x) * (c.y - a.y) - (b.y - a.y) * (c.x - a.x);
        if area == 0.0 || !area.is_finite() {
            return false;
        }
        let x0 = a.x.min(b.x).min(c.x).floor().max(0.0) as usize;
        let y0 = a.y.min(b.y).min(c.y).floor().max(0.0) as usize;
        let x1 = (a.x.max(b.x).max(c.x).ceil().max(0.0) as usize).min(self.width);
        let y1 = (a.y.max(b.y).max(c.y).ceil().max(0.0) as usize).min(self.height);
        let inv = [1.0 / a.depth, 1.0 / b.depth, 1.0 / c.depth];
        for py in y0..y1 {
            let sy = py as f64 + 0.5;
            for px in x0..x1 {
                let sx = px as f64 + 0.5;
                let w0 = ((b.x - sx) * (c.y - sy) - (b.y - sy) * (c.x - sx)) / area;
                let w1 = ((c.x - sx) * (a.y - sy) - (c.y - sy) * (a.x - sx)) / area;
                let w2 = 1.0 - w0 - w1;
                if w0 < 0.0 || w1 < 0.0 || w2 < 0.0 {
                    continue;
                }
                // 1/depth, not depth, is linear across the screen.
                let depth = 1.0 / (w0 * inv[0] + w1 * inv[1] + w2 * inv[2]);
                if visit(py * self.width + px, depth) {
                    return true;
                }
            }
        }
        false
    }
}

/// The triangles of `mesh` the camera `view` sees, with a margin, as a mesh of their own
/// (unused vertices dropped, positions, normals and colours kept in step).
///
/// `margin` is a fraction of the view, [`DEFAULT_MARGIN`] usually, at most [`MAX_MARGIN`]:
/// - the frustum is widened by it (the tangents of its half-angles times `1 + margin`), so
///   triangles just off screen are kept;
/// - a triangle is front-facing when the cosine between its normal and the direction to the
///   eye is above `-margin`, so triangles turning edge-on are kept;
/// - a triangle is unoccluded when one of its covered pixels, vertices or its centroid lies no
///   deeper than `margin` times the mesh's bounding diagonal behind the nearest surface
///   there, so the surface just behind a silhouette is kept.
///
/// With margin 0 the part is what the camera draws (to the z-buffer's resolution); a larger
/// margin lets the camera move further before a hole shows.
pub fn visible_part(mesh: &Mesh, view: &View, margin: f64) -> Result<Mesh, ViewError> {
    let camera = Camera::new(view, margin)?;
    let Some((lo, hi)) = mesh.bounds() else {
        return Ok(Mesh::default());
    };
    let diagonal = (0..3).map(|i| f64::from(hi[i] - lo[i]).powi(2)).sum::<f64>().sqrt();
    let tolerance = margin * diagonal;
    // Nearer than this is at the eye: no pixel to put it on.
    let near = diagonal.max(f64::MIN_POSITIVE) * 1e-6;

    let screen = Screen::new(view.aspect);
    let (width, height) = (screen.width as f64, screen.height as f64);
    let camera_space: Vec<[f64; 3]> = mesh.positions.iter().map(|p| camera.to_camera(p.map(f64::from))).collect();
    let projected: Vec<Option<Projected>> = camera_space
        .iter()
        .map(|&[x, y, z]| {
            (z > near).then(|| Projected {
                x: (x / (z * camera.half_w) + 1.0) * 0.5 * width,
                y: (1.0 - y / (z * camera.half_h)) * 0.5 * height,
                depth: z,
            })
        })
        .collect();

    // The candidates: facing the eye and overlapping the widened frustum. `None` marks one
    // that crosses the eye's plane: kept, but with no pixels to test.
    let mut candidates: Vec<(usize, Option<[Projected; 3]>)> = Vec::new();
    for (i, t) in mesh.triangles.iter().enumerate() {
        // In the world's frame: the camera's (right, up, forward) is left-handed, which would
        // turn the normal round.
        let [a, b, c] = t.map(|v| mesh.positions[v as usize].map(f64::from));
        let normal = cross(sub(b, a), sub(c, a));
        let centroid: [f64; 3] = std::array::from_fn(|k| (a[k] + b[k] + c[k]) / 3.0);
        let to_eye = sub(camera.eye, centroid);
        let scale = norm(normal) * norm(to_eye);
        if scale == 0.0 || !scale.is_finite() || dot(normal, to_eye) <= -margin * scale {
            continue;
        }
        let corners = t.map(|v| projected[v as usize]);
        match corners {
            [Some(p), Some(q), Some(r)] => {
                let off = (p.x < 0.0 && q.x < 0.0 && r.x < 0.0)
                    || (p.y < 0.0 && q.y < 0.0 && r.y < 0.0)
                    || (p.x >= width && q.x >= width && r.x >= width)
                    || (p.y >= height && q.y >= height && r.y >= height);
                if !off {
                    candidates.push((i, Some([p, q, r])));
                }
            }
            [None, None, None] => {}
            _ => candidates.push((i, None)),
        }
    }

    // The nearest depth at each pixel; infinite where nothing is.
    let mut nearest = vec![f64::INFINITY; screen.width * screen.height];
    for corners in candidates.iter().filter_map(|(_, c)| c.as_ref()) {
        screen.raster(corners, |i, d| {
            nearest[i] = nearest[i].min(d);
            false
        });
    }

    let seen = |p: &Projected| screen.pixel(p.x, p.y).is_some_and(|i| p.depth <= nearest[i] + tolerance);
    let keep: Vec<usize> = candidates
        .iter()
        .filter(|(_, corners)| match corners {
            None => true,
            Some(c) => {
                let centroid = Projected {
                    x: (c[0].x + c[1].x + c[2].x) / 3.0,
                    y: (c[0].y + c[1].y + c[2].y) / 3.0,
                    depth: 3.0 / (1.0 / c[0].depth + 1.0 / c[1].depth + 1.0 / c[2].depth),
                };
                c.iter().chain([&centroid]).any(seen) || screen.raster(c, |i, d| d <= nearest[i] + tolerance)
            }
        })
        .map(|&(i, _)| i)
        .collect();
    Ok(submesh(mesh, &keep))
}

/// The triangles `keep` of `mesh` (indices in order) with only the vertices they use,
/// renumbered, their attributes kept in step.
fn submesh(mesh: &Mesh, keep: &[usize]) -> Mesh {
    const UNUSED: u32 = u32::MAX;
    let mut index = vec![UNUSED; mesh.positions.len()];
    let mut used: Vec<usize> = Vec::new();
    let triangles = keep
        .iter()
        .map(|&t| {
            mesh.triangles[t].map(|v| {
                let slot = &mut index[v as usize];
                if *slot == UNUSED {
                    *slot = used.len() as u32;
                    used.push(v as usize);
                }
                *slot
            })
        })
        .collect();
    let pick = |attribute: &[[f32; 3]]| {
        if attribute.is_empty() {
            Vec::new()
        } else {
            used.iter().map(|&v| attribute[v]).collect()
        }
    };
    Mesh { positions: pick(&mesh.positions), normals: pick(&mesh.normals), colors: pick(&mesh.colors), triangles }
}

fn sub(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

fn cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]
}

fn norm(a: [f64; 3]) -> f64 {
    dot(a, a).sqrt()
}

/// The unit vector along `a`, or `None` when it has no direction.
fn normalise(a: [f64; 3]) -> Option<[f64; 3]> {
    let n = norm(a);
    (n > 0.0 && n.is_finite()).then(|| a.map(|v| v / n))
}
