//! `/api/models/{id}/access`: a model's sharing settings (visibility, protection, the export
//! formats its viewers may use, the roles granted to named users), read and replaced by its
//! owner only.

use axum::extract::State;
use axum::routing::get;
use axum::Router;
use serde::Deserialize;
use serde_json::{json, Value};

use crate::access::{forbidden, format_name, model_access, no_model, parse_format, GrantRole, Protection, Visibility};
use crate::activity::{record, Action, Client, Event};
use crate::app::SharedState;
use crate::auth::Caller;
use crate::error::ApiError;
use crate::extract::{Json, Path};
use crate::store::{AccessSettings, Grant, ModelId, SettingsRefused};

pub(crate) fn router() -> Router<SharedState> {
    Router::new().route("/api/models/{id}/access", get(read).put(replace))
}

/// The body of a `PUT`: every setting, replacing the old ones whole.
#[derive(Deserialize)]
struct NewSettings {
    visibility: Visibility,
    protection: Protection,
    exports: Vec<String>,
    grants: Vec<NewGrant>,
}

#[derive(Deserialize)]
struct NewGrant {
    user: String,
    role: GrantRole,
}

async fn read(
    State(state): State<SharedState>,
    caller: Caller,
    Path(id): Path<ModelId>,
) -> Result<axum::Json<Value>, ApiError> {
    owner_only(&state, &caller, id, "read its access settings").await?;
    let settings = state.store.run(move |store| store.access_settings(id)).await?.ok_or_else(|| no_model(id))?;
    Ok(axum::Json(settings_json(&settings)))
}

async fn replace(
    State(state): State<SharedState>,
    caller: Caller,
    client: Client,
    Path(id): Path<ModelId>,
    Json(body): Json<NewSettings>,
) -> Result<axum::Json<Value>, ApiError> {
    owner_only(&state, &caller, id, "change its access settings").await?;
    let settings = valid_settings(body)?;
    let stored = settings.clone();
    let outcome = state.store.run(move |store| store.set_access(id, &stored)).await?;
    outcome.map_err(|refused| match refused {
        SettingsRefused::NoModel => no_model(id),
        SettingsRefused::UnknownUser(name) => {
            ApiError::invalid(format!("there is no user named `{name}` to grant a role"))
        }
        SettingsRefused::GrantToOwner(name) => {
            ApiError::invalid(format!("`{name}` owns model {id}: an owner needs no grant"))
        }
    })?;
    let event = Event::new(&caller, &client, Action::Share).model(id);
    record(&state, event).await;
    Ok(axum::Json(settings_json(&settings)))
}

/// 404 if the caller may not see model `id`, 403 if they see it but do not own it.
async fn owner_only(state: &SharedState, caller: &Caller, id: ModelId, what: &str) -> Result<(), ApiError> {
    let access = model_access(state, caller, id).await?;
    if access.is_owner() {
        Ok(())
    } else {
        Err(forbidden(id, access.role, what))
    }
}

/// The settings of a `PUT` body: the export formats known (422 listing them otherwise) and in
/// their canonical order, each user granted at most once, the grants ordered by name.
fn valid_settings(body: NewSettings) -> Result<AccessSettings, ApiError> {
    let asked = body.exports.iter().map(|name| parse_format(name)).collect::<Result<Vec<_>, _>>()?;
    let exports = mesh::io::Format::ALL.into_iter().filter(|f| asked.contains(f)).collect();
    let mut grants: Vec<Grant> = body.grants.into_iter().map(|g| Grant { user: g.user, role: g.role }).collect();
    grants.sort_by(|a, b| a.user.cmp(&b.user));
    if let Some(twice) = grants.windows(2).find(|pair| pair[0].user == pair[1].user) {
        return Err(ApiError::invalid(format!("`{}` is granted a role more than once", twice[0].user)));
    }
    Ok(AccessSettings { visibility: body.visibility, protection: body.protection, exports, grants })
}

fn settings_json(settings: &AccessSettings) -> Value {
    let exports: Vec<&str> = settings.exports.iter().map(|&f| format_name(f)).collect();
    let grants: Vec<Value> = settings.grants.iter().map(|g| json!({ "user": g.user, "role": g.role })).collect();
    json!({
        "visibility": settings.visibility, "protection": settings.protection,
        "exports": exports, "grants": grants,
    })
}
