//! The same-origin rule, in every mode: a request that changes something (any method but GET,
//! HEAD and OPTIONS) or opens a WebSocket is refused (403) when a browser says it comes from
//! another site: `Sec-Fetch-Site: cross-site`, or an `Origin` whose host and port are not
//! those of the request's `Host`. Requests without these headers (scripts, `curl`) pass: only
//! browsers send them, and only browsers carry a victim's cookies or reach a local server
//! from a foreign page.

use axum::http::header::{HOST, ORIGIN, UPGRADE};
use axum::http::{HeaderMap, Method, StatusCode, Uri};

use crate::error::ApiError;

/// Whether the request changes something or opens a WebSocket, so must be same-origin.
pub(crate) fn is_guarded(method: &Method, headers: &HeaderMap) -> bool {
    changes_state(method) || is_upgrade(headers)
}

/// Every method but the safe ones.
pub(crate) fn changes_state(method: &Method) -> bool {
    !matches!(*method, Method::GET | Method::HEAD | Method::OPTIONS)
}

fn is_upgrade(headers: &HeaderMap) -> bool {
    headers.get_all(UPGRADE).iter().any(|v| v.to_str().is_ok_and(|v| v.to_ascii_lowercase().contains("websocket")))
}

fn cross_origin(what: &str) -> ApiError {
    ApiError::new(
        StatusCode::FORBIDDEN,
        format!("cross-origin requests that change anything or open a WebSocket are refused ({what})"),
    )
}

/// Refuses a cross-site request.
pub(crate) fn check(headers: &HeaderMap, uri: &Uri) -> Result<(), ApiError> {
    if headers.get("sec-fetch-site").is_some_and(|v| v.as_bytes().eq_ignore_ascii_case(b"cross-site")) {
        return Err(cross_origin("Sec-Fetch-Site: cross-site"));
    }
    let Some(origin) = headers.get(ORIGIN) else { return Ok(()) };
    let origin = origin.to_str().map_err(|_| cross_origin("the Origin is not text"))?;
    let host = headers.get(HOST).and_then(|v| v.to_str().ok()).or_else(|| uri.authority().map(|a| a.as_str()));
    let Some(host) = host else { return Err(cross_origin("the request has no Host")) };
    if same_origin(origin, host) {
        Ok(())
    } else {
        Err(cross_origin("the Origin is not this server"))
    }
}

/// Whether `origin` (`scheme://host[:port]`) names the server reached as `host` (`host[:port]`).
fn same_origin(origin: &str, host: &str) -> bool {
    let Some((scheme, authority)) = origin.split_once("://") else { return false };
    let default_port = match scheme.to_ascii_lowercase().as_str() {
        "http" => 80,
        "https" => 443,
        _ => return false,
    };
    match (split_port(authority, default_port), split_port(host, default_port)) {
        (Some((a, p)), Some((b, q))) => a.eq_ignore_ascii_case(b) && p == q,
        _ => false,
    }
}

/// `host[:port]` (an IPv6 host in brackets) as the host and the port, the default if none.
fn split_port(authority: &str, default_port: u16) -> Option<(&str, u16)> {
    if authority.is_empty() || authority.contains(['/', '@', '?', '#']) {
        return None;
    }
    let host_end = if authority.starts_with('[') {
        authority.find(']')? + 1
    } else {
        authority.find(':').unwrap_or(authority.len())
    };
    let (host, rest) = authority.split_at(host_end);
    match rest.strip_prefix(':') {
        Some(port) => Some((host, port.parse().ok()?)),
        None if rest.is_empty() => Some((host, default_port)),
        None => None,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn origins_match_their_host_and_port_only() {
        assert!(same_origin("http://127.0.0.1:8080", "127.0.0.1:8080"));
        assert!(same_origin("http://Example.com", "example.com:80"));
        assert!(same_origin("https://example.com", "example.com"));
        assert!(same_origin("http://[::1]:8080", "[::1]:8080"));
        assert!(!same_origin("http://127.0.0.1:8081", "127.0.0.1:8080"));
        assert!(!same_origin("http://evil.example", "127.0.0.1:8080"));
        assert!(!same_origin("null", "127.0.0.1:8080"));
        assert!(!same_origin("https://example.com", "example.com:80"));
        assert!(!same_origin("http://example.com.evil:80", "example.com"));
        assert!(!same_origin("file://", "example.com"));
    }

    #[test]
    fn only_changes_and_websockets_are_guarded() {
        let mut headers = HeaderMap::new();
        assert!(!is_guarded(&Method::GET, &headers));
        assert!(is_guarded(&Method::POST, &headers) && is_guarded(&Method::DELETE, &headers));
        headers.insert(UPGRADE, "WebSocket".parse().unwrap());
        assert!(is_guarded(&Method::GET, &headers));
    }
}
