//! The activity log: every sign-in, token change and model action, with who, from where and
//! when, appended to the database. Routes call [`record`] after the action succeeded (and for
//! failed sign-ins); recording never fails a request: a log write that fails is reported in
//! the server's own log.
//!
//! Recording does not wait for the database. [`record`] hands the event to a bounded queue
//! and returns; one writer thread appends what is queued in one transaction per batch (one
//! disk sync however many events a burst made) and deletes the rows past the retention
//! setting at start and once a day. A full queue drops the event, counts it and says so in
//! the server's log; the count is appended to the log itself as an `events_lost` entry when
//! the writer catches up, so a gap in the log shows. The queue holds [`QUEUE_EVENTS`]: full
//! means the database has not taken a write for that long a burst, and waiting for it would
//! make every request that records hang on the disk, which is worse than a counted gap.
//!
//! The log is also read without a server: [`read_log`] and [`append_log`] open a data folder
//! directly (`wrmr log`, tests).

use std::fmt;
use std::net::{IpAddr, SocketAddr};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::mpsc::{self, RecvTimeoutError, SyncSender, TrySendError};
use std::sync::Arc;
use std::thread::JoinHandle;
use std::time::{Duration, Instant, SystemTime, UNIX_EPOCH};

use axum::extract::{ConnectInfo, FromRequestParts};
use axum::http::header::USER_AGENT;
use axum::http::request::Parts;
use serde::{Deserialize, Serialize};

use crate::app::SharedState;
use crate::auth::Caller;
use crate::log_limit::{self, RateLimit, LOG_INTERVAL};
use crate::store::{ModelId, OpenError, SharedStore, Store};

/// The longest user agent kept, in bytes.
const MAX_AGENT_BYTES: usize = 256;
/// The longest detail kept, in bytes.
const MAX_DETAIL_BYTES: usize = 512;
/// The events that may wait for the writer; past that they are dropped and counted.
pub(crate) const QUEUE_EVENTS: usize = 10_000;
/// The most events one transaction appends.
const MAX_BATCH: usize = 500;
/// How often the rows past the retention are deleted, after the first time at start.
const RETENTION_INTERVAL: Duration = Duration::from_secs(24 * 60 * 60);
/// The most events one read returns, and how many when the reader does not say.
pub const MAX_LIMIT: usize = 1000;
pub const DEFAULT_LIMIT: usize = 100;

/// What was done.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Action {
    Login,
    LoginFailed,
    Logout,
    TokenCreated,
    TokenRevoked,
    Create,
    Read,
    Save,
    Restore,
    Delete,
    Share,
    Export,
    /// A viewer looked at the model (a mesh, pictures, slides, a live view).
    View,
    /// The log's own entry for events it dropped because its queue was full; the detail says
    /// how many.
    EventsLost,
}

impl Action {
    /// The name stored and shown, as in the API.
    pub fn as_str(self) -> &'static str {
        match self {
            Action::Login => "login",
            Action::LoginFailed => "login_failed",
            Action::Logout => "logout",
            Action::TokenCreated => "token_created",
            Action::TokenRevoked => "token_revoked",
            Action::Create => "create",
            Action::Read => "read",
            Action::Save => "save",
            Action::Restore => "restore",
            Action::Delete => "delete",
            Action::Share => "share",
            Action::Export => "export",
            Action::View => "view",
            Action::EventsLost => "events_lost",
        }
    }
}

/// Where a request came from: the peer's address and its user agent.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct Client {
    pub(crate) address: Option<IpAddr>,
    pub(crate) agent: String,
}

impl<S: Send + Sync> FromRequestParts<S> for Client {
    type Rejection = std::convert::Infallible;

    async fn from_request_parts(parts: &mut Parts, _state: &S) -> Result<Client, Self::Rejection> {
        let address = parts.extensions.get::<ConnectInfo<SocketAddr>>().map(|info| info.0.ip());
        let agent = parts.headers.get(USER_AGENT).and_then(|v| v.to_str().ok()).unwrap_or("");
        Ok(Client { address, agent: truncated(agent, MAX_AGENT_BYTES).to_string() })
    }
}

/// One entry of the log. Build it with [`Event::new`] and the setters, so a caller names only
/// what it has: `Event::new(&caller, &client, Action::Save).model(id).version(n)`.
#[derive(Clone, Debug)]
pub(crate) struct Event<'a> {
    /// Who did it. For a sign-in, the user who signed in (the request itself came from no one).
    pub(crate) caller: &'a Caller,
    pub(crate) client: &'a Client,
    pub(crate) action: Action,
    pub(crate) model: Option<ModelId>,
    pub(crate) version: Option<u32>,
    /// A short note: the name tried by a failed sign-in, a token's name, the export format, the
    /// new access settings. Never a password, token or session id.
    pub(crate) detail: Option<String>,
}

impl<'a> Event<'a> {
    pub(crate) fn new(caller: &'a Caller, client: &'a Client, action: Action) -> Event<'a> {
        Event { caller, client, action, model: None, version: None, detail: None }
    }

    pub(crate) fn model(mut self, id: ModelId) -> Event<'a> {
        self.model = Some(id);
        self
    }

    pub(crate) fn version(mut self, n: u32) -> Event<'a> {
        self.version = Some(n);
        self
    }

    pub(crate) fn detail(mut self, detail: impl Into<String>) -> Event<'a> {
        self.detail = Some(detail.into());
        self
    }
}

/// Appends `event` to the log: queues it for the writer and returns at once.
pub(crate) async fn record(state: &SharedState, event: Event<'_>) {
    state.activity.send(Row::from_event(&event, SystemTime::now()));
}

/// An entry as it is appended: owned, with the time it happened.
#[derive(Clone, Debug)]
pub(crate) struct Row {
    pub(crate) at: SystemTime,
    pub(crate) user_id: Option<i64>,
    pub(crate) user_name: Option<String>,
    pub(crate) address: Option<String>,
    pub(crate) agent: String,
    pub(crate) action: Action,
    pub(crate) model: Option<ModelId>,
    pub(crate) version: Option<u32>,
    pub(crate) detail: Option<String>,
}

impl Row {
    fn from_event(event: &Event, at: SystemTime) -> Row {
        let (user_id, user_name) = match event.caller {
            Caller::Local => (None, Some("local".to_string())),
            Caller::Anonymous => (None, None),
            Caller::User(user) => (Some(user.id), Some(user.name.clone())),
        };
        Row {
            at,
            user_id,
            user_name,
            // An IPv4 peer on a dual-stack socket reads as itself, not as ::ffff:a.b.c.d.
            address: event.client.address.map(|a| a.to_canonical().to_string()),
            agent: event.client.agent.clone(),
            action: event.action,
            model: event.model,
            version: event.version,
            detail: event.detail.as_deref().map(|d| truncated(d, MAX_DETAIL_BYTES).to_string()),
        }
    }

    /// Seconds since the Unix epoch, with milliseconds, as SQLite's `unixepoch` reads them.
    pub(crate) fn unix_seconds(&self) -> f64 {
        let since = self.at.duration_since(UNIX_EPOCH).unwrap_or_default();
        since.as_millis() as f64 / 1000.0
    }
}

/// The queue to the writer thread, as the application state holds it.
pub(crate) struct ActivityLog {
    /// `None` only while dropping, so the writer sees the queue close.
    sender: Option<SyncSender<Row>>,
    /// Events dropped since the writer last wrote their count.
    lost: Arc<AtomicU64>,
    writer: Option<JoinHandle<()>>,
}

impl ActivityLog {
    /// Deletes the rows older than `retention_days` now, then starts the writer, which deletes
    /// them again once a day. A failure of either is logged: the server runs without a log
    /// rather than not at all.
    pub(crate) fn start(store: &SharedStore, retention_days: u32) -> ActivityLog {
        let store = store.inner();
        apply_retention(&store, retention_days);
        let (sender, events) = mpsc::sync_channel(QUEUE_EVENTS);
        let lost = Arc::new(AtomicU64::new(0));
        let counted = lost.clone();
        let writer = std::thread::Builder::new()
            .name("wrmr-activity".into())
            .spawn(move || write_events(&store, &events, &counted, retention_days))
            .map_err(|e| tracing::error!("cannot start the activity log's writer: {e}; nothing will be recorded"))
            .ok();
        ActivityLog { sender: Some(sender), lost, writer }
    }

    pub(crate) fn send(&self, row: Row) {
        static FULL: RateLimit = RateLimit::new(LOG_INTERVAL);
        let Some(sender) = &self.sender else { return };
        match sender.try_send(row) {
            Ok(()) => {}
            Err(TrySendError::Full(row)) => {
                let lost = self.lost.fetch_add(1, Ordering::Relaxed) + 1;
                log_limit::warn(
                    &FULL,
                    format_args!(
                        "the activity log's queue is full ({QUEUE_EVENTS} events): a {} event was not recorded ({lost} lost so far)",
                        row.action.as_str()
                    ),
                );
            }
            Err(TrySendError::Disconnected(row)) => log_limit::warn(
                &FULL,
                format_args!("the activity log has no writer: a {} event was not recorded", row.action.as_str()),
            ),
        }
    }
}

impl Drop for ActivityLog {
    /// Closes the queue and waits for the writer to append what is still in it, so a server
    /// that shuts down keeps every event it recorded.
    fn drop(&mut self) {
        self.sender = None;
        if let Some(writer) = self.writer.take() {
            let _ = writer.join();
        }
    }
}

fn write_events(store: &Store, events: &mpsc::Receiver<Row>, lost: &AtomicU64, retention_days: u32) {
    let mut next_retention = Instant::now() + RETENTION_INTERVAL;
    loop {
        match events.recv_timeout(next_retention.saturating_duration_since(Instant::now())) {
            Ok(first) => {
                let mut batch = vec![first];
                batch.extend(events.try_iter().take(MAX_BATCH - 1));
                let dropped = lost.swap(0, Ordering::Relaxed);
                if dropped > 0 {
                    batch.push(lost_entry(dropped));
                }
                if let Err(e) = store.append_activity(&batch) {
                    tracing::error!("the activity log cannot append {} events: {e}", batch.len());
                }
            }
            Err(RecvTimeoutError::Timeout) => {
                apply_retention(store, retention_days);
                next_retention = Instant::now() + RETENTION_INTERVAL;
            }
            Err(RecvTimeoutError::Disconnected) => return,
        }
    }
}

fn lost_entry(count: u64) -> Row {
    Row {
        at: SystemTime::now(),
        user_id: None,
        user_name: None,
        address: None,
        agent: String::new(),
        action: Action::EventsLost,
        model: None,
        version: None,
        detail: Some(format!("{count} events were not recorded: the log's queue was full")),
    }
}

fn apply_retention(store: &Store, days: u32) {
    match store.delete_activity_older_than(days) {
        Ok(0) => {}
        Ok(n) => tracing::info!("the activity log deleted {n} entries older than {days} days"),
        Err(e) => tracing::error!("the activity log cannot delete the entries older than {days} days: {e}"),
    }
}

/// The longest prefix of `text` of at most `max` bytes that ends on a character boundary.
fn truncated(text: &str, max: usize) -> &str {
    let mut end = text.len().min(max);
    while !text.is_char_boundary(end) {
        end -= 1;
    }
    &text[..end]
}

/// Which entries to read: every filter given must hold. `since` and `until` are RFC 3339 times
/// (or dates, `YYYY-MM-DD`, meaning midnight UTC); `since` is inclusive, `until` exclusive.
/// Entries come newest first; `before` (an entry id, a page's `next`) continues a read.
#[derive(Clone, Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LogQuery {
    pub model: Option<i64>,
    /// The user's name at the time (`local` for local mode).
    pub user: Option<String>,
    pub since: Option<String>,
    pub until: Option<String>,
    /// At most this many entries, 1 to [`MAX_LIMIT`]; [`DEFAULT_LIMIT`] if not given.
    pub limit: Option<usize>,
    pub before: Option<i64>,
}

/// One entry as it is read back.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct LogEntry {
    pub id: i64,
    pub time: String,
    /// The user's name at the time; `None` for an anonymous visitor.
    pub user: Option<String>,
    pub address: Option<String>,
    pub agent: String,
    pub action: String,
    pub model: Option<i64>,
    pub version: Option<u32>,
    pub detail: Option<String>,
}

/// A page of entries, newest first, and the `before` that reads the next page, if any.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct LogPage {
    pub events: Vec<LogEntry>,
    pub next: Option<i64>,
}

/// An entry to append without a server ([`append_log`]): what [`record`] stores for a request.
#[derive(Clone, Debug)]
pub struct NewEntry {
    pub at: SystemTime,
    pub user_id: Option<i64>,
    pub user_name: Option<String>,
    pub address: Option<IpAddr>,
    pub agent: String,
    pub action: Action,
    pub model: Option<i64>,
    pub version: Option<u32>,
    pub detail: Option<String>,
}

/// Why the log could not be read.
#[derive(Debug)]
pub enum LogError {
    /// The data folder has no database yet.
    NoDatabase(PathBuf),
    /// The database cannot be opened.
    Open(OpenError),
    /// `since` or `until` is not a time.
    BadTime {
        param: &'static str,
        value: String,
    },
    /// `limit` is out of range.
    BadLimit(usize),
    Database(rusqlite::Error),
}

impl fmt::Display for LogError {
    fn fmt(&self, f: &mut fmt::Formatter) -> fmt::Result {
        match self {
            LogError::NoDatabase(dir) => {
                write!(
                    f,
                    "there is no wrmr database in {} (has `wrmr serve` run with this data folder?)",
                    dir.display()
                )
            }
            LogError::Open(e) => e.fmt(f),
            LogError::BadTime { param, value } => write!(
                f,
                "{param} `{value}` is not a time: give an RFC 3339 time (2024-05-01T12:00:00Z) or a date (2024-05-01)"
            ),
            LogError::BadLimit(limit) => write!(f, "limit {limit} is out of range: give 1 to {MAX_LIMIT}"),
            LogError::Database(e) => write!(f, "database: {e}"),
        }
    }
}

impl std::error::Error for LogError {}

impl From<rusqlite::Error> for LogError {
    fn from(e: rusqlite::Error) -> LogError {
        LogError::Database(e)
    }
}

/// Opens the database of the data folder `dir`, which must exist already.
fn open_existing(dir: &Path) -> Result<Arc<Store>, LogError> {
    match Store::open_existing(dir) {
        Ok(Some(store)) => Ok(store.inner()),
        Ok(None) => Err(LogError::NoDatabase(dir.to_path_buf())),
        Err(e) => Err(LogError::Open(e)),
    }
}

/// Reads a page of the log of the data folder `dir`.
pub fn read_log(dir: &Path, query: &LogQuery) -> Result<LogPage, LogError> {
    open_existing(dir)?.activity_page(query)
}

/// Appends `entries` to the log of the data folder `dir` in one transaction.
pub fn append_log(dir: &Path, entries: &[NewEntry]) -> Result<(), LogError> {
    let rows: Vec<Row> = entries
        .iter()
        .map(|e| Row {
            at: e.at,
            user_id: e.user_id,
            user_name: e.user_name.clone(),
            address: e.address.map(|a| a.to_canonical().to_string()),
            agent: truncated(&e.agent, MAX_AGENT_BYTES).to_string(),
            action: e.action,
            model: e.model,
            version: e.version,
            detail: e.detail.as_deref().map(|d| truncated(d, MAX_DETAIL_BYTES).to_string()),
        })
        .collect();
    Ok(open_existing(dir)?.append_activity(&rows)?)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::auth::User;

    #[test]
    fn events_become_rows_with_the_user_at_the_time() {
        let client = Client { address: Some("::ffff:10.1.2.3".parse().unwrap()), agent: "curl/8".into() };
        let alice = Caller::User(User { id: 7, name: "alice".into(), admin: false });
        let at = UNIX_EPOCH + Duration::from_millis(1_700_000_000_123);
        let row = Row::from_event(&Event::new(&alice, &client, Action::Save).model(3).version(2).detail("x"), at);
        assert_eq!((row.user_id, row.user_name.as_deref()), (Some(7), Some("alice")));
        assert_eq!(row.address.as_deref(), Some("10.1.2.3"));
        assert_eq!((row.model, row.version, row.detail.as_deref()), (Some(3), Some(2), Some("x")));
        assert_eq!(row.unix_seconds(), 1_700_000_000.123);
        let local = Row::from_event(&Event::new(&Caller::Local, &client, Action::Read), at);
        assert_eq!((local.user_id, local.user_name.as_deref()), (None, Some("local")));
        let anonymous = Row::from_event(&Event::new(&Caller::Anonymous, &client, Action::View), at);
        assert_eq!((anonymous.user_id, anonymous.user_name), (None, None));
    }

    #[tokio::test]
    async fn recorded_events_are_in_the_database_once_the_server_stops() {
        let dir = tempfile::tempdir().unwrap();
        let settings = crate::ServerSettings::new(dir.path().to_path_buf());
        let state = Arc::new(crate::AppState::open(&settings).unwrap());
        let client = Client { address: Some("127.0.0.1".parse().unwrap()), agent: "test agent".into() };
        for n in 1..=3 {
            record(&state, Event::new(&Caller::Local, &client, Action::Save).model(9).version(n)).await;
        }
        record(&state, Event::new(&Caller::Anonymous, &client, Action::LoginFailed).detail("name tried: eve")).await;
        drop(state);
        let page = read_log(dir.path(), &LogQuery::default()).unwrap();
        let got: Vec<_> = page
            .events
            .iter()
            .map(|e| (e.action.as_str(), e.user.as_deref(), e.version, e.detail.as_deref()))
            .collect();
        assert_eq!(
            got,
            [
                ("login_failed", None, None, Some("name tried: eve")),
                ("save", Some("local"), Some(3), None),
                ("save", Some("local"), Some(2), None),
                ("save", Some("local"), Some(1), None),
            ]
        );
        assert!(page.events.iter().all(|e| e.address.as_deref() == Some("127.0.0.1") && e.agent == "test agent"));
    }

    #[test]
    fn long_details_are_cut_on_a_character_boundary() {
        let client = Client { address: None, agent: String::new() };
        let detail = "é".repeat(MAX_DETAIL_BYTES);
        let row =
            Row::from_event(&Event::new(&Caller::Local, &client, Action::Share).detail(detail), SystemTime::now());
        let kept = row.detail.unwrap();
        assert_eq!(kept.len(), MAX_DETAIL_BYTES);
        assert!(kept.chars().all(|c| c == 'é'));
    }

    #[test]
    fn action_names_match_their_serde_names() {
        for action in [Action::Login, Action::LoginFailed, Action::TokenRevoked, Action::View, Action::EventsLost] {
            assert_eq!(serde_json::to_value(action).unwrap(), action.as_str());
        }
    }
}
