//! The files built into the binary by build.rs: the bundled example models and the web client,
//! so one executable runs anywhere. The client's `js/facts.js` is written by build.rs from the
//! Rust constants the page shares (`crates/server/tests/facts.rs` checks its values).

include!(concat!(env!("OUT_DIR"), "/embedded.rs"));

/// A file of the web client by its path below `web/`.
pub(crate) fn web_file(path: &str) -> Option<&'static [u8]> {
    WEB.binary_search_by(|(p, _)| (*p).cmp(path)).ok().map(|i| WEB[i].1)
}

/// The pages of the web client: each `.html` file with its contents.
#[cfg(test)]
pub(crate) fn web_pages() -> impl Iterator<Item = (&'static str, &'static [u8])> {
    WEB.iter().copied().filter(|(path, _)| path.ends_with(".html"))
}
