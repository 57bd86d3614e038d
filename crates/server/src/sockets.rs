//! The WebSockets open (`/api/live`, `/api/session`): at most `sockets` in all and
//! `sockets_per_client` per client (its address, as for connections); past either the upgrade
//! is answered 503. An open socket is pinged every `socket_ping` and closed once nothing at
//! all (a message or a pong) has come from its client for `socket_idle`: a browser answers
//! pings by itself, so this closes the sockets of clients that went away without closing.
//!
//! What a socket holds is bounded by these caps: one message of at most the body limit, one
//! render at a time (of at most the largest frame) and the model it shows.

use std::collections::HashMap;
use std::net::{IpAddr, Ipv4Addr, SocketAddr};
use std::sync::{Arc, Mutex};
use std::time::Duration;

use axum::body::Bytes;
use axum::extract::ws::{CloseFrame, Message, WebSocket};
use axum::extract::{ConnectInfo, FromRequestParts};
use axum::http::request::Parts;
use axum::http::StatusCode;
use serde_json::json;
use tokio::time::Instant;

use crate::app::SharedState;
use crate::connections::client_of;
use crate::error::ApiError;
use crate::limits::ServerLimits;

/// How long closing an idle socket waits for its close frame to be sent.
const CLOSE_WAIT: Duration = Duration::from_secs(1);
/// The close code of a socket closed for being idle ("going away").
const CLOSE_IDLE: u16 = 1001;

/// The sockets open, in all and per client.
pub(crate) struct Sockets {
    total: usize,
    per_client: usize,
    idle: Duration,
    ping: Duration,
    open: Arc<Mutex<(usize, HashMap<IpAddr, usize>)>>,
}

/// A socket's place among those open, given back when it is dropped.
pub(crate) struct SocketPlace {
    open: Arc<Mutex<(usize, HashMap<IpAddr, usize>)>>,
    client: IpAddr,
    idle: Duration,
    ping: Duration,
}

impl Sockets {
    pub(crate) fn new(limits: &ServerLimits) -> Sockets {
        Sockets {
            total: limits.sockets.max(1),
            per_client: limits.sockets_per_client.max(1),
            idle: limits.socket_idle,
            ping: limits.socket_ping.min(limits.socket_idle),
            open: Arc::default(),
        }
    }

    /// A place for a socket of `client`, or the 503 of a full cap.
    fn admit(&self, client: IpAddr) -> Result<SocketPlace, ApiError> {
        let mut open = self.open.lock().unwrap_or_else(|e| e.into_inner());
        let (total, per_client) = &mut *open;
        let mine = per_client.get(&client).copied().unwrap_or(0);
        let refused = if mine >= self.per_client {
            format!("this address has {mine} WebSockets open, the most one client may")
        } else if *total >= self.total {
            format!("the server has {total} WebSockets open, the most it keeps")
        } else {
            *per_client.entry(client).or_insert(0) += 1;
            *total += 1;
            return Ok(SocketPlace { open: self.open.clone(), client, idle: self.idle, ping: self.ping });
        };
        Err(ApiError::new(StatusCode::SERVICE_UNAVAILABLE, format!("{refused}; close one and try again"))
            .with_detail(json!({ "sockets_per_client": self.per_client, "sockets": self.total })))
    }
}

impl Drop for SocketPlace {
    fn drop(&mut self) {
        let mut open = self.open.lock().unwrap_or_else(|e| e.into_inner());
        let (total, per_client) = &mut *open;
        *total -= 1;
        if let Some(mine) = per_client.get_mut(&self.client) {
            *mine -= 1;
            if *mine == 0 {
                per_client.remove(&self.client);
            }
        }
    }
}

/// Takes a place for the WebSocket a request upgrades to (503 past a cap).
impl FromRequestParts<SharedState> for SocketPlace {
    type Rejection = ApiError;

    async fn from_request_parts(parts: &mut Parts, state: &SharedState) -> Result<SocketPlace, ApiError> {
        let peer =
            parts.extensions.get::<ConnectInfo<SocketAddr>>().map_or(IpAddr::V4(Ipv4Addr::UNSPECIFIED), |c| c.0.ip());
        state.sockets.admit(client_of(peer))
    }
}

impl SocketPlace {
    /// `socket`, pinged and closed when idle, holding this place while it is open.
    pub(crate) fn watch(self, socket: WebSocket) -> WatchedSocket {
        let now = Instant::now();
        WatchedSocket { socket, heard: now, next_ping: now + self.ping, place: self }
    }
}

/// A WebSocket that pings its client and ends once the client is silent for too long.
pub(crate) struct WatchedSocket {
    socket: WebSocket,
    /// When the client was last heard from.
    heard: Instant,
    next_ping: Instant,
    place: SocketPlace,
}

impl WatchedSocket {
    /// The next message from the client; `None` once the socket ended or was closed for
    /// being idle. Cancel-safe, as `WebSocket::recv`: a select may drop it between messages.
    pub(crate) async fn recv(&mut self) -> Option<Result<Message, axum::Error>> {
        loop {
            let silent_until = self.heard + self.place.idle;
            tokio::select! {
                message = self.socket.recv() => {
                    self.heard = Instant::now();
                    return message;
                }
                () = tokio::time::sleep_until(self.next_ping.min(silent_until)) => {
                    let now = Instant::now();
                    if now >= silent_until {
                        let reason = format!("nothing heard for {} s", self.place.idle.as_secs_f64());
                        let close = Message::Close(Some(CloseFrame { code: CLOSE_IDLE, reason: reason.into() }));
                        let _ = tokio::time::timeout(CLOSE_WAIT, self.socket.send(close)).await;
                        return None;
                    }
                    self.next_ping = now + self.place.ping;
                    if self.socket.send(Message::Ping(Bytes::new())).await.is_err() {
                        return None;
                    }
                }
            }
        }
    }

    pub(crate) async fn send(&mut self, message: Message) -> Result<(), axum::Error> {
        self.socket.send(message).await
    }
}
