-- Accounts: users, their browser sessions and API tokens, and who owns each model. Session ids
-- and tokens are stored only as SHA-256 hashes (hex), passwords only as argon2id PHC strings.
-- A removed user keeps its row (the log and the history name it) but can no longer sign in.
CREATE TABLE users (
    id INTEGER PRIMARY KEY AUTOINCREMENT,
    name TEXT NOT NULL UNIQUE,
    password TEXT NOT NULL,
    admin INTEGER NOT NULL DEFAULT 0,
    created TEXT NOT NULL,
    removed TEXT
);
CREATE TABLE sessions (
    id_hash TEXT PRIMARY KEY,
    user_id INTEGER NOT NULL REFERENCES users(id),
    csrf TEXT NOT NULL,
    created TEXT NOT NULL,
    expires TEXT NOT NULL
);
CREATE INDEX sessions_user ON sessions(user_id);
CREATE TABLE tokens (
    id INTEGER PRIMARY KEY AUTOINCREMENT,
    user_id INTEGER NOT NULL REFERENCES users(id),
    name TEXT NOT NULL,
    hash TEXT NOT NULL UNIQUE,
    created TEXT NOT NULL,
    last_used TEXT,
    expires TEXT
);
CREATE INDEX tokens_user ON tokens(user_id);
-- NULL: made in local mode, before any account; the first account created claims these.
ALTER TABLE models ADD COLUMN owner INTEGER REFERENCES users(id);
-- Who saved each version; NULL for the local user.
ALTER TABLE versions ADD COLUMN author INTEGER REFERENCES users(id);
