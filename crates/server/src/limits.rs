//! The bounds the server holds requests and its own memory to ([`ServerLimits`], docs/API.md
//! "Limits"), and the one check of a model source's size that saving and evaluating share.

use std::time::Duration;

use crate::auth::AuthLimits;

/// The bounds on what one request may ask for and on what the server keeps.
#[derive(Clone, Debug)]
pub struct ServerLimits {
    /// The largest request body.
    pub body_bytes: usize,
    /// The largest model source, saved or evaluated.
    pub source_bytes: usize,
    /// The most register-tape operations a model may compile to before it is evaluated.
    pub operations: usize,
    /// The most triangles one mesh may have.
    pub triangles: usize,
    /// How long one evaluation (mesh, export, slice) may run, waiting for a worker included.
    pub time: Duration,
    /// Evaluations that run at once, each on its own blocking thread.
    pub workers: usize,
    /// Evaluations that may wait for a worker; past that a request is refused with 503.
    pub queue: usize,
    /// Evaluations one client (a signed-in user, else an address) may have running or
    /// waiting at once; past it its next is refused with 503.
    pub jobs_per_client: usize,
    /// The memory the rendered slides may take: their JPEG bytes and their decks' compiled
    /// models, by estimate.
    pub slide_cache_bytes: usize,
    /// How long one deck of slides may be rendered ahead, from its start.
    pub slides_ahead_time: Duration,
    /// The bytes of JPEG one deck rendered ahead may make; past them the rest waits to be asked for.
    pub slides_ahead_bytes: usize,
    /// The compiled models kept for the requests that follow, at most.
    pub compiled_models: usize,
    /// The memory the compiled models kept may take, by an estimate of their size in bytes.
    pub compiled_bytes: usize,
    /// How many days the activity log keeps an entry; older ones are deleted at start and once
    /// a day. At least 1.
    pub activity_retention_days: u32,
    /// Sessions, sign-in rate limits and the look for new accounts.
    pub auth: AuthLimits,
    /// Connections open at once, in all; past it a new one is answered 503 and closed. Keep it
    /// below the process's limit of open files (`ulimit -n`).
    pub connections: usize,
    /// Connections open at once from one client (an IPv4 address or an IPv6 /64).
    pub connections_per_client: usize,
    /// How long a client has to send a request head, which is also how long an idle
    /// keep-alive connection stays open; past it the connection is closed.
    pub header_time: Duration,
    /// How long a client has to send a request body, from its head; past it the request is
    /// answered 408.
    pub body_time: Duration,
    /// WebSockets open at once, in all; past it an upgrade is answered 503.
    pub sockets: usize,
    /// WebSockets open at once from one client.
    pub sockets_per_client: usize,
    /// How long a WebSocket stays open with nothing (no message, no pong) from its client.
    pub socket_idle: Duration,
    /// How often an open WebSocket is pinged.
    pub socket_ping: Duration,
}

impl Default for ServerLimits {
    fn default() -> ServerLimits {
        let workers = std::thread::available_parallelism().map_or(2, |n| n.get());
        ServerLimits {
            body_bytes: 2 << 20,
            source_bytes: 1 << 20,
            operations: 500_000,
            triangles: 8_000_000,
            time: Duration::from_secs(20),
            workers,
            queue: 4 * workers,
            jobs_per_client: (5 * workers / 2).max(2),
            slide_cache_bytes: 256 << 20,
            slides_ahead_time: Duration::from_secs(300),
            slides_ahead_bytes: 64 << 20,
            compiled_models: 64,
            compiled_bytes: 256 << 20,
            activity_retention_days: 365,
            auth: AuthLimits::default(),
            connections: 768,
            connections_per_client: 64,
            header_time: Duration::from_secs(15),
            body_time: Duration::from_secs(60),
            sockets: 256,
            sockets_per_client: 16,
            socket_idle: Duration::from_secs(90),
            socket_ping: Duration::from_secs(30),
        }
    }
}

/// A model source past the size limit (413).
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct SourceTooLarge {
    pub(crate) bytes: usize,
    pub(crate) limit: usize,
}

impl std::fmt::Display for SourceTooLarge {
    fn fmt(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
        write!(f, "the model source is {} bytes; the limit is {}", self.bytes, self.limit)
    }
}

/// Refuses a model source longer than `limit` bytes.
pub(crate) fn check_source(source: &str, limit: usize) -> Result<(), SourceTooLarge> {
    if source.len() > limit {
        return Err(SourceTooLarge { bytes: source.len(), limit });
    }
    Ok(())
}
