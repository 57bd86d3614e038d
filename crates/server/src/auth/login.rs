//! Signing in with a user name and password, for `/api/auth/login` and for making a token:
//! rate-limited ([`super::rate_limit`]), verified off the async threads with at most
//! `password_checks` argon2 verifications at once (each takes 19 MiB and tens of
//! milliseconds), and with one answer for an unknown user and a wrong password.

use std::time::Duration;

use axum::http::header::RETRY_AFTER;
use axum::http::StatusCode;
use axum::response::{IntoResponse, Response};
use serde_json::json;

use super::{password, Caller, User};
use crate::activity::{self, Action, Client};
use crate::app::SharedState;
use crate::error::ApiError;

/// Why a sign-in was refused: an error, or too many failures (429 with `Retry-After`).
pub(crate) enum Refused {
    Error(ApiError),
    Wait(Duration),
}

impl From<ApiError> for Refused {
    fn from(e: ApiError) -> Refused {
        Refused::Error(e)
    }
}

impl IntoResponse for Refused {
    fn into_response(self) -> Response {
        match self {
            Refused::Error(e) => e.into_response(),
            Refused::Wait(wait) => {
                // Whole seconds, rounded up, so a client that waits that long is let in.
                let seconds = wait.as_secs() + u64::from(wait.subsec_nanos() > 0);
                let error = ApiError::new(
                    StatusCode::TOO_MANY_REQUESTS,
                    format!("too many failed sign-ins; try again in {seconds} s"),
                )
                .with_detail(json!({ "retry_after_seconds": seconds }));
                ([(RETRY_AFTER, seconds.to_string())], error).into_response()
            }
        }
    }
}

/// The one answer to a wrong user name or password.
fn wrong() -> ApiError {
    ApiError::new(StatusCode::UNAUTHORIZED, "wrong user name or password")
}

/// The user whose name and password these are.
pub(crate) async fn check(state: &SharedState, client: &Client, name: &str, password: String) -> Result<User, Refused> {
    let limiter = &state.auth.limiter;
    if let Some(wait) = limiter.wait(name, client.address) {
        return Err(Refused::Wait(wait));
    }
    let lookup = name.to_string();
    let found = state.store.run(move |store| store.user_for_login(&lookup)).await.map_err(ApiError::from)?;
    let permit = state.auth.password_checks.acquire().await.map_err(ApiError::internal)?;
    let (row, stored) = found.map_or((None, None), |(row, stored)| (Some(row), Some(stored)));
    let matched = tokio::task::spawn_blocking(move || password::verify(&password, stored.as_deref()))
        .await
        .map_err(ApiError::internal)?;
    drop(permit);
    match row {
        Some(row) if matched => {
            limiter.succeeded(name);
            Ok(User::from(row))
        }
        _ => {
            limiter.failed(name, client.address);
            let caller = Caller::Anonymous;
            activity::record(state, activity::Event::new(&caller, client, Action::LoginFailed)).await;
            Err(wrong().into())
        }
    }
}
