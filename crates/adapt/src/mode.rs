//! The four ways wrmr can deliver a model to a browser.

use std::fmt;

use serde::{Deserialize, Serialize};

#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Mode {
    /// The server renders pictures; the browser only shows them.
    ServerImages,
    /// The server meshes the model; the browser draws the mesh.
    ServerMesh,
    /// The browser meshes the model with its JavaScript module and draws the mesh.
    ClientMesh,
    /// The browser ray-marches the model's GLSL shader.
    ClientRaymarch,
}

impl Mode {
    pub const ALL: [Mode; 4] = [Mode::ServerImages, Mode::ServerMesh, Mode::ClientMesh, Mode::ClientRaymarch];

    /// The name on the wire, `server-images` ...
    pub fn name(self) -> &'static str {
        match self {
            Mode::ServerImages => "server-images",
            Mode::ServerMesh => "server-mesh",
            Mode::ClientMesh => "client-mesh",
            Mode::ClientRaymarch => "client-raymarch",
        }
    }

    /// The mode named `name`, as on the wire.
    pub fn parse(name: &str) -> Option<Mode> {
        Mode::ALL.into_iter().find(|m| m.name() == name)
    }

    /// What the mode does, for sentences: "the server sends pictures".
    pub fn describe(self) -> &'static str {
        match self {
            Mode::ServerImages => "the server sends pictures",
            Mode::ServerMesh => "the server makes the mesh",
            Mode::ClientMesh => "the browser meshes the model itself",
            Mode::ClientRaymarch => "the browser ray-marches the model",
        }
    }

    pub(crate) fn index(self) -> usize {
        self as usize
    }
}

impl fmt::Display for Mode {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_round_trip_through_serde() {
        for mode in Mode::ALL {
            let json = serde_json::to_string(&mode).unwrap();
            assert_eq!(json, format!("\"{}\"", mode.name()));
            assert_eq!(serde_json::from_str::<Mode>(&json).unwrap(), mode);
            assert_eq!(Mode::parse(mode.name()), Some(mode));
        }
        assert_eq!(Mode::parse("client-magic"), None);
    }
}
