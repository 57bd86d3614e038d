//! The slides the server has rendered, kept within a memory budget: the decks (a compiled
//! model with its grid and image size, by key) and their JPEG images, dropped least recently
//! used first (a deck with its images) once the bytes they hold pass the budget or the decks
//! [`MAX_DECKS`]. A deck is charged the estimated bytes of its compiled model, which may be
//! far more than its images: many decks of different heavy models must not hold gigabytes.
//! The deck just added or used is kept even past the budget, so the bound is the budget and
//! one model.

use std::collections::HashMap;
use std::hash::{Hash, Hasher};
use std::sync::{Arc, Mutex};

use render::slides::Grid;
use render::{Cut, Settings};

use crate::eval::model::Prepared;

/// Decks kept at most (each holds a compiled model).
const MAX_DECKS: usize = 64;

/// A matrix of views of one model.
#[derive(Clone)]
pub(crate) struct Deck {
    pub(crate) prepared: Arc<Prepared>,
    pub(crate) grid: Grid,
    pub(crate) width: usize,
    pub(crate) height: usize,
    pub(crate) cut: Option<Cut>,
}

impl Deck {
    /// The render settings of view (`i`, `j`).
    pub(crate) fn settings(&self, i: usize, j: usize) -> Settings {
        let mut settings = Settings::new(self.width, self.height, self.grid.camera(i, j));
        settings.cut = self.cut;
        settings
    }
}

/// What a deck is made from, hashed into its key.
pub(crate) fn key(
    source: &str,
    params: Option<&[f64]>,
    object: Option<&str>,
    cut: Option<Cut>,
    grid: Grid,
    size: [usize; 2],
) -> String {
    let mut h = std::collections::hash_map::DefaultHasher::new();
    source.hash(&mut h);
    params.map(|p| p.iter().map(|v| v.to_bits()).collect::<Vec<_>>()).hash(&mut h);
    object.map(str::to_lowercase).hash(&mut h);
    cut.map(|c| c.point.iter().chain(&c.normal).map(|v| v.to_bits()).collect::<Vec<_>>()).hash(&mut h);
    (grid, size).hash(&mut h);
    format!("{:016x}", h.finish())
}

pub(crate) struct SlideCache {
    budget: usize,
    inner: Mutex<Inner>,
}

/// A deck's key and the view's column and row.
type ImageKey = (String, usize, usize);

#[derive(Default)]
struct Inner {
    /// A clock of uses, for the least recently used.
    tick: u64,
    /// The bytes held: the images' and the decks' estimates.
    used: usize,
    /// Each deck with its estimated bytes and its last use.
    decks: HashMap<String, (Deck, usize, u64)>,
    images: HashMap<ImageKey, (Arc<Vec<u8>>, u64)>,
}

/// What the least recently used entry is.
enum Oldest {
    Deck(String),
    Image(ImageKey),
}

impl Inner {
    fn now(&mut self) -> u64 {
        self.tick += 1;
        self.tick
    }

    /// Drops a deck and its images.
    fn drop_deck(&mut self, key: &str) {
        if let Some((_, bytes, _)) = self.decks.remove(key) {
            self.used -= bytes;
        }
        let gone: Vec<_> = self.images.keys().filter(|(k, _, _)| k == key).cloned().collect();
        for image in gone {
            if let Some((bytes, _)) = self.images.remove(&image) {
                self.used -= bytes.len();
            }
        }
    }

    /// Drops the least recently used decks and images but deck `keep` while past a bound.
    fn shrink(&mut self, budget: usize, keep: &str) {
        while self.used > budget || self.decks.len() > MAX_DECKS {
            let deck = self.decks.iter().filter(|(k, _)| *k != keep).min_by_key(|(_, (_, _, used))| *used);
            let image = if self.decks.len() > MAX_DECKS {
                None
            } else {
                self.images.iter().filter(|((k, _, _), _)| k != keep).min_by_key(|(_, (_, used))| *used)
            };
            let oldest = match (deck, image) {
                (Some((_, (_, _, du))), Some((i, (_, iu)))) if iu < du => Oldest::Image(i.clone()),
                (Some((d, _)), _) => Oldest::Deck(d.clone()),
                (None, Some((i, _))) => Oldest::Image(i.clone()),
                // Only deck `keep` and its images are left: drop its oldest image, or stop.
                (None, None) => match self.images.iter().min_by_key(|(_, (_, used))| *used) {
                    Some((i, _)) if self.used > budget => Oldest::Image(i.clone()),
                    _ => return,
                },
            };
            match oldest {
                Oldest::Deck(key) => self.drop_deck(&key),
                Oldest::Image(image) => {
                    if let Some((bytes, _)) = self.images.remove(&image) {
                        self.used -= bytes.len();
                    }
                }
            }
        }
    }
}

impl SlideCache {
    /// A cache keeping decks and images up to `budget` bytes in all.
    pub(crate) fn new(budget: usize) -> SlideCache {
        SlideCache { budget, inner: Mutex::new(Inner::default()) }
    }

    fn lock(&self) -> std::sync::MutexGuard<'_, Inner> {
        // A poisoned lock still guards consistent maps: every update is a single insert or remove.
        self.inner.lock().unwrap_or_else(|e| e.into_inner())
    }

    pub(crate) fn deck(&self, key: &str) -> Option<Deck> {
        let mut inner = self.lock();
        let now = inner.now();
        let (deck, _, used) = inner.decks.get_mut(key)?;
        *used = now;
        Some(deck.clone())
    }

    /// Adds a deck, charged its model's estimated bytes, dropping the least recently used
    /// decks and images past the budget or [`MAX_DECKS`].
    pub(crate) fn add_deck(&self, key: &str, deck: Deck) {
        let bytes = deck.prepared.estimated_bytes() + std::mem::size_of::<Deck>() + key.len();
        let mut inner = self.lock();
        let now = inner.now();
        inner.used += bytes;
        if let Some((_, old, _)) = inner.decks.insert(key.to_string(), (deck, bytes, now)) {
            inner.used -= old;
        }
        inner.shrink(self.budget, key);
    }

    pub(crate) fn image(&self, key: &str, i: usize, j: usize) -> Option<Arc<Vec<u8>>> {
        let mut inner = self.lock();
        let now = inner.now();
        let (bytes, used) = inner.images.get_mut(&(key.to_string(), i, j))?;
        *used = now;
        Some(bytes.clone())
    }

    /// Whether view (`i`, `j`) of deck `key` is kept, without counting as a use.
    pub(crate) fn has(&self, key: &str, i: usize, j: usize) -> bool {
        self.lock().images.contains_key(&(key.to_string(), i, j))
    }

    /// How many views of deck `key` are kept.
    pub(crate) fn kept(&self, key: &str) -> usize {
        self.lock().images.keys().filter(|(k, _, _)| k == key).count()
    }

    /// Keeps an image, dropping the least recently used ones past the budget (an image larger
    /// than the whole budget is not kept).
    pub(crate) fn put(&self, key: &str, i: usize, j: usize, bytes: Arc<Vec<u8>>) {
        if bytes.len() > self.budget {
            return;
        }
        let mut inner = self.lock();
        let now = inner.now();
        inner.used += bytes.len();
        if let Some((old, _)) = inner.images.insert((key.to_string(), i, j), (bytes, now)) {
            inner.used -= old.len();
        }
        inner.shrink(self.budget, key);
    }

    /// The bytes held and how many images there are.
    #[cfg(test)]
    fn usage(&self) -> (usize, usize) {
        let inner = self.lock();
        (inner.used, inner.images.len())
    }

    /// The bytes held and the decks kept.
    pub(crate) fn held(&self) -> (usize, usize) {
        let inner = self.lock();
        (inner.used, inner.decks.len())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn image(n: usize) -> Arc<Vec<u8>> {
        Arc::new(vec![0; n])
    }

    #[test]
    fn the_least_recently_used_images_go_first() {
        let cache = SlideCache::new(100);
        cache.put("k", 0, 0, image(40));
        cache.put("k", 1, 0, image(40));
        assert!(cache.image("k", 0, 0).is_some()); // (0, 0) is now the more recent
        cache.put("k", 2, 0, image(40));
        assert_eq!(cache.usage(), (80, 2));
        assert!(
            cache.image("k", 1, 0).is_none() && cache.image("k", 0, 0).is_some() && cache.image("k", 2, 0).is_some()
        );
        // Replacing an image counts its bytes once; one past the budget is not kept.
        cache.put("k", 2, 0, image(50));
        assert_eq!(cache.usage(), (90, 2));
        cache.put("k", 3, 0, image(101));
        assert_eq!(cache.usage(), (90, 2));
    }

    #[test]
    fn keys_differ_by_everything_they_hash() {
        let grid = Grid::new(30, 30).unwrap();
        let base = key("m", Some(&[1.0]), None, None, grid, [64, 64]);
        assert_eq!(base, key("m", Some(&[1.0]), None, None, grid, [64, 64]));
        assert_ne!(base, key("m2", Some(&[1.0]), None, None, grid, [64, 64]));
        assert_ne!(base, key("m", Some(&[2.0]), None, None, grid, [64, 64]));
        assert_ne!(base, key("m", Some(&[1.0]), None, None, Grid::new(30, 22).unwrap(), [64, 64]));
        assert_ne!(base, key("m", Some(&[1.0]), None, None, grid, [64, 32]));
    }
}
