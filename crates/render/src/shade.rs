//! Lighting as the web viewer lights its meshes (web/js/viewer.js, three.js with physically
//! based units): a hemisphere light (sky 0xf2f4ff, ground 0x3a3026, 1.3, its sky along +y as
//! three.js places it by default), a white key light (2.0) and a blue-white rim light (0.7)
//! that ride with the camera and shine at the origin; Lambertian diffuse (albedo / pi, metalness
//! 0.05) in linear light, the colours converted from and back to sRGB. Faces are two-sided.

use crate::camera::{dot, normalize, View};

const SKY: [f64; 3] = [0xf2 as f64 / 255.0, 0xf4 as f64 / 255.0, 1.0];
const GROUND: [f64; 3] = [0x3a as f64 / 255.0, 0x30 as f64 / 255.0, 0x26 as f64 / 255.0];
const HEMISPHERE: f64 = 1.3;
const KEY: f64 = 2.0;
const RIM: f64 = 0.7;
const RIM_COLOUR: [f64; 3] = [0xc8 as f64 / 255.0, 0xd8 as f64 / 255.0, 1.0];
const METALNESS: f64 = 0.05;

/// The lights of one view: the directions towards the key and the rim light.
#[derive(Clone, Copy, Debug)]
pub struct Lights {
    key: [f64; 3],
    rim: [f64; 3],
    sky: [[f64; 3]; 2],
}

impl Lights {
    pub fn new(view: &View) -> Lights {
        // The viewer's lights sit at these offsets in camera space (x right, y up, z back).
        let at = |[x, y, z]: [f64; 3]| {
            let p: [f64; 3] =
                std::array::from_fn(|k| view.eye[k] + x * view.right[k] + y * view.up[k] - z * view.forward[k]);
            normalize(p).unwrap_or(view.forward.map(|c| -c))
        };
        Lights { key: at([0.6, -0.8, 1.4]), rim: at([-1.0, 1.0, 0.4]), sky: [SKY, GROUND].map(|c| c.map(to_linear)) }
    }

    /// The colour of a surface of sRGB colour `albedo` (0..1) and unit normal `normal`, seen
    /// along `dir`.
    pub fn shade(&self, albedo: [f32; 3], normal: [f64; 3], dir: [f64; 3]) -> [u8; 3] {
        let n = if dot(normal, dir) > 0.0 { normal.map(|c| -c) } else { normal };
        let up = 0.5 * n[1] + 0.5;
        let (key, rim) = (dot(n, self.key).max(0.0), dot(n, self.rim).max(0.0));
        std::array::from_fn(|c| {
            let hemisphere = HEMISPHERE * (self.sky[1][c] + (self.sky[0][c] - self.sky[1][c]) * up);
            let light = hemisphere + KEY * key + RIM * to_linear(RIM_COLOUR[c]) * rim;
            let diffuse = to_linear(albedo[c] as f64) * (1.0 - METALNESS) / std::f64::consts::PI;
            (to_srgb(diffuse * light) * 255.0).round() as u8
        })
    }
}

fn to_linear(c: f64) -> f64 {
    if c <= 0.04045 {
        c / 12.92
    } else {
        ((c + 0.055) / 1.055).powf(2.4)
    }
}

fn to_srgb(c: f64) -> f64 {
    let c = c.clamp(0.0, 1.0);
    if c <= 0.0031308 {
        c * 12.92
    } else {
        1.055 * c.powf(1.0 / 2.4) - 0.055
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Camera;

    #[test]
    fn a_face_towards_the_camera_is_lit_and_keeps_its_hue() {
        let view = Camera::default().view(8, 8).unwrap();
        let lights = Lights::new(&view);
        let towards = view.forward.map(|c| -c);
        let red = lights.shade([1.0, 0.0, 0.0], towards, view.forward);
        assert!(red[0] > 150 && red[1] == 0 && red[2] == 0, "{red:?}");
        // Two-sided: the back of the face shades as its front.
        assert_eq!(
            lights.shade([0.5, 0.5, 0.5], view.forward, view.forward),
            lights.shade([0.5, 0.5, 0.5], towards, view.forward)
        );
        // A face turned away from the key light is darker.
        let side = lights.shade([0.5, 0.5, 0.5], view.right, view.forward);
        assert!(side[0] < lights.shade([0.5, 0.5, 0.5], towards, view.forward)[0]);
        assert!((to_srgb(to_linear(0.3)) - 0.3).abs() < 1e-12);
    }
}
