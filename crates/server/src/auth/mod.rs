//! Who is calling: the [`Caller`] of every request, found from its bearer token or session
//! cookie, or the one local user when the server runs in local mode (no accounts yet and a
//! loopback address). Every route takes a `Caller` and decides with it ([`crate::access`] for
//! models); nothing here decides what a caller may do.
//!
//! One middleware, [`guard`], runs before every route: it refuses cross-origin requests that
//! change something or open a WebSocket ([`origin`]), finds the caller (local mode, else a
//! bearer token, else a session cookie, else anonymous), refuses a bad token (401) and a
//! cookie-authenticated change without the session's `X-CSRF-Token` (403), and leaves the
//! [`Identity`] in the request's extensions, where the `Caller` extractor reads it. docs/
//! SECURITY.md "Authentication" describes the scheme.

mod login;
mod mode;
mod origin;
pub(crate) mod password;
mod rate_limit;
mod secret;
pub(crate) mod session;
pub(crate) mod token;

use std::time::Duration;

use axum::extract::{FromRequestParts, Request, State};
use axum::http::header::AUTHORIZATION;
use axum::http::request::Parts;
use axum::http::StatusCode;
use axum::middleware::Next;
use axum::response::{IntoResponse, Response};

use crate::app::SharedState;
use crate::error::ApiError;
use crate::store::UserRow;

pub(crate) use login::{check as check_password, Refused};
pub use mode::NoAccounts;
pub(crate) use mode::{check_exposure, is_loopback};
pub(crate) use secret::Secret;

pub(crate) type UserId = i64;

/// The header that carries the session's CSRF token on a change signed in by cookie.
pub(crate) const CSRF_HEADER: &str = "x-csrf-token";

/// A signed-in user.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct User {
    pub(crate) id: UserId,
    pub(crate) name: String,
    pub(crate) admin: bool,
}

impl From<UserRow> for User {
    fn from(row: UserRow) -> User {
        User { id: row.id, name: row.name, admin: row.admin }
    }
}

#[derive(Clone, Debug, PartialEq)]
pub(crate) enum Caller {
    /// Local mode: no account exists and the server listens on loopback; this one user owns
    /// every model and may do everything.
    Local,
    /// No (valid) credentials, on a server with accounts.
    Anonymous,
    /// A user signed in by session cookie or bearer token.
    User(User),
}

impl Caller {
    /// The user, if one is signed in.
    pub(crate) fn user(&self) -> Option<&User> {
        match self {
            Caller::User(user) => Some(user),
            Caller::Local | Caller::Anonymous => None,
        }
    }

    /// Whether the caller may run arbitrary computation (compile, mesh or render a posted
    /// `source`): the local user and signed-in users, not anonymous visitors, so an exposed
    /// server is not a free render farm.
    pub(crate) fn may_compute(&self) -> bool {
        !matches!(self, Caller::Anonymous)
    }

    /// Whether the caller administers users and reads the whole activity log.
    pub(crate) fn is_admin(&self) -> bool {
        match self {
            Caller::Local => true,
            Caller::Anonymous => false,
            Caller::User(user) => user.admin,
        }
    }
}

/// How the caller was recognised.
#[derive(Clone, Debug)]
pub(crate) enum Via {
    /// Local mode, or no credentials.
    Nothing,
    /// A session cookie: the session's stored hash and its CSRF token.
    Session { id_hash: String, csrf: Secret },
    /// A bearer token.
    Token,
}

/// The verified caller of a request and how it was recognised, put in the request's
/// extensions by [`guard`].
#[derive(Clone, Debug)]
pub(crate) struct Identity {
    pub(crate) caller: Caller,
    pub(crate) via: Via,
}

impl Identity {
    fn plain(caller: Caller) -> Identity {
        Identity { caller, via: Via::Nothing }
    }
}

/// The bounds of authentication: sessions, sign-in rate limits and how often a server with no
/// accounts looks for new ones.
#[derive(Clone, Debug)]
pub struct AuthLimits {
    /// How long a browser session lasts from sign-in.
    pub session_lifetime: Duration,
    /// Failed sign-ins in a row for one account name before each further one is delayed.
    pub failures_per_account: u32,
    /// Failed sign-ins in a row from one client address before each further one is delayed.
    pub failures_per_address: u32,
    /// The first delay; each further failure doubles it.
    pub first_delay: Duration,
    /// The longest delay.
    pub longest_delay: Duration,
    /// The account names and the client addresses the rate limits remember, at most, each.
    pub remembered_clients: usize,
    /// How often a server with no accounts looks again whether one was added.
    pub accounts_recheck: Duration,
    /// Password verifications (argon2id, 19 MiB each) that run at once.
    pub password_checks: usize,
}

impl Default for AuthLimits {
    fn default() -> AuthLimits {
        AuthLimits {
            session_lifetime: Duration::from_secs(14 * 24 * 3600),
            failures_per_account: 5,
            failures_per_address: 20,
            first_delay: Duration::from_secs(1),
            longest_delay: Duration::from_secs(15 * 60),
            remembered_clients: 10_000,
            accounts_recheck: Duration::from_secs(1),
            password_checks: std::thread::available_parallelism().map_or(2, |n| n.get()),
        }
    }
}

/// The authentication state the server keeps.
pub(crate) struct Auth {
    pub(crate) limits: AuthLimits,
    /// Whether the server is behind a TLS proxy: the cookie is `Secure`, and local mode is off.
    pub(crate) behind_tls: bool,
    pub(crate) mode: mode::Mode,
    pub(crate) limiter: rate_limit::LoginLimiter,
    pub(crate) password_checks: tokio::sync::Semaphore,
}

impl Auth {
    pub(crate) fn new(limits: &AuthLimits, behind_tls: bool) -> Auth {
        Auth {
            limits: limits.clone(),
            behind_tls,
            mode: mode::Mode::new(behind_tls, limits.accounts_recheck),
            limiter: rate_limit::LoginLimiter::new(limits),
            password_checks: tokio::sync::Semaphore::new(limits.password_checks.max(1)),
        }
    }
}

/// The middleware before every route: the same-origin rule, then who is calling.
pub(crate) async fn guard(State(state): State<SharedState>, request: Request, next: Next) -> Response {
    // The body is not `Sync`: the checks borrow only the head, across their awaits.
    let (mut parts, body) = request.into_parts();
    match identify(&state, &parts).await {
        Ok(Ok(identity)) => {
            parts.extensions.insert(identity);
            next.run(Request::from_parts(parts, body)).await
        }
        Ok(Err(bad_token)) => bad_token.into_response(),
        Err(error) => error.into_response(),
    }
}

async fn identify(state: &SharedState, request: &Parts) -> Result<Result<Identity, token::BadToken>, ApiError> {
    let (method, headers) = (&request.method, &request.headers);
    if origin::is_guarded(method, headers) {
        origin::check(headers, &request.uri)?;
    }
    if state.auth.mode.is_local(&state.store).await? {
        return Ok(Ok(Identity::plain(Caller::Local)));
    }
    if let Some(authorization) = headers.get(AUTHORIZATION) {
        return token::authenticate(state, authorization).await;
    }
    let Some(id) = session::from_headers(headers) else { return Ok(Ok(Identity::plain(Caller::Anonymous))) };
    let id_hash = id.hash();
    let Some((user, csrf)) = session::find(state, id_hash.clone()).await? else {
        return Ok(Ok(Identity::plain(Caller::Anonymous)));
    };
    if origin::changes_state(method) {
        let sent = headers.get(CSRF_HEADER).ok_or_else(|| {
            ApiError::new(
                StatusCode::FORBIDDEN,
                "a change signed in by cookie needs the header X-CSRF-Token (from /api/auth/login or /api/auth/me)",
            )
        })?;
        if !sent.to_str().is_ok_and(|sent| csrf.matches(sent)) {
            return Err(ApiError::new(StatusCode::FORBIDDEN, "the X-CSRF-Token is not this session's"));
        }
    }
    Ok(Ok(Identity { caller: Caller::User(user), via: Via::Session { id_hash, csrf } }))
}

impl FromRequestParts<SharedState> for Identity {
    type Rejection = ApiError;

    async fn from_request_parts(parts: &mut Parts, _state: &SharedState) -> Result<Identity, ApiError> {
        parts
            .extensions
            .get::<Identity>()
            .cloned()
            .ok_or_else(|| ApiError::internal("the authentication layer did not run"))
    }
}

impl FromRequestParts<SharedState> for Caller {
    type Rejection = ApiError;

    async fn from_request_parts(parts: &mut Parts, state: &SharedState) -> Result<Caller, ApiError> {
        Identity::from_request_parts(parts, state).await.map(|identity| identity.caller)
    }
}
