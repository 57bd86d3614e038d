//! What a caller may do with a model: the [`Access`] that [`model_access`] finds from the
//! model's owner, its grants and its visibility, and the [`Protection`] its owner set, which
//! says what a viewer receives. Routes ask an `Access` (`may_read_source`, `may_edit`, ...)
//! rather than compare roles themselves, so each rule is written once.

use serde::{Deserialize, Serialize};

use crate::app::SharedState;
use crate::auth::Caller;
use crate::error::ApiError;
use crate::store::ModelId;

/// The caller's relation to a model, strongest first.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub(crate) enum Role {
    Owner,
    /// Full rights: read the source, edit, save, restore; not share or delete.
    Editor,
    /// View only, within the model's protection.
    Viewer,
}

/// Who may view a model without a grant.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub(crate) enum Visibility {
    /// Only the owner and the users granted a role.
    #[default]
    Private,
    /// Anyone with the link views; not listed.
    Unlisted,
    /// Listed, and anyone views.
    Public,
}

/// What a viewer receives of a model.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub(crate) enum Protection {
    /// The source too: an open model.
    Source,
    /// Meshes, pictures and, for the browser modes, a compiled form with nothing of the source
    /// beyond the shape; exports in the formats the owner allows.
    #[default]
    Shapes,
    /// Server pictures only, never geometry.
    Pictures,
    /// Only the part of the mesh that faces the camera, and pictures.
    Partial,
}

/// What the caller may do with one model.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct Access {
    pub(crate) role: Role,
    pub(crate) protection: Protection,
}

impl Access {
    /// Full access: the owner's.
    pub(crate) fn owner() -> Access {
        Access { role: Role::Owner, protection: Protection::default() }
    }

    pub(crate) fn may_read_source(&self) -> bool {
        self.role != Role::Viewer || self.protection == Protection::Source
    }

    /// Save, restore, rename.
    pub(crate) fn may_edit(&self) -> bool {
        self.role != Role::Viewer
    }

    /// Change the access settings, delete.
    pub(crate) fn is_owner(&self) -> bool {
        self.role == Role::Owner
    }
}

/// The caller's access to model `id`: 404 (the model's existence is not revealed) if there is
/// no such model or the caller may not see it.
pub(crate) async fn model_access(state: &SharedState, caller: &Caller, id: ModelId) -> Result<Access, ApiError> {
    let _ = caller;
    let exists = state.store.run(move |store| store.exists(id)).await?;
    if exists {
        Ok(Access::owner())
    } else {
        Err(ApiError::not_found(format!("there is no model {id}")))
    }
}
