//! How a request names its model, and the one place such a name becomes what the evaluation
//! layer evaluates for one caller: every evaluation route takes a [`ModelChoice`], a posted
//! `source` (its text) or a saved `model` (its id, and optionally a `version`, by default the
//! latest), with the parameter values and the object, and resolves it with the request's
//! [`Caller`] into a [`Chosen`] model: the [`ModelRequest`] to evaluate and the caller's
//! [`Access`] to it.
//!
//! [`Chosen`]'s checks then say what the caller may receive of it: owners and editors, a
//! viewer of a model with `source` protection, and anyone with the source they posted receive
//! everything; other viewers only what the model's [`Protection`] allows (docs/API.md,
//! "Protection"). Each rule is written here once, and every route asks it.

use adapt::{Allowed, Mode};
use axum::http::StatusCode;
use mesh::io::Format;
use serde::Deserialize;

use crate::access::{model_access, Access, Protection, Role};
use crate::activity::{self, Action, Client, Event};
use crate::app::SharedState;
use crate::auth::Caller;
use crate::error::ApiError;
use crate::eval::convert::Form;
use crate::eval::model::ModelRequest;
use crate::eval::EvalError;
use crate::store::ModelId;

#[derive(Clone, Debug, Default, Deserialize, PartialEq)]
pub(crate) struct ModelChoice {
    #[serde(default)]
    source: Option<String>,
    #[serde(default)]
    model: Option<ModelId>,
    #[serde(default)]
    version: Option<u32>,
    #[serde(default)]
    params: Option<Vec<f64>>,
    #[serde(default)]
    object: Option<String>,
}

/// A saved model's version.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Saved {
    pub(crate) id: ModelId,
    pub(crate) version: u32,
}

/// A model resolved for a caller: what to evaluate, and what the caller may receive of it.
#[derive(Clone, Debug)]
pub(crate) struct Chosen {
    pub(crate) model: ModelRequest,
    pub(crate) access: Access,
    /// The saved model, `None` for a posted source.
    pub(crate) saved: Option<Saved>,
}

/// 401 for a posted source from a caller who may not compute.
fn sign_in() -> ApiError {
    ApiError::new(StatusCode::UNAUTHORIZED, "sign in to compute posted models")
}

impl ModelChoice {
    /// The model to evaluate for `caller`: the source given, or the saved model's version
    /// (by default its latest) with the caller's access to it. 422 for both or neither of
    /// `source` and `model` (the request's shape is wrong), 401 for a posted source from a
    /// caller who may not compute (an anonymous visitor of a server with accounts), 404 for
    /// no such saved model, one the caller may not see, or no such version, 413 for a source
    /// past the limit.
    pub(crate) async fn resolve(&self, state: &SharedState, caller: &Caller) -> Result<Chosen, ApiError> {
        match (&self.source, self.model) {
            (Some(source), None) => {
                if self.version.is_some() {
                    return Err(ApiError::invalid("`version` names a version of a saved `model`, not of a `source`"));
                }
                if !caller.may_compute() {
                    return Err(sign_in());
                }
                let model = self.request(source.clone(), state)?;
                // The caller wrote it: nothing of it is hidden from them.
                Ok(Chosen { model, access: Access::owner(), saved: None })
            }
            (None, Some(id)) => {
                let access = model_access(state, caller, id).await?;
                let n = self.version;
                let found = state
                    .store
                    .run(move |store| match n {
                        Some(n) => store.version(id, n),
                        None => store.latest(id),
                    })
                    .await?;
                let found = found.ok_or_else(|| match n {
                    Some(n) => ApiError::not_found(format!("model {id} has no version {n}")),
                    None => ApiError::not_found(format!("there is no model {id}")),
                })?;
                let saved = Saved { id, version: found.version };
                Ok(Chosen { model: self.request(found.source, state)?, access, saved: Some(saved) })
            }
            (None, None) => {
                Err(ApiError::invalid("name the model: give `source` (its text) or `model` (a saved model's id)"))
            }
            (Some(_), Some(_)) => Err(ApiError::invalid("give either `source` or `model`, not both")),
        }
    }

    fn request(&self, source: String, state: &SharedState) -> Result<ModelRequest, ApiError> {
        Ok(ModelRequest::new(source, self.params.clone(), self.object.clone(), state.source_bytes)?)
    }
}

/// A seed for the protected code's shuffle, new for every answer, so two answers do not
/// share an order to compare (the standard library's hasher keys are random per process and
/// thread and advance with each use).
fn shuffle_seed() -> u64 {
    use std::hash::BuildHasher;
    std::collections::hash_map::RandomState::new().hash_one(0u8)
}

/// What a viewer of a `partial` model is told it may have.
const PARTIAL: &str = "pictures and the part of the mesh facing the camera";

/// What bounds a caller who may not read the source: the model's protection, but `source`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) enum Limit {
    Shapes,
    Pictures,
    Partial,
}

/// The name `/api/export` takes for `format`.
fn format_name(format: Format) -> &'static str {
    match format {
        Format::StlAscii => "stl-ascii",
        other => other.extension(),
    }
}

fn forbidden(message: impl Into<String>) -> ApiError {
    ApiError::new(StatusCode::FORBIDDEN, message)
}

/// The 403 of a route that delivers geometry to a viewer who may have pictures only, or
/// pictures and the facing part of the mesh.
fn no_geometry(limit: Limit) -> ApiError {
    let allowed = if limit == Limit::Pictures { "pictures" } else { PARTIAL };
    forbidden(format!("the owner of this model allows its viewers {allowed} only"))
}

impl Chosen {
    /// What bounds what the caller receives; `None` when it receives everything (it may read
    /// the source).
    pub(crate) fn limit(&self) -> Option<Limit> {
        if self.access.may_read_source() {
            return None;
        }
        match self.access.protection {
            Protection::Source => None,
            Protection::Shapes => Some(Limit::Shapes),
            Protection::Pictures => Some(Limit::Pictures),
            Protection::Partial => Some(Limit::Partial),
        }
    }

    /// A mesh (`/api/mesh`, the server-mesh display mode): `facing` says whether the request
    /// asks only for the part facing its camera. Viewers of a `pictures` model get none, those
    /// of a `partial` one only the facing part.
    pub(crate) fn may_mesh(&self, facing: bool) -> Result<(), ApiError> {
        match self.limit() {
            Some(Limit::Pictures) => Err(no_geometry(Limit::Pictures)),
            Some(Limit::Partial) if !facing => Err(forbidden(
                "the owner of this model allows its viewers only the part of the mesh facing the camera: \
                 send `view` (the camera: eye, target, up, fov, aspect)",
            )),
            _ => Ok(()),
        }
    }

    /// A mesh file in `format` (`/api/export`): viewers of a `shapes` model get the formats
    /// its owner allows (`allowed`), those of `pictures` and `partial` models none.
    pub(crate) fn may_export(&self, format: Format, allowed: &[Format]) -> Result<(), ApiError> {
        match self.limit() {
            None => Ok(()),
            Some(Limit::Shapes) if allowed.contains(&format) => Ok(()),
            Some(Limit::Shapes) if allowed.is_empty() => {
                Err(forbidden("the owner does not allow exports of this model"))
            }
            Some(Limit::Shapes) => {
                let names: Vec<&str> = allowed.iter().map(|&f| format_name(f)).collect();
                Err(forbidden(format!("the owner allows exports of this model as {} only", names.join(", "))))
            }
            Some(limit) => Err(no_geometry(limit)),
        }
    }

    /// Whether the export route must read the formats the owner allows (only a `shapes`
    /// model's viewer is bound by them).
    pub(crate) fn needs_export_formats(&self) -> bool {
        self.limit() == Some(Limit::Shapes)
    }

    /// A cross-section's picture (`/api/slice`): geometry, so not for viewers of `pictures`
    /// or `partial` models.
    pub(crate) fn may_slice(&self) -> Result<(), ApiError> {
        match self.limit() {
            Some(limit @ (Limit::Pictures | Limit::Partial)) => Err(no_geometry(limit)),
            None | Some(Limit::Shapes) => Ok(()),
        }
    }

    /// The form of the model's code (`/api/convert`, the browser display modes): open for
    /// those who receive everything (`compact` as asked), protected for viewers of a `shapes`
    /// model, none for viewers of `pictures` and `partial` models.
    pub(crate) fn code_form(&self, compact: bool) -> Result<Form, ApiError> {
        match self.limit() {
            None => Ok(Form::Open { compact }),
            Some(Limit::Shapes) => Ok(Form::Protected { seed: shuffle_seed() }),
            Some(limit) => Err(no_geometry(limit)),
        }
    }

    /// The compile report (`/api/compile`): its diagnostics, parameters and objects reveal the
    /// source, so only for those who may read it.
    pub(crate) fn may_compile(&self) -> Result<(), ApiError> {
        match self.limit() {
            None => Ok(()),
            Some(_) => Err(forbidden(
                "viewers may not compile this model: its diagnostics, parameters and objects would reveal the source",
            )),
        }
    }

    /// The display modes the adaptive engine may offer (`/api/adapt`, the session): all, or
    /// for a viewer those its protection allows, which the reason names.
    pub(crate) fn modes(&self) -> Allowed {
        match self.limit() {
            None | Some(Limit::Shapes) => Allowed::all(),
            Some(Limit::Pictures) => Allowed::only(&[Mode::ServerImages], "server pictures"),
            Some(Limit::Partial) => Allowed::only(&[Mode::ServerImages, Mode::ServerMesh], PARTIAL),
        }
    }

    /// An evaluation's failure as the caller is told it. Whoever may read the source is told
    /// everything; others neither the diagnostics nor a message that could quote the source
    /// (an unknown object's lists the objects, a lowering error names its line, a panic says
    /// anything), only what kind of failure it was, with its status.
    pub(crate) fn shown<T>(&self, result: Result<T, EvalError>) -> Result<T, ApiError> {
        result.map_err(|e| match (self.limit(), e) {
            (None, e) => e.into(),
            (Some(_), EvalError::DoesNotCompile { .. }) => ApiError::bad_request("the model does not compile"),
            (Some(_), EvalError::Invalid(_)) => {
                ApiError::invalid("the model cannot be evaluated as asked (its owner can see why)")
            }
            (Some(_), e @ EvalError::Panicked(_)) => ApiError::new(ApiError::from(e).status, "the evaluation failed"),
            (Some(_), e) => e.into(),
        })
    }

    /// Logs a viewer's look at the saved model (a mesh, pictures, slides, a live view, a
    /// session); owners and editors at work on it are not logged as views.
    pub(crate) async fn record_view(&self, state: &SharedState, caller: &Caller, client: &Client) {
        if self.access.role == Role::Viewer {
            self.record(state, caller, client, Action::View).await;
        }
    }

    /// Logs an export, by anyone, with its format as the detail.
    pub(crate) async fn record_export(&self, state: &SharedState, caller: &Caller, client: &Client, format: Format) {
        activity::record(state, self.event(caller, client, Action::Export).detail(format_name(format))).await;
    }

    async fn record(&self, state: &SharedState, caller: &Caller, client: &Client, action: Action) {
        activity::record(state, self.event(caller, client, action)).await;
    }

    fn event<'a>(&self, caller: &'a Caller, client: &'a Client, action: Action) -> Event<'a> {
        let event = Event::new(caller, client, action);
        match self.saved {
            Some(saved) => event.model(saved.id).version(saved.version),
            None => event,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const SOURCE: &str = "m(x[3], a[1]) { m = 1 - x[1]^2; }";

    fn chosen(role: Role, protection: Protection) -> Chosen {
        let model = ModelRequest::new(SOURCE.into(), None, None, 1 << 20).unwrap();
        Chosen { model, access: Access { role, protection }, saved: Some(Saved { id: 7, version: 2 }) }
    }

    fn status<T>(result: Result<T, ApiError>) -> u16 {
        result.map_or_else(|e| e.status.as_u16(), |_| 200)
    }

    /// Every rule for every role and protection: the statuses of a mesh of the whole model, a
    /// mesh of the facing part, an OBJ export with OBJ allowed, one with nothing allowed, a
    /// slice, code, a compile report, and the modes offered.
    #[test]
    fn what_each_role_receives_under_each_protection() {
        use Protection::*;
        let all = Mode::ALL.to_vec();
        let pictures = vec![Mode::ServerImages];
        let partial = vec![Mode::ServerImages, Mode::ServerMesh];
        let viewers = [
            (Source, [200, 200, 200, 200, 200, 200, 200], &all),
            (Shapes, [200, 200, 200, 403, 200, 200, 403], &all),
            (Pictures, [403, 403, 403, 403, 403, 403, 403], &pictures),
            (Partial, [403, 200, 403, 403, 403, 403, 403], &partial),
        ];
        for (protection, statuses, modes) in viewers {
            let c = chosen(Role::Viewer, protection);
            let got = [
                status(c.may_mesh(false)),
                status(c.may_mesh(true)),
                status(c.may_export(Format::Obj, &[Format::Obj, Format::StlBinary])),
                status(c.may_export(Format::Obj, &[])),
                status(c.may_slice()),
                status(c.code_form(false)),
                status(c.may_compile()),
            ];
            assert_eq!(got, statuses, "a viewer of a {protection:?} model");
            assert_eq!(&c.modes().modes(), modes, "a viewer of a {protection:?} model");
        }
        for role in [Role::Owner, Role::Editor] {
            for protection in [Source, Shapes, Pictures, Partial] {
                let c = chosen(role, protection);
                assert_eq!(c.limit(), None);
                assert_eq!(c.code_form(true).unwrap(), Form::Open { compact: true });
                assert_eq!(status(c.may_export(Format::Glb, &[])), 200);
                assert!(!c.modes().is_restricted());
            }
        }
    }

    #[test]
    fn a_viewer_is_told_what_failed_but_nothing_the_source_says() {
        let object = || EvalError::Invalid("no object named `x`; the file defines secretWidget".into());
        let broken = || EvalError::DoesNotCompile { diagnostics: Vec::new() };
        let owner = chosen(Role::Owner, Protection::Shapes);
        assert!(owner.shown::<()>(Err(object())).unwrap_err().message.contains("secretWidget"));
        assert!(owner.shown::<()>(Err(broken())).unwrap_err().diagnostics.is_some());
        for protection in [Protection::Shapes, Protection::Pictures, Protection::Partial] {
            let viewer = chosen(Role::Viewer, protection);
            let e = viewer.shown::<()>(Err(object())).unwrap_err();
            assert_eq!((e.status.as_u16(), e.message.contains("secretWidget")), (422, false));
            let e = viewer.shown::<()>(Err(broken())).unwrap_err();
            assert_eq!((e.status.as_u16(), e.diagnostics.is_none()), (400, true));
            let e = viewer.shown::<()>(Err(EvalError::Panicked("at secretWidget".into()))).unwrap_err();
            assert_eq!((e.status.as_u16(), e.detail.is_none()), (500, true));
            assert_eq!(viewer.shown::<()>(Err(EvalError::Busy)).unwrap_err().status.as_u16(), 503);
        }
    }

    #[test]
    fn a_shapes_viewer_gets_protected_code_and_only_the_exports_allowed_said_so() {
        let c = chosen(Role::Viewer, Protection::Shapes);
        let (Form::Protected { seed: a }, Form::Protected { seed: b }) =
            (c.code_form(false).unwrap(), c.code_form(false).unwrap())
        else {
            panic!("a viewer of a shapes model gets open code");
        };
        assert_ne!(a, b, "each answer is shuffled anew");
        let allowed = [Format::Obj, Format::StlAscii];
        assert_eq!(status(c.may_export(Format::StlAscii, &allowed)), 200);
        assert_eq!(status(c.may_export(Format::StlBinary, &allowed)), 403);
        let refused = c.may_export(Format::Glb, &allowed).unwrap_err();
        assert_eq!(refused.message, "the owner allows exports of this model as obj, stl-ascii only");
        let none = c.may_export(Format::Obj, &[]).unwrap_err();
        assert_eq!(none.message, "the owner does not allow exports of this model");
        assert!(c.needs_export_formats());
        let pictures = chosen(Role::Viewer, Protection::Pictures).may_slice().unwrap_err();
        assert_eq!(pictures.message, "the owner of this model allows its viewers pictures only");
        let modes = chosen(Role::Viewer, Protection::Partial).modes();
        assert_eq!(
            modes.restriction().as_deref(),
            Some("the owner allows pictures and the part of the mesh facing the camera only")
        );
    }
}
