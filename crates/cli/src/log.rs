//! `wrmr log`: the activity log of a data folder, read from its database directly (the server
//! may be running or not), newest first: a table, or one JSON object a line with `--json`.

use std::io::Write;
use std::path::PathBuf;
use std::process::ExitCode;

use clap::Args;
use server::activity::{read_log, LogEntry, LogQuery, MAX_LIMIT};

#[derive(Args)]
pub struct LogArgs {
    /// Only the entries of this model.
    #[arg(long, value_name = "ID")]
    model: Option<i64>,
    /// Only the entries of this user (the name at the time; `local` in local mode).
    #[arg(long, value_name = "NAME")]
    user: Option<String>,
    /// Only the entries at or after this time: RFC 3339 (2024-05-01T12:00:00Z) or a date.
    #[arg(long, value_name = "TIME")]
    since: Option<String>,
    /// Only the entries before this time.
    #[arg(long, value_name = "TIME")]
    until: Option<String>,
    /// At most this many entries, the newest (default: all).
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u64).range(1..))]
    limit: Option<u64>,
    /// One JSON object a line instead of a table.
    #[arg(long)]
    json: bool,
    /// The data folder (default: the user's data folder, `.../wrmr`).
    #[arg(long, value_name = "DIR")]
    data: Option<PathBuf>,
}

pub fn run(args: &LogArgs) -> Result<ExitCode, String> {
    let dir = args
        .data
        .clone()
        .or_else(server::default_data_dir)
        .ok_or("this system has no user data folder; pass --data DIR")?;
    let mut wanted = args.limit.map_or(usize::MAX, |n| usize::try_from(n).unwrap_or(usize::MAX));
    let mut query = LogQuery {
        model: args.model,
        user: args.user.clone(),
        since: args.since.clone(),
        until: args.until.clone(),
        ..LogQuery::default()
    };
    let mut out = std::io::stdout().lock();
    let mut shown = 0usize;
    if !args.json {
        writeln!(
            out,
            "{:<24}  {:<16}  {:<15}  {:<13}  {:>5}  {:>7}  DETAIL",
            "TIME", "USER", "ADDRESS", "ACTION", "MODEL", "VERSION"
        )
        .map_err(|e| e.to_string())?;
    }
    while wanted > 0 {
        query.limit = Some(wanted.min(MAX_LIMIT));
        let page = read_log(&dir, &query).map_err(|e| e.to_string())?;
        for entry in &page.events {
            let line = if args.json { serde_json::to_string(entry).map_err(|e| e.to_string())? } else { row(entry) };
            // A closed pipe (`wrmr log | head`) ends the listing quietly.
            if writeln!(out, "{line}").is_err() {
                return Ok(ExitCode::SUCCESS);
            }
        }
        shown += page.events.len();
        wanted -= page.events.len();
        match page.next {
            Some(next) => query.before = Some(next),
            None => break,
        }
    }
    if !args.json && shown == 0 {
        eprintln!("wrmr: no entries in the activity log of {} match", dir.display());
    }
    Ok(ExitCode::SUCCESS)
}

/// One entry as a line of the table; the user agent goes last, with the detail.
fn row(e: &LogEntry) -> String {
    let text = |v: &Option<String>, none: &str| v.clone().unwrap_or_else(|| none.to_string());
    let number = |v: Option<i64>| v.map_or_else(|| "-".to_string(), |n| n.to_string());
    let mut detail = e.detail.clone().unwrap_or_default();
    if !e.agent.is_empty() {
        if !detail.is_empty() {
            detail.push_str("  ");
        }
        detail.push_str(&format!("[{}]", e.agent));
    }
    format!(
        "{:<24}  {:<16}  {:<15}  {:<13}  {:>5}  {:>7}  {detail}",
        e.time,
        text(&e.user, "(anonymous)"),
        text(&e.address, "-"),
        e.action,
        number(e.model),
        number(e.version.map(i64::from)),
    )
}
