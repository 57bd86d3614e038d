//! Users, their browser sessions and their API tokens (migration 0002). Session ids and tokens
//! arrive here already hashed (SHA-256, hex) and passwords as argon2id PHC strings: nothing
//! stored here is a secret that signs anyone in.
//!
//! Every write that decides something across rows (the first user claims the unowned models)
//! is an `IMMEDIATE` transaction, since `wrmr user` may write the same database while the
//! server runs.

use rusqlite::{params, OptionalExtension, TransactionBehavior};

use super::{SharedStore, Store, NOW};

pub(crate) type UserId = i64;

/// A user as the store has it, without the password.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct UserRow {
    pub(crate) id: UserId,
    pub(crate) name: String,
    pub(crate) admin: bool,
}

/// A user in the list of every user, removed ones included.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct UserListing {
    pub(crate) name: String,
    pub(crate) admin: bool,
    pub(crate) created: String,
    pub(crate) removed: Option<String>,
}

/// What adding a user did.
#[derive(Clone, Debug, PartialEq)]
pub(crate) enum NewUser {
    /// Added; `claimed` models made in local mode now belong to it (the first user only).
    Added { user: UserRow, claimed: usize },
    /// A user of that name exists.
    Taken,
    /// A user of that name existed and was removed: names are not reused, since the log and
    /// the history name it.
    Removed,
    /// Only the first user was to be added, and there is one already.
    NotFirst,
}

/// A token as its owner lists it.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub(crate) struct TokenInfo {
    pub(crate) id: i64,
    pub(crate) name: String,
    pub(crate) created: String,
    pub(crate) last_used: Option<String>,
    pub(crate) expires: Option<String>,
}

/// How far `now` is moved for an expiry: SQLite's modifier text.
fn later(seconds: f64) -> String {
    format!("{seconds:+.3} seconds")
}

fn user_row(r: &rusqlite::Row) -> rusqlite::Result<UserRow> {
    Ok(UserRow { id: r.get(0)?, name: r.get(1)?, admin: r.get(2)? })
}

impl SharedStore {
    /// The store itself, for callers outside the async runtime (the start-up check, the
    /// `wrmr user` commands).
    pub(crate) fn blocking(&self) -> &Store {
        &self.0
    }
}

impl Store {
    /// Whether any user was ever added (removed ones count: once accounts exist, the server
    /// stays in accounts mode).
    pub(crate) fn has_users(&self) -> rusqlite::Result<bool> {
        self.conn().query_row("SELECT EXISTS (SELECT 1 FROM users)", [], |r| r.get(0))
    }

    /// Adds a user with the password hash `phc`. The first user ever added claims every model
    /// that has no owner. With `only_first`, adds nothing if any user exists.
    pub(crate) fn add_user(&self, name: &str, phc: &str, admin: bool, only_first: bool) -> rusqlite::Result<NewUser> {
        let mut conn = self.conn();
        let tx = conn.transaction_with_behavior(TransactionBehavior::Immediate)?;
        let first = !tx.query_row("SELECT EXISTS (SELECT 1 FROM users)", [], |r| r.get::<_, bool>(0))?;
        if only_first && !first {
            return Ok(NewUser::NotFirst);
        }
        let existing: Option<Option<String>> =
            tx.query_row("SELECT removed FROM users WHERE name = ?1", [name], |r| r.get(0)).optional()?;
        match existing {
            Some(None) => return Ok(NewUser::Taken),
            Some(Some(_)) => return Ok(NewUser::Removed),
            None => {}
        }
        tx.execute(
            &format!("INSERT INTO users (name, password, admin, created) VALUES (?1, ?2, ?3, {NOW})"),
            params![name, phc, admin],
        )?;
        let id = tx.last_insert_rowid();
        let claimed = if first { tx.execute("UPDATE models SET owner = ?1 WHERE owner IS NULL", [id])? } else { 0 };
        tx.commit()?;
        Ok(NewUser::Added { user: UserRow { id, name: name.to_string(), admin }, claimed })
    }

    /// A user who may sign in, with its password hash.
    pub(crate) fn user_for_login(&self, name: &str) -> rusqlite::Result<Option<(UserRow, String)>> {
        self.conn()
            .query_row("SELECT id, name, admin, password FROM users WHERE name = ?1 AND removed IS NULL", [name], |r| {
                Ok((user_row(r)?, r.get(3)?))
            })
            .optional()
    }

    /// Every user, removed ones included, in the order they were added.
    pub(crate) fn users(&self) -> rusqlite::Result<Vec<UserListing>> {
        let conn = self.conn();
        let mut stmt = conn.prepare("SELECT name, admin, created, removed FROM users ORDER BY id")?;
        let rows = stmt.query_map([], |r| {
            Ok(UserListing { name: r.get(0)?, admin: r.get(1)?, created: r.get(2)?, removed: r.get(3)? })
        })?;
        rows.collect()
    }

    /// Sets a user's password hash and ends its browser sessions (its tokens stay); `false` if
    /// there is no such user.
    pub(crate) fn set_password(&self, name: &str, phc: &str) -> rusqlite::Result<bool> {
        let mut conn = self.conn();
        let tx = conn.transaction_with_behavior(TransactionBehavior::Immediate)?;
        let Some(id) = live_user(&tx, name)? else { return Ok(false) };
        tx.execute("UPDATE users SET password = ?1 WHERE id = ?2", params![phc, id])?;
        tx.execute("DELETE FROM sessions WHERE user_id = ?1", [id])?;
        tx.commit()?;
        Ok(true)
    }

    /// Marks a user removed and ends its sessions and tokens; `false` if there is no such user.
    pub(crate) fn remove_user(&self, name: &str) -> rusqlite::Result<bool> {
        let mut conn = self.conn();
        let tx = conn.transaction_with_behavior(TransactionBehavior::Immediate)?;
        let Some(id) = live_user(&tx, name)? else { return Ok(false) };
        tx.execute(&format!("UPDATE users SET removed = {NOW} WHERE id = ?1"), [id])?;
        tx.execute("DELETE FROM sessions WHERE user_id = ?1", [id])?;
        tx.execute("DELETE FROM tokens WHERE user_id = ?1", [id])?;
        tx.commit()?;
        Ok(true)
    }

    /// Records a session that lasts `seconds`, and forgets every expired one.
    pub(crate) fn add_session(&self, user: UserId, id_hash: &str, csrf: &str, seconds: f64) -> rusqlite::Result<()> {
        let conn = self.conn();
        conn.execute(&format!("DELETE FROM sessions WHERE expires <= {NOW}"), [])?;
        conn.execute(
            &format!(
                "INSERT INTO sessions (id_hash, user_id, csrf, created, expires)
                 VALUES (?1, ?2, ?3, {NOW}, strftime('%Y-%m-%dT%H:%M:%fZ', 'now', ?4))"
            ),
            params![id_hash, user, csrf, later(seconds)],
        )?;
        Ok(())
    }

    /// The user of a session that has not expired, and the session's CSRF token.
    pub(crate) fn session(&self, id_hash: &str) -> rusqlite::Result<Option<(UserRow, String)>> {
        self.conn()
            .query_row(
                &format!(
                    "SELECT u.id, u.name, u.admin, s.csrf FROM sessions s JOIN users u ON u.id = s.user_id
                     WHERE s.id_hash = ?1 AND s.expires > {NOW} AND u.removed IS NULL"
                ),
                [id_hash],
                |r| Ok((user_row(r)?, r.get(3)?)),
            )
            .optional()
    }

    pub(crate) fn end_session(&self, id_hash: &str) -> rusqlite::Result<()> {
        self.conn().execute("DELETE FROM sessions WHERE id_hash = ?1", [id_hash]).map(drop)
    }

    /// Records a token, expiring after `seconds` if given.
    pub(crate) fn add_token(
        &self,
        user: UserId,
        name: &str,
        hash: &str,
        seconds: Option<f64>,
    ) -> rusqlite::Result<TokenInfo> {
        let conn = self.conn();
        conn.execute(
            &format!(
                "INSERT INTO tokens (user_id, name, hash, created, expires)
                 VALUES (?1, ?2, ?3, {NOW}, CASE WHEN ?4 IS NULL THEN NULL ELSE strftime('%Y-%m-%dT%H:%M:%fZ', 'now', ?4) END)"
            ),
            params![user, name, hash, seconds.map(later)],
        )?;
        let id = conn.last_insert_rowid();
        conn.query_row("SELECT id, name, created, last_used, expires FROM tokens WHERE id = ?1", [id], token_info)
    }

    /// The user of a token that has not expired; notes the token's use (at most once a
    /// minute, so a busy script does not write on every request).
    pub(crate) fn use_token(&self, hash: &str) -> rusqlite::Result<Option<UserRow>> {
        let conn = self.conn();
        let found = conn
            .query_row(
                &format!(
                    "SELECT u.id, u.name, u.admin, t.id FROM tokens t JOIN users u ON u.id = t.user_id
                     WHERE t.hash = ?1 AND (t.expires IS NULL OR t.expires > {NOW}) AND u.removed IS NULL"
                ),
                [hash],
                |r| Ok((user_row(r)?, r.get::<_, i64>(3)?)),
            )
            .optional()?;
        if let Some((_, id)) = &found {
            conn.execute(
                &format!(
                    "UPDATE tokens SET last_used = {NOW} WHERE id = ?1
                     AND (last_used IS NULL OR last_used < strftime('%Y-%m-%dT%H:%M:%fZ', 'now', '-60 seconds'))"
                ),
                [id],
            )?;
        }
        Ok(found.map(|(user, _)| user))
    }

    /// A user's tokens, oldest first.
    pub(crate) fn tokens(&self, user: UserId) -> rusqlite::Result<Vec<TokenInfo>> {
        let conn = self.conn();
        let mut stmt =
            conn.prepare("SELECT id, name, created, last_used, expires FROM tokens WHERE user_id = ?1 ORDER BY id")?;
        let rows = stmt.query_map([user], token_info)?;
        rows.collect()
    }

    /// Revokes one of a user's tokens; `false` if the user has no such token.
    pub(crate) fn revoke_token(&self, user: UserId, id: i64) -> rusqlite::Result<bool> {
        let changed = self.conn().execute("DELETE FROM tokens WHERE id = ?1 AND user_id = ?2", params![id, user])?;
        Ok(changed == 1)
    }
}

fn token_info(r: &rusqlite::Row) -> rusqlite::Result<TokenInfo> {
    Ok(TokenInfo { id: r.get(0)?, name: r.get(1)?, created: r.get(2)?, last_used: r.get(3)?, expires: r.get(4)? })
}

fn live_user(tx: &rusqlite::Transaction, name: &str) -> rusqlite::Result<Option<UserId>> {
    tx.query_row("SELECT id FROM users WHERE name = ?1 AND removed IS NULL", [name], |r| r.get(0)).optional()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_first_user_claims_unowned_models_and_names_are_not_reused() {
        let dir = tempfile::tempdir().unwrap();
        let shared = Store::open(dir.path()).unwrap();
        let store = shared.blocking();
        store.create("a", "one", None).unwrap();
        store.create("b", "two", None).unwrap();
        assert!(!store.has_users().unwrap());
        let NewUser::Added { user, claimed } = store.add_user("ann", "phc1", true, false).unwrap() else { panic!() };
        assert_eq!((user.name.as_str(), user.admin, claimed), ("ann", true, 2));
        assert_eq!(store.add_user("bob", "phc2", false, true).unwrap(), NewUser::NotFirst);
        let NewUser::Added { claimed, .. } = store.add_user("bob", "phc2", false, false).unwrap() else { panic!() };
        assert_eq!(claimed, 0);
        assert_eq!(store.add_user("bob", "x", false, false).unwrap(), NewUser::Taken);
        assert!(store.remove_user("bob").unwrap());
        assert!(!store.remove_user("bob").unwrap());
        assert_eq!(store.add_user("bob", "x", false, false).unwrap(), NewUser::Removed);
        assert!(store.user_for_login("bob").unwrap().is_none());
        let names: Vec<_> = store.users().unwrap().into_iter().map(|u| (u.name, u.removed.is_some())).collect();
        assert_eq!(names, [("ann".to_string(), false), ("bob".to_string(), true)]);
        assert!(store.has_users().unwrap());
    }

    #[test]
    fn sessions_expire_and_a_new_password_ends_them() {
        let dir = tempfile::tempdir().unwrap();
        let shared = Store::open(dir.path()).unwrap();
        let store = shared.blocking();
        let NewUser::Added { user, .. } = store.add_user("ann", "phc", false, false).unwrap() else { panic!() };
        store.add_session(user.id, "h1", "c1", 3600.0).unwrap();
        store.add_session(user.id, "h2", "c2", -1.0).unwrap();
        assert_eq!(store.session("h1").unwrap(), Some((user.clone(), "c1".to_string())));
        assert_eq!(store.session("h2").unwrap(), None);
        assert!(store.set_password("ann", "phc2").unwrap());
        assert_eq!(store.session("h1").unwrap(), None);
        assert_eq!(store.user_for_login("ann").unwrap().unwrap().1, "phc2");
    }

    #[test]
    fn tokens_are_used_listed_and_revoked_by_their_owner_only() {
        let dir = tempfile::tempdir().unwrap();
        let shared = Store::open(dir.path()).unwrap();
        let store = shared.blocking();
        let NewUser::Added { user: ann, .. } = store.add_user("ann", "p", false, false).unwrap() else { panic!() };
        let NewUser::Added { user: bob, .. } = store.add_user("bob", "p", false, false).unwrap() else { panic!() };
        let token = store.add_token(ann.id, "script", "hash1", None).unwrap();
        store.add_token(ann.id, "old", "hash2", Some(-1.0)).unwrap();
        assert_eq!(store.use_token("hash1").unwrap(), Some(ann.clone()));
        assert_eq!(store.use_token("hash2").unwrap(), None);
        assert!(store.tokens(ann.id).unwrap()[0].last_used.is_some());
        assert!(!store.revoke_token(bob.id, token.id).unwrap());
        assert!(store.revoke_token(ann.id, token.id).unwrap());
        assert_eq!(store.use_token("hash1").unwrap(), None);
    }
}
