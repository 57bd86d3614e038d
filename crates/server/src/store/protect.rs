//! What the protection of a model reads from the store: the export formats its owner lets
//! viewers download (`models.exports`, the formats' API names, comma-separated).

use mesh::io::Format;
use rusqlite::OptionalExtension;

use super::{ModelId, Store};

impl Store {
    /// The export formats viewers of model `id` may download; empty when there is no such
    /// model or none are allowed. A name no format has allows nothing.
    pub(crate) fn export_formats(&self, id: ModelId) -> rusqlite::Result<Vec<Format>> {
        let conn = self.conn();
        let stored: Option<String> = conn
            .query_row("SELECT exports FROM models WHERE id = ?1 AND deleted IS NULL", [id], |r| r.get(0))
            .optional()?;
        Ok(stored.unwrap_or_default().split(',').filter_map(|name| Format::from_extension(name.trim())).collect())
    }
}
