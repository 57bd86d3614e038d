//! How a request names its model, the same for every route that evaluates one (`/api/adapt`,
//! the session, the image routes): `source`, its text, or `model`, a saved model's id (its
//! latest version), with the parameter values and the object; and the one place such a choice
//! becomes a [`ModelRequest`].

use serde::Deserialize;

use crate::analysis::ModelRequest;
use crate::error::ApiError;
use crate::state::SharedState;
use crate::store::ModelId;

#[derive(Clone, Debug, Default, Deserialize, PartialEq)]
pub struct ModelChoice {
    #[serde(default)]
    pub source: Option<String>,
    #[serde(default)]
    pub model: Option<ModelId>,
    #[serde(default)]
    pub params: Option<Vec<f64>>,
    #[serde(default)]
    pub object: Option<String>,
}

impl ModelChoice {
    /// The model to evaluate: the source given or the saved model's latest version. 422 for
    /// both or neither of `source` and `model` (the request's shape is wrong), 404 for no such
    /// saved model, 413 for a source past the limit.
    pub async fn resolve(&self, state: &SharedState) -> Result<ModelRequest, ApiError> {
        let source = match (&self.source, self.model) {
            (Some(source), None) => source.clone(),
            (None, Some(id)) => {
                let latest = state.db(move |store| Ok(store.latest(id)?)).await?;
                latest.ok_or_else(|| ApiError::not_found(format!("there is no model {id}")))?.source
            }
            (None, None) => {
                return Err(ApiError::invalid("name the model: give `source` (its text) or `model` (a saved model's id)"))
            }
            (Some(_), Some(_)) => return Err(ApiError::invalid("give either `source` or `model`, not both")),
        };
        state.limits.check_source(&source)?;
        Ok(ModelRequest { source, params: self.params.clone(), object: self.object.clone() })
    }
}
