//! Browser sessions: a random id in the `wrmr_session` cookie (HttpOnly, SameSite=Lax,
//! Path=/, Max-Age the session's lifetime, Secure behind TLS), kept on the server only as its
//! SHA-256 with the user, an expiry and the session's CSRF token. Signing out deletes the
//! record, so the cookie is worth nothing after, wherever a copy of it went.

use std::time::Duration;

use axum::http::header::COOKIE as COOKIE_HEADER;
use axum::http::{HeaderMap, HeaderValue};

use super::secret::Secret;
use super::User;
use crate::app::SharedState;
use crate::error::ApiError;

/// The name of the session cookie.
pub(crate) const COOKIE: &str = "wrmr_session";

/// The `Set-Cookie` value that holds session `id` for `lifetime`.
pub(crate) fn cookie(id: &Secret, lifetime: Duration, secure: bool) -> HeaderValue {
    set_cookie(id.expose(), lifetime.as_secs(), secure)
}

/// The `Set-Cookie` value that makes the browser forget the session cookie.
pub(crate) fn removal(secure: bool) -> HeaderValue {
    set_cookie("", 0, secure)
}

fn set_cookie(value: &str, max_age: u64, secure: bool) -> HeaderValue {
    let secure = if secure { "; Secure" } else { "" };
    HeaderValue::try_from(format!("{COOKIE}={value}; HttpOnly; SameSite=Lax; Path=/; Max-Age={max_age}{secure}"))
        .expect("a cookie of hex digits is a valid header value")
}

/// The session id the request's cookies carry, if any.
pub(crate) fn from_headers(headers: &HeaderMap) -> Option<Secret> {
    headers
        .get_all(COOKIE_HEADER)
        .iter()
        .filter_map(|v| v.to_str().ok())
        .flat_map(|v| v.split(';'))
        .filter_map(|pair| pair.trim().split_once('='))
        .find(|(name, value)| *name == COOKIE && !value.is_empty())
        .map(|(_, value)| Secret::new(value.to_string()))
}

/// A new session for `user`: the cookie to set and the session's CSRF token.
pub(crate) async fn start(state: &SharedState, user: &User) -> Result<(HeaderValue, Secret), ApiError> {
    let id = Secret::random("").map_err(ApiError::internal)?;
    let csrf = Secret::random("").map_err(ApiError::internal)?;
    let lifetime = state.auth.limits.session_lifetime;
    let (hash, token, user_id) = (id.hash(), csrf.expose().to_string(), user.id);
    state.store.run(move |store| store.add_session(user_id, &hash, &token, lifetime.as_secs_f64())).await?;
    Ok((cookie(&id, lifetime, state.auth.behind_tls), csrf))
}

/// The user of a live session and its CSRF token.
pub(crate) async fn find(state: &SharedState, id_hash: String) -> Result<Option<(User, Secret)>, ApiError> {
    let found = state.store.run(move |store| store.session(&id_hash)).await?;
    Ok(found.map(|(row, csrf)| (User::from(row), Secret::new(csrf))))
}

/// Deletes a session record.
pub(crate) async fn end(state: &SharedState, id_hash: String) -> Result<(), ApiError> {
    Ok(state.store.run(move |store| store.end_session(&id_hash)).await?)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_cookie_has_every_attribute_and_is_found_among_others() {
        let id = Secret::new("abc123".into());
        let set = cookie(&id, Duration::from_secs(3600), false);
        assert_eq!(set, "wrmr_session=abc123; HttpOnly; SameSite=Lax; Path=/; Max-Age=3600");
        assert!(cookie(&id, Duration::from_secs(1), true).to_str().unwrap().ends_with("; Secure"));
        assert_eq!(removal(false), "wrmr_session=; HttpOnly; SameSite=Lax; Path=/; Max-Age=0");
        let mut headers = HeaderMap::new();
        headers.append(COOKIE_HEADER, "theme=dark; wrmr_session_x=1".parse().unwrap());
        assert_eq!(from_headers(&headers), None);
        headers.append(COOKIE_HEADER, "a=b;  wrmr_session=abc123".parse().unwrap());
        assert_eq!(from_headers(&headers), Some(id));
    }
}
