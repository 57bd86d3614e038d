//! The security headers of every response: a strict Content-Security-Policy, `nosniff`, no
//! referrer, no framing, and no CORS (no `Access-Control-*` header is ever sent, so browsers
//! keep other sites' pages from reading the API).
//!
//! The policy allows exactly what the page does: its scripts, styles, images and connections
//! (fetch and WebSockets) from this origin; images also from `data:` (the icon) and `blob:`
//! (slides and frames). No page has an inline script (a test below holds every page built
//! into the binary to that), so `script-src` is `'self'` alone. The mesh worker alone may also import a `blob:` module: the model compiled to JavaScript.
//! Styles may also be inline: the editor (CodeMirror) writes its styles into `<style>`
//! elements it creates; scripts never may.

use std::sync::OnceLock;

use axum::extract::Request;
use axum::http::header::{CONTENT_SECURITY_POLICY, REFERRER_POLICY, X_CONTENT_TYPE_OPTIONS, X_FRAME_OPTIONS};
use axum::http::{HeaderName, HeaderValue};
use axum::middleware::Next;
use axum::response::Response;

/// The worker that imports a `blob:` module (web/js/client-mesh.js starts it).
const MESH_WORKER: &str = "/js/mesh-worker.js";

/// The policy's parts but `script-src`.
const REST: &str =
    "default-src 'self'; style-src 'self' 'unsafe-inline'; img-src 'self' data: blob:; connect-src 'self'; \
worker-src 'self'; font-src 'self'; object-src 'none'; base-uri 'none'; form-action 'self'; frame-ancestors 'none'";

/// The policies of the pages and of the mesh worker.
struct Policies {
    page: HeaderValue,
    worker: HeaderValue,
}

fn policies() -> &'static Policies {
    static POLICIES: OnceLock<Policies> = OnceLock::new();
    POLICIES.get_or_init(|| {
        let page = format!("script-src 'self'; {REST}");
        let worker = format!("script-src 'self' blob:; {REST}");
        Policies {
            page: HeaderValue::from_str(&page).expect("the policy is ASCII"),
            worker: HeaderValue::from_str(&worker).expect("the policy is ASCII"),
        }
    })
}

/// Sets the security headers on the response to `req`.
pub(crate) async fn secure(req: Request, next: Next) -> Response {
    let worker = req.uri().path() == MESH_WORKER;
    let mut response = next.run(req).await;
    let headers = response.headers_mut();
    let policies = policies();
    headers.insert(CONTENT_SECURITY_POLICY, if worker { policies.worker.clone() } else { policies.page.clone() });
    headers.insert(X_CONTENT_TYPE_OPTIONS, HeaderValue::from_static("nosniff"));
    headers.insert(REFERRER_POLICY, HeaderValue::from_static("no-referrer"));
    headers.insert(X_FRAME_OPTIONS, HeaderValue::from_static("DENY"));
    headers.insert(HeaderName::from_static("cross-origin-opener-policy"), HeaderValue::from_static("same-origin"));
    let cors: Vec<HeaderName> =
        headers.keys().filter(|name| name.as_str().starts_with("access-control-")).cloned().collect();
    for name in cors {
        headers.remove(name);
    }
    response
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::embedded::web_pages;

    /// Whether `page` has a `<script>` element without a `src`: one the policy would block.
    fn has_inline_script(page: &str) -> bool {
        page.match_indices("<script").any(|(at, _)| {
            let tag = &page[at..];
            !tag[..tag.find('>').unwrap_or(tag.len())].contains("src=")
        })
    }

    #[test]
    fn no_page_of_the_client_has_an_inline_script() {
        assert!(has_inline_script("<head><script>a = 1;</script></head>"));
        assert!(!has_inline_script("<head><script type=\"module\" src=\"js/main.js\"></script></head>"));
        let pages: Vec<&str> = web_pages().map(|(path, _)| path).collect();
        assert!(pages.contains(&"index.html") && pages.contains(&"convert.html"), "{pages:?}");
        for (path, page) in web_pages() {
            assert!(!has_inline_script(&String::from_utf8_lossy(page)), "{path} has an inline script");
        }
    }

    #[test]
    fn scripts_come_from_this_origin_only_and_blob_modules_only_in_the_worker() {
        let page = policies().page.to_str().unwrap();
        let scripts = page.split(';').next().unwrap();
        assert_eq!(scripts, "script-src 'self'", "{page}");
        assert!(!page.contains("unsafe-eval"), "{page}");
        assert!(policies().worker.to_str().unwrap().starts_with("script-src 'self' blob:;"));
    }
}
