//! The accounts of a data folder, as `wrmr user` manages them: add (the first account ever
//! added claims every model made in local mode), list, set a password, remove. It works on the
//! database directly, with or without a server running on the same folder; a running server
//! in local mode notices the first account within `AuthLimits::accounts_recheck`.
//!
//! A removed user keeps its row, since the log and the history name it, but can no longer
//! sign in: its sessions and tokens are deleted and its name is not given to anyone else.

use std::fmt;
use std::path::Path;

use crate::auth::password::{self, PasswordError};
use crate::store::{NewUser, OpenError, SharedStore, Store};

/// The longest user name, in characters.
pub const MAX_NAME_CHARS: usize = 32;

/// One account as `wrmr user list` shows it.
#[derive(Clone, Debug, PartialEq)]
pub struct Account {
    pub name: String,
    pub admin: bool,
    /// When it was added (RFC 3339).
    pub created: String,
    /// When it was removed, if it was.
    pub removed: Option<String>,
}

/// Why an account operation failed.
#[derive(Debug)]
pub enum AccountError {
    /// The data folder's database cannot be opened.
    Open(OpenError),
    /// The user name does not fit the rules.
    BadName(String),
    /// The password does not fit the policy (the message says how).
    BadPassword(String),
    /// A user of that name exists.
    Taken(String),
    /// A user of that name existed and was removed; names are not reused.
    WasRemoved(String),
    /// No user of that name (or it was removed).
    NoSuchUser(String),
    /// The database failed.
    Database(String),
    /// The password could not be hashed.
    Hash(String),
}

impl fmt::Display for AccountError {
    fn fmt(&self, f: &mut fmt::Formatter) -> fmt::Result {
        match self {
            AccountError::Open(e) => e.fmt(f),
            AccountError::BadName(name) => write!(
                f,
                "the user name {name:?} is not allowed: use 1 to {MAX_NAME_CHARS} lowercase letters, digits, \
                 '.', '_' or '-', starting with a letter or digit"
            ),
            AccountError::BadPassword(why) => f.write_str(why),
            AccountError::Taken(name) => write!(f, "a user named {name} already exists"),
            AccountError::WasRemoved(name) => {
                write!(f, "a user named {name} existed and was removed; its name is not reused (the log names it)")
            }
            AccountError::NoSuchUser(name) => write!(f, "there is no user named {name}"),
            AccountError::Database(e) => write!(f, "database: {e}"),
            AccountError::Hash(e) => write!(f, "cannot hash the password: {e}"),
        }
    }
}

impl std::error::Error for AccountError {}

impl From<rusqlite::Error> for AccountError {
    fn from(e: rusqlite::Error) -> AccountError {
        AccountError::Database(e.to_string())
    }
}

impl From<PasswordError> for AccountError {
    fn from(e: PasswordError) -> AccountError {
        AccountError::BadPassword(e.to_string())
    }
}

/// Refuses a user name outside the rules.
pub(crate) fn check_name(name: &str) -> Result<(), AccountError> {
    let allowed = |c: char| c.is_ascii_lowercase() || c.is_ascii_digit() || matches!(c, '.' | '_' | '-');
    let starts_well = name.starts_with(|c: char| c.is_ascii_lowercase() || c.is_ascii_digit());
    if !starts_well || name.len() > MAX_NAME_CHARS || !name.chars().all(allowed) {
        return Err(AccountError::BadName(name.to_string()));
    }
    Ok(())
}

/// Checks a new account's name and password and hashes the password.
pub(crate) fn prepare(name: &str, password: &str) -> Result<String, AccountError> {
    check_name(name)?;
    password::check_policy(password)?;
    password::hash(password).map_err(|e| AccountError::Hash(e.to_string()))
}

/// The accounts of one data folder.
pub struct Accounts {
    store: SharedStore,
}

impl Accounts {
    /// Opens (creating if needed) the database in `data_dir`.
    pub fn open(data_dir: &Path) -> Result<Accounts, AccountError> {
        Ok(Accounts { store: Store::open(data_dir).map_err(AccountError::Open)? })
    }

    /// Adds a user; answers how many models made in local mode it claimed (only the first
    /// account claims any).
    pub fn add(&self, name: &str, password: &str, admin: bool) -> Result<usize, AccountError> {
        let phc = prepare(name, password)?;
        match self.store.blocking().add_user(name, &phc, admin, false)? {
            NewUser::Added { claimed, .. } => Ok(claimed),
            NewUser::Taken => Err(AccountError::Taken(name.to_string())),
            NewUser::Removed => Err(AccountError::WasRemoved(name.to_string())),
            NewUser::NotFirst => unreachable!("add_user answers NotFirst only when asked for the first user"),
        }
    }

    /// Every account, removed ones included, in the order they were added.
    pub fn list(&self) -> Result<Vec<Account>, AccountError> {
        let users = self.store.blocking().users()?;
        Ok(users
            .into_iter()
            .map(|u| Account { name: u.name, admin: u.admin, created: u.created, removed: u.removed })
            .collect())
    }

    /// Sets a user's password; the user's browser sessions end (its tokens stay).
    pub fn set_password(&self, name: &str, password: &str) -> Result<(), AccountError> {
        password::check_policy(password)?;
        let phc = password::hash(password).map_err(|e| AccountError::Hash(e.to_string()))?;
        if self.store.blocking().set_password(name, &phc)? {
            Ok(())
        } else {
            Err(AccountError::NoSuchUser(name.to_string()))
        }
    }

    /// Removes a user: it can no longer sign in, and its sessions and tokens end.
    pub fn remove(&self, name: &str) -> Result<(), AccountError> {
        if self.store.blocking().remove_user(name)? {
            Ok(())
        } else {
            Err(AccountError::NoSuchUser(name.to_string()))
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_follow_the_rules() {
        for good in ["ann", "a", "bob.smith", "x_1-2", "7up", &"a".repeat(MAX_NAME_CHARS)] {
            assert!(check_name(good).is_ok(), "{good}");
        }
        for bad in ["", "Ann", ".ann", "-x", "a b", "anné", "a/b", &"a".repeat(MAX_NAME_CHARS + 1)] {
            assert!(matches!(check_name(bad), Err(AccountError::BadName(_))), "{bad}");
        }
    }
}
