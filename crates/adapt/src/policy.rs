//! The choice of a mode: the classic decision table ([`classic`]) over the hardware classes,
//! and beyond it the estimates: of the modes the client can run and that suit it, the table's
//! choice stands unless another is clearly faster ([`TABLE_MARGIN`], by
//! [`Estimates::score`]), and then the fastest wins. Only the modes [`Allowed`] are offered
//! (a mode the model's owner does not allow cannot run). Every choice comes with its reason in
//! plain words.

use serde::Serialize;

use crate::allowed::Allowed;
use crate::cost::ModelCost;
use crate::estimate::{Estimate, Estimates, MESH_MEMORY_SHARE, RAYMARCH_FRAME_BUDGET_MS};
use crate::mode::Mode;
use crate::profile::{Hardware, Profile};

/// Another mode replaces the table's when it is estimated this many times faster.
pub const TABLE_MARGIN: f64 = 1.5;

/// The classic policy: no 3-D -> pictures; weak hardware -> the server meshes; strong
/// hardware with a good link -> the browser meshes; with a slow link -> the browser
/// ray-marches, so only the tiny shader crosses the network.
pub fn classic(hw: &Hardware) -> Mode {
    match (hw.draws_3d, hw.strong(), hw.good_bandwidth) {
        (false, _, _) => Mode::ServerImages,
        (true, false, _) => Mode::ServerMesh,
        (true, true, true) => Mode::ClientMesh,
        (true, true, false) => Mode::ClientRaymarch,
    }
}

/// Whether a mode can run on a client, and whether it suits it.
#[derive(Clone, Debug, PartialEq)]
pub enum Fit {
    Suitable,
    /// It can run, but should not be chosen: why.
    Unsuitable(String),
    /// It cannot run: why.
    Impossible(String),
}

/// A decision: the mode, why, and every mode's estimated time to the first good frame.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Decision {
    pub mode: Mode,
    pub reason: String,
    pub estimates: Estimates,
}

/// One profile and model, assessed: the classes, the estimates and each mode's fit.
pub struct Assessment {
    pub profile: Profile,
    pub hardware: Hardware,
    pub estimates: Estimates,
    pub fits: [Fit; 4],
    pub allowed: Allowed,
    /// The table's mode and the one chosen.
    pub classic: Mode,
    pub chosen: Mode,
}

impl Assessment {
    /// Every mode offered.
    pub fn new(profile: &Profile, cost: &ModelCost) -> Assessment {
        Assessment::within(profile, cost, &Allowed::all())
    }

    /// Only the `allowed` modes offered.
    pub fn within(profile: &Profile, cost: &ModelCost, allowed: &Allowed) -> Assessment {
        let hardware = Hardware::assess(profile);
        let estimates = Estimates::of(profile, cost);
        let fits = Mode::ALL.map(|mode| match allowed.restriction().filter(|_| !allowed.allows(mode)) {
            Some(restriction) => Fit::Impossible(restriction),
            None => fit(mode, profile, &hardware, cost, &estimates),
        });
        let classic = classic(&hardware);
        let suitable = |m: Mode| fits[m.index()] == Fit::Suitable;
        let fastest = Mode::ALL
            .into_iter()
            .filter(|&m| suitable(m))
            .min_by(|a, b| estimates.score(*a).total_cmp(&estimates.score(*b)))
            .unwrap_or(Mode::ServerImages);
        let chosen = if suitable(classic) && estimates.score(classic) <= TABLE_MARGIN * estimates.score(fastest) {
            classic
        } else {
            fastest
        };
        Assessment { profile: profile.clone(), hardware, estimates, fits, allowed: allowed.clone(), classic, chosen }
    }

    pub fn fit(&self, mode: Mode) -> &Fit {
        &self.fits[mode.index()]
    }

    pub fn decision(&self) -> Decision {
        self.decision_for(self.chosen, self.reason(self.chosen))
    }

    pub fn decision_for(&self, mode: Mode, reason: String) -> Decision {
        Decision { mode, reason, estimates: self.estimates.clone() }
    }

    /// Why the chosen mode is the right one for this client, in a sentence; for another
    /// mode, what it would do here. When the owner allows only some modes, it says so.
    pub fn reason(&self, mode: Mode) -> String {
        let reason = self.unrestricted_reason(mode);
        match self.allowed.restriction() {
            Some(restriction) if !reason.to_lowercase().contains(&restriction) => {
                format!("{reason} {}.", capitalise(&restriction))
            }
            _ => reason,
        }
    }

    fn unrestricted_reason(&self, mode: Mode) -> String {
        let hw = &self.hardware;
        let how = self.how(mode);
        if mode == Mode::ServerImages && !hw.draws_3d {
            let why = if self.profile.webgl == 1 {
                "Only WebGL 1 is available and the 3-D viewer needs WebGL 2"
            } else {
                "WebGL is not available"
            };
            return format!("{why}, so {}: {how}.", mode.describe());
        }
        if mode != self.chosen {
            return format!("{}: {how}.", capitalise(mode.describe()));
        }
        if mode == self.classic {
            let why = match (hw.strong(), hw.good_bandwidth) {
                (false, _) => capitalise(&join(&hw.weaknesses)),
                (true, good) => format!(
                    "The hardware is strong and the link is {} ({})",
                    if good { "fast" } else { "slow" },
                    mbps(self.profile.bandwidth_mbps)
                ),
            };
            return format!("{why}, so {}: {how}.", mode.describe());
        }
        match self.fit(self.classic) {
            Fit::Suitable if !hw.strong() => format!(
                "{}, so the work stays on the server, and {}, clearly the fastest here: {how} ({} for {}).",
                capitalise(&join(&hw.weaknesses)),
                mode.describe(),
                duration(self.estimates.ms(self.classic)),
                self.classic
            ),
            Fit::Suitable => format!(
                "{}, clearly the fastest here: {how} ({} for {}).",
                capitalise(mode.describe()),
                duration(self.estimates.ms(self.classic)),
                self.classic
            ),
            Fit::Unsuitable(why) | Fit::Impossible(why) => {
                format!("{}, so {}: {how}.", capitalise(why), mode.describe())
            }
        }
    }

    /// What the mode moves and computes here, and when the first frame comes.
    fn how(&self, mode: Mode) -> String {
        let Some(e) = self.estimates.get(mode) else {
            return "it cannot run here".into();
        };
        let link = mbps(self.profile.bandwidth_mbps);
        let Estimate { total_ms, bytes, frame_ms, .. } = e;
        let first = duration(total_ms);
        match mode {
            Mode::ServerImages => format!("each {} picture crosses the {link} link, the first in {first}", size(bytes)),
            Mode::ServerMesh => format!("the {} mesh crosses the {link} link, the first frame in {first}", size(bytes)),
            Mode::ClientMesh => format!(
                "its {} module crosses the {link} link and meshes in {}, the first frame in {first}",
                size(bytes),
                duration(frame_ms)
            ),
            Mode::ClientRaymarch => format!(
                "only {} cross the {link} link and the GPU draws a frame in {}, the first in {first}",
                size(bytes),
                duration(frame_ms)
            ),
        }
    }
}

/// The decision for one profile and model, without history.
pub fn decide(profile: &Profile, cost: &ModelCost) -> Decision {
    Assessment::new(profile, cost).decision()
}

/// [`decide`] among the `allowed` modes only.
pub fn decide_within(profile: &Profile, cost: &ModelCost, allowed: &Allowed) -> Decision {
    Assessment::within(profile, cost, allowed).decision()
}

fn fit(mode: Mode, profile: &Profile, hw: &Hardware, cost: &ModelCost, estimates: &Estimates) -> Fit {
    if mode == Mode::ServerImages {
        return Fit::Suitable;
    }
    if estimates.get(mode).is_none() {
        return Fit::Impossible(if !hw.draws_3d {
            "the browser cannot draw 3-D (no WebGL 2)".into()
        } else if mode == Mode::ClientMesh {
            "the model cannot be written in JavaScript yet".into()
        } else {
            "the model cannot be written as a shader yet".into()
        });
    }
    let mesh_memory = 3.0 * cost.mesh_bytes as f64;
    if matches!(mode, Mode::ServerMesh | Mode::ClientMesh) && mesh_memory > MESH_MEMORY_SHARE * profile.memory_gb * 1e9
    {
        return Fit::Unsuitable(format!(
            "the {} mesh is too big for {} GB of memory",
            size(cost.mesh_bytes as f64),
            profile.memory_gb
        ));
    }
    if matches!(mode, Mode::ClientMesh | Mode::ClientRaymarch) && !hw.strong() {
        return Fit::Unsuitable(join(&hw.weaknesses));
    }
    let frame = estimates.get(mode).map_or(0.0, |e| e.frame_ms);
    if mode == Mode::ClientRaymarch && frame > RAYMARCH_FRAME_BUDGET_MS {
        return Fit::Unsuitable(format!("the GPU would take {} a frame to ray-march this model", duration(frame)));
    }
    Fit::Suitable
}

fn join(items: &[impl ToString]) -> String {
    let items: Vec<String> = items.iter().map(ToString::to_string).collect();
    match items.split_last() {
        None => String::new(),
        Some((last, [])) => last.clone(),
        Some((last, rest)) => format!("{} and {last}", rest.join(", ")),
    }
}

fn capitalise(text: &str) -> String {
    let mut chars = text.chars();
    chars.next().map_or_else(String::new, |c| c.to_uppercase().chain(chars).collect())
}

/// `14 kB`, `2.6 MB`.
fn size(bytes: f64) -> String {
    if bytes < 1e6 {
        format!("{:.0} kB", (bytes / 1e3).max(1.0))
    } else {
        format!("{:.1} MB", bytes / 1e6)
    }
}

/// `9 ms`, `2.3 s`.
pub(crate) fn duration(ms: f64) -> String {
    if ms < 1000.0 {
        format!("{ms:.0} ms")
    } else {
        format!("{:.1} s", ms / 1000.0)
    }
}

/// `1 Mbit/s`, `0.5 Mbit/s`.
fn mbps(value: f64) -> String {
    if value >= 10.0 || value.fract() == 0.0 {
        format!("{value:.0} Mbit/s")
    } else {
        format!("{value:.1} Mbit/s")
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::estimate::tests::{strong, typical};

    fn weak(p: Profile) -> Profile {
        Profile { renderer: "ANGLE (Google, Vulkan 1.3.0 (SwiftShader Device (Subzero)))".into(), ..p }
    }

    #[test]
    fn the_decision_table_in_all_eight_combinations() {
        for draws_3d in [false, true] {
            for is_strong in [false, true] {
                for good in [false, true] {
                    let mut p = Profile { webgl: if draws_3d { 2 } else { 0 }, ..strong() };
                    p.bandwidth_mbps = if good { 20.0 } else { 1.0 };
                    if !is_strong {
                        p = weak(p);
                    }
                    let hw = Hardware::assess(&p);
                    assert_eq!((hw.draws_3d, hw.strong(), hw.good_bandwidth), (draws_3d, is_strong, good));
                    let expected = match (draws_3d, is_strong, good) {
                        (false, _, _) => Mode::ServerImages,
                        (true, false, _) => Mode::ServerMesh,
                        (true, true, true) => Mode::ClientMesh,
                        (true, true, false) => Mode::ClientRaymarch,
                    };
                    assert_eq!(classic(&hw), expected, "3D {draws_3d}, strong {is_strong}, good link {good}");
                }
            }
        }
    }

    #[test]
    fn no_webgl_means_pictures_in_plain_words() {
        for webgl in [0, 1] {
            let d = decide(&Profile { webgl, ..strong() }, &typical());
            assert_eq!(d.mode, Mode::ServerImages);
            let expected =
                if webgl == 0 { "WebGL is not available, so the server sends pictures" } else { "Only WebGL 1" };
            assert!(d.reason.starts_with(expected), "{}", d.reason);
        }
    }

    #[test]
    fn weak_hardware_gets_the_servers_mesh_and_says_why() {
        let d = decide(&weak(Profile { bandwidth_mbps: 20.0, ..strong() }), &typical());
        assert_eq!(d.mode, Mode::ServerMesh);
        assert!(
            d.reason.starts_with("The GPU is a software renderer (swiftshader), so the server makes the mesh"),
            "{}",
            d.reason
        );
        // Pictures win over a slow link when the mesh is big, and the reason still says why
        // the browser does not do the work.
        let slow = decide(&weak(Profile { bandwidth_mbps: 0.5, ..strong() }), &typical());
        assert_eq!(slow.mode, Mode::ServerImages, "{}", slow.reason);
        assert!(
            slow.reason.starts_with("The GPU is a software renderer (swiftshader), so the work stays on the server, and the server sends pictures, clearly the fastest here: each 115 kB picture crosses the 0.5 Mbit/s link"),
            "{}",
            slow.reason
        );
    }

    #[test]
    fn a_strong_client_on_a_slow_link_ray_marches() {
        let d = decide(&Profile { bandwidth_mbps: 1.0, ..strong() }, &typical());
        assert_eq!(d.mode, Mode::ClientRaymarch);
        assert!(d.reason.contains("only 14 kB cross the 1 Mbit/s link and the GPU draws a frame in"), "{}", d.reason);
    }

    #[test]
    fn the_estimates_overrule_the_table_when_clearly_faster() {
        // Strong and a good link: the table says client-mesh, but a slow JavaScript engine
        // and a model that cannot become a shader change the ranking.
        let good = Profile { bandwidth_mbps: 20.0, ..strong() };
        assert_eq!(classic(&Hardware::assess(&good)), Mode::ClientMesh);
        let heavy = ModelCost { tape_ops: 20_000, shader_bytes: None, ..typical() };
        let d = decide(&good, &heavy);
        assert_eq!(d.mode, Mode::ServerMesh, "{}", d.reason);
        assert!(d.reason.contains("clearly the fastest here"), "{}", d.reason);
        // A model JavaScript cannot run leaves ray marching even on a good link.
        let no_js = decide(&good, &ModelCost { js_bytes: None, ..typical() });
        assert_eq!(no_js.mode, Mode::ClientRaymarch, "{}", no_js.reason);
        assert!(no_js.reason.starts_with("The model cannot be written in JavaScript yet"), "{}", no_js.reason);
    }

    #[test]
    fn ray_marching_a_model_too_heavy_for_the_gpu_is_unsuitable() {
        let p = Profile { bandwidth_mbps: 1.0, gpu_frame_ms: 20.0, ..strong() };
        let a = Assessment::new(&p, &ModelCost { shape_ops: 5000, ..typical() });
        assert!(matches!(a.fit(Mode::ClientRaymarch), Fit::Unsuitable(why) if why.contains("a frame")));
        assert_ne!(a.chosen, Mode::ClientRaymarch);
    }

    #[test]
    fn the_chosen_mode_is_never_much_slower_than_the_fastest_suitable() {
        for mbps in [0.5, 1.0, 2.0, 4.0, 8.0, 14.0, 50.0] {
            for p in [Profile { bandwidth_mbps: mbps, ..strong() }, weak(Profile { bandwidth_mbps: mbps, ..strong() })]
            {
                let a = Assessment::new(&p, &typical());
                let best = Mode::ALL
                    .into_iter()
                    .filter(|&m| *a.fit(m) == Fit::Suitable)
                    .map(|m| a.estimates.score(m))
                    .fold(f64::INFINITY, f64::min);
                assert!(a.estimates.score(a.chosen) <= TABLE_MARGIN * best, "{mbps} Mbit/s: {}", a.reason(a.chosen));
            }
        }
    }

    #[test]
    fn numbers_read_as_people_write_them() {
        assert_eq!((size(14_000.0), size(2_600_000.0)), ("14 kB".to_string(), "2.6 MB".to_string()));
        assert_eq!((duration(9.2), duration(2300.0)), ("9 ms".to_string(), "2.3 s".to_string()));
        assert_eq!(
            (mbps(1.0), mbps(0.5), mbps(14.2)),
            ("1 Mbit/s".to_string(), "0.5 Mbit/s".to_string(), "14 Mbit/s".to_string())
        );
        assert_eq!(join(&["a", "b", "c"]), "a, b and c");
    }
}
