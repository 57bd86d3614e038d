//! Local mode or accounts mode. The server is in local mode while no account exists and it
//! listens on a loopback address (and was not told it is behind a TLS proxy, which would
//! bring other people in through loopback): then every request is the one local user.
//!
//! Accounts may be added by `wrmr user add` while the server runs on the same data folder, so
//! while none exist the server looks again, at most once per `accounts_recheck`; once they
//! exist, that stays (removed users count too: the server never falls back to local mode).
//! A server that would be reachable from elsewhere with no account refuses to start.

use std::net::{IpAddr, SocketAddr};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Mutex, OnceLock};
use std::time::{Duration, Instant};

use crate::store::{SharedStore, StoreError};

/// Whether `ip` is loopback, an IPv4-mapped IPv6 loopback address included.
pub(crate) fn is_loopback(ip: IpAddr) -> bool {
    ip.to_canonical().is_loopback()
}

/// Why the server refuses to start: it would serve everyone as the local user.
#[derive(Clone, Debug, PartialEq)]
pub struct NoAccounts {
    pub addr: SocketAddr,
    pub behind_tls: bool,
}

impl std::fmt::Display for NoAccounts {
    fn fmt(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
        let reach = if self.behind_tls { "behind a TLS proxy".to_string() } else { format!("on {}", self.addr) };
        write!(
            f,
            "refusing to serve {reach} with no accounts: anyone who reaches it could read and change every model. \
             Create the first account on the same data folder, then start again: \
             wrmr user add NAME --admin --password-stdin [--data DIR]"
        )
    }
}

impl std::error::Error for NoAccounts {}

/// Refuses to serve on `addr` when it is not loopback (or the server is behind TLS) and no
/// account exists.
pub(crate) fn check_exposure(addr: SocketAddr, behind_tls: bool, accounts_exist: bool) -> Result<(), NoAccounts> {
    if accounts_exist || (is_loopback(addr.ip()) && !behind_tls) {
        return Ok(());
    }
    Err(NoAccounts { addr, behind_tls })
}

pub(crate) struct Mode {
    /// Set by `serve` from its listener; unset means "not known to be loopback".
    listening: OnceLock<SocketAddr>,
    behind_tls: bool,
    accounts: AtomicBool,
    checked: Mutex<Option<Instant>>,
    recheck: Duration,
}

impl Mode {
    pub(crate) fn new(behind_tls: bool, recheck: Duration) -> Mode {
        Mode {
            listening: OnceLock::new(),
            behind_tls,
            accounts: AtomicBool::new(false),
            checked: Mutex::new(None),
            recheck,
        }
    }

    /// Tells the server where it listens (once; later calls are ignored).
    pub(crate) fn listening_on(&self, addr: SocketAddr) {
        let _ = self.listening.set(addr);
    }

    /// Notes that an account now exists (the server made it).
    pub(crate) fn accounts_created(&self) {
        self.accounts.store(true, Ordering::Release);
    }

    /// Whether the server is in local mode now.
    pub(crate) async fn is_local(&self, store: &SharedStore) -> Result<bool, StoreError> {
        let loopback = self.listening.get().is_some_and(|addr| is_loopback(addr.ip()));
        if !loopback || self.behind_tls || self.accounts.load(Ordering::Acquire) {
            return Ok(false);
        }
        let due = {
            let mut checked = self.checked.lock().unwrap_or_else(|poisoned| poisoned.into_inner());
            let due = checked.is_none_or(|at| at.elapsed() >= self.recheck);
            if due {
                *checked = Some(Instant::now());
            }
            due
        };
        if due && store.run(|store| store.has_users()).await? {
            self.accounts_created();
        }
        Ok(!self.accounts.load(Ordering::Acquire))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn only_loopback_without_tls_may_start_with_no_accounts() {
        let at = |s: &str| s.parse::<SocketAddr>().unwrap();
        assert!(check_exposure(at("127.0.0.1:8080"), false, false).is_ok());
        assert!(check_exposure(at("[::1]:8080"), false, false).is_ok());
        assert!(check_exposure(at("0.0.0.0:8080"), false, true).is_ok());
        let refused = check_exposure(at("0.0.0.0:8080"), false, false).unwrap_err();
        assert!(refused.to_string().contains("wrmr user add NAME --admin --password-stdin"), "{refused}");
        assert!(refused.to_string().contains("0.0.0.0:8080"), "{refused}");
        assert!(check_exposure(at("127.0.0.1:8080"), true, false).is_err());
        assert!(is_loopback("::ffff:127.0.0.1".parse().unwrap()));
        assert!(!is_loopback("::".parse().unwrap()));
    }
}
