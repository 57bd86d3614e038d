//! `GET /api/activity`: a page of the activity log. Administrators read all of it; a model's
//! owner reads that model's entries (`model=ID`); anyone else is refused: 404 for a model they
//! may not see, 403 otherwise.

use axum::extract::{Query, State};
use axum::http::{StatusCode, Uri};
use axum::routing::get;
use axum::{Json, Router};

use crate::access::model_access;
use crate::activity::{LogError, LogPage, LogQuery};
use crate::app::SharedState;
use crate::auth::Caller;
use crate::error::ApiError;

pub(crate) fn router() -> Router<SharedState> {
    Router::new().route("/api/activity", get(activity))
}

async fn activity(State(state): State<SharedState>, caller: Caller, uri: Uri) -> Result<Json<LogPage>, ApiError> {
    let Query(query) = Query::<LogQuery>::try_from_uri(&uri)
        .map_err(|rejection| ApiError::bad_request(format!("bad query: {}", rejection.body_text())))?;
    if !caller.is_admin() {
        let Some(model) = query.model else {
            return Err(ApiError::new(
                StatusCode::FORBIDDEN,
                "only an administrator reads the whole activity log; a model's owner reads its log with model=ID",
            ));
        };
        if !model_access(&state, &caller, model).await?.is_owner() {
            return Err(ApiError::new(StatusCode::FORBIDDEN, format!("only the owner of model {model} reads its log")));
        }
    }
    let page = state.store.run(move |store| Ok(store.activity_page(&query))).await?;
    page.map(Json).map_err(|e| match e {
        LogError::BadTime { .. } | LogError::BadLimit(_) => ApiError::invalid(e.to_string()),
        _ => ApiError::internal(e),
    })
}
