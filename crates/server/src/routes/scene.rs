//! The scene an image request names, the same for `/api/render`, `/api/slides` and
//! `/api/live`: the model as every evaluation names it ([`ModelChoice`]) and the plane of a
//! cross-section. Pictures are what every protection lets a viewer have, so a scene asks no
//! more of the caller than that it may see the model.

use render::Cut;
use serde::Deserialize;

use crate::app::SharedState;
use crate::auth::Caller;
use crate::error::ApiError;
use crate::eval::imaging::z_axis;
use crate::model_choice::{Chosen, ModelChoice};

#[derive(Clone, Debug, Default, Deserialize, PartialEq)]
pub(crate) struct SceneRequest {
    #[serde(flatten)]
    model: ModelChoice,
    #[serde(default)]
    plane: Option<PlaneRequest>,
}

/// A cross-section as `/api/slice` takes it (`extent` and `resolution` are not needed here):
/// the part on the side the normal points to is cut away.
#[derive(Clone, Copy, Debug, Deserialize, PartialEq)]
struct PlaneRequest {
    #[serde(default)]
    point: [f64; 3],
    #[serde(default = "z_axis")]
    normal: [f64; 3],
}

/// A scene ready to compile: the model chosen and the cut.
pub(crate) struct Scene {
    pub(crate) chosen: Chosen,
    pub(crate) cut: Option<Cut>,
}

impl SceneRequest {
    /// The model to draw for `caller` ([`ModelChoice::resolve`]) and the cut.
    pub(crate) async fn resolve(&self, state: &SharedState, caller: &Caller) -> Result<Scene, ApiError> {
        let chosen = self.model.resolve(state, caller).await?;
        Ok(Scene { chosen, cut: self.plane.map(|p| Cut { point: p.point, normal: p.normal }) })
    }
}
