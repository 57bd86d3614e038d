//! `/api/models`: the user's saved models and their versions.

use axum::extract::State;
use axum::http::header::LOCATION;
use axum::http::StatusCode;
use axum::response::IntoResponse;
use axum::routing::get;
use axum::Router;
use serde::Deserialize;
use serde_json::{json, Value};

use crate::app::SharedState;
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

async fn list(State(state): State<SharedState>) -> Result<axum::Json<Value>, ApiError> {
    let models = state.store.run(|store| store.list()).await?;
    Ok(axum::Json(json!({ "models": models })))
}

async fn create(State(state): State<SharedState>, Json(body): Json<NewModel>) -> Result<impl IntoResponse, ApiError> {
    let name = valid_name(&body.name)?;
    check_source(&body.source, state.source_bytes)?;
    let (id, version) = state.store.run(move |store| store.create(&name, &body.source)).await?;
    let location = [(LOCATION, format!("/api/models/{id}"))];
    Ok((StatusCode::CREATED, location, axum::Json(json!({ "id": id, "version": version }))))
}

async fn read(State(state): State<SharedState>, Path(id): Path<ModelId>) -> Result<axum::Json<Value>, ApiError> {
    let latest = state.store.run(move |store| store.latest(id)).await?.ok_or_else(|| no_model(id))?;
    Ok(axum::Json(version_json(latest, "updated")))
}

async fn save(
    State(state): State<SharedState>,
    Path(id): Path<ModelId>,
    Json(body): Json<Save>,
) -> Result<axum::Json<Value>, ApiError> {
    let name = body.name.as_deref().map(valid_name).transpose()?;
    check_source(&body.source, state.source_bytes)?;
    let version = state
        .store
        .run(move |store| store.save(id, &body.source, name.as_deref()))
        .await?
        .ok_or_else(|| no_model(id))?;
    Ok(axum::Json(json!({ "id": id, "version": version })))
}

async fn delete(State(state): State<SharedState>, Path(id): Path<ModelId>) -> Result<StatusCode, ApiError> {
    let deleted = state.store.run(move |store| store.delete(id)).await?;
    if deleted {
        Ok(StatusCode::NO_CONTENT)
    } else {
        Err(no_model(id))
    }
}

async fn versions(State(state): State<SharedState>, Path(id): Path<ModelId>) -> Result<axum::Json<Value>, ApiError> {
    let versions = state.store.run(move |store| store.versions(id)).await?.ok_or_else(|| no_model(id))?;
    Ok(axum::Json(json!({ "versions": versions })))
}

async fn version(
    State(state): State<SharedState>,
    Path((id, n)): Path<(ModelId, u32)>,
) -> Result<axum::Json<Value>, ApiError> {
    // The version, or whether the model exists (for which 404 to answer).
    let found = state
        .store
        .run(move |store| match store.version(id, n)? {
            Some(v) => Ok(Ok(v)),
            None => Ok(Err(store.exists(id)?)),
        })
        .await?;
    let found = match found {
        Ok(v) => v,
        Err(true) => return Err(ApiError::not_found(format!("model {id} has no version {n}"))),
        Err(false) => return Err(no_model(id)),
    };
    Ok(axum::Json(version_json(found, "created")))
}

fn no_model(id: ModelId) -> ApiError {
    ApiError::not_found(format!("there is no model {id}"))
}

/// A version as the API shows it; `time_key` names its timestamp.
fn version_json(v: Version, time_key: &str) -> Value {
    json!({ "id": v.id, "name": v.name, "version": v.version, "source": v.source, time_key: v.created })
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
