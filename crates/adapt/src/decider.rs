//! Decisions over time for one client: the [`Decider`] holds the current mode and leaves it
//! only when another is clearly better ([`Decider::MARGIN`] faster, or the current one no
//! longer suits the client) for [`Decider::CONFIRMATIONS`] profiles in a row, so noisy
//! measurements do not make the viewer flap; it leaves at once when the current mode becomes
//! impossible. A user's override pins the mode while it can run. Only the modes the model's
//! owner allows ([`Decider::set_allowed`]) are offered.

use crate::allowed::Allowed;
use crate::cost::ModelCost;
use crate::mode::Mode;
use crate::policy::{Assessment, Decision, Fit};
use crate::profile::Profile;

/// A decision and whether it changed the mode.
#[derive(Clone, Debug, PartialEq)]
pub struct Update {
    pub decision: Decision,
    pub switched: bool,
}

#[derive(Clone, Debug, Default)]
pub struct Decider {
    current: Option<Mode>,
    /// A better mode seen in the last profiles, and how many in a row.
    pending: Option<(Mode, u32)>,
    pinned: Option<Mode>,
    allowed: Allowed,
    /// The next decision takes the best mode at once (the override was just lifted).
    fresh: bool,
}

impl Decider {
    /// A challenger must be estimated at least this much faster than the current mode.
    pub const MARGIN: f64 = 0.25;
    /// Profiles in a row that must agree before the mode changes.
    pub const CONFIRMATIONS: u32 = 3;

    pub fn new() -> Decider {
        Decider::default()
    }

    /// Pins `mode` (the user chose it), or with `None` goes back to deciding, at once.
    pub fn set_override(&mut self, mode: Option<Mode>) {
        self.fresh = self.pinned.is_some() && mode.is_none();
        self.pinned = mode;
        self.pending = None;
    }

    /// Offers only `allowed` modes from the next decision on (those of the model shown); a
    /// current mode left out is left at once.
    pub fn set_allowed(&mut self, allowed: Allowed) {
        self.allowed = allowed;
    }

    /// The decision for the latest profile and model.
    pub fn update(&mut self, profile: &Profile, cost: &ModelCost) -> Update {
        let a = Assessment::within(profile, cost, &self.allowed);
        let (mode, reason) = self.next(&a);
        let switched = self.current != Some(mode);
        self.current = Some(mode);
        Update { decision: a.decision_for(mode, reason), switched }
    }

    fn next(&mut self, a: &Assessment) -> (Mode, String) {
        if let Some(pin) = self.pinned {
            return match a.fit(pin) {
                Fit::Impossible(why) => (a.chosen, format!("You chose {pin}, but {why}. {}", a.reason(a.chosen))),
                _ => (pin, format!("You chose {pin}: {}", lower_first(&a.reason(pin)))),
            };
        }
        let target = a.chosen;
        let fresh = std::mem::take(&mut self.fresh);
        let Some(current) = self.current.filter(|&m| !fresh && !matches!(a.fit(m), Fit::Impossible(_))) else {
            self.pending = None;
            return (target, a.reason(target));
        };
        if target == current {
            self.pending = None;
            return (current, a.reason(current));
        }
        let clearly_better = *a.fit(current) != Fit::Suitable
            || a.estimates.score(target) < (1.0 - Decider::MARGIN) * a.estimates.score(current);
        if !clearly_better {
            self.pending = None;
            return (current, a.reason(current));
        }
        let seen = match self.pending {
            Some((mode, n)) if mode == target => n + 1,
            _ => 1,
        };
        if seen >= Decider::CONFIRMATIONS {
            self.pending = None;
            return (target, a.reason(target));
        }
        self.pending = Some((target, seen));
        let waiting = format!(
            " {target} looks better ({}); it takes over if that lasts.",
            crate::policy::duration(a.estimates.ms(target))
        );
        (current, a.reason(current) + &waiting)
    }
}

fn lower_first(text: &str) -> String {
    let mut chars = text.chars();
    chars.next().map_or_else(String::new, |c| c.to_lowercase().chain(chars).collect())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::estimate::tests::{strong, typical};

    fn at(mbps: f64) -> Profile {
        Profile { bandwidth_mbps: mbps, ..strong() }
    }

    #[test]
    fn the_first_profile_decides_at_once() {
        let mut d = Decider::new();
        let first = d.update(&at(1.0), &typical());
        assert!(first.switched);
        assert_eq!(first.decision.mode, Mode::ClientRaymarch);
        let again = d.update(&at(1.0), &typical());
        assert!(!again.switched);
        assert_eq!(again.decision, first.decision);
    }

    #[test]
    fn alternating_noisy_profiles_do_not_flap() {
        // Pictures over a 0.5 Mbit/s link for a weak client, the server's mesh over 20: a
        // measurement that jumps between the two every time must not move the mode.
        let weak = |mbps: f64| Profile { renderer: "llvmpipe".into(), ..at(mbps) };
        let cost = typical();
        assert_ne!(Assessment::new(&weak(0.5), &cost).chosen, Assessment::new(&weak(20.0), &cost).chosen);
        let mut d = Decider::new();
        let first = d.update(&weak(20.0), &cost).decision.mode;
        for i in 0..20 {
            let u = d.update(&weak(if i % 2 == 0 { 0.5 } else { 20.0 }), &cost);
            assert!(!u.switched, "profile {i}: {}", u.decision.reason);
            assert_eq!(u.decision.mode, first);
        }
    }

    #[test]
    fn a_lasting_change_switches_after_the_confirmations() {
        let weak = |mbps: f64| Profile { renderer: "llvmpipe".into(), ..at(mbps) };
        let cost = typical();
        let mut d = Decider::new();
        assert_eq!(d.update(&weak(20.0), &cost).decision.mode, Mode::ServerMesh);
        for n in 1..Decider::CONFIRMATIONS {
            let u = d.update(&weak(0.5), &cost);
            assert!(!u.switched, "after {n}");
            assert_eq!(u.decision.mode, Mode::ServerMesh);
            assert!(u.decision.reason.contains("server-images looks better"), "{}", u.decision.reason);
        }
        let u = d.update(&weak(0.5), &cost);
        assert!(u.switched);
        assert_eq!(u.decision.mode, Mode::ServerImages);
    }

    #[test]
    fn a_small_advantage_does_not_switch() {
        let cost = typical();
        let mut d = Decider::new();
        let start = d.update(&at(1.0), &cost).decision;
        assert_eq!(start.mode, Mode::ClientRaymarch);
        // The link gets a little faster: ray marching stays best, nothing moves however long.
        for _ in 0..10 {
            assert!(!d.update(&at(1.3), &cost).switched);
        }
    }

    #[test]
    fn losing_webgl_switches_at_once() {
        let mut d = Decider::new();
        assert_eq!(d.update(&at(1.0), &typical()).decision.mode, Mode::ClientRaymarch);
        let u = d.update(&Profile { webgl: 0, ..at(1.0) }, &typical());
        assert!(u.switched);
        assert_eq!(u.decision.mode, Mode::ServerImages);
    }

    #[test]
    fn an_override_pins_the_mode_until_it_is_lifted() {
        let mut d = Decider::new();
        d.update(&at(1.0), &typical());
        d.set_override(Some(Mode::ServerMesh));
        let pinned = d.update(&at(1.0), &typical());
        assert!(pinned.switched);
        assert_eq!(pinned.decision.mode, Mode::ServerMesh);
        assert!(
            pinned.decision.reason.starts_with("You chose server-mesh: the server makes the mesh"),
            "{}",
            pinned.decision.reason
        );
        for mbps in [0.5, 100.0, 0.5] {
            assert_eq!(d.update(&at(mbps), &typical()).decision.mode, Mode::ServerMesh);
        }
        // An impossible choice is not followed, and says why.
        let u = d.update(&Profile { webgl: 0, ..at(1.0) }, &typical());
        assert_eq!(u.decision.mode, Mode::ServerImages);
        assert!(
            u.decision.reason.starts_with("You chose server-mesh, but the browser cannot draw 3-D"),
            "{}",
            u.decision.reason
        );
        d.set_override(None);
        assert_eq!(d.update(&at(1.0), &typical()).decision.mode, Mode::ClientRaymarch);
    }

    #[test]
    fn only_the_modes_the_owner_allows_are_offered_and_the_reason_says_so() {
        let mut d = Decider::new();
        assert_eq!(d.update(&at(1.0), &typical()).decision.mode, Mode::ClientRaymarch);
        // A viewer of a model whose owner allows pictures only: the current mode is left at
        // once, whatever the hardware.
        d.set_allowed(Allowed::only(&[], "server pictures"));
        let u = d.update(&at(1.0), &typical());
        assert!(u.switched);
        assert_eq!(u.decision.mode, Mode::ServerImages);
        assert!(
            u.decision.reason.starts_with("The owner allows server pictures only, so the server sends pictures"),
            "{}",
            u.decision.reason
        );
        // A choice the owner does not allow is not followed either, and says why.
        d.set_override(Some(Mode::ClientMesh));
        let pinned = d.update(&at(50.0), &typical());
        assert_eq!(pinned.decision.mode, Mode::ServerImages);
        assert!(
            pinned.decision.reason.starts_with("You chose client-mesh, but the owner allows server pictures only."),
            "{}",
            pinned.decision.reason
        );
        d.set_override(None);
        // Pictures and the part of the mesh facing the camera: a weak client on a good link
        // gets the server's mesh, and is told the owner limits it even where the limit did not
        // decide.
        d.set_allowed(Allowed::only(&[Mode::ServerMesh], "pictures and the part of the mesh facing the camera"));
        let weak = Profile { renderer: "llvmpipe".into(), ..at(20.0) };
        let u = d.update(&weak, &typical());
        assert_eq!(u.decision.mode, Mode::ServerMesh);
        assert!(
            u.decision.reason.ends_with("The owner allows pictures and the part of the mesh facing the camera only."),
            "{}",
            u.decision.reason
        );
        // On a slow link, where it would ray-march, it gets the best of what is allowed: after
        // the confirmations, pictures.
        let mut slow = d.update(&at(1.0), &typical());
        for _ in 1..Decider::CONFIRMATIONS {
            assert_eq!(slow.decision.mode, Mode::ServerMesh, "{}", slow.decision.reason);
            slow = d.update(&at(1.0), &typical());
        }
        assert!(slow.switched);
        assert_eq!(slow.decision.mode, Mode::ServerImages);
        assert!(slow
            .decision
            .reason
            .contains("The owner allows pictures and the part of the mesh facing the camera only"));
        // Everything allowed again: the client's best mode comes back.
        d.set_allowed(Allowed::all());
        for _ in 0..Decider::CONFIRMATIONS {
            d.update(&at(1.0), &typical());
        }
        let back = d.update(&at(1.0), &typical()).decision;
        assert_eq!(back.mode, Mode::ClientRaymarch);
        assert!(!back.reason.contains("owner"), "{}", back.reason);
    }
}
