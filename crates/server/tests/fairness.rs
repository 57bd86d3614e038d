//! Fair queuing: one client flooding the pool with heavy meshes is capped at its share of jobs
//! and waits behind itself; a polite client's mesh waits for one worker at most, not the flood.

mod common;

use std::io::{Read, Write};
use std::net::{SocketAddr, TcpStream};
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::time::{Duration, Instant};

use serde_json::{json, Value};
use server::ServerLimits;

/// `POST path` with `body` from the loopback address `from`: the status and how long it took.
fn post_from(base: &str, from: &str, path: &str, body: &Value) -> (u16, Duration) {
    let started = Instant::now();
    let to: SocketAddr = base.trim_start_matches("http://").parse().unwrap();
    let socket = socket2::Socket::new(socket2::Domain::IPV4, socket2::Type::STREAM, None).unwrap();
    socket.bind(&format!("{from}:0").parse::<SocketAddr>().unwrap().into()).unwrap();
    socket.connect(&to.into()).unwrap();
    let mut stream: TcpStream = socket.into();
    let body = body.to_string();
    let head = format!(
        "POST {path} HTTP/1.1\r\nhost: wrmr\r\ncontent-type: application/json\r\ncontent-length: {}\r\nconnection: close\r\n\r\n",
        body.len()
    );
    stream.write_all(head.as_bytes()).unwrap();
    stream.write_all(body.as_bytes()).unwrap();
    let mut reply = Vec::new();
    stream.read_to_end(&mut reply).unwrap();
    let status =
        String::from_utf8_lossy(&reply[..12.min(reply.len())]).split(' ').nth(1).unwrap_or("0").parse().unwrap();
    (status, started.elapsed())
}

#[test]
fn a_flooding_client_does_not_delay_a_polite_one() {
    let limits = ServerLimits { workers: 1, queue: 16, jobs_per_client: 4, ..ServerLimits::default() };
    let server = common::start_with(limits);
    // About half a second per mesh alone here: the flood's queue of four would be two seconds.
    let heavy = json!({ "source": common::heavy_model().replace("20000", "2000"), "resolution": 8 });
    let polite = json!({ "source": common::BALL, "resolution": 16 });
    // Alone, for the usual latencies.
    let (status, alone_heavy) = post_from(&server.base, "127.0.0.2", "/api/mesh", &heavy);
    assert_eq!(status, 200);
    let (status, alone_polite) = post_from(&server.base, "127.0.0.3", "/api/mesh", &polite);
    assert_eq!(status, 200);
    let (stop, busy_refusals, flood_done) = (AtomicBool::new(false), AtomicUsize::new(0), AtomicUsize::new(0));
    let latencies = std::thread::scope(|scope| {
        // Six at a time from one client, two past its share of four.
        for _ in 0..6 {
            scope.spawn(|| {
                while !stop.load(Ordering::Relaxed) {
                    match post_from(&server.base, "127.0.0.2", "/api/mesh", &heavy).0 {
                        // Its own queue may keep a flood job past its deadline.
                        200 | 504 => flood_done.fetch_add(1, Ordering::Relaxed),
                        503 => {
                            std::thread::sleep(Duration::from_millis(5));
                            busy_refusals.fetch_add(1, Ordering::Relaxed)
                        }
                        other => panic!("a flood request answered {other}"),
                    };
                }
            });
        }
        std::thread::sleep(alone_heavy * 3);
        let latencies: Vec<Duration> = (0..4)
            .map(|_| {
                let (status, took) = post_from(&server.base, "127.0.0.3", "/api/mesh", &polite);
                assert_eq!(status, 200);
                std::thread::sleep(alone_heavy / 2);
                took
            })
            .collect();
        stop.store(true, Ordering::Relaxed);
        latencies
    });
    assert!(busy_refusals.load(Ordering::Relaxed) > 0, "the flood was never refused past its share");
    assert!(flood_done.load(Ordering::Relaxed) >= 4, "the flood was not served");
    // At most the job on the worker, then the polite one: never the flood's queue of three more.
    let bound = alone_polite + alone_heavy * 2 + Duration::from_millis(300);
    for took in &latencies {
        assert!(
            *took < bound,
            "a polite mesh took {took:?} under the flood (alone {alone_polite:?}, a flood job {alone_heavy:?}): {latencies:?}"
        );
    }
}
