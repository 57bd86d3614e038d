//! Slides rendered ahead: when a client is put in server-images mode, the deck of slides it
//! will turn through is rendered in the background, so turning it does not wait for the server.
//! One job per deck (its key covers the model's source, parameters, object, cut, grid and
//! size), one job rendering at a time and a few waiting; every slide is a background job on the
//! pool, which yields to each request's job (a live frame, a slide asked for). A job starts
//! from the view the client looks from and works outward, and stops at its own time and byte
//! limits (`ServerLimits::slides_ahead_*`) or once no client wants it any more (every [`Claim`] on
//! it dropped: the sessions closed, left the mode or moved to other slides); its images go to
//! the slide cache like any other.

use std::collections::HashMap;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use frep::Cancel;
use render::slides::Grid;
use tokio::sync::Semaphore;

use crate::slides::{jpeg, Slides};

/// Decks that may wait for the one being rendered; past them a deck is rendered on request only.
const WAITING: usize = 4;

pub(crate) struct SlidesAhead {
    /// The decks queued or being rendered, by key.
    jobs: Mutex<HashMap<String, Job>>,
    /// Numbers the jobs, so a job ending removes only itself.
    next: AtomicU64,
    /// One deck is rendered at a time.
    turn: Arc<Semaphore>,
    /// How long one deck may be rendered ahead and the bytes of JPEG it may make.
    time: Duration,
    bytes: usize,
}

struct Job {
    id: u64,
    /// The claims on it; at none it is stopped.
    wanted: usize,
    stop: Cancel,
}

/// A client's wish for a deck rendered ahead; dropping it withdraws the wish.
pub(crate) struct Claim {
    ahead: Arc<SlidesAhead>,
    key: String,
}

impl Drop for Claim {
    fn drop(&mut self) {
        let mut jobs = self.ahead.jobs();
        let Some(job) = jobs.get_mut(&self.key) else { return };
        job.wanted -= 1;
        if job.wanted == 0 {
            job.stop.cancel();
            jobs.remove(&self.key);
        }
    }
}

impl SlidesAhead {
    /// Rendering ahead for at most `time` and `bytes` of JPEG per deck.
    pub(crate) fn new(time: Duration, bytes: usize) -> SlidesAhead {
        SlidesAhead { jobs: Mutex::default(), next: AtomicU64::new(0), turn: Arc::new(Semaphore::new(1)), time, bytes }
    }

    fn jobs(&self) -> std::sync::MutexGuard<'_, HashMap<String, Job>> {
        // A poisoned lock still guards a consistent map: every update is made under it at once.
        self.jobs.lock().unwrap_or_else(|e| e.into_inner())
    }

    /// Whether deck `key` is queued or being rendered ahead.
    pub(crate) fn rendering(&self, key: &str) -> bool {
        self.jobs().contains_key(key)
    }
}

/// Renders the views of deck `key` (announced, so in the slide cache) that are not kept,
/// from view `first` outward, for as long as the claim returned (or another on the same
/// deck) lives: joins the deck's job if it has one, starts one unless every view is kept
/// or too many wait.
pub(crate) fn claim(slides: &Slides, key: &str, first: (usize, usize)) -> Claim {
    let claim = Claim { ahead: slides.ahead.clone(), key: key.to_string() };
    let complete = slides.cache.deck(key).is_none_or(|deck| slides.cache.kept(key) >= deck.grid.len());
    let mut jobs = slides.ahead.jobs();
    if let Some(job) = jobs.get_mut(key) {
        job.wanted += 1;
        return claim;
    }
    if complete || jobs.len() > WAITING {
        return claim;
    }
    let (id, stop) = (slides.ahead.next.fetch_add(1, Ordering::Relaxed), Cancel::new());
    jobs.insert(key.to_string(), Job { id, wanted: 1, stop: stop.clone() });
    let (slides, key) = (slides.clone(), key.to_string());
    tokio::spawn(async move {
        render(&slides, &key, first, &stop).await;
        let mut jobs = slides.ahead.jobs();
        if jobs.get(&key).is_some_and(|job| job.id == id) {
            jobs.remove(&key);
        }
    });
    claim
}

async fn render(slides: &Slides, key: &str, first: (usize, usize), stop: &Cancel) {
    let ahead = &slides.ahead;
    let Ok(_turn) = ahead.turn.clone().acquire_owned().await else { return };
    let Some(grid) = slides.cache.deck(key).map(|deck| deck.grid) else { return };
    let started = Instant::now();
    let mut bytes = 0;
    for (i, j) in outward(grid, first) {
        loop {
            if stop.is_cancelled() {
                return;
            }
            if started.elapsed() > ahead.time || bytes > ahead.bytes {
                tracing::info!("slides {key}: rendering ahead stopped at its limit");
                return;
            }
            // A deck the cache let go of is not rendered for nobody.
            let Some(deck) = slides.cache.deck(key) else { return };
            if slides.cache.has(key, i, j) {
                break;
            }
            match slides.eval.draw_in_background(deck.prepared.clone(), deck.settings(i, j), jpeg).await {
                Some(Ok(image)) => {
                    bytes += image.len();
                    slides.cache.put(key, i, j, Arc::new(image));
                    break;
                }
                Some(Err(e)) => {
                    tracing::warn!("slides {key}: rendering ahead stopped: {e}");
                    return;
                }
                None => {} // a request came first: this view again, once the pool is quiet
            }
        }
    }
}

/// The view of `grid` nearest to azimuth and elevation in degrees, as the slider picks it.
pub(crate) fn nearest(grid: Grid, azimuth: f64, elevation: f64) -> (usize, usize) {
    let step = 360.0 / grid.lon as f64;
    let i = (azimuth.rem_euclid(360.0) / step).round() as usize % grid.lon;
    let j = if grid.lat == 1 {
        0
    } else {
        (((elevation.clamp(-90.0, 90.0) + 90.0) / 180.0) * (grid.lat - 1) as f64).round() as usize
    };
    (i, j)
}

/// Every view of `grid` once, nearest to `first` first (steps around the circle of longitude,
/// which closes, plus steps in latitude).
fn outward(grid: Grid, (i0, j0): (usize, usize)) -> Vec<(usize, usize)> {
    let mut views: Vec<(usize, usize)> = grid.cells().collect();
    views.sort_by_key(|&(i, j)| {
        let di = i.abs_diff(i0);
        (di.min(grid.lon - di) + j.abs_diff(j0), j.abs_diff(j0))
    });
    views
}

#[cfg(test)]
mod tests {
    use std::collections::HashSet;

    use super::*;

    #[test]
    fn views_go_outward_from_the_first_and_cover_the_grid() {
        let grid = Grid::new(8, 5).unwrap();
        let views = outward(grid, (7, 2));
        assert_eq!(views.len(), 40);
        assert_eq!(views.iter().collect::<HashSet<_>>().len(), 40);
        assert_eq!(views[0], (7, 2));
        // Then the four neighbours, across the seam of longitude too, along the circle first.
        let mut next: Vec<_> = views[1..5].to_vec();
        next.sort();
        assert_eq!(next, [(0, 2), (6, 2), (7, 1), (7, 3)]);
        assert_eq!(views[1..3].iter().filter(|v| v.1 == 2).count(), 2);
        assert!(views.last().is_some_and(|&(i, j)| i == 3 && (j == 0 || j == 4)), "{views:?}");
    }

    #[test]
    fn the_nearest_view_is_the_sliders() {
        let grid = Grid::new(30, 30).unwrap();
        assert_eq!(nearest(grid, 0.0, 0.0), (0, 15)); // 29 rows apart: 14.5 rounds up
        assert_eq!(nearest(grid, -12.0, 90.0), (29, 29));
        assert_eq!(nearest(grid, 359.0, -90.0), (0, 0));
        assert_eq!(nearest(Grid::new(4, 1).unwrap(), 95.0, 40.0), (1, 0));
    }
}
