//! Request extractors whose rejections are [`ApiError`]s, so a malformed body or path gets the
//! same JSON error shape as everything else: `Json` (any content type; 400 for malformed JSON,
//! 422 for wrong types or missing fields, 413 past the body limit, 408 for a body that did not
//! arrive in time), `Path` (400) and `Upgrade`, a WebSocket upgrade (400 for a request that is
//! not an upgrade).

use axum::body::Body;
use axum::extract::{FromRequest, FromRequestParts, Request};
use axum::http::header::CONTENT_LENGTH;
use axum::http::request::Parts;
use axum::http::StatusCode;
use http_body_util::BodyExt;
use serde::de::DeserializeOwned;
use serde_json::json;

use crate::app::SharedState;
use crate::connections::BodyTimeout;
use crate::error::ApiError;

/// A body past the limit is still read, up to this many times the limit, and dropped: a client
/// cut off while sending often loses the 413 that explains why.
const DRAIN_FACTOR: usize = 8;

/// A JSON body. The content type is not checked: clients that post JSON as text still work.
pub(crate) struct Json<T>(pub(crate) T);

impl<T: DeserializeOwned> FromRequest<SharedState> for Json<T> {
    type Rejection = ApiError;

    async fn from_request(req: Request, state: &SharedState) -> Result<Json<T>, ApiError> {
        let bytes = read_limited(req, state.body_bytes).await?;
        serde_json::from_slice(&bytes).map(Json).map_err(|e| match e.classify() {
            serde_json::error::Category::Data => ApiError::invalid(format!("the request does not fit: {e}")),
            _ => ApiError::bad_request(format!("the request body is not valid JSON: {e}")),
        })
    }
}

async fn read_limited(req: Request, limit: usize) -> Result<Vec<u8>, ApiError> {
    let too_large = || {
        ApiError::too_large(format!("the request body is larger than the limit of {limit} bytes"))
            .with_detail(json!({ "limit_bytes": limit }))
    };
    let drain = limit.saturating_mul(DRAIN_FACTOR);
    let declared = req.headers().get(CONTENT_LENGTH).and_then(|v| v.to_str().ok()?.parse::<usize>().ok());
    if declared.is_some_and(|n| n > drain) {
        return Err(too_large());
    }
    let mut body: Body = req.into_body();
    let mut bytes = Vec::new();
    let mut seen = 0usize;
    while let Some(frame) = body.frame().await {
        let frame = frame.map_err(|e| {
            if timed_out(&e) {
                ApiError::new(StatusCode::REQUEST_TIMEOUT, e.to_string())
            } else {
                ApiError::bad_request(format!("cannot read the request body: {e}"))
            }
        })?;
        let Ok(data) = frame.into_data() else { continue };
        seen += data.len();
        if seen <= limit {
            bytes.extend_from_slice(&data);
        } else if seen > drain {
            break;
        }
    }
    if seen > limit {
        return Err(too_large());
    }
    Ok(bytes)
}

/// Whether reading the body failed because it did not arrive in time (the connection's body
/// timeout, [`BodyTimeout`]), somewhere in the error's chain.
fn timed_out(e: &axum::Error) -> bool {
    let mut cause: Option<&(dyn std::error::Error + 'static)> = Some(e);
    while let Some(error) = cause {
        if error.is::<BodyTimeout>() {
            return true;
        }
        cause = error.source();
    }
    false
}

/// Path parameters, such as the model id and version number.
pub(crate) struct Path<T>(pub(crate) T);

impl<T: DeserializeOwned + Send, S: Send + Sync> FromRequestParts<S> for Path<T> {
    type Rejection = ApiError;

    async fn from_request_parts(parts: &mut Parts, state: &S) -> Result<Path<T>, ApiError> {
        axum::extract::Path::<T>::from_request_parts(parts, state)
            .await
            .map(|p| Path(p.0))
            .map_err(|rejection| ApiError::bad_request(format!("bad path: {}", rejection.body_text())))
    }
}

/// A WebSocket upgrade. A request that is not one (a plain GET of a WebSocket route) is a 400
/// naming the route and what is missing, in the JSON error shape rather than axum's plain text.
pub(crate) struct Upgrade(pub(crate) axum::extract::ws::WebSocketUpgrade);

impl<S: Send + Sync> FromRequestParts<S> for Upgrade {
    type Rejection = ApiError;

    async fn from_request_parts(parts: &mut Parts, state: &S) -> Result<Upgrade, ApiError> {
        axum::extract::ws::WebSocketUpgrade::from_request_parts(parts, state).await.map(Upgrade).map_err(|rejection| {
            ApiError::bad_request(format!("{} is a WebSocket: {}", parts.uri.path(), rejection.body_text()))
        })
    }
}
