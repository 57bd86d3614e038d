//! Sign-in rate limits, per account name and per client address, with growing delays: after
//! `threshold` failures in a row, each further failure bars the next attempt for a delay that
//! starts at `first_delay` and doubles up to `longest_delay`; an attempt while barred is
//! answered 429 with `Retry-After`, its password unchecked. A success clears the account's
//! count (not the address's: one good password must not unlock guessing at others).
//!
//! Unknown account names are counted like real ones, so the limits reveal nothing. An IPv6
//! client is counted by its /64 network, the block one subscriber usually holds. Each table
//! keeps at most `remembered` entries: when full, those quiet for a day go first, then the
//! quietest; a failure's count is forgotten after a day without failures.

use std::collections::HashMap;
use std::hash::Hash;
use std::net::IpAddr;
use std::sync::{Mutex, MutexGuard};
use std::time::{Duration, Instant};

use super::AuthLimits;

/// How long a count lasts without a new failure.
const FORGET_AFTER: Duration = Duration::from_secs(24 * 3600);
/// The longest account name kept as a key, in bytes.
const MAX_KEY_BYTES: usize = 64;

#[derive(Clone, Copy, Debug)]
struct Entry {
    failures: u32,
    last: Instant,
    barred_until: Option<Instant>,
}

/// The failures of one kind of key.
struct Counters<K> {
    map: HashMap<K, Entry>,
    threshold: u32,
    remembered: usize,
}

impl<K: Hash + Eq + Clone> Counters<K> {
    fn new(threshold: u32, remembered: usize) -> Counters<K> {
        Counters { map: HashMap::new(), threshold, remembered: remembered.max(1) }
    }

    /// How long `key` must still wait, if barred.
    fn wait(&self, key: &K, now: Instant) -> Option<Duration> {
        let until = self.map.get(key)?.barred_until?;
        (until > now).then(|| until - now)
    }

    fn fail(&mut self, key: &K, now: Instant, first: Duration, longest: Duration) {
        if !self.map.contains_key(key) && self.map.len() >= self.remembered {
            self.make_room(now);
        }
        let entry = self.map.entry(key.clone()).or_insert(Entry { failures: 0, last: now, barred_until: None });
        if now.duration_since(entry.last) >= FORGET_AFTER {
            entry.failures = 0;
        }
        entry.failures = entry.failures.saturating_add(1);
        entry.last = now;
        if entry.failures >= self.threshold {
            let doublings = (entry.failures - self.threshold).min(31);
            let delay = first.checked_mul(1 << doublings).map_or(longest, |d| d.min(longest));
            entry.barred_until = Some(now + delay);
        }
    }

    fn clear(&mut self, key: &K) {
        self.map.remove(key);
    }

    /// Forgets what is stale, else the entry quietest for longest.
    fn make_room(&mut self, now: Instant) {
        self.map.retain(|_, e| now.duration_since(e.last) < FORGET_AFTER || e.barred_until.is_some_and(|u| u > now));
        if self.map.len() >= self.remembered {
            let quietest = self.map.iter().min_by_key(|(_, e)| e.last).map(|(k, _)| k.clone());
            if let Some(key) = quietest {
                self.map.remove(&key);
            }
        }
    }
}

/// Where an attempt comes from, as counted: an IPv4 address or an IPv6 /64.
#[derive(Clone, Debug, PartialEq, Eq, Hash)]
enum AddressKey {
    V4([u8; 4]),
    V6([u8; 8]),
}

fn address_key(address: IpAddr) -> AddressKey {
    match address.to_canonical() {
        IpAddr::V4(v4) => AddressKey::V4(v4.octets()),
        IpAddr::V6(v6) => AddressKey::V6(v6.octets()[..8].try_into().expect("16 bytes have 8")),
    }
}

fn account_key(name: &str) -> String {
    let mut end = name.len().min(MAX_KEY_BYTES);
    while !name.is_char_boundary(end) {
        end -= 1;
    }
    name[..end].to_string()
}

/// The sign-in limiter the server keeps.
pub(crate) struct LoginLimiter {
    accounts: Mutex<Counters<String>>,
    addresses: Mutex<Counters<AddressKey>>,
    first: Duration,
    longest: Duration,
}

fn lock<T>(mutex: &Mutex<T>) -> MutexGuard<'_, T> {
    // Every update leaves the tables whole, so a panic elsewhere does not spoil them.
    mutex.lock().unwrap_or_else(|poisoned| poisoned.into_inner())
}

impl LoginLimiter {
    pub(crate) fn new(limits: &AuthLimits) -> LoginLimiter {
        LoginLimiter {
            accounts: Mutex::new(Counters::new(limits.failures_per_account, limits.remembered_clients)),
            addresses: Mutex::new(Counters::new(limits.failures_per_address, limits.remembered_clients)),
            first: limits.first_delay,
            longest: limits.longest_delay,
        }
    }

    /// How long an attempt for `account` from `address` must wait, if it is barred.
    pub(crate) fn wait(&self, account: &str, address: Option<IpAddr>) -> Option<Duration> {
        self.wait_at(account, address, Instant::now())
    }

    pub(crate) fn failed(&self, account: &str, address: Option<IpAddr>) {
        self.failed_at(account, address, Instant::now());
    }

    pub(crate) fn succeeded(&self, account: &str) {
        lock(&self.accounts).clear(&account_key(account));
    }

    fn wait_at(&self, account: &str, address: Option<IpAddr>, now: Instant) -> Option<Duration> {
        let by_account = lock(&self.accounts).wait(&account_key(account), now);
        let by_address = address.and_then(|a| lock(&self.addresses).wait(&address_key(a), now));
        by_account.max(by_address)
    }

    fn failed_at(&self, account: &str, address: Option<IpAddr>, now: Instant) {
        lock(&self.accounts).fail(&account_key(account), now, self.first, self.longest);
        if let Some(address) = address {
            lock(&self.addresses).fail(&address_key(address), now, self.first, self.longest);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn limiter(per_account: u32, per_address: u32, remembered: usize) -> LoginLimiter {
        LoginLimiter::new(&AuthLimits {
            failures_per_account: per_account,
            failures_per_address: per_address,
            remembered_clients: remembered,
            ..AuthLimits::default()
        })
    }

    const HOME: Option<IpAddr> = Some(IpAddr::V4(std::net::Ipv4Addr::new(192, 0, 2, 1)));

    #[test]
    fn delays_double_from_the_threshold_up_to_the_longest() {
        let limiter = limiter(3, 1000, 100);
        let t = Instant::now();
        let mut waits = Vec::new();
        let mut now = t;
        for _ in 0..16 {
            assert_eq!(limiter.wait_at("ann", HOME, now), None, "not barred once the delay has passed");
            limiter.failed_at("ann", HOME, now);
            let wait = limiter.wait_at("ann", HOME, now).unwrap_or_default();
            waits.push(wait.as_secs());
            now += wait;
        }
        assert_eq!(waits, [0, 0, 1, 2, 4, 8, 16, 32, 64, 128, 256, 512, 900, 900, 900, 900]);
        limiter.succeeded("ann");
        assert_eq!(limiter.wait_at("ann", None, now), None, "a success clears the account");
        limiter.failed_at("ann", None, now);
        assert_eq!(limiter.wait_at("ann", None, now), None, "and its count starts again");
    }

    #[test]
    fn an_address_is_limited_across_accounts_and_a_success_does_not_clear_it() {
        let limiter = limiter(100, 3, 100);
        let now = Instant::now();
        for name in ["a", "b", "c"] {
            limiter.failed_at(name, HOME, now);
        }
        assert_eq!(limiter.wait_at("d", HOME, now), Some(Duration::from_secs(1)));
        assert_eq!(limiter.wait_at("d", None, now), None);
        limiter.succeeded("d");
        assert_eq!(limiter.wait_at("d", HOME, now), Some(Duration::from_secs(1)));
        let v6 = |s: &str| Some(s.parse::<IpAddr>().unwrap());
        for _ in 0..3 {
            limiter.failed_at("x", v6("2001:db8:1:2::1"), now);
        }
        assert!(limiter.wait_at("y", v6("2001:db8:1:2:ffff::9"), now).is_some(), "the same /64");
        assert!(limiter.wait_at("y", v6("2001:db8:1:3::1"), now).is_none(), "another /64");
    }

    #[test]
    fn the_tables_stay_bounded_and_forget_the_quietest() {
        let limiter = limiter(1, 1000, 10);
        let t = Instant::now();
        for i in 0..1000u64 {
            limiter.failed_at(&format!("user{i}"), None, t + Duration::from_millis(i));
        }
        let accounts = lock(&limiter.accounts);
        assert_eq!(accounts.map.len(), 10);
        assert!(accounts.map.contains_key("user999") && !accounts.map.contains_key("user0"));
        drop(accounts);
        let later = t + FORGET_AFTER + Duration::from_secs(3600);
        limiter.failed_at("user999", None, later);
        let accounts = lock(&limiter.accounts);
        assert_eq!(accounts.map["user999"].failures, 1, "a count is forgotten after a quiet day");
    }
}
