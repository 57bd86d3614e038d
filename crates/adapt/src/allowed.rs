//! The modes a client may be offered: all of them, or only those a model's owner lets its
//! viewers have (a protected model's viewer may get pictures only, or pictures and the part of
//! the mesh that faces the camera). A mode that is not allowed cannot run for this client,
//! whatever its hardware, and the reason says who decided: "the owner allows ... only".

use crate::mode::Mode;

#[derive(Clone, Debug, PartialEq)]
pub struct Allowed {
    modes: [bool; 4],
    /// What the owner allows, in words for the reason.
    what: String,
}

impl Default for Allowed {
    fn default() -> Allowed {
        Allowed::all()
    }
}

impl Allowed {
    /// Every mode.
    pub fn all() -> Allowed {
        Allowed { modes: [true; 4], what: "every mode".into() }
    }

    /// Only `modes`, which the reason names as `what` ("server pictures"). Server pictures are
    /// always among them: the one mode every client can run, and the one that delivers no
    /// geometry.
    pub fn only(modes: &[Mode], what: impl Into<String>) -> Allowed {
        let mut allowed = [false; 4];
        allowed[Mode::ServerImages.index()] = true;
        for mode in modes {
            allowed[mode.index()] = true;
        }
        Allowed { modes: allowed, what: what.into() }
    }

    pub fn allows(&self, mode: Mode) -> bool {
        self.modes[mode.index()]
    }

    /// Whether some mode is left out.
    pub fn is_restricted(&self) -> bool {
        self.modes.contains(&false)
    }

    /// The modes allowed, in [`Mode::ALL`]'s order.
    pub fn modes(&self) -> Vec<Mode> {
        Mode::ALL.into_iter().filter(|&m| self.allows(m)).collect()
    }

    /// "the owner allows server pictures only", when some mode is left out.
    pub fn restriction(&self) -> Option<String> {
        self.is_restricted().then(|| format!("the owner allows {} only", self.what))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn server_pictures_are_always_allowed_and_the_restriction_says_who() {
        let all = Allowed::all();
        assert!(Mode::ALL.iter().all(|&m| all.allows(m)));
        assert_eq!(all.restriction(), None);
        let pictures = Allowed::only(&[], "server pictures");
        assert_eq!(pictures.modes(), [Mode::ServerImages]);
        assert_eq!(pictures.restriction().as_deref(), Some("the owner allows server pictures only"));
        let partial = Allowed::only(&[Mode::ServerMesh], "pictures and the facing part of the mesh");
        assert_eq!(partial.modes(), [Mode::ServerImages, Mode::ServerMesh]);
        assert!(partial.is_restricted() && !partial.allows(Mode::ClientMesh));
        // Naming every mode restricts nothing.
        assert_eq!(Allowed::only(&Mode::ALL, "everything").restriction(), None);
    }
}
