//! Who owns each model and with whom it is shared: `models.owner`, `visibility`, `protection`
//! and `exports`, and the `grants` of roles to named users (migration 0003). The store only
//! reads and writes these; [`crate::access::decide`] decides what they allow.

use mesh::io::Format;
use rusqlite::types::{Assign, FromSql, FromSqlError, FromSqlResult, ValueRef};
use rusqlite::{params, OptionalExtension, ToSql};

use super::{ModelId, Store, Summary};
use crate::access::{format_name, GrantRole, Protection, Sharing, Visibility};
use crate::auth::UserId;

/// Which models a listing is for: everything (the local user), one user's (owned, granted
/// and public), or an anonymous visitor's (public).
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) enum Listing {
    All,
    User(UserId),
    Anonymous,
}

/// A model in a listing, with what decides the caller's role on it.
#[derive(Debug)]
pub(crate) struct Listed {
    pub(crate) summary: Summary,
    /// The owner's user name; `None` for a model no account owns.
    pub(crate) owner_name: Option<String>,
    pub(crate) sharing: Sharing,
}

/// A role granted to a user, by name.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct Grant {
    pub(crate) user: String,
    pub(crate) role: GrantRole,
}

/// A model's access settings, as its owner reads and replaces them.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct AccessSettings {
    pub(crate) visibility: Visibility,
    pub(crate) protection: Protection,
    /// The formats viewers may export, in [`Format::ALL`]'s order, without repeats.
    pub(crate) exports: Vec<Format>,
    /// Ordered by user name.
    pub(crate) grants: Vec<Grant>,
}

/// Why new access settings were not stored; nothing was changed.
#[derive(Clone, Debug, PartialEq)]
pub(crate) enum SettingsRefused {
    /// There is no such model (or it was deleted).
    NoModel,
    /// No account has this name (or it was removed).
    UnknownUser(String),
    /// This user owns the model: an owner needs no grant.
    GrantToOwner(String),
}

impl Store {
    /// What decides the access of the user `user` (or of a caller with no account) to model
    /// `id`: its sharing settings and the user's grant. `None` if there is no such model.
    pub(crate) fn sharing(&self, id: ModelId, user: Option<UserId>) -> rusqlite::Result<Option<Sharing>> {
        let conn = self.conn();
        conn.query_row(
            "SELECT m.owner, m.visibility, m.protection,
                    (SELECT role FROM grants WHERE model_id = m.id AND user_id = ?2)
             FROM models m WHERE m.id = ?1 AND m.deleted IS NULL",
            params![id, user],
            |r| Ok(Sharing { owner: r.get(0)?, visibility: r.get(1)?, protection: r.get(2)?, grant: r.get(3)? }),
        )
        .optional()
    }

    /// The models not deleted that `listing` lists, most recently saved first, each at its
    /// latest version: all of them, or those the user owns, is granted or that are public
    /// (never an unlisted model the user has no grant on), or the public ones.
    pub(crate) fn list(&self, listing: Listing) -> rusqlite::Result<Vec<Listed>> {
        let (all, user) = match listing {
            Listing::All => (true, None),
            Listing::User(id) => (false, Some(id)),
            Listing::Anonymous => (false, None),
        };
        let conn = self.conn();
        let mut stmt = conn.prepare(
            "SELECT m.id, m.name, v.version, v.created, m.owner, u.name, m.visibility, m.protection, g.role
             FROM models m
             JOIN versions v ON v.model_id = m.id
                 AND v.version = (SELECT MAX(version) FROM versions WHERE model_id = m.id)
             LEFT JOIN users u ON u.id = m.owner
             LEFT JOIN grants g ON g.model_id = m.id AND g.user_id = ?1
             WHERE m.deleted IS NULL
                 AND (?2 OR m.owner = ?1 OR g.role IS NOT NULL OR m.visibility = 'public')
             ORDER BY v.created DESC, m.id DESC",
        )?;
        let rows = stmt.query_map(params![user, all], |r| {
            Ok(Listed {
                summary: Summary { id: r.get(0)?, name: r.get(1)?, version: r.get(2)?, updated: r.get(3)? },
                owner_name: r.get(5)?,
                sharing: Sharing { owner: r.get(4)?, visibility: r.get(6)?, protection: r.get(7)?, grant: r.get(8)? },
            })
        })?;
        rows.collect()
    }

    /// The export formats viewers of model `id` may download; empty when there is no such
    /// model or none are allowed.
    pub(crate) fn export_formats(&self, id: ModelId) -> rusqlite::Result<Vec<Format>> {
        let conn = self.conn();
        conn.query_row("SELECT exports FROM models WHERE id = ?1 AND deleted IS NULL", [id], |r| exports_from(r, 0))
            .optional()
            .map(Option::unwrap_or_default)
    }

    /// Model `id`'s access settings, with the grants to users that were not removed; `None`
    /// if there is no such model.
    pub(crate) fn access_settings(&self, id: ModelId) -> rusqlite::Result<Option<AccessSettings>> {
        let mut conn = self.conn();
        // One read transaction, so a change in between cannot split the answer.
        let tx = conn.transaction()?;
        let found = tx
            .query_row(
                "SELECT visibility, protection, exports FROM models WHERE id = ?1 AND deleted IS NULL",
                [id],
                |r| Ok((r.get(0)?, r.get(1)?, exports_from(r, 2)?)),
            )
            .optional()?;
        let Some((visibility, protection, exports)) = found else { return Ok(None) };
        let mut stmt = tx.prepare(
            "SELECT u.name, g.role FROM grants g JOIN users u ON u.id = g.user_id
             WHERE g.model_id = ?1 AND u.removed IS NULL ORDER BY u.name",
        )?;
        let grants = stmt.query_map([id], |r| Ok(Grant { user: r.get(0)?, role: r.get(1)? }))?;
        let grants = grants.collect::<rusqlite::Result<Vec<_>>>()?;
        Ok(Some(AccessSettings { visibility, protection, exports, grants }))
    }

    /// Replaces model `id`'s access settings and all its grants, in one transaction: either
    /// everything is stored or, refused, nothing is.
    pub(crate) fn set_access(
        &self,
        id: ModelId,
        settings: &AccessSettings,
    ) -> rusqlite::Result<Result<(), SettingsRefused>> {
        let mut conn = self.conn();
        let tx = conn.transaction()?;
        let owner: Option<Option<UserId>> = tx
            .query_row("SELECT owner FROM models WHERE id = ?1 AND deleted IS NULL", [id], |r| r.get(0))
            .optional()?;
        let Some(owner) = owner else { return Ok(Err(SettingsRefused::NoModel)) };
        let mut grants = Vec::with_capacity(settings.grants.len());
        for grant in &settings.grants {
            let user: Option<UserId> = tx
                .query_row("SELECT id FROM users WHERE name = ?1 AND removed IS NULL", [&grant.user], |r| r.get(0))
                .optional()?;
            match user {
                None => return Ok(Err(SettingsRefused::UnknownUser(grant.user.clone()))),
                Some(user) if Some(user) == owner => return Ok(Err(SettingsRefused::GrantToOwner(grant.user.clone()))),
                Some(user) => grants.push((user, grant.role)),
            }
        }
        tx.execute(
            "UPDATE models SET visibility = ?1, protection = ?2, exports = ?3 WHERE id = ?4",
            params![settings.visibility, settings.protection, exports_text(&settings.exports), id],
        )?;
        tx.execute("DELETE FROM grants WHERE model_id = ?1", [id])?;
        for (user, role) in grants {
            tx.execute("INSERT INTO grants (model_id, user_id, role) VALUES (?1, ?2, ?3)", params![id, user, role])?;
        }
        tx.commit()?;
        Ok(Ok(()))
    }
}

/// The `exports` column: the formats' API names, comma-separated, in [`Format::ALL`]'s order.
fn exports_text(exports: &[Format]) -> String {
    let names: Vec<&str> = Format::ALL.into_iter().filter(|f| exports.contains(f)).map(format_name).collect();
    names.join(",")
}

fn exports_from(row: &rusqlite::Row, column: usize) -> rusqlite::Result<Vec<Format>> {
    let text: String = row.get(column)?;
    text.split(',')
        .filter(|name| !name.is_empty())
        .map(|name| {
            Format::ALL.into_iter().find(|&f| format_name(f) == name).ok_or_else(|| {
                let cause = format!("unknown export format `{name}` in models.exports");
                rusqlite::Error::FromSqlConversionFailure(column, rusqlite::types::Type::Text, cause.into())
            })
        })
        .collect()
}

/// The enums stored as their lower-case names, the same the API uses and the schema checks.
macro_rules! text_enum {
    ($type:ty { $($variant:ident => $name:literal),+ $(,)? }) => {
        impl ToSql for $type {
            fn to_sql(&self, a: Assign) -> rusqlite::Result<()> {
                match self { $(<$type>::$variant => $name),+ }.to_sql(a)
            }
        }

        impl FromSql for $type {
            fn column_result(value: ValueRef<'_>) -> FromSqlResult<Self> {
                match value.as_str()? {
                    $($name => Ok(<$type>::$variant),)+
                    other => Err(FromSqlError::Other(
                        format!("`{other}` is not a {}", stringify!($type)).into(),
                    )),
                }
            }
        }
    };
}

text_enum!(Visibility { Private => "private", Unlisted => "unlisted", Public => "public" });
text_enum!(Protection { Source => "source", Shapes => "shapes", Pictures => "pictures", Partial => "partial" });
text_enum!(GrantRole { Editor => "editor", Viewer => "viewer" });

#[cfg(test)]
mod tests {
    use super::*;
    use crate::store::SharedStore;

    /// A store with users `ann` (1), `bob` (2), `cy` (3, removed) and a model `ann` owns and
    /// one no one owns.
    fn store_with_users() -> (tempfile::TempDir, SharedStore, ModelId, ModelId) {
        let dir = tempfile::tempdir().unwrap();
        let shared = Store::open(dir.path()).unwrap();
        let store = &*shared.0;
        {
            let conn = store.conn();
            for (name, removed) in [("ann", None), ("bob", None), ("cy", Some("2026-01-01T00:00:00.000Z"))] {
                conn.execute(
                    "INSERT INTO users (name, password, created, removed) VALUES (?1, '!', '2026-01-01T00:00:00.000Z', ?2)",
                    params![name, removed],
                )
                .unwrap();
            }
        }
        let owned = store.create("owned", "src", Some(1)).unwrap().0;
        let unowned = store.create("unowned", "src", None).unwrap().0;
        (dir, shared, owned, unowned)
    }

    fn settings(grants: &[(&str, GrantRole)]) -> AccessSettings {
        AccessSettings {
            visibility: Visibility::Unlisted,
            protection: Protection::Partial,
            exports: vec![Format::StlAscii, Format::Obj],
            grants: grants.iter().map(|&(user, role)| Grant { user: user.into(), role }).collect(),
        }
    }

    #[test]
    fn new_models_are_private_shapes_with_no_exports_and_no_grants() {
        let (_dir, shared, owned, unowned) = store_with_users();
        let store = &*shared.0;
        let expected =
            Sharing { owner: Some(1), visibility: Visibility::Private, protection: Protection::Shapes, grant: None };
        assert_eq!(store.sharing(owned, Some(2)).unwrap(), Some(expected.clone()));
        assert_eq!(store.sharing(unowned, None).unwrap(), Some(Sharing { owner: None, ..expected }));
        assert_eq!(store.sharing(999, Some(1)).unwrap(), None);
        let read = store.access_settings(owned).unwrap().unwrap();
        assert_eq!((read.visibility, read.protection, read.exports, read.grants), Default::default());
    }

    #[test]
    fn models_record_their_owner_and_versions_their_author() {
        let (_dir, shared, owned, unowned) = store_with_users();
        let store = &*shared.0;
        store.save(owned, "by bob", None, Some(2)).unwrap().unwrap();
        let conn = store.conn();
        let owner = |id: ModelId| -> Option<UserId> {
            conn.query_row("SELECT owner FROM models WHERE id = ?1", [id], |r| r.get(0)).unwrap()
        };
        assert_eq!((owner(owned), owner(unowned)), (Some(1), None));
        let mut stmt = conn.prepare("SELECT author FROM versions WHERE model_id = ?1 ORDER BY version").unwrap();
        let authors: Vec<Option<UserId>> = stmt.query_map([owned], |r| r.get(0)).unwrap().map(Result::unwrap).collect();
        assert_eq!(authors, [Some(1), Some(2)]);
    }

    #[test]
    fn settings_are_replaced_whole_and_read_back() {
        let (_dir, shared, owned, _) = store_with_users();
        let store = &*shared.0;
        store.set_access(owned, &settings(&[("bob", GrantRole::Viewer)])).unwrap().unwrap();
        let mut stored = settings(&[("bob", GrantRole::Viewer)]);
        stored.exports = vec![Format::Obj, Format::StlAscii];
        assert_eq!(store.access_settings(owned).unwrap().unwrap(), stored);
        let bob = store.sharing(owned, Some(2)).unwrap().unwrap();
        assert_eq!(
            (bob.grant, bob.visibility, bob.protection),
            (Some(GrantRole::Viewer), Visibility::Unlisted, Protection::Partial)
        );

        store.set_access(owned, &settings(&[])).unwrap().unwrap();
        assert_eq!(store.sharing(owned, Some(2)).unwrap().unwrap().grant, None);
        assert!(store.access_settings(owned).unwrap().unwrap().grants.is_empty());
    }

    #[test]
    fn refused_settings_change_nothing() {
        let (_dir, shared, owned, unowned) = store_with_users();
        let store = &*shared.0;
        store.set_access(owned, &settings(&[("bob", GrantRole::Editor)])).unwrap().unwrap();
        let before = store.access_settings(owned).unwrap();
        let mut other = settings(&[("bob", GrantRole::Viewer), ("zed", GrantRole::Viewer)]);
        other.visibility = Visibility::Public;
        assert_eq!(store.set_access(owned, &other).unwrap(), Err(SettingsRefused::UnknownUser("zed".into())));
        assert_eq!(
            store.set_access(owned, &settings(&[("cy", GrantRole::Viewer)])).unwrap(),
            Err(SettingsRefused::UnknownUser("cy".into()))
        );
        assert_eq!(
            store.set_access(owned, &settings(&[("ann", GrantRole::Editor)])).unwrap(),
            Err(SettingsRefused::GrantToOwner("ann".into()))
        );
        assert_eq!(store.access_settings(owned).unwrap(), before);
        assert_eq!(store.set_access(999, &settings(&[])).unwrap(), Err(SettingsRefused::NoModel));
        // No one owns an unowned model, so any existing user may be granted a role on it.
        store.set_access(unowned, &settings(&[("ann", GrantRole::Editor)])).unwrap().unwrap();
    }

    #[test]
    fn listings_hold_what_each_may_list() {
        let (_dir, shared, owned, unowned) = store_with_users();
        let store = &*shared.0;
        let public = store.create("public", "src", Some(2)).unwrap().0;
        let unlisted = store.create("unlisted", "src", Some(2)).unwrap().0;
        let granted = store.create("granted", "src", Some(2)).unwrap().0;
        let open = |visibility| AccessSettings { visibility, ..settings(&[]) };
        store.set_access(public, &open(Visibility::Public)).unwrap().unwrap();
        store.set_access(unlisted, &open(Visibility::Unlisted)).unwrap().unwrap();
        store.set_access(granted, &settings(&[("ann", GrantRole::Viewer)])).unwrap().unwrap();
        let ids = |listing| -> Vec<ModelId> {
            let mut ids: Vec<ModelId> = store.list(listing).unwrap().iter().map(|l| l.summary.id).collect();
            ids.sort();
            ids
        };
        assert_eq!(ids(Listing::All), [owned, unowned, public, unlisted, granted]);
        assert_eq!(ids(Listing::User(1)), [owned, public, granted]);
        assert_eq!(ids(Listing::User(2)), [public, unlisted, granted]);
        assert_eq!(ids(Listing::Anonymous), [public]);

        let listed = store.list(Listing::User(1)).unwrap();
        let of = |id| listed.iter().find(|l| l.summary.id == id).unwrap();
        assert_eq!((of(owned).owner_name.as_deref(), of(owned).sharing.grant), (Some("ann"), None));
        assert_eq!(
            (of(granted).owner_name.as_deref(), of(granted).sharing.grant),
            (Some("bob"), Some(GrantRole::Viewer))
        );
        let all = store.list(Listing::All).unwrap();
        assert_eq!(all.iter().find(|l| l.summary.id == unowned).unwrap().owner_name, None);
    }
}
