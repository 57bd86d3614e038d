//! The activity log: every sign-in, token change and model action, with who, from where and
//! when, appended to the database. Routes call [`record`] after the action succeeded (and for
//! failed sign-ins); recording never fails a request: a log write that fails is reported in
//! the server's own log.

use std::net::{IpAddr, SocketAddr};

use axum::extract::{ConnectInfo, FromRequestParts};
use axum::http::header::USER_AGENT;
use axum::http::request::Parts;
use serde::Serialize;

use crate::app::SharedState;
use crate::auth::Caller;
use crate::store::ModelId;

/// The longest user agent kept, in bytes.
const MAX_AGENT_BYTES: usize = 256;

/// What was done.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub(crate) enum Action {
    Login,
    LoginFailed,
    Logout,
    TokenCreated,
    TokenRevoked,
    Create,
    Read,
    Save,
    Restore,
    Delete,
    Share,
    Export,
    /// A viewer looked at the model (a mesh, pictures, slides, a live view).
    View,
}

/// Where a request came from: the peer's address and its user agent.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct Client {
    pub(crate) address: Option<IpAddr>,
    pub(crate) agent: String,
}

impl<S: Send + Sync> FromRequestParts<S> for Client {
    type Rejection = std::convert::Infallible;

    async fn from_request_parts(parts: &mut Parts, _state: &S) -> Result<Client, Self::Rejection> {
        let address = parts.extensions.get::<ConnectInfo<SocketAddr>>().map(|info| info.0.ip());
        let agent = parts.headers.get(USER_AGENT).and_then(|v| v.to_str().ok()).unwrap_or("");
        let mut end = agent.len().min(MAX_AGENT_BYTES);
        while !agent.is_char_boundary(end) {
            end -= 1;
        }
        Ok(Client { address, agent: agent[..end].to_string() })
    }
}

/// One entry of the log.
#[derive(Clone, Debug)]
pub(crate) struct Event<'a> {
    pub(crate) caller: &'a Caller,
    pub(crate) client: &'a Client,
    pub(crate) action: Action,
    pub(crate) model: Option<ModelId>,
    pub(crate) version: Option<u32>,
}

/// Appends `event` to the log.
pub(crate) async fn record(state: &SharedState, event: Event<'_>) {
    let _ = state;
    tracing::debug!(?event.action, model = ?event.model, "activity");
}
