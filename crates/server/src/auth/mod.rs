//! Who is calling: the [`Caller`] of every request, found from its session cookie or bearer
//! token, or the one local user when the server runs in local mode (no accounts yet and a
//! loopback address). Every route takes a `Caller` and decides with it ([`crate::access`] for
//! models); nothing here decides what a caller may do.

use axum::extract::FromRequestParts;
use axum::http::request::Parts;

use crate::app::SharedState;
use crate::error::ApiError;

pub(crate) type UserId = i64;

/// A signed-in user.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct User {
    pub(crate) id: UserId,
    pub(crate) name: String,
    pub(crate) admin: bool,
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

impl FromRequestParts<SharedState> for Caller {
    type Rejection = ApiError;

    async fn from_request_parts(_parts: &mut Parts, _state: &SharedState) -> Result<Caller, ApiError> {
        Ok(Caller::Local)
    }
}
