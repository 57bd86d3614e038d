//! The one error type of the API: a status and the JSON body `{"error": MESSAGE, "detail": ...}`
//! every failing route answers with (docs/API.md lists the statuses), and the one mapping of
//! the evaluation layer's [`EvalError`] onto it.

use axum::http::StatusCode;
use axum::response::{IntoResponse, Response};
use axum::Json;
use serde_json::{json, Value};

use crate::eval::EvalError;
use crate::limits::SourceTooLarge;
use crate::log_limit::{self, RateLimit, LOG_INTERVAL};
use crate::store::StoreError;

#[derive(Debug)]
pub(crate) struct ApiError {
    pub(crate) status: StatusCode,
    pub(crate) message: String,
    pub(crate) detail: Option<Value>,
    /// Compiler diagnostics, top-level in the body, for requests whose model does not compile.
    pub(crate) diagnostics: Option<Value>,
}

impl ApiError {
    pub(crate) fn new(status: StatusCode, message: impl Into<String>) -> ApiError {
        ApiError { status, message: message.into(), detail: None, diagnostics: None }
    }

    pub(crate) fn with_detail(mut self, detail: impl Into<Value>) -> ApiError {
        self.detail = Some(detail.into());
        self
    }

    pub(crate) fn bad_request(message: impl Into<String>) -> ApiError {
        ApiError::new(StatusCode::BAD_REQUEST, message)
    }

    /// A well-formed request whose values are out of range or of the wrong kind.
    pub(crate) fn invalid(message: impl Into<String>) -> ApiError {
        ApiError::new(StatusCode::UNPROCESSABLE_ENTITY, message)
    }

    pub(crate) fn not_found(message: impl Into<String>) -> ApiError {
        ApiError::new(StatusCode::NOT_FOUND, message)
    }

    pub(crate) fn too_large(message: impl Into<String>) -> ApiError {
        ApiError::new(StatusCode::PAYLOAD_TOO_LARGE, message)
    }

    /// A failure of the server itself; the cause goes to the log, not to the client.
    pub(crate) fn internal(cause: impl std::fmt::Display) -> ApiError {
        tracing::error!("internal error: {cause}");
        ApiError::new(StatusCode::INTERNAL_SERVER_ERROR, "internal server error")
    }
}

impl IntoResponse for ApiError {
    fn into_response(self) -> Response {
        if self.status == StatusCode::SERVICE_UNAVAILABLE {
            // A full pool refuses every request of a burst: one line per interval is enough.
            static BUSY: RateLimit = RateLimit::new(LOG_INTERVAL);
            log_limit::warn(&BUSY, format_args!("{}: {}", self.status, self.message));
        } else if self.status.is_server_error() {
            tracing::warn!("{}: {}", self.status, self.message);
        }
        let mut body = json!({ "error": self.message });
        if let Some(detail) = self.detail {
            body["detail"] = detail;
        }
        if let Some(diagnostics) = self.diagnostics {
            body["diagnostics"] = diagnostics;
        }
        (self.status, Json(body)).into_response()
    }
}

impl From<SourceTooLarge> for ApiError {
    fn from(e: SourceTooLarge) -> ApiError {
        ApiError::too_large(e.to_string()).with_detail(json!({ "limit_bytes": e.limit }))
    }
}

/// Each kind of evaluation failure as its status, message and detail.
impl From<EvalError> for ApiError {
    fn from(e: EvalError) -> ApiError {
        let message = e.to_string();
        match e {
            EvalError::DoesNotCompile { diagnostics } => {
                let mut error = ApiError::bad_request(message);
                error.diagnostics = Some(json!(diagnostics));
                error
            }
            EvalError::SourceTooLarge(too_large) => too_large.into(),
            EvalError::TooComplex { operations, limit, .. } => {
                ApiError::invalid(message).with_detail(json!({ "operations": operations, "limit": limit }))
            }
            EvalError::Invalid(_) => ApiError::invalid(message),
            EvalError::TimeLimit { seconds } => {
                ApiError::new(StatusCode::GATEWAY_TIMEOUT, message).with_detail(json!({ "limit_seconds": seconds }))
            }
            EvalError::Busy => ApiError::new(StatusCode::SERVICE_UNAVAILABLE, message),
            EvalError::Panicked(panic) => ApiError::new(StatusCode::INTERNAL_SERVER_ERROR, message).with_detail(panic),
            EvalError::Cancelled | EvalError::Internal(_) => ApiError::internal(message),
        }
    }
}

impl From<StoreError> for ApiError {
    fn from(e: StoreError) -> ApiError {
        ApiError::internal(e)
    }
}
