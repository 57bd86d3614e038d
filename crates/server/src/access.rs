//! What a caller may do with a model: the [`Access`] that [`model_access`] finds from the
//! model's owner, its grants and its visibility, and the [`Protection`] its owner set, which
//! says what a viewer receives. Routes ask an `Access` (`may_read_source`, `may_edit`,
//! `is_owner`) rather than compare roles themselves, so each rule is written once, in
//! [`decide`]: the model routes, the evaluation routes and the model list all go through it.
//!
//! The rules (docs/SECURITY.md, "Who may do what"): the local user owns every model; a
//! signed-in user owns the models whose `owner` they are and holds the role a grant gives
//! them; anyone, anonymous visitors included, views an `unlisted` or `public` model; everyone
//! else gets 404, so a private model's existence is not revealed. Being an administrator
//! gives no access to models.

use mesh::io::Format;
use serde::{Deserialize, Serialize};

use crate::app::SharedState;
use crate::auth::{Caller, UserId};
use crate::error::ApiError;
use crate::store::{Listed, Listing, ModelId};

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

/// The role a grant gives a named user: never ownership, which only the model's `owner` has.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub(crate) enum GrantRole {
    Editor,
    Viewer,
}

impl From<GrantRole> for Role {
    fn from(role: GrantRole) -> Role {
        match role {
            GrantRole::Editor => Role::Editor,
            GrantRole::Viewer => Role::Viewer,
        }
    }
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

/// The export formats by the names the API uses (`/api/export`'s `format`, the `exports` of a
/// model's access settings), in the order they are listed.
pub(crate) const EXPORT_FORMATS: [&str; 6] = ["obj", "x3d", "stl", "stl-ascii", "ply", "glb"];

/// The API's name of an export format: `mesh::io`'s extension, but `stl-ascii` for ASCII STL,
/// which shares its extension with binary STL.
pub(crate) fn format_name(format: Format) -> &'static str {
    match format {
        Format::StlAscii => "stl-ascii",
        other => other.extension(),
    }
}

/// The export format a name stands for; 422 listing the formats for one that is not.
pub(crate) fn parse_format(name: &str) -> Result<Format, ApiError> {
    Format::ALL.into_iter().find(|&f| format_name(f) == name).ok_or_else(|| {
        ApiError::invalid(format!("unknown export format `{name}`: the formats are {}", EXPORT_FORMATS.join(" ")))
            .with_detail(serde_json::json!({ "formats": EXPORT_FORMATS }))
    })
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

/// A model's sharing settings as the store keeps them, and the grant the caller holds, if any:
/// everything [`decide`] needs. (The export formats, which only bound what a viewer
/// downloads, are in the store's `AccessSettings`.)
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct Sharing {
    /// `None`: made in local mode before any account existed, and not claimed since.
    pub(crate) owner: Option<UserId>,
    pub(crate) visibility: Visibility,
    pub(crate) protection: Protection,
    /// The caller's grant on the model (none for the local user and anonymous visitors).
    pub(crate) grant: Option<GrantRole>,
}

/// The one decision of who may see a model and in which role; `None`: the caller may not see
/// it at all. The local user owns everything; a user is owner, then what their grant says,
/// then a viewer of an unlisted or public model; anonymous visitors view unlisted and public
/// models. Administrators are users like any other here.
pub(crate) fn decide(caller: &Caller, sharing: &Sharing) -> Option<Access> {
    let role = match caller {
        Caller::Local => Some(Role::Owner),
        Caller::User(user) if sharing.owner == Some(user.id) => Some(Role::Owner),
        Caller::User(_) if sharing.grant.is_some() => sharing.grant.map(Role::from),
        Caller::User(_) | Caller::Anonymous => (sharing.visibility != Visibility::Private).then_some(Role::Viewer),
    }?;
    Some(Access { role, protection: sharing.protection })
}

/// The caller's access to model `id`: 404 (the model's existence is not revealed) if there is
/// no such model or the caller may not see it.
pub(crate) async fn model_access(state: &SharedState, caller: &Caller, id: ModelId) -> Result<Access, ApiError> {
    let user = caller.user().map(|user| user.id);
    let sharing = state.store.run(move |store| store.sharing(id, user)).await?;
    sharing.and_then(|sharing| decide(caller, &sharing)).ok_or_else(|| no_model(id))
}

/// The models the caller may list, most recently saved first, each with the caller's access:
/// every model for the local user; a user's own, those granted to them and the public ones;
/// an anonymous visitor's, the public ones. Unlisted models are viewed by link, not listed.
pub(crate) async fn visible_models(state: &SharedState, caller: &Caller) -> Result<Vec<(Listed, Access)>, ApiError> {
    let listing = match caller {
        Caller::Local => Listing::All,
        Caller::User(user) => Listing::User(user.id),
        Caller::Anonymous => Listing::Anonymous,
    };
    let listed = state.store.run(move |store| store.list(listing)).await?;
    // The store narrowed the list; the roles, and so the last word, come from `decide`.
    Ok(listed.into_iter().filter_map(|l| decide(caller, &l.sharing).map(|access| (l, access))).collect())
}

/// The 404 of a model that does not exist or that the caller may not see: the same answer for
/// both, so existence is not revealed.
pub(crate) fn no_model(id: ModelId) -> ApiError {
    ApiError::not_found(format!("there is no model {id}"))
}

/// The 403 of a visible model whose `role` may not do `what` ("save it", "delete it", ...).
pub(crate) fn forbidden(id: ModelId, role: Role, what: &str) -> ApiError {
    let role = match role {
        Role::Owner => "the owner",
        Role::Editor => "an editor",
        Role::Viewer => "a viewer",
    };
    ApiError::new(axum::http::StatusCode::FORBIDDEN, format!("you are {role} of model {id} and may not {what}"))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::auth::User;

    const OWNER: UserId = 1;
    const OTHER: UserId = 2;

    fn user(id: UserId, admin: bool) -> Caller {
        Caller::User(User { id, name: format!("user{id}"), admin })
    }

    fn sharing(
        owner: Option<UserId>,
        grant: Option<GrantRole>,
        visibility: Visibility,
        protection: Protection,
    ) -> Sharing {
        Sharing { owner, visibility, protection, grant }
    }

    /// The role every caller gets for every owner, grant and visibility, against the rules
    /// written out as a table; the protection is passed through unchanged.
    #[test]
    fn every_caller_owner_grant_and_visibility() {
        use GrantRole::{Editor as E, Viewer as V};
        use Visibility::{Private, Public, Unlisted};
        let callers = [
            ("local", Caller::Local),
            ("anonymous", Caller::Anonymous),
            ("owner", user(OWNER, false)),
            ("owner-admin", user(OWNER, true)),
            ("other", user(OTHER, false)),
            ("other-admin", user(OTHER, true)),
        ];
        for (name, caller) in &callers {
            for owner in [None, Some(OWNER)] {
                for grant in [None, Some(E), Some(V)] {
                    // Anonymous visitors and the local user hold no grants.
                    if grant.is_some() && !matches!(caller, Caller::User(_)) {
                        continue;
                    }
                    for visibility in [Private, Unlisted, Public] {
                        for protection in
                            [Protection::Source, Protection::Shapes, Protection::Pictures, Protection::Partial]
                        {
                            let is_owner = matches!(caller, Caller::User(u) if Some(u.id) == owner);
                            let expected = match (caller, grant) {
                                (Caller::Local, _) => Some(Role::Owner),
                                (Caller::User(_), _) if is_owner => Some(Role::Owner),
                                (Caller::User(_), Some(E)) => Some(Role::Editor),
                                (Caller::User(_), Some(V)) => Some(Role::Viewer),
                                _ if visibility == Private => None,
                                _ => Some(Role::Viewer),
                            };
                            let found = decide(caller, &sharing(owner, grant, visibility, protection));
                            let case =
                                format!("{name}, owner {owner:?}, grant {grant:?}, {visibility:?}, {protection:?}");
                            assert_eq!(found.as_ref().map(|a| a.role), expected, "{case}");
                            if let Some(access) = found {
                                assert_eq!(access.protection, protection, "{case}");
                            }
                        }
                    }
                }
            }
        }
    }

    #[test]
    fn an_unowned_model_belongs_to_nobody_but_the_local_user() {
        let unowned = sharing(None, None, Visibility::Private, Protection::Shapes);
        assert_eq!(decide(&Caller::Local, &unowned).map(|a| a.role), Some(Role::Owner));
        for caller in [user(OWNER, true), user(OTHER, false), Caller::Anonymous] {
            assert_eq!(decide(&caller, &unowned), None, "{caller:?}");
        }
    }

    #[test]
    fn what_each_role_may_do_under_each_protection() {
        for protection in [Protection::Source, Protection::Shapes, Protection::Pictures, Protection::Partial] {
            for role in [Role::Owner, Role::Editor] {
                let a = Access { role, protection };
                assert!(a.may_read_source() && a.may_edit(), "{role:?} {protection:?}");
                assert_eq!(a.is_owner(), role == Role::Owner);
            }
            let viewer = Access { role: Role::Viewer, protection };
            assert!(!viewer.may_edit() && !viewer.is_owner());
            assert_eq!(viewer.may_read_source(), protection == Protection::Source, "{protection:?}");
        }
    }

    #[test]
    fn export_format_names_round_trip_and_unknown_ones_list_the_formats() {
        let names: Vec<&str> = Format::ALL.into_iter().map(format_name).collect();
        assert_eq!(names, EXPORT_FORMATS);
        for name in EXPORT_FORMATS {
            assert_eq!(format_name(parse_format(name).unwrap()), name);
        }
        let error = parse_format("step").unwrap_err();
        assert_eq!(error.status, 422);
        assert!(error.message.contains("`step`") && error.message.contains("obj x3d stl stl-ascii ply glb"));
    }

    #[test]
    fn refusals_say_who_and_what() {
        let error = forbidden(7, Role::Viewer, "save it");
        assert_eq!(error.status, 403);
        assert_eq!(error.message, "you are a viewer of model 7 and may not save it");
        assert_eq!(no_model(7).status, 404);
    }
}
