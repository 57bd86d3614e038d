//! The web client at `/`: the files of `web/` built into the binary, with their content types.
//! Everything that is not an API route lands here; unknown `/api/...` paths answer JSON 404s.

use axum::http::header::{CACHE_CONTROL, CONTENT_TYPE};
use axum::http::{Method, Uri};
use axum::response::{IntoResponse, Response};
use axum::Router;

use crate::app::SharedState;
use crate::embedded::web_file;
use crate::error::ApiError;

pub(crate) fn router() -> Router<SharedState> {
    Router::new().fallback(serve)
}

async fn serve(method: Method, uri: Uri) -> Result<Response, ApiError> {
    let path = uri.path();
    if path == "/api" || path.starts_with("/api/") {
        return Err(ApiError::not_found(format!("no API route {path}")));
    }
    if method != Method::GET && method != Method::HEAD {
        return Err(ApiError::new(axum::http::StatusCode::METHOD_NOT_ALLOWED, "only GET serves files"));
    }
    let mut file = path.trim_start_matches('/').to_string();
    if file.is_empty() || file.ends_with('/') {
        file.push_str("index.html");
    }
    let body = web_file(&file).ok_or_else(|| ApiError::not_found(format!("no file {path}")))?;
    // The files change with the binary, so browsers revalidate rather than keep stale ones.
    Ok(([(CONTENT_TYPE, content_type(&file)), (CACHE_CONTROL, "no-cache")], body).into_response())
}

fn content_type(file: &str) -> &'static str {
    let extension = file.rsplit_once('.').map_or("", |(_, e)| e);
    match extension.to_ascii_lowercase().as_str() {
        "html" | "htm" => "text/html; charset=utf-8",
        "js" | "mjs" => "text/javascript; charset=utf-8",
        "css" => "text/css; charset=utf-8",
        "json" | "map" => "application/json",
        "svg" => "image/svg+xml",
        "png" => "image/png",
        "jpg" | "jpeg" => "image/jpeg",
        "gif" => "image/gif",
        "webp" => "image/webp",
        "ico" => "image/x-icon",
        "wasm" => "application/wasm",
        "woff2" => "font/woff2",
        "woff" => "font/woff",
        "ttf" => "font/ttf",
        "txt" | "md" | "hf" => "text/plain; charset=utf-8",
        _ => "application/octet-stream",
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn content_types_by_extension() {
        assert_eq!(content_type("index.html"), "text/html; charset=utf-8");
        assert_eq!(content_type("vendor/three.module.JS"), "text/javascript; charset=utf-8");
        assert_eq!(content_type("LICENSE"), "application/octet-stream");
    }
}
