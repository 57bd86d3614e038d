//! The perspective camera, as the web viewer's three.js `PerspectiveCamera` sees: a vertical
//! field of view, z up, looking from `eye` at `target`; and the ray through each pixel centre.

/// The web viewer's starting point of view.
pub const DEFAULT_EYE: [f64; 3] = [26.0, -34.0, 20.0];
/// The web viewer's vertical field of view, in degrees.
pub const DEFAULT_FOV: f64 = 35.0;
/// Fields of view a camera may have, in degrees.
pub const FOV_RANGE: std::ops::RangeInclusive<f64> = 1.0..=170.0;

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Camera {
    pub eye: [f64; 3],
    pub target: [f64; 3],
    pub up: [f64; 3],
    /// The vertical field of view, in degrees.
    pub fov: f64,
}

impl Default for Camera {
    fn default() -> Camera {
        Camera { eye: DEFAULT_EYE, target: [0.0; 3], up: [0.0, 0.0, 1.0], fov: DEFAULT_FOV }
    }
}

/// The distance of the viewer's default eye from the origin (about 47.2).
pub fn default_distance() -> f64 {
    length(DEFAULT_EYE)
}

impl Camera {
    /// A camera on a sphere around the origin: `azimuth` degrees counter-clockwise from +x
    /// about z, `elevation` degrees above the xy plane (-90..90; the poles look straight down
    /// or up with the image's top towards -azimuth), `distance` from the origin.
    pub fn orbit(azimuth: f64, elevation: f64, distance: f64) -> Camera {
        let (az, el) = (azimuth.to_radians(), elevation.clamp(-90.0, 90.0).to_radians());
        let towards_eye = [el.cos() * az.cos(), el.cos() * az.sin(), el.sin()];
        // The image's up is the direction of rising elevation, defined at the poles too.
        let up = [-el.sin() * az.cos(), -el.sin() * az.sin(), el.cos()];
        Camera { eye: towards_eye.map(|c| c * distance), target: [0.0; 3], up, fov: DEFAULT_FOV }
    }

    /// The azimuth and elevation of [`Camera::default`], in degrees.
    pub fn default_view() -> (f64, f64) {
        let [x, y, z] = DEFAULT_EYE;
        (y.atan2(x).to_degrees(), z.atan2(x.hypot(y)).to_degrees())
    }

    /// The camera's frame for a `width` x `height` image, or why the camera is unusable.
    pub fn view(&self, width: usize, height: usize) -> Result<View, String> {
        let finite = |v: &[f64; 3]| v.iter().all(|c| c.is_finite());
        if !(finite(&self.eye) && finite(&self.target) && finite(&self.up)) {
            return Err("the camera's eye, target and up must be finite".into());
        }
        if !(self.fov.is_finite() && FOV_RANGE.contains(&self.fov)) {
            return Err(format!("the field of view must be {} to {} degrees", FOV_RANGE.start(), FOV_RANGE.end()));
        }
        if width == 0 || height == 0 {
            return Err("the image must be at least 1 x 1 pixels".into());
        }
        let forward = normalize(sub(self.target, self.eye)).ok_or("the camera's eye and target must differ")?;
        let right = normalize(cross(forward, self.up)).ok_or("the camera's up must not be parallel to its view")?;
        let up = cross(right, forward);
        let half = (self.fov.to_radians() / 2.0).tan();
        let aspect = width as f64 / height as f64;
        Ok(View {
            eye: self.eye,
            forward,
            right,
            up,
            across: right.map(|c| c * 2.0 * half * aspect / width as f64),
            down: up.map(|c| -c * 2.0 * half / height as f64),
            corner: std::array::from_fn(|k| forward[k] + up[k] * half - right[k] * half * aspect),
            width,
            height,
        })
    }
}

/// A camera's frame for one image size: the eye, its unit axes, and the ray direction of
/// every pixel, `corner + (col + 0.5) * across + (row + 0.5) * down`, scaled so that its
/// component along `forward` is 1 (a point at parameter `z` along it is at depth `z`).
#[derive(Clone, Copy, Debug)]
pub struct View {
    pub eye: [f64; 3],
    pub forward: [f64; 3],
    pub right: [f64; 3],
    pub up: [f64; 3],
    across: [f64; 3],
    down: [f64; 3],
    corner: [f64; 3],
    pub width: usize,
    pub height: usize,
}

impl View {
    /// The direction through the centre of pixel (`col`, `row`), row 0 at the top.
    pub fn ray(&self, col: usize, row: usize) -> [f64; 3] {
        let (a, b) = (col as f64 + 0.5, row as f64 + 0.5);
        std::array::from_fn(|k| self.corner[k] + a * self.across[k] + b * self.down[k])
    }

    /// The point at depth `z` along `dir` from the eye.
    pub fn at(&self, dir: [f64; 3], z: f64) -> [f64; 3] {
        std::array::from_fn(|k| self.eye[k] + z * dir[k])
    }
}

pub(crate) fn sub(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

pub(crate) fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

pub(crate) fn cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]
}

pub(crate) fn length(a: [f64; 3]) -> f64 {
    dot(a, a).sqrt()
}

pub(crate) fn normalize(a: [f64; 3]) -> Option<[f64; 3]> {
    let l = length(a);
    (l.is_finite() && l > 1e-12).then(|| a.map(|c| c / l))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: [f64; 3], b: [f64; 3]) -> bool {
        (0..3).all(|k| (a[k] - b[k]).abs() < 1e-9)
    }

    #[test]
    fn the_default_view_is_the_viewers() {
        let (az, el) = Camera::default_view();
        let orbit = Camera::orbit(az, el, default_distance());
        assert!(close(orbit.eye, DEFAULT_EYE), "{:?}", orbit.eye);
        let (a, b) = (orbit.view(64, 48).unwrap(), Camera::default().view(64, 48).unwrap());
        assert!(close(a.up, b.up) && close(a.right, b.right));
    }

    #[test]
    fn rays_span_the_field_of_view() {
        let view = Camera::default().view(200, 100).unwrap();
        // The centre of the image looks along forward; the top edge at fov/2 above it.
        let mid = [view.ray(99, 49), view.ray(100, 50)];
        let centre: [f64; 3] = std::array::from_fn(|k| (mid[0][k] + mid[1][k]) / 2.0);
        assert!(close(centre, view.forward));
        let top = view.ray(100, 0);
        let angle = dot(normalize(top).unwrap(), view.forward).acos().to_degrees();
        assert!((angle - (17.5 - 35.0 / 200.0 * 0.5 * 1.0)).abs() < 0.2, "{angle}");
        assert!(dot(top, view.up) > 0.0 && dot(view.ray(0, 50), view.right) < 0.0);
    }

    #[test]
    fn the_poles_have_a_frame() {
        for el in [-90.0, 90.0] {
            let view = Camera::orbit(30.0, el, 10.0).view(8, 8).unwrap();
            assert!((view.forward[2] + el.signum()).abs() < 1e-9);
        }
        assert!(Camera { up: [1.0, 0.0, 0.0], eye: [5.0, 0.0, 0.0], ..Camera::default() }.view(8, 8).is_err());
        assert!(Camera { fov: 0.0, ..Camera::default() }.view(8, 8).is_err());
        assert!(Camera { eye: [0.0; 3], ..Camera::default() }.view(8, 8).is_err());
    }
}
