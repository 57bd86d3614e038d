//! Time to the first good frame of each mode, from a profile and a model's cost: what crosses
//! the network (bytes / bandwidth, plus a round trip per request) and what must be computed
//! (work / the throughput measured where it runs: the server's own, the probe's JavaScript
//! score, the probe's GPU frame scaled by the shader's work). Modes are ranked by their
//! [`Estimates::score`]: the first frame and the next [`LATER_VIEWS`] views as the user turns
//! the model, which a mesh draws at once, the ray marcher in a frame and the server in a
//! round trip. The constants are stated here and in docs/API.md; they are estimates for
//! ranking modes, not promises.

use serde::ser::SerializeMap;
use serde::{Serialize, Serializer};

use crate::cost::ModelCost;
use crate::mode::Mode;
use crate::profile::{Hardware, Profile, GPU_BENCH_OPS};

/// The largest picture the server renders (device pixels).
pub const MAX_IMAGE_PIXELS: f64 = 1024.0 * 1024.0;
/// A JPEG of a shaded model on a plain background, per pixel.
pub const IMAGE_BYTES_PER_PIXEL: f64 = 0.25;
/// Average steps of the shader's ray per pixel (it stops at the surface or the box).
pub const MARCH_STEPS: f64 = 64.0;
/// Compiling the shader: a fixed part and a part per kB of source.
pub const SHADER_COMPILE_MS: f64 = 40.0;
pub const SHADER_COMPILE_MS_PER_KB: f64 = 8.0;
/// Marching-cubes bookkeeping per cell in JavaScript, in model operations.
pub const MC_OPS_PER_CELL: f64 = 40.0;
/// Model evaluations per mesh vertex in web/js/mesher.js: 5 refinement steps on its edge, 6
/// for its normal (central differences) and one for its colour.
pub const EVALS_PER_VERTEX: f64 = 12.0;
/// A ray-marched frame slower than this is no interactive view: the mode is unsuitable.
pub const RAYMARCH_FRAME_BUDGET_MS: f64 = 60.0;
/// Views after the first that the ranking counts: turning the model is part of seeing it.
pub const LATER_VIEWS: f64 = 4.0;
/// The share of the device's memory a mesh (its JavaScript and GPU copies, 3x its wire
/// size) may take.
pub const MESH_MEMORY_SHARE: f64 = 0.15;

/// The estimate of one mode.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Estimate {
    /// To the first good frame.
    pub total_ms: f64,
    /// Bytes that cross the network.
    pub bytes: f64,
    /// The part of the time spent on the network.
    pub transfer_ms: f64,
    /// For ray marching, one frame; for the other modes, the computation.
    pub frame_ms: f64,
    /// Each later view from another direction: 0 for a mesh on the client.
    pub view_ms: f64,
}

/// Every mode's estimate; `None` for a mode the client cannot run at all (no WebGL 2, or the
/// model cannot be written for it).
#[derive(Clone, Debug, PartialEq)]
pub struct Estimates([Option<Estimate>; 4]);

impl Estimates {
    pub fn of(profile: &Profile, cost: &ModelCost) -> Estimates {
        let hw = Hardware::assess(profile);
        let net = Network { mbps: profile.bandwidth_mbps, rtt: profile.latency_ms };
        let three_d = |e: Estimate| hw.draws_3d.then_some(e);
        Estimates([
            Some(server_images(profile, cost, &net)),
            three_d(server_mesh(cost, &net)),
            cost.js_bytes.and_then(|bytes| three_d(client_mesh(profile, cost, bytes, &net))),
            cost.shader_bytes.and_then(|bytes| three_d(client_raymarch(profile, cost, bytes, &net))),
        ])
    }

    pub fn get(&self, mode: Mode) -> Option<Estimate> {
        self.0[mode.index()]
    }

    /// The time to the first frame of `mode`, infinite when it cannot run.
    pub fn ms(&self, mode: Mode) -> f64 {
        self.get(mode).map_or(f64::INFINITY, |e| e.total_ms)
    }

    /// What modes are ranked by: the first frame and [`LATER_VIEWS`] more views.
    pub fn score(&self, mode: Mode) -> f64 {
        self.get(mode).map_or(f64::INFINITY, |e| e.total_ms + LATER_VIEWS * e.view_ms)
    }
}

/// `{"server-images": ms, ...}`, ms to 0.1, `null` for a mode that cannot run.
impl Serialize for Estimates {
    fn serialize<S: Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        let mut map = serializer.serialize_map(Some(4))?;
        for mode in Mode::ALL {
            map.serialize_entry(mode.name(), &self.get(mode).map(|e| (e.total_ms * 10.0).round() / 10.0))?;
        }
        map.end()
    }
}

struct Network {
    mbps: f64,
    rtt: f64,
}

impl Network {
    /// One request: a round trip, then the answer's bytes at the link's speed.
    fn fetch_ms(&self, bytes: f64) -> f64 {
        self.rtt + bytes * 8.0 / (self.mbps * 1000.0)
    }
}

/// The picture the viewer shows, in device pixels, within the server's cap.
fn image_pixels(profile: &Profile) -> f64 {
    profile.viewer_pixels().min(MAX_IMAGE_PIXELS)
}

fn server_images(profile: &Profile, cost: &ModelCost, net: &Network) -> Estimate {
    let pixels = image_pixels(profile);
    let bytes = pixels * IMAGE_BYTES_PER_PIXEL;
    let render = cost.server_render_ms_per_mpx * pixels / 1e6;
    let transfer_ms = net.fetch_ms(bytes);
    let total_ms = render + transfer_ms;
    Estimate { total_ms, bytes, transfer_ms, frame_ms: render, view_ms: total_ms }
}

fn server_mesh(cost: &ModelCost, net: &Network) -> Estimate {
    let bytes = cost.mesh_bytes as f64;
    let transfer_ms = net.fetch_ms(bytes);
    Estimate {
        total_ms: cost.server_mesh_ms + transfer_ms,
        bytes,
        transfer_ms,
        frame_ms: cost.server_mesh_ms,
        view_ms: 0.0,
    }
}

fn client_mesh(profile: &Profile, cost: &ModelCost, js_bytes: u64, net: &Network) -> Estimate {
    // The browser evaluates the whole grid (no interval pruning in JavaScript), then each vertex.
    let corners = (cost.mesh_resolution as f64 + 1.0).powi(3);
    let cells = (cost.mesh_resolution as f64).powi(3);
    let evaluations = corners + EVALS_PER_VERTEX * cost.mesh_vertices() as f64;
    let ops = evaluations * cost.tape_ops.max(1) as f64 + cells * MC_OPS_PER_CELL;
    let compute = ops / (profile.js_score * 1000.0);
    let bytes = js_bytes as f64;
    let transfer_ms = net.fetch_ms(bytes);
    Estimate { total_ms: transfer_ms + compute, bytes, transfer_ms, frame_ms: compute, view_ms: 0.0 }
}

/// One ray-marched frame of the model over the viewer, scaled from the probe's GPU frame.
pub fn raymarch_frame_ms(profile: &Profile, cost: &ModelCost) -> f64 {
    let ops = profile.viewer_pixels() * MARCH_STEPS * cost.shape_ops.max(1) as f64;
    profile.gpu_frame_ms * ops / GPU_BENCH_OPS
}

fn client_raymarch(profile: &Profile, cost: &ModelCost, shader_bytes: u64, net: &Network) -> Estimate {
    let bytes = shader_bytes as f64;
    let transfer_ms = net.fetch_ms(bytes);
    let compile = SHADER_COMPILE_MS + SHADER_COMPILE_MS_PER_KB * bytes / 1000.0;
    let frame_ms = raymarch_frame_ms(profile, cost);
    Estimate { total_ms: transfer_ms + compile + frame_ms, bytes, transfer_ms, frame_ms, view_ms: frame_ms }
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;

    /// A model like the bundled examples: a few hundred operations, a 100k-triangle mesh.
    pub fn typical() -> ModelCost {
        ModelCost {
            tape_ops: 300,
            shape_ops: 200,
            attributes: 3,
            mesh_resolution: 96,
            mesh_triangles: 100_000,
            mesh_bytes: 44 + 50_000 * 28 + 100_000 * 12,
            js_bytes: Some(30_000),
            shader_bytes: Some(14_000),
            server_mesh_ms: 150.0,
            server_render_ms_per_mpx: 400.0,
        }
    }

    pub fn strong() -> Profile {
        Profile {
            webgl: 2,
            renderer: "ANGLE (NVIDIA GeForce RTX 3060)".into(),
            cores: 8,
            memory_gb: 8.0,
            gpu_frame_ms: 0.5,
            js_score: 400.0,
            bandwidth_mbps: 50.0,
            latency_ms: 20.0,
            ..Profile::default()
        }
    }

    #[test]
    fn every_estimate_falls_as_bandwidth_rises() {
        let cost = typical();
        let mut last = Estimates::of(&Profile { bandwidth_mbps: 0.1, ..strong() }, &cost);
        for mbps in [0.5, 1.0, 2.0, 4.0, 8.0, 14.0, 100.0, 1000.0] {
            let next = Estimates::of(&Profile { bandwidth_mbps: mbps, ..strong() }, &cost);
            for mode in Mode::ALL {
                assert!(
                    next.ms(mode) < last.ms(mode),
                    "{mode} at {mbps} Mbit/s: {} vs {}",
                    next.ms(mode),
                    last.ms(mode)
                );
            }
            last = next;
        }
    }

    #[test]
    fn estimates_rise_with_latency_and_the_tape() {
        let cost = typical();
        let base = Estimates::of(&strong(), &cost);
        let far = Estimates::of(&Profile { latency_ms: 300.0, ..strong() }, &cost);
        let heavy = Estimates::of(&strong(), &ModelCost { tape_ops: 3000, shape_ops: 2000, ..cost.clone() });
        for mode in Mode::ALL {
            assert!(far.ms(mode) > base.ms(mode), "{mode}");
        }
        // The client computes with the tape; the server's measured times already include it.
        for mode in [Mode::ClientMesh, Mode::ClientRaymarch] {
            assert!(heavy.ms(mode) > base.ms(mode), "{mode}");
        }
        assert!(
            raymarch_frame_ms(&strong(), &ModelCost { shape_ops: 2000, ..cost.clone() })
                > 9.0 * raymarch_frame_ms(&strong(), &cost)
        );
    }

    #[test]
    fn transfers_are_bytes_over_bandwidth_plus_a_round_trip() {
        let cost = typical();
        let p = Profile { bandwidth_mbps: 1.0, latency_ms: 100.0, ..strong() };
        let e = Estimates::of(&p, &cost);
        let mesh = e.get(Mode::ServerMesh).unwrap();
        // 2.6 MB at 1 Mbit/s is 20.8 s.
        assert!((mesh.transfer_ms - (100.0 + cost.mesh_bytes as f64 * 8.0 / 1000.0)).abs() < 1e-6);
        assert!((mesh.total_ms - mesh.transfer_ms - 150.0).abs() < 1e-6);
        let shader = e.get(Mode::ClientRaymarch).unwrap();
        assert!((shader.transfer_ms - 212.0).abs() < 1e-6);
    }

    #[test]
    fn modes_that_cannot_run_have_no_estimate() {
        let cost = ModelCost { js_bytes: None, ..typical() };
        let e = Estimates::of(&strong(), &cost);
        assert!(e.get(Mode::ClientMesh).is_none() && e.get(Mode::ClientRaymarch).is_some());
        let no_webgl = Estimates::of(&Profile { webgl: 0, ..strong() }, &typical());
        assert_eq!(Mode::ALL.map(|m| no_webgl.get(m).is_some()), [true, false, false, false]);
        assert_eq!(serde_json::to_value(&no_webgl).unwrap()["client-mesh"], serde_json::Value::Null);
    }

    #[test]
    fn a_bigger_screen_costs_more_pictures_and_frames() {
        let cost = typical();
        let small = Estimates::of(&Profile { screen_width: 640, screen_height: 480, ..strong() }, &cost);
        let large = Estimates::of(&Profile { pixel_ratio: 2.0, ..strong() }, &cost);
        for mode in [Mode::ServerImages, Mode::ClientRaymarch] {
            assert!(large.ms(mode) > small.ms(mode), "{mode}");
        }
        assert_eq!(large.ms(Mode::ServerMesh), small.ms(Mode::ServerMesh));
    }
}
