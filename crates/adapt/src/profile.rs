//! What a client reports about itself ([`Profile`], the JSON of docs/API.md): WebGL, GPU,
//! network, CPU, memory, screen. Every field may be missing or `null` and then takes a
//! conservative default, one that never claims more than a weak client has; values out of
//! range are refused with the field's name. [`Hardware`] sorts a profile into what the
//! decision table needs: can it draw 3-D, is it weak and why, is the link good.

use std::fmt;

use serde::{Deserialize, Serialize};

/// The device class the client reports (from UA data, touch and screen size).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Device {
    Mobile,
    Tablet,
    Desktop,
}

impl Device {
    /// A common screen of the class, in CSS pixels, for a profile that does not say.
    pub fn typical_screen(self) -> (u32, u32) {
        match self {
            Device::Mobile => (390, 844),
            Device::Tablet => (820, 1180),
            Device::Desktop => (1280, 720),
        }
    }
}

/// A client's measurements, validated, with defaults filled in.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "RawProfile")]
pub struct Profile {
    /// 0 (none), 1 or 2; default 0.
    pub webgl: u8,
    /// The unmasked GPU renderer string; default empty (unknown).
    pub renderer: String,
    /// Measured download bandwidth in Mbit/s; default 1.
    pub bandwidth_mbps: f64,
    /// Measured round trip in ms; default 150.
    pub latency_ms: f64,
    /// Logical processors; default 2.
    pub cores: u32,
    /// Device memory in GB (browsers round it, at most 8); default 1.
    pub memory_gb: f64,
    /// Default desktop. It chooses the default screen and claims no strength.
    pub device: Device,
    /// The probe's GPU benchmark frame in ms ([`GPU_BENCH_OPS`] shader operations); default 100.
    pub gpu_frame_ms: f64,
    /// The probe's JavaScript benchmark in millions of model operations a second; default 20.
    pub js_score: f64,
    /// The screen in CSS pixels; default the device's [`Device::typical_screen`].
    pub screen_width: u32,
    pub screen_height: u32,
    /// Device pixels per CSS pixel; default 1.
    pub pixel_ratio: f64,
    /// Free text, for people and logs; default empty.
    pub os: String,
    pub browser: String,
}

/// The probe's GPU benchmark frame (web/js/probe.js): a `size` x `size` canvas whose fragment
/// shader runs `iterations` loops of `ops_per_iteration` arithmetic operations.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct GpuBench {
    pub size: u32,
    pub iterations: u32,
    pub ops_per_iteration: u32,
}

pub const GPU_BENCH: GpuBench = GpuBench { size: 256, iterations: 256, ops_per_iteration: 8 };

/// The work of the probe's GPU benchmark frame, in shader operations.
pub const GPU_BENCH_OPS: f64 =
    GPU_BENCH.size as f64 * GPU_BENCH.size as f64 * GPU_BENCH.iterations as f64 * GPU_BENCH.ops_per_iteration as f64;

/// The largest download the probe times, in bytes: 16 MiB, 9 s at 14 Mbit/s (the server's
/// `/api/probe/download` sends no more).
pub const MAX_PROBE_BYTES: u64 = 16 << 20;

/// The link speed from which the classic table counts a link as good.
pub const GOOD_BANDWIDTH_MBPS: f64 = 5.0;
/// A GPU whose benchmark frame takes longer than this is weak.
pub const WEAK_GPU_FRAME_MS: f64 = 25.0;
/// Fewer logical processors than this is weak.
pub const WEAK_CORES: u32 = 4;
/// Less memory than this (GB) is weak.
pub const WEAK_MEMORY_GB: f64 = 2.0;
/// A JavaScript benchmark score (Mop/s) below this is weak.
pub const WEAK_JS_SCORE: f64 = 50.0;

/// Renderer strings, in lower case, of GPUs that run on the CPU.
pub const SOFTWARE_RENDERERS: [&str; 6] =
    ["swiftshader", "llvmpipe", "softpipe", "software", "microsoft basic render", "apple software renderer"];

impl Default for Profile {
    fn default() -> Profile {
        Profile::try_from(RawProfile::default()).expect("the defaults are valid")
    }
}

impl Profile {
    /// Device pixels of the viewer: it fills about half of the screen beside the editor.
    pub fn viewer_pixels(&self) -> f64 {
        const VIEWER_SHARE: f64 = 0.5;
        let (w, h) = (self.screen_width as f64, self.screen_height as f64);
        w * h * self.pixel_ratio * self.pixel_ratio * VIEWER_SHARE
    }

    /// The software renderer the renderer string names, if it names one.
    pub fn software_renderer(&self) -> Option<&'static str> {
        let renderer = self.renderer.to_lowercase();
        SOFTWARE_RENDERERS.into_iter().find(|name| renderer.contains(name))
    }
}

/// Why a client counts as weak hardware.
#[derive(Clone, Debug, PartialEq)]
pub enum Weakness {
    SoftwareRenderer(&'static str),
    SlowGpu(f64),
    FewCores(u32),
    LittleMemory(f64),
    SlowJavaScript(f64),
}

impl fmt::Display for Weakness {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Weakness::SoftwareRenderer(name) => {
                write!(f, "the GPU is a software renderer ({name})")
            }
            Weakness::SlowGpu(ms) => write!(f, "the GPU took {ms:.0} ms over the test frame"),
            Weakness::FewCores(n) => write!(f, "the device has only {n} cores"),
            Weakness::LittleMemory(gb) => write!(f, "the device has only {gb} GB of memory"),
            Weakness::SlowJavaScript(score) => {
                write!(f, "JavaScript runs slowly ({score:.0} Mop/s)")
            }
        }
    }
}

/// The classes of the decision table, from a profile.
#[derive(Clone, Debug, PartialEq)]
pub struct Hardware {
    /// WebGL 2: the viewer (three.js) and the shaders need it.
    pub draws_3d: bool,
    /// Empty for strong hardware.
    pub weaknesses: Vec<Weakness>,
    pub good_bandwidth: bool,
}

impl Hardware {
    pub fn assess(p: &Profile) -> Hardware {
        let mut weaknesses = Vec::new();
        if let Some(name) = p.software_renderer() {
            weaknesses.push(Weakness::SoftwareRenderer(name));
        }
        if p.gpu_frame_ms > WEAK_GPU_FRAME_MS {
            weaknesses.push(Weakness::SlowGpu(p.gpu_frame_ms));
        }
        if p.cores < WEAK_CORES {
            weaknesses.push(Weakness::FewCores(p.cores));
        }
        if p.memory_gb < WEAK_MEMORY_GB {
            weaknesses.push(Weakness::LittleMemory(p.memory_gb));
        }
        if p.js_score < WEAK_JS_SCORE {
            weaknesses.push(Weakness::SlowJavaScript(p.js_score));
        }
        Hardware { draws_3d: p.webgl >= 2, weaknesses, good_bandwidth: p.bandwidth_mbps >= GOOD_BANDWIDTH_MBPS }
    }

    pub fn strong(&self) -> bool {
        self.weaknesses.is_empty()
    }
}

/// The profile as sent: every field optional.
#[derive(Default, Deserialize)]
struct RawProfile {
    webgl: Option<u8>,
    renderer: Option<String>,
    bandwidth_mbps: Option<f64>,
    latency_ms: Option<f64>,
    cores: Option<u32>,
    memory_gb: Option<f64>,
    device: Option<Device>,
    gpu_frame_ms: Option<f64>,
    js_score: Option<f64>,
    screen_width: Option<u32>,
    screen_height: Option<u32>,
    pixel_ratio: Option<f64>,
    os: Option<String>,
    browser: Option<String>,
}

/// The longest renderer, OS or browser string kept; longer ones are cut.
const MAX_TEXT: usize = 200;
/// The largest screen side taken, in CSS pixels.
const MAX_SCREEN: u32 = 16_384;

impl TryFrom<RawProfile> for Profile {
    type Error = String;

    fn try_from(raw: RawProfile) -> Result<Profile, String> {
        let webgl = raw.webgl.unwrap_or(0);
        if webgl > 2 {
            return Err(format!("`webgl` must be 0, 1 or 2, not {webgl}"));
        }
        let screen = |name: &str, value: Option<u32>, default: u32| match value.unwrap_or(default) {
            v @ 1..=MAX_SCREEN => Ok(v),
            v => Err(format!("`{name}` must be 1 to {MAX_SCREEN} CSS pixels, not {v}")),
        };
        let device = raw.device.unwrap_or(Device::Desktop);
        let (width, height) = device.typical_screen();
        let cores = raw.cores.unwrap_or(2);
        if cores == 0 {
            return Err("`cores` must be at least 1".into());
        }
        Ok(Profile {
            webgl,
            renderer: text(raw.renderer),
            bandwidth_mbps: positive("bandwidth_mbps", raw.bandwidth_mbps, 1.0)?,
            latency_ms: at_least_zero("latency_ms", raw.latency_ms, 150.0)?,
            cores,
            memory_gb: positive("memory_gb", raw.memory_gb, 1.0)?,
            device,
            gpu_frame_ms: positive("gpu_frame_ms", raw.gpu_frame_ms, 100.0)?,
            js_score: positive("js_score", raw.js_score, 20.0)?,
            screen_width: screen("screen_width", raw.screen_width, width)?,
            screen_height: screen("screen_height", raw.screen_height, height)?,
            pixel_ratio: match positive("pixel_ratio", raw.pixel_ratio, 1.0)? {
                r if r <= 8.0 => r,
                r => return Err(format!("`pixel_ratio` must be at most 8, not {r}")),
            },
            os: text(raw.os),
            browser: text(raw.browser),
        })
    }
}

fn text(value: Option<String>) -> String {
    value.unwrap_or_default().chars().take(MAX_TEXT).collect()
}

fn positive(name: &str, value: Option<f64>, default: f64) -> Result<f64, String> {
    match value.unwrap_or(default) {
        v if v.is_finite() && v > 0.0 => Ok(v),
        v => Err(format!("`{name}` must be a positive number, not {v}")),
    }
}

fn at_least_zero(name: &str, value: Option<f64>, default: f64) -> Result<f64, String> {
    match value.unwrap_or(default) {
        v if v.is_finite() && v >= 0.0 => Ok(v),
        v => Err(format!("`{name}` must be zero or a positive number, not {v}")),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(json: &str) -> Result<Profile, String> {
        serde_json::from_str(json).map_err(|e| e.to_string())
    }

    #[test]
    fn missing_and_null_fields_take_the_weak_defaults() {
        let p = parse(r#"{"webgl": null, "device": null}"#).unwrap();
        assert_eq!(p, Profile::default());
        assert_eq!((p.webgl, p.cores, p.bandwidth_mbps, p.device), (0, 2, 1.0, Device::Desktop));
        assert_eq!((p.screen_width, p.screen_height), (1280, 720));
        let phone = parse(r#"{"device": "mobile", "screen_height": 800}"#).unwrap();
        assert_eq!((phone.screen_width, phone.screen_height), (390, 800));
        let hw = Hardware::assess(&p);
        assert!(!hw.draws_3d && !hw.strong() && !hw.good_bandwidth);
    }

    #[test]
    fn a_full_profile_reads_back_as_sent() {
        let p = parse(
            r#"{"webgl": 2, "renderer": "ANGLE (NVIDIA GeForce RTX 3060)", "bandwidth_mbps": 50,
                "latency_ms": 12, "cores": 8, "memory_gb": 8, "device": "tablet", "gpu_frame_ms": 3,
                "js_score": 400, "screen_width": 1920, "screen_height": 1080, "pixel_ratio": 2,
                "os": "Linux", "browser": "Chromium 140", "extra": [1, 2]}"#,
        )
        .unwrap();
        assert_eq!((p.webgl, p.device, p.cores, p.pixel_ratio), (2, Device::Tablet, 8, 2.0));
        assert_eq!(p.viewer_pixels(), 1920.0 * 1080.0 * 4.0 * 0.5);
        let again: Profile = serde_json::from_value(serde_json::to_value(&p).unwrap()).unwrap();
        assert_eq!(again, p);
        assert!(Hardware::assess(&p).strong());
    }

    #[test]
    fn bad_values_are_refused_by_name() {
        for (json, field) in [
            (r#"{"webgl": 3}"#, "webgl"),
            (r#"{"bandwidth_mbps": 0}"#, "bandwidth_mbps"),
            (r#"{"latency_ms": -1}"#, "latency_ms"),
            (r#"{"cores": 0}"#, "cores"),
            (r#"{"pixel_ratio": 40}"#, "pixel_ratio"),
            (r#"{"screen_width": 0}"#, "screen_width"),
            (r#"{"device": "fridge"}"#, "fridge"),
            (r#"{"js_score": "fast"}"#, "fast"),
        ] {
            let error = parse(json).unwrap_err();
            assert!(error.contains(field), "{json}: {error}");
        }
    }

    #[test]
    fn software_renderers_and_slow_parts_are_weak() {
        let strong =
            Profile { webgl: 2, cores: 8, memory_gb: 8.0, gpu_frame_ms: 2.0, js_score: 300.0, ..Profile::default() };
        assert!(Hardware::assess(&strong).strong());
        let swiftshader = Profile {
            renderer: "ANGLE (Google, Vulkan 1.3.0 (SwiftShader Device (Subzero) (0x0000C0DE)), SwiftShader driver)"
                .into(),
            ..strong.clone()
        };
        assert_eq!(Hardware::assess(&swiftshader).weaknesses, [Weakness::SoftwareRenderer("swiftshader")]);
        let llvmpipe = Profile { renderer: "llvmpipe (LLVM 15.0.6, 256 bits)".into(), ..strong.clone() };
        assert_eq!(Hardware::assess(&llvmpipe).weaknesses, [Weakness::SoftwareRenderer("llvmpipe")]);
        for weak in [
            Profile { gpu_frame_ms: 60.0, ..strong.clone() },
            Profile { cores: 2, ..strong.clone() },
            Profile { memory_gb: 1.0, ..strong.clone() },
            Profile { js_score: 10.0, ..strong.clone() },
        ] {
            assert_eq!(Hardware::assess(&weak).weaknesses.len(), 1, "{weak:?}");
        }
    }
}
