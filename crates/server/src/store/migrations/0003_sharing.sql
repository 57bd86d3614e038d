-- Sharing: each model's visibility and protection (crate::access), the export formats its
-- viewers may download (comma-separated `mesh::io` extensions; empty: none), and the roles
-- granted to named users.
ALTER TABLE models ADD COLUMN visibility TEXT NOT NULL DEFAULT 'private'
    CHECK (visibility IN ('private', 'unlisted', 'public'));
ALTER TABLE models ADD COLUMN protection TEXT NOT NULL DEFAULT 'shapes'
    CHECK (protection IN ('source', 'shapes', 'pictures', 'partial'));
ALTER TABLE models ADD COLUMN exports TEXT NOT NULL DEFAULT '';
CREATE TABLE grants (
    model_id INTEGER NOT NULL REFERENCES models(id),
    user_id INTEGER NOT NULL REFERENCES users(id),
    role TEXT NOT NULL CHECK (role IN ('editor', 'viewer')),
    PRIMARY KEY (model_id, user_id)
);
CREATE INDEX grants_user ON grants(user_id);
