//! `/api/models`: the saved models and their versions, each answered within the caller's
//! access ([`crate::access`]): 404 for a model the caller may not see, 403 for what its role
//! may not do, and a model's source only to callers who may read it.

use axum::extract::State;
use axum::http::header::LOCATION;
use axum::http::StatusCode;
use axum::response::IntoResponse;
use axum::routing::{get, post};
use axum::Router;
use serde::Deserialize;
use serde_json::{json, Value};

use crate::access::{forbidden, model_access, no_model, visible_models, Access};
use crate::activity::{record, Action, Client, Event};
use crate::app::SharedState;
use crate::auth::Caller;
use crate::error::ApiError;
use crate::extract::{Json, Path};
use crate::limits::check_source;
use crate::store::{ModelId, Version};

/// The longest model name, in characters.
const MAX_NAME_CHARS: usize = 200;

pub(crate) fn router() -> Router<SharedState> {
    Router::new()
        .route("/api/models", get(list).post(create))
        .route("/api/models/{id}", get(read).put(save).delete(delete))
        .route("/api/models/{id}/versions", get(versions))
        .route("/api/models/{id}/versions/{n}", get(version))
        .route("/api/models/{id}/restore", post(restore))
}

#[derive(Deserialize)]
struct NewModel {
    name: String,
    source: String,
}

#[derive(Deserialize)]
struct Save {
    source: String,
    #[serde(default)]
    name: Option<String>,
}

#[derive(Deserialize)]
struct Restore {
    version: u32,
}

async fn list(State(state): State<SharedState>, caller: Caller) -> Result<axum::Json<Value>, ApiError> {
    let models: Vec<Value> = visible_models(&state, &caller)
        .await?
        .into_iter()
        .map(|(listed, access)| {
            let s = listed.summary;
            json!({
                "id": s.id, "name": s.name, "version": s.version, "updated": s.updated,
                "role": access.role, "owner": listed.owner_name,
                "visibility": listed.sharing.visibility, "protection": access.protection,
            })
        })
        .collect();
    Ok(axum::Json(json!({ "models": models })))
}

async fn create(
    State(state): State<SharedState>,
    caller: Caller,
    client: Client,
    Json(body): Json<NewModel>,
) -> Result<impl IntoResponse, ApiError> {
    if caller == Caller::Anonymous {
        return Err(ApiError::new(StatusCode::UNAUTHORIZED, "sign in to save models"));
    }
    let name = valid_name(&body.name)?;
    check_source(&body.source, state.source_bytes)?;
    let owner = caller.user().map(|user| user.id);
    let (id, version) = state.store.run(move |store| store.create(&name, &body.source, owner)).await?;
    record(&state, event(&caller, &client, Action::Create, id, version)).await;
    let location = [(LOCATION, format!("/api/models/{id}"))];
    Ok((StatusCode::CREATED, location, axum::Json(json!({ "id": id, "version": version }))))
}

async fn read(
    State(state): State<SharedState>,
    caller: Caller,
    client: Client,
    Path(id): Path<ModelId>,
) -> Result<axum::Json<Value>, ApiError> {
    let access = model_access(&state, &caller, id).await?;
    let latest = state.store.run(move |store| store.latest(id)).await?.ok_or_else(|| no_model(id))?;
    Ok(answer_version(&state, &caller, &client, &access, latest, "updated").await)
}

async fn save(
    State(state): State<SharedState>,
    caller: Caller,
    client: Client,
    Path(id): Path<ModelId>,
    Json(body): Json<Save>,
) -> Result<axum::Json<Value>, ApiError> {
    let access = model_access(&state, &caller, id).await?;
    if !access.may_edit() {
        return Err(forbidden(id, access.role, "save it"));
    }
    let name = body.name.as_deref().map(valid_name).transpose()?;
    check_source(&body.source, state.source_bytes)?;
    let author = caller.user().map(|user| user.id);
    let version = state
        .store
        .run(move |store| store.save(id, &body.source, name.as_deref(), author))
        .await?
        .ok_or_else(|| no_model(id))?;
    record(&state, event(&caller, &client, Action::Save, id, version)).await;
    Ok(axum::Json(json!({ "id": id, "version": version })))
}

/// Saves version `n`'s source as a new version (the model keeps its current name).
async fn restore(
    State(state): State<SharedState>,
    caller: Caller,
    client: Client,
    Path(id): Path<ModelId>,
    Json(body): Json<Restore>,
) -> Result<axum::Json<Value>, ApiError> {
    let access = model_access(&state, &caller, id).await?;
    if !access.may_edit() {
        return Err(forbidden(id, access.role, "restore a version of it"));
    }
    let n = body.version;
    let author = caller.user().map(|user| user.id);
    let old = state.store.run(move |store| store.version(id, n)).await?;
    let old = old.ok_or_else(|| ApiError::not_found(format!("model {id} has no version {n}")))?;
    let version =
        state.store.run(move |store| store.save(id, &old.source, None, author)).await?.ok_or_else(|| no_model(id))?;
    record(&state, event(&caller, &client, Action::Restore, id, n)).await;
    Ok(axum::Json(json!({ "id": id, "version": version, "restored": n })))
}

async fn delete(
    State(state): State<SharedState>,
    caller: Caller,
    client: Client,
    Path(id): Path<ModelId>,
) -> Result<StatusCode, ApiError> {
    let access = model_access(&state, &caller, id).await?;
    if !access.is_owner() {
        return Err(forbidden(id, access.role, "delete it"));
    }
    if !state.store.run(move |store| store.delete(id)).await? {
        return Err(no_model(id));
    }
    let event = Event::new(&caller, &client, Action::Delete).model(id);
    record(&state, event).await;
    Ok(StatusCode::NO_CONTENT)
}

/// Every version's number and time, with its size only for callers who may read the source
/// (a source's length is something about it).
async fn versions(
    State(state): State<SharedState>,
    caller: Caller,
    Path(id): Path<ModelId>,
) -> Result<axum::Json<Value>, ApiError> {
    let access = model_access(&state, &caller, id).await?;
    let versions = state.store.run(move |store| store.versions(id)).await?.ok_or_else(|| no_model(id))?;
    let versions: Vec<Value> = versions
        .into_iter()
        .map(|v| match access.may_read_source() {
            true => json!({ "version": v.version, "created": v.created, "bytes": v.bytes }),
            false => json!({ "version": v.version, "created": v.created }),
        })
        .collect();
    Ok(axum::Json(json!({ "versions": versions })))
}

async fn version(
    State(state): State<SharedState>,
    caller: Caller,
    client: Client,
    Path((id, n)): Path<(ModelId, u32)>,
) -> Result<axum::Json<Value>, ApiError> {
    let access = model_access(&state, &caller, id).await?;
    let found = state.store.run(move |store| store.version(id, n)).await?;
    let found = found.ok_or_else(|| ApiError::not_found(format!("model {id} has no version {n}")))?;
    Ok(answer_version(&state, &caller, &client, &access, found, "created").await)
}

/// A version as the API shows it to a caller with `access`: its source only if they may read
/// it (which is then recorded), always their role and the model's protection; `time_key`
/// names its timestamp.
async fn answer_version(
    state: &SharedState,
    caller: &Caller,
    client: &Client,
    access: &Access,
    v: Version,
    time_key: &str,
) -> axum::Json<Value> {
    let mut body = json!({
        "id": v.id, "name": v.name, "version": v.version, time_key: v.created,
        "role": access.role, "protection": access.protection,
    });
    if access.may_read_source() {
        body["source"] = Value::String(v.source);
        record(state, event(caller, client, Action::Read, v.id, v.version)).await;
    }
    axum::Json(body)
}

fn event<'a>(caller: &'a Caller, client: &'a Client, action: Action, id: ModelId, version: u32) -> Event<'a> {
    Event::new(caller, client, action).model(id).version(version)
}

/// The name trimmed, if it is not empty and not too long.
fn valid_name(name: &str) -> Result<String, ApiError> {
    let name = name.trim();
    if name.is_empty() {
        return Err(ApiError::invalid("the model name must not be empty"));
    }
    if name.chars().count() > MAX_NAME_CHARS {
        return Err(ApiError::invalid(format!("the model name is longer than {MAX_NAME_CHARS} characters")));
    }
    Ok(name.to_string())
}
