//! The scene an image request names, the same for `/api/render`, `/api/slides` and
//! `/api/live`: the model as every evaluation names it ([`ModelChoice`]) and the plane of a
//! cross-section.

use render::Cut;
use serde::Deserialize;

use crate::app::SharedState;
use crate::error::ApiError;
use crate::eval::imaging::z_axis;
use crate::eval::model::ModelRequest;
use crate::model_choice::ModelChoice;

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

/// A scene ready to compile: the model request and the cut.
pub(crate) struct Scene {
    pub(crate) model: ModelRequest,
    pub(crate) cut: Option<Cut>,
}

impl SceneRequest {
    /// The model to draw ([`ModelChoice::resolve`]) and the cut.
    pub(crate) async fn resolve(&self, state: &SharedState) -> Result<Scene, ApiError> {
        let model = self.model.resolve(state).await?;
        Ok(Scene { model, cut: self.plane.map(|p| Cut { point: p.point, normal: p.normal }) })
    }
}
