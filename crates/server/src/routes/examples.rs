//! `/api/examples`: the example models built into the binary, with a description taken from
//! each file's header comment.

use std::sync::LazyLock;

use axum::routing::get;
use axum::{Json, Router};
use serde::Serialize;
use serde_json::{json, Value};

use crate::app::SharedState;
use crate::embedded::EXAMPLES;

/// The longest description, in characters.
const MAX_DESCRIPTION_CHARS: usize = 300;

pub(crate) fn router() -> Router<SharedState> {
    Router::new().route("/api/examples", get(list))
}

#[derive(Serialize)]
struct Example {
    name: &'static str,
    file: &'static str,
    description: String,
    source: &'static str,
}

static ALL: LazyLock<Vec<Example>> = LazyLock::new(|| {
    EXAMPLES
        .iter()
        .map(|&(file, source)| Example {
            name: file.strip_suffix(".hf").unwrap_or(file),
            file,
            description: describe(file, source),
            source,
        })
        .collect()
});

async fn list() -> Json<Value> {
    Json(json!({ "examples": *ALL }))
}

/// The first sentence of the header comment, without a leading `FILE:`.
fn describe(file: &str, source: &str) -> String {
    let header: Vec<&str> = source.lines().map_while(|l| l.trim_start().strip_prefix("--")).map(str::trim).collect();
    let text = header.join(" ");
    let text = text.strip_prefix(file).and_then(|t| t.strip_prefix(':')).unwrap_or(&text).trim();
    let sentence = text.find(". ").map_or(text, |end| &text[..=end]);
    sentence.chars().take(MAX_DESCRIPTION_CHARS).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn description_is_the_first_sentence_of_the_header() {
        let source = "-- ball.hf: a ball of radius 2,\n-- centred. Box: the default.\nball(x[3]) { ball = 1; }";
        assert_eq!(describe("ball.hf", source), "a ball of radius 2, centred.");
        assert_eq!(describe("m.hf", "m(x[3]) { m = 1; }"), "");
    }

    #[test]
    fn every_bundled_example_is_listed_with_a_description() {
        assert!(ALL.len() >= 10);
        assert!(ALL.iter().all(|e| !e.description.is_empty() && e.file.ends_with(".hf")));
    }
}
