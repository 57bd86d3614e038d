//! How a request names its model, and the one place such a name becomes the evaluation
//! layer's [`ModelRequest`]: [`ModelChoice`], for the routes that take `source` (its text) or
//! `model` (a saved model's id, its latest version) with the parameter values and the object
//! (`/api/adapt`, the session, the image routes), and [`SourceChoice`], for those that take
//! the text only (mesh, export, slice, convert).

use serde::Deserialize;

use crate::app::SharedState;
use crate::error::ApiError;
use crate::eval::model::ModelRequest;
use crate::store::ModelId;

#[derive(Clone, Debug, Default, Deserialize, PartialEq)]
pub(crate) struct ModelChoice {
    #[serde(default)]
    source: Option<String>,
    #[serde(default)]
    model: Option<ModelId>,
    #[serde(default)]
    params: Option<Vec<f64>>,
    #[serde(default)]
    object: Option<String>,
}

/// A model given by its text.
#[derive(Debug, Deserialize)]
pub(crate) struct SourceChoice {
    source: String,
    #[serde(default)]
    params: Option<Vec<f64>>,
    #[serde(default)]
    object: Option<String>,
}

impl From<SourceChoice> for ModelChoice {
    fn from(c: SourceChoice) -> ModelChoice {
        ModelChoice { source: Some(c.source), model: None, params: c.params, object: c.object }
    }
}

impl SourceChoice {
    pub(crate) fn new(source: String, params: Option<Vec<f64>>, object: Option<String>) -> SourceChoice {
        SourceChoice { source, params, object }
    }

    /// [`ModelChoice::resolve`] of the text.
    pub(crate) async fn resolve(self, state: &SharedState) -> Result<ModelRequest, ApiError> {
        ModelChoice::from(self).resolve(state).await
    }
}

impl ModelChoice {
    /// The model to evaluate: the source given or the saved model's latest version. 422 for
    /// both or neither of `source` and `model` (the request's shape is wrong), 404 for no such
    /// saved model, 413 for a source past the limit.
    pub(crate) async fn resolve(&self, state: &SharedState) -> Result<ModelRequest, ApiError> {
        let source = match (&self.source, self.model) {
            (Some(source), None) => source.clone(),
            (None, Some(id)) => {
                let latest = state.store.run(move |store| store.latest(id)).await?;
                latest.ok_or_else(|| ApiError::not_found(format!("there is no model {id}")))?.source
            }
            (None, None) => {
                return Err(ApiError::invalid(
                    "name the model: give `source` (its text) or `model` (a saved model's id)",
                ))
            }
            (Some(_), Some(_)) => return Err(ApiError::invalid("give either `source` or `model`, not both")),
        };
        Ok(ModelRequest::new(source, self.params.clone(), self.object.clone(), state.source_bytes)?)
    }
}
