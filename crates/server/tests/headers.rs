//! Security headers on every response, whatever the route and status, and no CORS.

mod common;

use std::time::Duration;

use serde_json::json;

/// The response to `method path` with `body`, sent as a cross-origin request when `origin`
/// names another site: status and headers.
fn headers_of(
    base: &str,
    method: &str,
    path: &str,
    body: Option<&[u8]>,
    origin: Option<&str>,
) -> (u16, ureq::http::HeaderMap) {
    let agent: ureq::Agent = ureq::Agent::config_builder()
        .http_status_as_error(false)
        .allow_non_standard_methods(true)
        .timeout_global(Some(Duration::from_secs(60)))
        .build()
        .into();
    let mut request = ureq::http::Request::builder().method(method).uri(format!("{base}{path}"));
    if let Some(origin) = origin {
        request = request.header("origin", origin).header("access-control-request-method", "POST");
    }
    let request =
        request.header("content-type", "application/json").body(body.map(<[u8]>::to_vec).unwrap_or_default()).unwrap();
    let response = agent.run(request).expect("the server answers");
    (response.status().as_u16(), response.headers().clone())
}

/// A request (method, path, body, the Origin it is sent from) and the status it gets.
type Case<'a> = (&'a str, &'a str, Option<&'a [u8]>, Option<&'a str>, u16);

#[test]
fn every_route_and_status_carries_the_security_headers_and_no_cors() {
    let server = common::start();
    let compile = json!({ "source": common::BALL }).to_string();
    let mesh = json!({ "source": common::BALL, "resolution": 8 }).to_string();
    let huge = vec![b' '; 3 << 20];
    // Same-origin requests (no Origin header, as a browser sends a GET) and then cross-origin
    // ones, which the same-origin rule refuses when they would change something.
    let elsewhere = Some("https://elsewhere.example");
    let cases: Vec<Case> = vec![
        ("GET", "/", None, None, 200),
        ("GET", "/convert.html", None, None, 200),
        ("GET", "/js/main.js", None, None, 200),
        ("GET", "/js/mesh-worker.js", None, None, 200),
        ("GET", "/style.css", None, None, 200),
        ("GET", "/no-such-file", None, None, 404),
        ("GET", "/api/health", None, None, 200),
        ("GET", "/api/models", None, None, 200),
        ("GET", "/api/examples", None, None, 200),
        ("POST", "/api/compile", Some(compile.as_bytes()), None, 200),
        ("POST", "/api/mesh", Some(mesh.as_bytes()), None, 200),
        ("POST", "/api/mesh", Some(b"{not json"), None, 400),
        ("POST", "/api/compile", Some(&huge), None, 413),
        ("GET", "/api/live", None, None, 400),
        ("GET", "/api/session", None, None, 400),
        ("GET", "/api/no-such-route", None, None, 404),
        ("DELETE", "/api/health", None, None, 405),
        ("OPTIONS", "/api/mesh", None, None, 405),
        ("GET", "/api/models", None, elsewhere, 200),
        ("POST", "/api/compile", Some(compile.as_bytes()), elsewhere, 403),
        ("DELETE", "/api/models/1", None, elsewhere, 403),
        ("OPTIONS", "/api/mesh", None, elsewhere, 405),
    ];
    for (method, path, body, origin, status) in cases {
        let (got, headers) = headers_of(&server.base, method, path, body, origin);
        assert_eq!(got, status, "{method} {path}");
        let header = |name: &str| headers.get(name).map(|v| v.to_str().unwrap().to_string()).unwrap_or_default();
        let policy = header("content-security-policy");
        for part in ["default-src 'self'", "object-src 'none'", "base-uri 'none'", "frame-ancestors 'none'"] {
            assert!(policy.contains(part), "{method} {path}: {part} missing from {policy:?}");
        }
        let scripts = policy.split(';').next().unwrap();
        assert!(scripts.starts_with("script-src 'self'"), "{method} {path}: {scripts}");
        assert_eq!(scripts.contains("blob:"), path == "/js/mesh-worker.js", "{method} {path}: {scripts}");
        assert!(!scripts.contains("unsafe-"), "{policy}");
        assert!(policy.contains("style-src 'self' 'unsafe-inline'"), "{policy}");
        assert_eq!(header("x-content-type-options"), "nosniff", "{method} {path}");
        assert_eq!(header("referrer-policy"), "no-referrer", "{method} {path}");
        assert_eq!(header("x-frame-options"), "DENY", "{method} {path}");
        let cors: Vec<_> = headers.keys().filter(|k| k.as_str().starts_with("access-control-")).collect();
        assert!(cors.is_empty(), "{method} {path}: {cors:?}");
    }
}
