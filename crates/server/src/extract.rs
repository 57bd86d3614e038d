//! Request extractors whose rejections are [`ApiError`]s, so a malformed body or path gets the
//! same JSON error shape as everything else: `Json` (any content type; 400 for malformed JSON,
//! 422 for wrong types or missing fields, 413 past the body limit) and `Path` (400).

use axum::body::Bytes;
use axum::extract::{FromRequest, FromRequestParts, Request};
use axum::http::request::Parts;
use axum::http::StatusCode;
use serde::de::DeserializeOwned;
use serde_json::json;

use crate::error::ApiError;
use crate::state::SharedState;

/// A JSON body. The content type is not checked: clients that post JSON as text still work.
pub struct Json<T>(pub T);

impl<T: DeserializeOwned> FromRequest<SharedState> for Json<T> {
    type Rejection = ApiError;

    async fn from_request(req: Request, state: &SharedState) -> Result<Json<T>, ApiError> {
        let bytes = Bytes::from_request(req, state).await.map_err(|rejection| {
            if rejection.status() == StatusCode::PAYLOAD_TOO_LARGE {
                let limit = state.limits.body_bytes;
                ApiError::too_large(format!("the request body is larger than the limit of {limit} bytes"))
                    .with_detail(json!({ "limit_bytes": limit }))
            } else {
                ApiError::new(rejection.status(), rejection.body_text())
            }
        })?;
        serde_json::from_slice(&bytes).map(Json).map_err(|e| match e.classify() {
            serde_json::error::Category::Data => ApiError::invalid(format!("the request does not fit: {e}")),
            _ => ApiError::bad_request(format!("the request body is not valid JSON: {e}")),
        })
    }
}

/// Path parameters, such as the model id and version number.
pub struct Path<T>(pub T);

impl<T: DeserializeOwned + Send, S: Send + Sync> FromRequestParts<S> for Path<T> {
    type Rejection = ApiError;

    async fn from_request_parts(parts: &mut Parts, state: &S) -> Result<Path<T>, ApiError> {
        axum::extract::Path::<T>::from_request_parts(parts, state)
            .await
            .map(|p| Path(p.0))
            .map_err(|rejection| ApiError::bad_request(format!("bad path: {}", rejection.body_text())))
    }
}
