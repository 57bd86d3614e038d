//! The security headers of every response: a strict Content-Security-Policy, `nosniff`, no
//! referrer, no framing, and no CORS (no `Access-Control-*` header is ever sent, so browsers
//! keep other sites' pages from reading the API).
//!
//! The policy allows exactly what the page does: its scripts, styles, images and connections
//! (fetch and WebSockets) from this origin; images also from `data:` (the icon) and `blob:`
//! (slides and frames); the one inline script of each page (the theme, set before the first
//! paint) by its hash, computed here from the pages built into the binary so it follows them.
//! The mesh worker alone may also import a `blob:` module: the model compiled to JavaScript.
//! Styles may also be inline: the editor (CodeMirror) writes its styles into `<style>`
//! elements it creates; scripts never may.

use std::sync::OnceLock;

use axum::extract::Request;
use axum::http::header::{CONTENT_SECURITY_POLICY, REFERRER_POLICY, X_CONTENT_TYPE_OPTIONS, X_FRAME_OPTIONS};
use axum::http::{HeaderName, HeaderValue};
use axum::middleware::Next;
use axum::response::Response;
use base64::Engine;
use sha2::{Digest, Sha256};

use crate::embedded::web_pages;

/// The worker that imports a `blob:` module (web/js/client-mesh.js starts it).
const MESH_WORKER: &str = "/js/mesh-worker.js";

/// The policy's parts but `script-src`.
const REST: &str =
    "default-src 'self'; style-src 'self' 'unsafe-inline'; img-src 'self' data: blob:; connect-src 'self'; \
worker-src 'self'; font-src 'self'; object-src 'none'; base-uri 'none'; form-action 'self'; frame-ancestors 'none'";

/// The hashes (`'sha256-...'`) of every inline `<script>` of `pages`.
fn inline_script_hashes<'a>(pages: impl Iterator<Item = &'a [u8]>) -> Vec<String> {
    let mut hashes = Vec::new();
    for page in pages {
        let text = String::from_utf8_lossy(page);
        let mut rest = text.as_ref();
        while let Some(start) = rest.find("<script") {
            let after = &rest[start..];
            let Some(open_end) = after.find('>') else { break };
            let (tag, body) = (&after[..open_end], &after[open_end + 1..]);
            let Some(close) = body.find("</script>") else { break };
            if !tag.contains("src=") {
                let digest = Sha256::digest(&body.as_bytes()[..close]);
                let hash = format!("'sha256-{}'", base64::engine::general_purpose::STANDARD.encode(digest));
                if !hashes.contains(&hash) {
                    hashes.push(hash);
                }
            }
            rest = &body[close..];
        }
    }
    hashes
}

/// The policies of the pages and of the mesh worker.
struct Policies {
    page: HeaderValue,
    worker: HeaderValue,
}

fn policies() -> &'static Policies {
    static POLICIES: OnceLock<Policies> = OnceLock::new();
    POLICIES.get_or_init(|| {
        let hashes = inline_script_hashes(web_pages().map(|(_, page)| page)).join(" ");
        let page = format!("script-src 'self' {hashes}; {REST}");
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

    #[test]
    fn inline_scripts_are_hashed_and_external_ones_are_not() {
        let page = b"<head><script>a = 1;</script><script type=\"module\" src=\"js/main.js\"></script>\
<script>\n b();\n</script></head>";
        let hashes = inline_script_hashes([&page[..]].into_iter());
        // `echo -n 'a = 1;' | openssl dgst -sha256 -binary | base64`
        assert_eq!(hashes.len(), 2, "{hashes:?}");
        assert_eq!(hashes[0], "'sha256-+B4P3mELzC9+K6hvRZAJzBhAm2vqILTv5LBWPkH5ONA='");
    }

    #[test]
    fn every_page_of_the_client_has_its_inline_scripts_allowed() {
        let page = policies().page.to_str().unwrap();
        assert!(page.contains("'sha256-"), "{page}");
        let scripts = page.split(';').next().unwrap();
        assert!(
            !page.contains("unsafe-inline") && !page.contains("unsafe-eval") && !scripts.contains("blob:"),
            "{page}"
        );
        assert!(policies().worker.to_str().unwrap().starts_with("script-src 'self' blob:;"));
    }
}
