//! Saved models in SQLite, with their whole history: every save adds a version and nothing is
//! overwritten; deleting only marks the model. A save is one transaction, committed with WAL
//! and `synchronous=FULL` before it is acknowledged, so a crash loses no acknowledged save.
//!
//! Timestamps are RFC 3339 UTC text made by SQLite (`2024-05-01T12:00:00.123Z`). Handlers
//! reach the store through [`SharedStore`], which runs each operation on a blocking thread;
//! its failures are [`StoreError`]s, failures of the server.

use std::fmt;
use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex, MutexGuard};

use rusqlite::{params, Connection, OptionalExtension, Transaction};

use crate::auth::UserId;

mod access;
mod activity;
mod users;

pub(crate) use access::{AccessSettings, Grant, Listed, Listing, SettingsRefused};
pub(crate) use users::{NewUser, TokenInfo, UserRow};

/// The database file inside the data folder.
const DATABASE_FILE: &str = "wrmr.sqlite3";

/// Schema migrations, in order, one file each in `migrations/`; `schema_version` records how
/// many have run. A migration, once released, is never edited: a change is a new file.
const MIGRATIONS: &[&str] = &[
    include_str!("migrations/0001_models.sql"),
    include_str!("migrations/0002_accounts.sql"),
    include_str!("migrations/0003_sharing.sql"),
    include_str!("migrations/0004_activity.sql"),
];

const NOW: &str = "strftime('%Y-%m-%dT%H:%M:%fZ', 'now')";

pub(crate) type ModelId = i64;

/// A model in the list: its latest version.
#[derive(Debug)]
pub(crate) struct Summary {
    pub(crate) id: ModelId,
    pub(crate) name: String,
    pub(crate) version: u32,
    pub(crate) updated: String,
}

/// One stored version of a model, with the name it was saved under.
#[derive(Debug)]
pub(crate) struct Version {
    pub(crate) id: ModelId,
    pub(crate) name: String,
    pub(crate) version: u32,
    pub(crate) source: String,
    pub(crate) created: String,
}

#[derive(Debug, serde::Serialize)]
pub(crate) struct VersionInfo {
    pub(crate) version: u32,
    pub(crate) created: String,
    pub(crate) bytes: i64,
}

pub(crate) struct Store {
    conn: Mutex<Connection>,
}

/// The store as the async handlers share it: each operation runs off the async threads, since
/// SQLite calls block.
#[derive(Clone)]
pub(crate) struct SharedStore(Arc<Store>);

/// Why a store operation failed: a failure of the server, not of the request.
#[derive(Debug)]
pub(crate) enum StoreError {
    Database(rusqlite::Error),
    /// The blocking thread the operation ran on went away.
    Worker(tokio::task::JoinError),
}

impl fmt::Display for StoreError {
    fn fmt(&self, f: &mut fmt::Formatter) -> fmt::Result {
        match self {
            StoreError::Database(e) => write!(f, "database: {e}"),
            StoreError::Worker(e) => e.fmt(f),
        }
    }
}

impl SharedStore {
    /// Runs `work` on the store on a blocking thread.
    pub(crate) async fn run<T: Send + 'static>(
        &self,
        work: impl FnOnce(&Store) -> rusqlite::Result<T> + Send + 'static,
    ) -> Result<T, StoreError> {
        let store = self.0.clone();
        tokio::task::spawn_blocking(move || work(&store))
            .await
            .map_err(StoreError::Worker)?
            .map_err(StoreError::Database)
    }
}

/// Why the store could not be opened.
#[derive(Debug)]
pub enum OpenError {
    /// The data folder cannot be created.
    DataFolder { dir: PathBuf, cause: std::io::Error },
    /// The database file cannot be opened or set up.
    Database { path: PathBuf, cause: rusqlite::Error },
    /// A schema migration failed; `step` counts from 1.
    Migration { path: PathBuf, step: usize, cause: rusqlite::Error },
    /// The database was made by a newer wrmr.
    NewerSchema { path: PathBuf, found: usize, known: usize },
}

impl fmt::Display for OpenError {
    fn fmt(&self, f: &mut fmt::Formatter) -> fmt::Result {
        match self {
            OpenError::DataFolder { dir, cause } => write!(f, "cannot create the data folder {}: {cause}", dir.display()),
            OpenError::Database { path, cause } => write!(f, "database {}: {cause}", path.display()),
            OpenError::Migration { path, step, cause } => write!(f, "database {}: migration {step}: {cause}", path.display()),
            OpenError::NewerSchema { path, found, known } => write!(
                f,
                "database {}: the database has schema version {found}, newer than this wrmr knows ({known}); use a newer wrmr",
                path.display()
            ),
        }
    }
}

impl std::error::Error for OpenError {}

impl Store {
    /// Opens (creating the folder and the file if needed) and migrates the database.
    pub(crate) fn open(dir: &Path) -> Result<SharedStore, OpenError> {
        std::fs::create_dir_all(dir).map_err(|cause| OpenError::DataFolder { dir: dir.to_path_buf(), cause })?;
        let path = dir.join(DATABASE_FILE);
        let fail = |cause: rusqlite::Error| OpenError::Database { path: path.clone(), cause };
        let mut conn = Connection::open(&path).map_err(fail)?;
        conn.pragma_update(None, "journal_mode", "WAL").map_err(fail)?;
        conn.pragma_update(None, "synchronous", "FULL").map_err(fail)?;
        conn.pragma_update(None, "foreign_keys", true).map_err(fail)?;
        migrate(&mut conn, &path)?;
        Ok(SharedStore(Arc::new(Store { conn: Mutex::new(conn) })))
    }

    fn conn(&self) -> MutexGuard<'_, Connection> {
        // A panic while holding the lock left no transaction open (dropping one rolls it
        // back), so the connection is still good.
        self.conn.lock().unwrap_or_else(|poisoned| poisoned.into_inner())
    }

    /// Whether the database answers a trivial query (the health probe).
    pub(crate) fn ping(&self) -> rusqlite::Result<()> {
        self.conn().query_row("SELECT 1", [], |_| Ok(()))
    }

    /// A new model with its first version, owned and saved by `owner` (`None`: the local
    /// user, before any account exists).
    pub(crate) fn create(&self, name: &str, source: &str, owner: Option<UserId>) -> rusqlite::Result<(ModelId, u32)> {
        let mut conn = self.conn();
        let tx = conn.transaction()?;
        tx.execute(&format!("INSERT INTO models (name, created, owner) VALUES (?1, {NOW}, ?2)"), params![name, owner])?;
        let id = tx.last_insert_rowid();
        let version = add_version(&tx, id, name, source, owner)?;
        tx.commit()?;
        Ok((id, version))
    }

    /// Saves a new version by `author` (`None`: the local user), renaming the model when
    /// `name` is given; `None` if there is no such model (or it was deleted).
    pub(crate) fn save(
        &self,
        id: ModelId,
        source: &str,
        name: Option<&str>,
        author: Option<UserId>,
    ) -> rusqlite::Result<Option<u32>> {
        let mut conn = self.conn();
        let tx = conn.transaction()?;
        let Some(current) = live_name(&tx, id)? else { return Ok(None) };
        let name = name.unwrap_or(&current);
        if name != current {
            tx.execute("UPDATE models SET name = ?1 WHERE id = ?2", params![name, id])?;
        }
        let version = add_version(&tx, id, name, source, author)?;
        tx.commit()?;
        Ok(Some(version))
    }

    /// The latest version of a model.
    pub(crate) fn latest(&self, id: ModelId) -> rusqlite::Result<Option<Version>> {
        self.version_where(id, "v.version = (SELECT MAX(version) FROM versions WHERE model_id = m.id)", None)
    }

    /// Version `n` of a model.
    pub(crate) fn version(&self, id: ModelId, n: u32) -> rusqlite::Result<Option<Version>> {
        self.version_where(id, "v.version = ?2", Some(n))
    }

    fn version_where(&self, id: ModelId, condition: &str, n: Option<u32>) -> rusqlite::Result<Option<Version>> {
        let conn = self.conn();
        let sql = format!(
            "SELECT m.id, v.name, v.version, v.source, v.created FROM models m JOIN versions v ON v.model_id = m.id
             WHERE m.id = ?1 AND m.deleted IS NULL AND {condition}"
        );
        let row = |r: &rusqlite::Row| {
            Ok(Version { id: r.get(0)?, name: r.get(1)?, version: r.get(2)?, source: r.get(3)?, created: r.get(4)? })
        };
        match n {
            Some(n) => conn.query_row(&sql, params![id, n], row),
            None => conn.query_row(&sql, params![id], row),
        }
        .optional()
    }

    /// Every version of a model, oldest first; `None` if there is no such model.
    pub(crate) fn versions(&self, id: ModelId) -> rusqlite::Result<Option<Vec<VersionInfo>>> {
        let mut conn = self.conn();
        // One read transaction, so a save in between cannot split the answer.
        let tx = conn.transaction()?;
        if live_name(&tx, id)?.is_none() {
            return Ok(None);
        }
        let mut stmt = tx.prepare(
            "SELECT version, created, length(CAST(source AS BLOB)) FROM versions WHERE model_id = ?1 ORDER BY version",
        )?;
        let rows =
            stmt.query_map([id], |r| Ok(VersionInfo { version: r.get(0)?, created: r.get(1)?, bytes: r.get(2)? }))?;
        rows.collect::<rusqlite::Result<Vec<_>>>().map(Some)
    }

    /// Hides a model from the list and from reads; its versions stay in the database. `false`
    /// if there was no such model.
    pub(crate) fn delete(&self, id: ModelId) -> rusqlite::Result<bool> {
        let conn = self.conn();
        let changed =
            conn.execute(&format!("UPDATE models SET deleted = {NOW} WHERE id = ?1 AND deleted IS NULL"), [id])?;
        Ok(changed == 1)
    }
}

fn migrate(conn: &mut Connection, path: &Path) -> Result<(), OpenError> {
    let path = path.to_path_buf();
    let done = schema_version(conn).map_err(|cause| OpenError::Database { path: path.clone(), cause })?;
    if done > MIGRATIONS.len() {
        return Err(OpenError::NewerSchema { path, found: done, known: MIGRATIONS.len() });
    }
    for (i, sql) in MIGRATIONS.iter().enumerate().skip(done) {
        apply(conn, sql, i + 1).map_err(|cause| OpenError::Migration { path: path.clone(), step: i + 1, cause })?;
    }
    Ok(())
}

fn schema_version(conn: &Connection) -> rusqlite::Result<usize> {
    conn.execute("CREATE TABLE IF NOT EXISTS schema_version (version INTEGER NOT NULL)", [])?;
    let done: Option<i64> = conn.query_row("SELECT version FROM schema_version", [], |r| r.get(0)).optional()?;
    Ok(done.map_or(0, |v| v as usize))
}

/// Runs one migration and records it, in one transaction.
fn apply(conn: &mut Connection, sql: &str, version: usize) -> rusqlite::Result<()> {
    let tx = conn.transaction()?;
    tx.execute_batch(sql)?;
    tx.execute("DELETE FROM schema_version", [])?;
    tx.execute("INSERT INTO schema_version (version) VALUES (?1)", [version as i64])?;
    tx.commit()
}

/// The name of a model that exists and is not deleted.
fn live_name(tx: &Transaction, id: ModelId) -> rusqlite::Result<Option<String>> {
    tx.query_row("SELECT name FROM models WHERE id = ?1 AND deleted IS NULL", [id], |r| r.get(0)).optional()
}

fn add_version(
    tx: &Transaction,
    id: ModelId,
    name: &str,
    source: &str,
    author: Option<UserId>,
) -> rusqlite::Result<u32> {
    let version: u32 =
        tx.query_row("SELECT COALESCE(MAX(version), 0) + 1 FROM versions WHERE model_id = ?1", [id], |r| r.get(0))?;
    tx.execute(
        &format!(
            "INSERT INTO versions (model_id, version, name, source, created, author) VALUES (?1, ?2, ?3, ?4, {NOW}, ?5)"
        ),
        params![id, version, name, source, author],
    )?;
    Ok(version)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn saves_add_versions_and_delete_hides() {
        let dir = tempfile::tempdir().unwrap();
        let store = Store::open(dir.path()).unwrap();
        let store = &*store.0;
        let (id, v) = store.create("ball", "one", None).unwrap();
        assert_eq!(v, 1);
        assert_eq!(store.save(id, "two", None, None).unwrap(), Some(2));
        assert_eq!(store.save(id, "three", Some("sphere"), None).unwrap(), Some(3));
        let latest = store.latest(id).unwrap().unwrap();
        assert_eq!((latest.name.as_str(), latest.version, latest.source.as_str()), ("sphere", 3, "three"));
        let first = store.version(id, 1).unwrap().unwrap();
        assert_eq!(first.source, "one");
        let sizes: Vec<i64> = store.versions(id).unwrap().unwrap().iter().map(|v| v.bytes).collect();
        assert_eq!(sizes, [3, 3, 5]);
        assert!(store.delete(id).unwrap());
        assert!(!store.delete(id).unwrap());
        assert!(store.latest(id).unwrap().is_none());
        assert!(store.list(Listing::All).unwrap().is_empty());
        assert_eq!(store.save(id, "four", None, None).unwrap(), None);
    }

    #[test]
    fn reopening_keeps_everything_and_does_not_migrate_twice() {
        let dir = tempfile::tempdir().unwrap();
        let id = Store::open(dir.path()).unwrap().0.create("m", "é", None).unwrap().0;
        let store = &*Store::open(dir.path()).unwrap().0;
        assert_eq!(store.versions(id).unwrap().unwrap()[0].bytes, 2);
        assert_eq!(store.list(Listing::All).unwrap().len(), 1);
    }
}
