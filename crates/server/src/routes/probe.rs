//! `/api/probe/download`: bytes for the client probe to time (web/js/probe.js). They are
//! random, so no compression on the way shrinks them, made as they are sent (a large probe
//! holds no memory), and never cached.

use std::convert::Infallible;
use std::time::{SystemTime, UNIX_EPOCH};

use axum::body::{Body, Bytes};
use axum::extract::Query;
use axum::http::header::{CACHE_CONTROL, CONTENT_LENGTH, CONTENT_TYPE};
use axum::response::{IntoResponse, Response};
use axum::routing::get;
use axum::Router;
use serde::Deserialize;

use crate::app::SharedState;
use crate::error::ApiError;

pub use adapt::profile::MAX_PROBE_BYTES;
/// The probe when `bytes` is not given.
const DEFAULT_PROBE_BYTES: u64 = 64 << 10;
const CHUNK: usize = 64 << 10;

pub(crate) fn router() -> Router<SharedState> {
    Router::new().route("/api/probe/download", get(download))
}

#[derive(Deserialize)]
struct DownloadQuery {
    bytes: Option<u64>,
}

async fn download(
    query: Result<Query<DownloadQuery>, axum::extract::rejection::QueryRejection>,
) -> Result<Response, ApiError> {
    let Query(query) = query
        .map_err(|e| ApiError::bad_request(format!("`bytes` must be a whole number of bytes: {}", e.body_text())))?;
    let total = query.bytes.unwrap_or(DEFAULT_PROBE_BYTES).clamp(1, MAX_PROBE_BYTES);
    let seed = SystemTime::now().duration_since(UNIX_EPOCH).map_or(1, |d| d.as_nanos() as u64) | 1;
    let chunks = total.div_ceil(CHUNK as u64);
    let stream = futures_util::stream::iter((0..chunks).map(move |i| {
        let len = (total - i * CHUNK as u64).min(CHUNK as u64) as usize;
        Ok::<_, Infallible>(Bytes::from(random_bytes(seed.wrapping_add(i.wrapping_mul(0x9E37_79B9_7F4A_7C15)), len)))
    }));
    let headers = [
        (CONTENT_TYPE, "application/octet-stream".to_string()),
        (CACHE_CONTROL, "no-store".to_string()),
        (CONTENT_LENGTH, total.to_string()),
    ];
    Ok((headers, Body::from_stream(stream)).into_response())
}

/// `len` bytes of xorshift64* from `seed`.
fn random_bytes(seed: u64, len: usize) -> Vec<u8> {
    let mut state = seed | 1;
    let mut out = Vec::with_capacity(len + 8);
    while out.len() < len {
        state ^= state >> 12;
        state ^= state << 25;
        state ^= state >> 27;
        out.extend_from_slice(&state.wrapping_mul(0x2545_F491_4F6C_DD1D).to_le_bytes());
    }
    out.truncate(len);
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_bytes_do_not_compress() {
        let bytes = random_bytes(12345, 1 << 16);
        let mut counts = [0usize; 256];
        for &b in &bytes {
            counts[b as usize] += 1;
        }
        // Near 8 bits of entropy a byte: nothing for a compressor to take.
        let n = bytes.len() as f64;
        let entropy: f64 = counts.iter().filter(|&&c| c > 0).map(|&c| -(c as f64 / n) * (c as f64 / n).log2()).sum();
        assert!(entropy > 7.99, "{entropy}");
        assert_ne!(random_bytes(1, 64), random_bytes(3, 64));
    }
}
