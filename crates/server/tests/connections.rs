//! Connection limits and timeouts: request heads that never end, clients that open more
//! connections than their share, and bodies that never arrive do not keep the server from
//! answering everyone else.

mod common;

use std::io::{Read, Write};
use std::net::{SocketAddr, TcpStream};
use std::time::{Duration, Instant};

use server::ServerLimits;

/// A connection to the server from the loopback address `from` (any of 127.0.0.0/8).
fn connect_from(base: &str, from: &str) -> TcpStream {
    let to: SocketAddr = base.trim_start_matches("http://").parse().unwrap();
    let socket = socket2::Socket::new(socket2::Domain::IPV4, socket2::Type::STREAM, None).unwrap();
    socket.bind(&format!("{from}:0").parse::<SocketAddr>().unwrap().into()).unwrap();
    socket.connect(&to.into()).unwrap();
    socket.into()
}

/// Reads what the server sends until it closes the connection, within `limit`: the bytes,
/// and whether it closed.
fn read_to_close(stream: &mut TcpStream, limit: Duration) -> (Vec<u8>, bool) {
    stream.set_read_timeout(Some(limit)).unwrap();
    let mut got = Vec::new();
    let mut buf = [0u8; 4096];
    loop {
        match stream.read(&mut buf) {
            Ok(0) => return (got, true),
            Ok(n) => got.extend_from_slice(&buf[..n]),
            Err(e) if matches!(e.kind(), std::io::ErrorKind::WouldBlock | std::io::ErrorKind::TimedOut) => {
                return (got, false)
            }
            // A reset is a close too.
            Err(_) => return (got, true),
        }
    }
}

/// `GET /api/health` on a new connection from `from`: the status line and how long it took.
fn health_from(base: &str, from: &str) -> (String, Duration) {
    let started = Instant::now();
    let mut stream = connect_from(base, from);
    stream.write_all(b"GET /api/health HTTP/1.1\r\nhost: wrmr\r\nconnection: close\r\n\r\n").unwrap();
    let (reply, _) = read_to_close(&mut stream, Duration::from_secs(10));
    let text = String::from_utf8_lossy(&reply).to_string();
    (text.lines().next().unwrap_or_default().to_string(), started.elapsed())
}

#[test]
fn half_sent_request_heads_are_closed_and_health_still_answers() {
    let limits = ServerLimits {
        header_time: Duration::from_millis(600),
        connections: 400,
        connections_per_client: 400,
        ..ServerLimits::default()
    };
    let server = common::start_with(limits);
    let mut stalled: Vec<TcpStream> = (0..200)
        .map(|_| {
            let mut stream = connect_from(&server.base, "127.0.0.1");
            stream.write_all(b"POST /api/mesh HTTP/1.1\r\nhost: wrmr\r\ncontent-ty").unwrap();
            stream
        })
        .collect();
    let opened = Instant::now();
    let (status, took) = health_from(&server.base, "127.0.0.1");
    assert_eq!(status, "HTTP/1.1 200 OK");
    assert!(took < Duration::from_millis(250), "health took {took:?} among 200 stalled heads");
    for stream in &mut stalled {
        let (_, closed) = read_to_close(stream, Duration::from_secs(3));
        assert!(closed, "a stalled head was still open after {:?}", opened.elapsed());
    }
    assert!(opened.elapsed() < Duration::from_secs(3), "{:?}", opened.elapsed());
    // Their places are given back: a full share of new connections is admitted.
    let (status, _) = health_from(&server.base, "127.0.0.1");
    assert_eq!(status, "HTTP/1.1 200 OK");
}

#[test]
fn a_client_past_its_share_is_refused_at_once_and_others_are_served() {
    let limits = ServerLimits { connections: 24, connections_per_client: 8, ..ServerLimits::default() };
    let server = common::start_with(limits);
    let greedy: Vec<TcpStream> = (0..8).map(|_| connect_from(&server.base, "127.0.0.2")).collect();
    // The server counts a connection once it has accepted it.
    std::thread::sleep(Duration::from_millis(100));
    let started = Instant::now();
    let mut ninth = connect_from(&server.base, "127.0.0.2");
    let (reply, closed) = read_to_close(&mut ninth, Duration::from_secs(2));
    assert!(closed && started.elapsed() < Duration::from_millis(500), "{:?}", started.elapsed());
    let reply = String::from_utf8_lossy(&reply);
    assert!(reply.starts_with("HTTP/1.1 503") && reply.contains("too many connections"), "{reply}");
    let (status, took) = health_from(&server.base, "127.0.0.1");
    assert_eq!(status, "HTTP/1.1 200 OK");
    assert!(took < Duration::from_millis(250), "{took:?}");
    // Past the cap in all, everyone is refused until connections close.
    let more: Vec<TcpStream> = (3..7)
        .flat_map(|k| (0..4).map(move |_| k))
        .map(|k| connect_from(&server.base, &format!("127.0.0.{k}")))
        .collect();
    std::thread::sleep(Duration::from_millis(100));
    let (status, _) = health_from(&server.base, "127.0.0.1");
    assert!(status.starts_with("HTTP/1.1 503"), "{status}");
    drop((greedy, more));
    std::thread::sleep(Duration::from_millis(100));
    let (status, _) = health_from(&server.base, "127.0.0.2");
    assert_eq!(status, "HTTP/1.1 200 OK");
}

#[test]
fn a_body_that_never_arrives_is_answered_408_in_time() {
    let limits = ServerLimits { body_time: Duration::from_millis(500), ..ServerLimits::default() };
    let server = common::start_with(limits);
    let mut stream = connect_from(&server.base, "127.0.0.1");
    let started = Instant::now();
    stream.write_all(b"POST /api/compile HTTP/1.1\r\nhost: wrmr\r\ncontent-length: 1000\r\n\r\n{\"source\":").unwrap();
    let (reply, _) = read_to_close(&mut stream, Duration::from_secs(3));
    let reply = String::from_utf8_lossy(&reply);
    assert!(reply.starts_with("HTTP/1.1 408"), "{reply}");
    assert!(reply.contains("not received within 0.5 s"), "{reply}");
    assert!(started.elapsed() < Duration::from_secs(2), "{:?}", started.elapsed());
}

#[test]
fn idle_keep_alive_connections_are_closed_after_the_head_time() {
    let limits = ServerLimits { header_time: Duration::from_millis(500), ..ServerLimits::default() };
    let server = common::start_with(limits);
    let mut stream = connect_from(&server.base, "127.0.0.1");
    stream.write_all(b"GET /api/health HTTP/1.1\r\nhost: wrmr\r\n\r\n").unwrap();
    let started = Instant::now();
    let (reply, closed) = read_to_close(&mut stream, Duration::from_secs(3));
    assert!(String::from_utf8_lossy(&reply).starts_with("HTTP/1.1 200"));
    assert!(closed, "the idle connection stayed open");
    let idle = started.elapsed();
    assert!(idle >= Duration::from_millis(400) && idle < Duration::from_secs(2), "{idle:?}");
}

/// Opens `/api/session` from `from`: the socket, or the status the upgrade was refused with.
fn session_from(base: &str, from: &str) -> Result<tungstenite::WebSocket<TcpStream>, u16> {
    let stream = connect_from(base, from);
    let url = format!("{}/api/session", base.replace("http://", "ws://"));
    match tungstenite::client(url.as_str(), stream) {
        Ok((socket, _)) => Ok(socket),
        Err(tungstenite::HandshakeError::Failure(tungstenite::Error::Http(response))) => {
            Err(response.status().as_u16())
        }
        Err(e) => panic!("the upgrade failed otherwise: {e}"),
    }
}

#[test]
fn websockets_are_capped_per_client_and_in_all() {
    let limits = ServerLimits { sockets: 5, sockets_per_client: 3, ..ServerLimits::default() };
    let server = common::start_with(limits);
    let mut mine: Vec<_> = (0..3).map(|_| session_from(&server.base, "127.0.0.2").unwrap()).collect();
    assert_eq!(session_from(&server.base, "127.0.0.2").err(), Some(503), "a fourth from one client");
    let others: Vec<_> = (0..2).map(|_| session_from(&server.base, "127.0.0.3").unwrap()).collect();
    assert_eq!(session_from(&server.base, "127.0.0.4").err(), Some(503), "a sixth in all");
    // The sockets admitted work, and a closed one gives its place back.
    let mut socket = mine.pop().unwrap();
    socket.send(tungstenite::Message::text(r#"{"type":"ping","t":1}"#)).unwrap();
    let pong = socket.read().unwrap();
    assert!(pong.to_text().unwrap().contains("pong"), "{pong:?}");
    socket.close(None).unwrap();
    while socket.read().is_ok() {}
    std::thread::sleep(Duration::from_millis(100));
    assert!(session_from(&server.base, "127.0.0.4").is_ok());
    drop((mine, others));
}

#[test]
fn a_silent_websocket_is_closed_and_one_that_answers_pings_stays() {
    let limits = ServerLimits {
        socket_ping: Duration::from_millis(100),
        socket_idle: Duration::from_millis(500),
        ..ServerLimits::default()
    };
    let server = common::start_with(limits);
    let mut answering = session_from(&server.base, "127.0.0.1").unwrap();
    let mut silent = session_from(&server.base, "127.0.0.1").unwrap();
    answering.get_mut().set_read_timeout(Some(Duration::from_millis(50))).unwrap();
    let started = Instant::now();
    let mut pings = 0;
    while started.elapsed() < Duration::from_millis(1500) {
        // Reading answers the pings read with pongs.
        match answering.read() {
            Ok(tungstenite::Message::Ping(_)) => pings += 1,
            Ok(other) => panic!("the answering socket got {other:?}"),
            Err(tungstenite::Error::Io(e)) if e.kind() == std::io::ErrorKind::WouldBlock => {}
            Err(e) => panic!("the answering socket ended after {:?}: {e}", started.elapsed()),
        }
    }
    assert!(pings >= 5, "{pings} pings in 1.5 s");
    // The silent one never read, so never answered: it was closed with a reason. Its frames
    // are read raw (a client reading them would answer the pings into a closed socket).
    let (raw, closed) = read_to_close(silent.get_mut(), Duration::from_secs(2));
    assert!(closed, "the silent socket is still open");
    let mut close = 1001u16.to_be_bytes().to_vec();
    close.extend_from_slice(b"nothing heard for 0.5 s");
    assert!(raw.windows(close.len()).any(|w| w == close), "no close frame with its reason in {raw:?}");
}
