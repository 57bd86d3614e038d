//! Who a request's heavy jobs count for: the signed-in user, else the client's address (as
//! connections count it). A layer around every route sets it in a task-local for the
//! request's handler, and the evaluation pool reads it when a job is submitted, to serve
//! clients in turn and cap each one's jobs ([`crate::eval::pool`]). Work started outside a
//! request's task (WebSocket views) counts for no client: it is served in turn as one.

use std::net::SocketAddr;

use axum::extract::{ConnectInfo, FromRequestParts, Request, State};
use axum::middleware::Next;
use axum::response::Response;

use crate::app::SharedState;
use crate::auth::Caller;
use crate::connections::client_of;

tokio::task_local! {
    static CLIENT: String;
}

/// The client the current task's jobs count for, if a request set one.
pub(crate) fn current_client() -> Option<String> {
    CLIENT.try_with(Clone::clone).ok()
}

/// Runs the request with its client set.
pub(crate) async fn scope(State(state): State<SharedState>, req: Request, next: Next) -> Response {
    let (mut parts, body) = req.into_parts();
    let user = Caller::from_request_parts(&mut parts, &state).await.ok().and_then(|c| c.user().map(|u| u.id));
    let client = match user {
        Some(id) => format!("user {id}"),
        None => match parts.extensions.get::<ConnectInfo<SocketAddr>>() {
            Some(ConnectInfo(peer)) => format!("address {}", client_of(peer.ip())),
            None => String::new(),
        },
    };
    CLIENT.scope(client, next.run(Request::from_parts(parts, body))).await
}
