//! Personal API tokens for scripts: `wrmr_` and 64 hex digits, sent as
//! `Authorization: Bearer TOKEN`, shown once when made and kept only as their SHA-256, with an
//! optional expiry and the time last used. A wrong, expired or revoked token is refused
//! (401), never treated as anonymous, so a script learns at once that its token is bad.

use axum::http::header::WWW_AUTHENTICATE;
use axum::http::{HeaderValue, StatusCode};
use axum::response::{IntoResponse, Response};

use super::secret::Secret;
use super::{Caller, Identity, User, Via};
use crate::app::SharedState;
use crate::error::ApiError;
use crate::store::TokenInfo;

/// What every token starts with, so a leaked one is easy to recognise.
pub(crate) const PREFIX: &str = "wrmr_";
/// The longest token name, in characters.
pub(crate) const MAX_NAME_CHARS: usize = 64;
/// The longest lifetime a token may be given: ten years.
pub(crate) const MAX_SECONDS: u64 = 10 * 366 * 24 * 3600;

/// A refused `Authorization` header: 401 with `WWW-Authenticate: Bearer`.
pub(crate) struct BadToken(&'static str);

impl IntoResponse for BadToken {
    fn into_response(self) -> Response {
        let challenge = HeaderValue::from_static("Bearer error=\"invalid_token\"");
        ([(WWW_AUTHENTICATE, challenge)], ApiError::new(StatusCode::UNAUTHORIZED, self.0)).into_response()
    }
}

/// The identity an `Authorization` header proves.
pub(crate) async fn authenticate(
    state: &SharedState,
    header: &HeaderValue,
) -> Result<Result<Identity, BadToken>, ApiError> {
    let Some(token) = header.to_str().ok().and_then(|v| v.strip_prefix("Bearer ")) else {
        return Ok(Err(BadToken("the Authorization header must be `Bearer TOKEN`")));
    };
    let hash = Secret::new(token.trim().to_string()).hash();
    match state.store.run(move |store| store.use_token(&hash)).await? {
        Some(row) => Ok(Ok(Identity { caller: Caller::User(User::from(row)), via: Via::Token })),
        None => Ok(Err(BadToken("the token is wrong, expired or revoked"))),
    }
}

/// Makes a token for `user`, lasting `seconds` if given: its record and the token itself.
pub(crate) async fn create(
    state: &SharedState,
    user: &User,
    name: String,
    seconds: Option<u64>,
) -> Result<(TokenInfo, Secret), ApiError> {
    let token = Secret::random(PREFIX).map_err(ApiError::internal)?;
    let (hash, user_id) = (token.hash(), user.id);
    let info = state.store.run(move |store| store.add_token(user_id, &name, &hash, seconds.map(|s| s as f64))).await?;
    Ok((info, token))
}
