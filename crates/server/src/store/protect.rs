//! What the protection of a model reads from the store: the export formats its owner lets
//! viewers download (`models.exports`, comma-separated `mesh::io` extensions).

use rusqlite::OptionalExtension;

use super::{ModelId, Store};

impl Store {
    /// The export formats viewers of model `id` may download, as stored (lower case, no
    /// dots); empty when there is no such model or none are allowed.
    pub(crate) fn export_formats(&self, id: ModelId) -> rusqlite::Result<Vec<String>> {
        let conn = self.conn();
        let stored: Option<String> = conn
            .query_row("SELECT exports FROM models WHERE id = ?1 AND deleted IS NULL", [id], |r| r.get(0))
            .optional()?;
        Ok(stored
            .unwrap_or_default()
            .split(',')
            .map(|name| name.trim().to_ascii_lowercase())
            .filter(|name| !name.is_empty())
            .collect())
    }
}
