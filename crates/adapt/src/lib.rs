//! wrmr's adaptive delivery engine, pure and without I/O: from a client's measured
//! [`Profile`] and a model's [`ModelCost`] to the [`Mode`] it is shown in. [`policy`] holds
//! the classic decision table and the choice by [`estimate`]d time to the first good frame,
//! each with its reason in plain words; [`Decider`] adds hysteresis and the user's override
//! for a session. Either offers only the modes [`Allowed`] (those a model's owner lets a viewer
//! have), and says so in its reason.
//!
//! ```
//! use adapt::{decide, Mode, ModelCost, Profile};
//! let phone_without_webgl: Profile = serde_json::from_str(r#"{"webgl": 0, "device": "mobile"}"#).unwrap();
//! let cost = ModelCost {
//!     tape_ops: 300, shape_ops: 200, attributes: 3, mesh_resolution: 96, mesh_triangles: 100_000,
//!     mesh_bytes: 2_600_000, js_bytes: Some(30_000), shader_bytes: Some(14_000),
//!     server_mesh_ms: 150.0, server_render_ms_per_mpx: 400.0,
//! };
//! let decision = decide(&phone_without_webgl, &cost);
//! assert_eq!(decision.mode, Mode::ServerImages);
//! assert!(decision.reason.starts_with("WebGL is not available, so the server sends pictures"));
//! ```

pub mod allowed;
pub mod cost;
pub mod decider;
pub mod estimate;
pub mod mode;
pub mod policy;
pub mod profile;

pub use allowed::Allowed;
pub use cost::ModelCost;
pub use decider::{Decider, Update};
pub use estimate::{Estimate, Estimates};
pub use mode::Mode;
pub use policy::{decide, decide_within, Decision};
pub use profile::{Device, Profile};
