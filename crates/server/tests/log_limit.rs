//! The rate limit of repeated warnings (every 503 of a full worker pool wrote a line: 13,795
//! in 3 minutes of load): the first is logged, then at most one per interval with the count
//! left out since. Decided with explicit instants, not by reading logs.

use std::time::{Duration, Instant};

use server::log_limit::{RateLimit, LOG_INTERVAL};

#[test]
fn the_first_warning_is_logged_then_one_per_interval_with_the_count_left_out() {
    let limit = RateLimit::new(Duration::from_secs(10));
    let start = Instant::now();
    let at = |ms: u64| start + Duration::from_millis(ms);
    assert_eq!(limit.check(at(0)), Some(0), "the first is logged");
    // A burst inside the interval: all left out.
    for ms in (1..10_000).step_by(7) {
        assert_eq!(limit.check(at(ms)), None, "at {ms} ms");
    }
    let burst = (1..10_000).step_by(7).count() as u64;
    // The first after the interval is logged with how many were left out.
    assert_eq!(limit.check(at(10_000)), Some(burst));
    assert_eq!(limit.check(at(10_001)), None);
    assert_eq!(limit.check(at(19_999)), None);
    assert_eq!(limit.check(at(20_000)), Some(2));
    // After a quiet spell the next one is logged at once, with nothing left out.
    assert_eq!(limit.check(at(95_000)), Some(0));
    assert_eq!(limit.check(at(95_001)), None);
}

#[test]
fn a_load_of_503s_writes_a_line_per_interval() {
    // 13,795 warnings over 3 minutes, as in the report: 18 lines, and every one counted.
    let limit = RateLimit::new(LOG_INTERVAL);
    let start = Instant::now();
    let (warnings, span) = (13_795u64, Duration::from_secs(180));
    let (mut lines, mut counted) = (0, 0);
    for i in 0..warnings {
        if let Some(left_out) = limit.check(start + span.mul_f64(i as f64 / warnings as f64)) {
            lines += 1;
            counted += 1 + left_out;
        }
    }
    assert_eq!(lines, 18);
    assert!(counted <= warnings && warnings - counted < warnings / 10, "{counted} of {warnings}");
}

#[test]
fn instants_out_of_order_do_not_log_twice() {
    let limit = RateLimit::new(Duration::from_secs(10));
    let now = Instant::now() + Duration::from_secs(60);
    assert_eq!(limit.check(now), Some(0));
    assert_eq!(limit.check(now - Duration::from_secs(30)), None);
}
