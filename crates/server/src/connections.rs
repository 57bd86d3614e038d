//! The HTTP server loop: accepts connections within a cap overall and per client address,
//! serves each with HTTP/1.1 (and its upgrade to WebSocket) under a time limit for every
//! request head, which is also how long an idle keep-alive connection stays open, and a time
//! limit for reading each request body. A connection past a cap is answered 503 at once if its
//! socket takes the bytes without waiting, and closed: it holds its file descriptor for no
//! longer than that. The peer's address reaches handlers as `ConnectInfo<SocketAddr>`.
//!
//! A client is its IP address, and for IPv6 its /64 network (one host commonly holds a whole
//! /64). An upgraded connection (a WebSocket) keeps its place in the count until it closes.

use std::collections::HashMap;
use std::convert::Infallible;
use std::future::Future;
use std::io;
use std::net::{IpAddr, Ipv6Addr, SocketAddr};
use std::pin::Pin;
use std::sync::{Arc, Mutex};
use std::task::{Context, Poll};
use std::time::Duration;

use axum::body::{Body, Bytes};
use axum::extract::ConnectInfo;
use axum::http::Request;
use axum::Router;
use http_body::{Body as HttpBody, Frame, SizeHint};
use hyper::body::Incoming;
use hyper::server::conn::http1;
use hyper_util::rt::{TokioIo, TokioTimer};
use tokio::io::{AsyncRead, AsyncWrite, ReadBuf};
use tokio::net::{TcpListener, TcpStream};
use tokio::sync::{mpsc, watch};
use tokio::time::{Instant, Sleep};

use crate::limits::ServerLimits;
use crate::log_limit::{self, RateLimit, LOG_INTERVAL};

/// How long accepting pauses after it failed (out of file descriptors, say), so the loop does
/// not spin while the condition lasts.
const ACCEPT_PAUSE: Duration = Duration::from_millis(50);
/// The answer to a connection past a cap, written only if the socket takes it at once.
const REFUSED: &[u8] = b"HTTP/1.1 503 Service Unavailable\r\ncontent-type: application/json\r\n\
content-length: 60\r\nretry-after: 5\r\nconnection: close\r\n\r\n\
{\"error\":\"too many connections from this address or in all\"}";

static ACCEPT_FAILED: RateLimit = RateLimit::new(LOG_INTERVAL);
static REFUSED_LOG: RateLimit = RateLimit::new(LOG_INTERVAL);

/// The bounds the loop serves within, from [`ServerLimits`].
#[derive(Clone, Copy, Debug)]
pub(crate) struct ConnectionLimits {
    pub(crate) total: usize,
    pub(crate) per_client: usize,
    pub(crate) header_time: Duration,
    pub(crate) body_time: Duration,
}

impl ConnectionLimits {
    pub(crate) fn new(limits: &ServerLimits) -> ConnectionLimits {
        ConnectionLimits {
            total: limits.connections.max(1),
            per_client: limits.connections_per_client.max(1),
            header_time: limits.header_time,
            body_time: limits.body_time,
        }
    }
}

/// The client a peer address counts for: its IPv4 address, or its IPv6 /64.
pub(crate) fn client_of(ip: IpAddr) -> IpAddr {
    match ip {
        IpAddr::V4(_) => ip,
        IpAddr::V6(v6) => match v6.to_ipv4_mapped() {
            Some(v4) => IpAddr::V4(v4),
            None => IpAddr::V6(Ipv6Addr::from(u128::from(v6) & !((1u128 << 64) - 1))),
        },
    }
}

/// The open connections, in all and per client.
#[derive(Default)]
struct Tally {
    open: Mutex<(usize, HashMap<IpAddr, usize>)>,
}

/// A connection's place in the [`Tally`], given back when it is dropped.
struct Place {
    tally: Arc<Tally>,
    client: IpAddr,
}

impl Tally {
    fn lock(&self) -> std::sync::MutexGuard<'_, (usize, HashMap<IpAddr, usize>)> {
        // A poisoned lock still guards consistent counts: each update is made whole under it.
        self.open.lock().unwrap_or_else(|e| e.into_inner())
    }

    /// A place for a connection of `client`, unless a cap is reached.
    fn admit(self: &Arc<Tally>, client: IpAddr, limits: &ConnectionLimits) -> Option<Place> {
        let mut open = self.lock();
        let (total, per_client) = &mut *open;
        let mine = per_client.entry(client).or_insert(0);
        if *total >= limits.total || *mine >= limits.per_client {
            if *mine == 0 {
                per_client.remove(&client);
            }
            return None;
        }
        *mine += 1;
        *total += 1;
        Some(Place { tally: self.clone(), client })
    }
}

impl Drop for Place {
    fn drop(&mut self) {
        let mut open = self.tally.lock();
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

/// A connection's stream, holding its place for as long as it is open (an upgraded one too).
struct Counted {
    stream: TcpStream,
    _place: Place,
}

impl AsyncRead for Counted {
    fn poll_read(mut self: Pin<&mut Self>, cx: &mut Context<'_>, buf: &mut ReadBuf<'_>) -> Poll<io::Result<()>> {
        Pin::new(&mut self.stream).poll_read(cx, buf)
    }
}

impl AsyncWrite for Counted {
    fn poll_write(mut self: Pin<&mut Self>, cx: &mut Context<'_>, buf: &[u8]) -> Poll<io::Result<usize>> {
        Pin::new(&mut self.stream).poll_write(cx, buf)
    }

    fn poll_flush(mut self: Pin<&mut Self>, cx: &mut Context<'_>) -> Poll<io::Result<()>> {
        Pin::new(&mut self.stream).poll_flush(cx)
    }

    fn poll_shutdown(mut self: Pin<&mut Self>, cx: &mut Context<'_>) -> Poll<io::Result<()>> {
        Pin::new(&mut self.stream).poll_shutdown(cx)
    }

    fn poll_write_vectored(
        mut self: Pin<&mut Self>,
        cx: &mut Context<'_>,
        bufs: &[io::IoSlice<'_>],
    ) -> Poll<io::Result<usize>> {
        Pin::new(&mut self.stream).poll_write_vectored(cx, bufs)
    }

    fn is_write_vectored(&self) -> bool {
        self.stream.is_write_vectored()
    }
}

/// A request body that fails once it has not been read whole within its time from the
/// request's head.
struct TimedBody {
    inner: Incoming,
    deadline: Pin<Box<Sleep>>,
    seconds: f64,
}

/// A request body not received in time.
#[derive(Debug)]
pub(crate) struct BodyTimeout {
    seconds: f64,
}

impl std::fmt::Display for BodyTimeout {
    fn fmt(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
        write!(f, "the request body was not received within {} s", self.seconds)
    }
}

impl std::error::Error for BodyTimeout {}

impl HttpBody for TimedBody {
    type Data = Bytes;
    type Error = Box<dyn std::error::Error + Send + Sync>;

    fn poll_frame(mut self: Pin<&mut Self>, cx: &mut Context<'_>) -> Poll<Option<Result<Frame<Bytes>, Self::Error>>> {
        if let Poll::Ready(frame) = Pin::new(&mut self.inner).poll_frame(cx) {
            return Poll::Ready(frame.map(|f| f.map_err(Into::into)));
        }
        match self.deadline.as_mut().poll(cx) {
            Poll::Ready(()) => Poll::Ready(Some(Err(Box::new(BodyTimeout { seconds: self.seconds })))),
            Poll::Pending => Poll::Pending,
        }
    }

    fn is_end_stream(&self) -> bool {
        self.inner.is_end_stream()
    }

    fn size_hint(&self) -> SizeHint {
        self.inner.size_hint()
    }
}

/// Serves `router` on `listener` within `limits` until `shutdown` completes, then lets the
/// connections open finish their requests for at most `wait`.
pub(crate) async fn serve(
    listener: TcpListener,
    router: Router,
    limits: ConnectionLimits,
    shutdown: impl Future<Output = ()>,
    wait: Duration,
) {
    let tally = Arc::new(Tally::default());
    let mut builder = http1::Builder::new();
    builder.timer(TokioTimer::new()).header_read_timeout(limits.header_time).keep_alive(true);
    // Told to every connection when the server stops; each holds a sender of `closed`, so
    // the channel ends once every connection has.
    let (stopping, stop) = watch::channel(false);
    let (closed, mut all_closed) = mpsc::channel::<()>(1);
    tokio::pin!(shutdown);
    loop {
        let (stream, peer) = tokio::select! {
            accepted = listener.accept() => match accepted {
                Ok(accepted) => accepted,
                Err(e) => {
                    log_limit::warn(&ACCEPT_FAILED, format_args!("cannot accept a connection: {e}"));
                    tokio::time::sleep(ACCEPT_PAUSE).await;
                    continue;
                }
            },
            () = &mut shutdown => break,
        };
        let Some(place) = tally.admit(client_of(peer.ip()), &limits) else {
            refuse(stream, peer);
            continue;
        };
        let _ = stream.set_nodelay(true);
        let io = TokioIo::new(Counted { stream, _place: place });
        let (router, body_time) = (router.clone(), limits.body_time);
        let service = hyper::service::service_fn(move |mut req: Request<Incoming>| {
            req.extensions_mut().insert(ConnectInfo(peer));
            let req = req.map(|inner| {
                let deadline = Box::pin(tokio::time::sleep_until(Instant::now() + body_time));
                Body::new(TimedBody { inner, deadline, seconds: body_time.as_secs_f64() })
            });
            let mut router = router.clone();
            async move {
                Ok::<_, Infallible>(tower_service::Service::call(&mut router, req).await.unwrap_or_else(|e| match e {}))
            }
        });
        let conn = builder.serve_connection(io, service).with_upgrades();
        let (mut stop, closed) = (stop.clone(), closed.clone());
        tokio::spawn(async move {
            let _closed = closed;
            tokio::pin!(conn);
            tokio::select! {
                _ = conn.as_mut() => return,
                _ = stop.wait_for(|stopping| *stopping) => conn.as_mut().graceful_shutdown(),
            }
            let _ = conn.await;
        });
    }
    drop(listener);
    let _ = stopping.send(true);
    drop(closed);
    let _ = tokio::time::timeout(wait, all_closed.recv()).await;
}

/// Answers a connection past a cap with 503 if its socket takes the bytes now, and closes it.
fn refuse(stream: TcpStream, peer: SocketAddr) {
    log_limit::warn(&REFUSED_LOG, format_args!("refused a connection from {peer}: too many connections"));
    let _ = stream.try_write(REFUSED);
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_refusal_is_a_whole_json_response() {
        let text = std::str::from_utf8(REFUSED).unwrap();
        let (head, body) = text.split_once("\r\n\r\n").unwrap();
        assert!(head.contains(&format!("content-length: {}", body.len())), "{head}");
        assert!(serde_json::from_str::<serde_json::Value>(body).unwrap()["error"].is_string());
    }

    #[test]
    fn a_client_is_its_address_or_its_ipv6_network() {
        let v4: IpAddr = "10.1.2.3".parse().unwrap();
        assert_eq!(client_of(v4), v4);
        let a: IpAddr = "2001:db8:1:2:aaaa::1".parse().unwrap();
        let b: IpAddr = "2001:db8:1:2:bbbb::9".parse().unwrap();
        let c: IpAddr = "2001:db8:1:3::1".parse().unwrap();
        assert_eq!(client_of(a), client_of(b));
        assert_ne!(client_of(a), client_of(c));
        assert_eq!(client_of("::ffff:10.1.2.3".parse().unwrap()), v4);
    }

    #[test]
    fn places_are_capped_in_all_and_per_client_and_given_back() {
        let limits =
            ConnectionLimits { total: 3, per_client: 2, header_time: Duration::ZERO, body_time: Duration::ZERO };
        let tally = Arc::new(Tally::default());
        let (a, b): (IpAddr, IpAddr) = ("10.0.0.1".parse().unwrap(), "10.0.0.2".parse().unwrap());
        let first = tally.admit(a, &limits).unwrap();
        let _second = tally.admit(a, &limits).unwrap();
        assert!(tally.admit(a, &limits).is_none(), "a third from one client");
        let _third = tally.admit(b, &limits).unwrap();
        assert!(tally.admit(b, &limits).is_none(), "a fourth in all");
        drop(first);
        assert!(tally.admit(a, &limits).is_some());
        assert_eq!(tally.lock().0, 2, "the place admitted and dropped at once is given back");
    }
}
