//! The slides layer: decks of views around a model (`render::slides`), each compiled once by
//! the evaluation layer and kept in the [`cache`] with its JPEG images, which are rendered on
//! request or [`ahead`] of it in the background. [`Slides`] is its state, cheap to clone.

pub(crate) mod ahead;
pub(crate) mod cache;

use std::sync::Arc;

use render::encode::{encode, Format};
use render::slides::Grid;
use render::{Cut, Frame};

use crate::eval::model::ModelRequest;
use crate::eval::{EvalError, Evaluation};
use crate::limits::ServerLimits;
use ahead::SlidesAhead;
use cache::{Deck, SlideCache};

#[derive(Clone)]
pub(crate) struct Slides {
    pub(crate) cache: Arc<SlideCache>,
    pub(crate) ahead: Arc<SlidesAhead>,
    eval: Arc<Evaluation>,
}

/// A slide as the client gets it.
fn jpeg(frame: Frame) -> Result<Vec<u8>, EvalError> {
    encode(&frame, Format::Jpeg).map_err(EvalError::internal)
}

impl Slides {
    pub(crate) fn new(limits: &ServerLimits, eval: Arc<Evaluation>) -> Slides {
        Slides {
            cache: Arc::new(SlideCache::new(limits.slide_cache_bytes)),
            ahead: Arc::new(SlidesAhead::new(limits.slides_ahead_time, limits.slides_ahead_bytes)),
            eval,
        }
    }

    /// The key of the deck of `model` with `cut` over `grid` at `size`, compiled into the
    /// cache unless it is there.
    pub(crate) async fn announce(
        &self,
        model: ModelRequest,
        cut: Option<Cut>,
        grid: Grid,
        size: [usize; 2],
    ) -> Result<String, EvalError> {
        let key = cache::key(model.source(), model.params(), model.object(), cut, grid, size);
        if self.cache.deck(&key).is_none() {
            let prepared = self.eval.prepare(model).await?;
            let [width, height] = size;
            self.cache.add_deck(&key, Deck { prepared, grid, width, height, cut });
        }
        Ok(key)
    }

    /// View (`i`, `j`) of `deck` (kept under `key`): kept, or rendered now and kept.
    pub(crate) async fn image(&self, key: &str, deck: Deck, i: usize, j: usize) -> Result<Arc<Vec<u8>>, EvalError> {
        if let Some(bytes) = self.cache.image(key, i, j) {
            return Ok(bytes);
        }
        let settings = deck.settings(i, j);
        let bytes = Arc::new(self.eval.draw(deck.prepared, settings, |frame, _| jpeg(frame)).await?);
        self.cache.put(key, i, j, bytes.clone());
        Ok(bytes)
    }
}
