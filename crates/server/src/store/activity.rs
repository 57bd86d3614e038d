//! The activity log's table (migration 0004): appending rows in batches, reading them back a
//! page at a time with filters, and the retention setting's delete, the only one: the
//! migration's trigger refuses every UPDATE. The rows and the query are [`crate::activity`]'s.

use std::path::Path;
use std::sync::Arc;

use rusqlite::types::Value;
use rusqlite::{params, params_from_iter, OptionalExtension};

use super::{OpenError, SharedStore, Store, DATABASE_FILE};
use crate::activity::{LogEntry, LogError, LogPage, LogQuery, Row, DEFAULT_LIMIT, MAX_LIMIT};

/// The format of every stored timestamp, as the store's `NOW` makes them.
const TIME_FORMAT: &str = "%Y-%m-%dT%H:%M:%fZ";

impl SharedStore {
    /// The store itself, for callers on a thread of their own (the log's writer, the CLI).
    pub(crate) fn inner(&self) -> Arc<Store> {
        self.0.clone()
    }
}

impl Store {
    /// Opens the database of the data folder `dir` if it has one; `None` if not (nothing is
    /// created).
    pub(crate) fn open_existing(dir: &Path) -> Result<Option<SharedStore>, OpenError> {
        if !dir.join(DATABASE_FILE).is_file() {
            return Ok(None);
        }
        Store::open(dir).map(Some)
    }

    /// Appends `rows` in one transaction.
    pub(crate) fn append_activity(&self, rows: &[Row]) -> rusqlite::Result<()> {
        let mut conn = self.conn();
        let tx = conn.transaction()?;
        {
            let mut insert = tx.prepare_cached(&format!(
                "INSERT INTO activity (time, user_id, user_name, address, agent, action, model_id, version, detail)
                 VALUES (strftime('{TIME_FORMAT}', ?1, 'unixepoch'), ?2, ?3, ?4, ?5, ?6, ?7, ?8, ?9)"
            ))?;
            for row in rows {
                insert.execute(params![
                    row.unix_seconds(),
                    row.user_id,
                    row.user_name,
                    row.address,
                    row.agent,
                    row.action.as_str(),
                    row.model,
                    row.version,
                    row.detail,
                ])?;
            }
        }
        tx.commit()
    }

    /// Deletes the rows older than `days` days; how many.
    pub(crate) fn delete_activity_older_than(&self, days: u32) -> rusqlite::Result<usize> {
        let conn = self.conn();
        conn.execute(
            &format!("DELETE FROM activity WHERE time < strftime('{TIME_FORMAT}', 'now', ?1)"),
            [format!("-{days} days")],
        )
    }

    /// A page of the rows `query` selects, newest first.
    pub(crate) fn activity_page(&self, query: &LogQuery) -> Result<LogPage, LogError> {
        let limit = query.limit.unwrap_or(DEFAULT_LIMIT);
        if !(1..=MAX_LIMIT).contains(&limit) {
            return Err(LogError::BadLimit(limit));
        }
        let since = query.since.as_deref().map(|t| self.normalized_time("since", t)).transpose()?;
        let until = query.until.as_deref().map(|t| self.normalized_time("until", t)).transpose()?;
        let mut conditions = Vec::new();
        let mut values: Vec<Value> = Vec::new();
        let mut filter = |condition: &str, value: Option<Value>| {
            if let Some(value) = value {
                values.push(value);
                conditions.push(format!("{condition} ?{}", values.len()));
            }
        };
        filter("model_id =", query.model.map(Value::Integer));
        filter("user_name =", query.user.clone().map(Value::Text));
        filter("time >=", since.map(Value::Text));
        filter("time <", until.map(Value::Text));
        filter("id <", query.before.map(Value::Integer));
        let condition =
            if conditions.is_empty() { String::new() } else { format!("WHERE {}", conditions.join(" AND ")) };
        // One more than asked for says whether there is a next page.
        values.push(Value::Integer(limit as i64 + 1));
        let sql = format!(
            "SELECT id, time, user_name, address, agent, action, model_id, version, detail FROM activity
             {condition} ORDER BY id DESC LIMIT ?{}",
            values.len()
        );
        let conn = self.conn();
        let mut stmt = conn.prepare(&sql)?;
        let rows = stmt.query_map(params_from_iter(values), |r| {
            Ok(LogEntry {
                id: r.get(0)?,
                time: r.get(1)?,
                user: r.get(2)?,
                address: r.get(3)?,
                agent: r.get(4)?,
                action: r.get(5)?,
                model: r.get(6)?,
                version: r.get(7)?,
                detail: r.get(8)?,
            })
        })?;
        let mut events = rows.collect::<rusqlite::Result<Vec<_>>>()?;
        let next = if events.len() > limit {
            events.truncate(limit);
            events.last().map(|e| e.id)
        } else {
            None
        };
        Ok(LogPage { events, next })
    }

    /// `text` in the stored time format, if it is an RFC 3339 time or a date.
    fn normalized_time(&self, param: &'static str, text: &str) -> Result<String, LogError> {
        let bad = || LogError::BadTime { param, value: text.to_string() };
        // SQLite also reads Julian day numbers and words such as `now`: only dates, with a time
        // or not, are times here.
        let b = text.as_bytes();
        let digits = |range: std::ops::Range<usize>| b.get(range).is_some_and(|d| d.iter().all(u8::is_ascii_digit));
        let dated = digits(0..4) && b.get(4) == Some(&b'-') && digits(5..7) && b.get(7) == Some(&b'-') && digits(8..10);
        if !dated || !(b.len() == 10 || matches!(b[10], b'T' | b't' | b' ')) {
            return Err(bad());
        }
        let conn = self.conn();
        let time: Option<String> = conn
            .query_row(&format!("SELECT strftime('{TIME_FORMAT}', ?1)"), [text], |r| r.get(0))
            .optional()?
            .flatten();
        time.ok_or_else(bad)
    }
}

#[cfg(test)]
mod tests {
    use std::time::{Duration, SystemTime, UNIX_EPOCH};

    use super::*;
    use crate::activity::Action;

    fn row(action: Action, model: Option<i64>, user: Option<&str>, at: SystemTime) -> Row {
        Row {
            at,
            user_id: None,
            user_name: user.map(str::to_string),
            address: Some("127.0.0.1".into()),
            agent: "test".into(),
            action,
            model,
            version: model.map(|_| 1),
            detail: None,
        }
    }

    fn query(f: impl FnOnce(&mut LogQuery)) -> LogQuery {
        let mut q = LogQuery::default();
        f(&mut q);
        q
    }

    #[test]
    fn rows_read_back_with_filters_and_pages() {
        let dir = tempfile::tempdir().unwrap();
        let store = Store::open(dir.path()).unwrap().inner();
        let at = UNIX_EPOCH + Duration::from_millis(1_700_000_000_250);
        let rows: Vec<Row> = (0..5)
            .map(|i| {
                row(
                    Action::Save,
                    Some(i % 2),
                    Some(if i < 3 { "ann" } else { "bob" }),
                    at + Duration::from_secs(i as u64),
                )
            })
            .collect();
        store.append_activity(&rows).unwrap();
        let all = store.activity_page(&LogQuery::default()).unwrap();
        let ids: Vec<i64> = all.events.iter().map(|e| e.id).collect();
        assert_eq!(ids, [5, 4, 3, 2, 1]);
        assert_eq!(all.next, None);
        assert_eq!(all.events[4].time, "2023-11-14T22:13:20.250Z");
        assert_eq!((all.events[0].action.as_str(), all.events[0].address.as_deref()), ("save", Some("127.0.0.1")));

        let model_one = store.activity_page(&query(|q| q.model = Some(1))).unwrap();
        assert_eq!(model_one.events.iter().map(|e| e.id).collect::<Vec<_>>(), [4, 2]);
        let bob = store.activity_page(&query(|q| q.user = Some("bob".into()))).unwrap();
        assert_eq!(bob.events.iter().map(|e| e.id).collect::<Vec<_>>(), [5, 4]);
        let window = query(|q| {
            q.since = Some("2023-11-14T22:13:21.250Z".into());
            q.until = Some("2023-11-14T23:13:23.250+01:00".into());
        });
        assert_eq!(store.activity_page(&window).unwrap().events.iter().map(|e| e.id).collect::<Vec<_>>(), [3, 2]);

        let first = store.activity_page(&query(|q| q.limit = Some(2))).unwrap();
        assert_eq!((first.events.len(), first.next), (2, Some(4)));
        let second = store.activity_page(&query(|q| (q.limit, q.before) = (Some(2), first.next))).unwrap();
        assert_eq!(second.events.iter().map(|e| e.id).collect::<Vec<_>>(), [3, 2]);
        let last = store.activity_page(&query(|q| (q.limit, q.before) = (Some(2), second.next))).unwrap();
        assert_eq!((last.events.len(), last.next), (1, None));
    }

    #[test]
    fn bad_times_and_limits_are_refused() {
        let dir = tempfile::tempdir().unwrap();
        let store = Store::open(dir.path()).unwrap().inner();
        for bad in ["now", "2460000.5", "2024-13-01", "yesterday", "2024-05-01X", ""] {
            let e = store.activity_page(&query(|q| q.since = Some(bad.into()))).unwrap_err();
            assert!(matches!(e, LogError::BadTime { param: "since", .. }), "{bad}: {e}");
        }
        assert!(store.activity_page(&query(|q| q.until = Some("2024-05-01".into()))).is_ok());
        for limit in [0, MAX_LIMIT + 1] {
            assert!(matches!(store.activity_page(&query(|q| q.limit = Some(limit))), Err(LogError::BadLimit(_))));
        }
    }

    #[test]
    fn a_full_queue_counts_what_it_drops_in_the_log() {
        use crate::activity::{ActivityLog, QUEUE_EVENTS};
        let dir = tempfile::tempdir().unwrap();
        let shared = Store::open(dir.path()).unwrap();
        let store = shared.inner();
        let log = ActivityLog::start(&shared, 365);
        // The writer waits for the database while the queue fills and overflows.
        let sent = QUEUE_EVENTS + 1000;
        {
            let _busy = store.conn();
            for _ in 0..sent {
                log.send(row(Action::View, Some(1), None, SystemTime::now()));
            }
        }
        drop(log);
        let conn = store.conn();
        let written: i64 =
            conn.query_row("SELECT COUNT(*) FROM activity WHERE action = 'view'", [], |r| r.get(0)).unwrap();
        let written = written as usize;
        let notes: Vec<String> = conn
            .prepare("SELECT detail FROM activity WHERE action = 'events_lost'")
            .unwrap()
            .query_map([], |r| r.get(0))
            .unwrap()
            .collect::<rusqlite::Result<_>>()
            .unwrap();
        let lost: usize = notes.iter().map(|n| n.split(' ').next().unwrap().parse::<usize>().unwrap()).sum();
        assert!(lost >= 500, "{notes:?}");
        assert_eq!(written + lost, sent, "{notes:?}");
        assert!(notes[0].ends_with("events were not recorded: the log's queue was full"), "{notes:?}");
    }

    #[test]
    fn retention_deletes_only_old_rows_and_updates_are_refused() {
        let dir = tempfile::tempdir().unwrap();
        let store = Store::open(dir.path()).unwrap().inner();
        let now = SystemTime::now();
        let day = Duration::from_secs(86_400);
        store
            .append_activity(&[
                row(Action::Login, None, Some("old"), now - 40 * day),
                row(Action::Login, None, Some("recent"), now - 20 * day),
                row(Action::Login, None, Some("now"), now),
            ])
            .unwrap();
        assert_eq!(store.delete_activity_older_than(30).unwrap(), 1);
        let left: Vec<Option<String>> =
            store.activity_page(&LogQuery::default()).unwrap().events.into_iter().map(|e| e.user).collect();
        assert_eq!(left, [Some("now".to_string()), Some("recent".to_string())]);
        let conn = store.conn();
        let refused = conn.execute("UPDATE activity SET user_name = 'someone else'", []).unwrap_err();
        assert!(refused.to_string().contains("append-only"), "{refused}");
    }
}
