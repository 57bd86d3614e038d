//! Which field evaluates the points of each block. Where the field specialises to boxes, each
//! chunk of the pass specialises the fields of its current layers' mixed blocks from their
//! tiles' (making them as it goes keeps only two layers of them alive), and evaluates every
//! sample, refinement probe and gradient of a block on the block's field, in small batches.
//! Those fields are exact in their boxes, bit for bit, so the mesh is the dense one. A field
//! that does not specialise evaluates everything itself.

use std::ops::RangeInclusive;

use super::{Grid, Part, BLOCK, TILE};
use crate::field::Field;

/// Which field evaluates a group of points.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Key {
    /// Block `i`'s (by [`Grid::block_index`]), or its tile's if the chunk holds none of its own.
    Block(usize),
    /// The field being meshed.
    Model,
}

/// The fields of the mixed blocks of a chunk's current layers of blocks (at most two, by
/// layer, then [`Grid::block_index`] within the layer), each specialised from its tile's;
/// `None` where that did not simplify it further.
#[derive(Default)]
pub(crate) struct BlockFields<'g> {
    layers: Vec<(usize, Vec<Option<Part<'g>>>)>,
}

impl<'f> Grid<'f> {
    /// The field of tile `t`'s specialisation, if the field made one.
    fn tile(&self, b: [usize; 3]) -> Option<&Part<'f>> {
        let t = b.map(|b| b / TILE);
        self.tiles.get((t[2] * self.tile_counts[1] + t[1]) * self.tile_counts[0] + t[0])?.as_ref()
    }

    /// Which field evaluates points of block `b` with the fields in `blocks`.
    pub(crate) fn key(&self, b: [usize; 3]) -> Key {
        match self.tile(b) {
            Some(_) => Key::Block(self.block_index(b)),
            None => Key::Model,
        }
    }

    /// The field of `key`: the block's own where `blocks` holds it, else its tile's; `None`
    /// for the model's.
    pub(crate) fn part<'a>(&'a self, blocks: &'a BlockFields<'_>, key: Key) -> Option<&'a dyn Field> {
        let Key::Block(i) = key else { return None };
        let layer = self.blocks[0] * self.blocks[1];
        let own =
            blocks.layers.iter().find(|(bz, _)| *bz == i / layer).and_then(|(_, fields)| fields[i % layer].as_ref());
        match own {
            Some(part) => Some(&**part),
            None => {
                let b = [i % self.blocks[0], i / self.blocks[0] % self.blocks[1], i / layer];
                self.tile(b).map(|part| &**part as &dyn Field)
            }
        }
    }

    /// Which field evaluates points of the edge along `axis` from padded point `p`: a
    /// containing block's (one with a field of its own in `blocks`, if any).
    pub(crate) fn edge_key(&self, blocks: &BlockFields<'_>, p: [u32; 3], axis: usize) -> Key {
        let g = p.map(|v| v as usize - 1);
        let range = |a: usize| if a == axis { g[a] / BLOCK..=g[a] / BLOCK } else { self.blocks_at(a, g[a]) };
        let mut first = None;
        for bz in range(2) {
            for by in range(1) {
                for bx in range(0) {
                    let b = [bx, by, bz];
                    let i = self.block_index(b);
                    let layer = self.blocks[0] * self.blocks[1];
                    let own = blocks.layers.iter().any(|(l, fields)| *l == bz && fields[i % layer].is_some());
                    if own {
                        return Key::Block(i);
                    }
                    first.get_or_insert(b);
                }
            }
        }
        first.map_or(Key::Model, |b| self.key(b))
    }

    /// Keeps in `blocks` the fields of the mixed blocks of `layers` only, specialising each
    /// from its tile's where missing.
    pub(crate) fn prepare<'a>(&'a self, blocks: &mut BlockFields<'a>, layers: RangeInclusive<usize>) {
        if self.tiles.is_empty() {
            return;
        }
        blocks.layers.retain(|(bz, _)| layers.contains(bz));
        for bz in layers {
            if blocks.layers.iter().any(|(l, _)| *l == bz) {
                continue;
            }
            let mut fields = Vec::with_capacity(self.blocks[0] * self.blocks[1]);
            for by in 0..self.blocks[1] {
                for bx in 0..self.blocks[0] {
                    let b = [bx, by, bz];
                    let tile = self.tile(b).filter(|_| self.is_mixed(b));
                    fields.push(tile.and_then(|t| {
                        let (lo, hi) = self.box_of(b, b.map(|v| v + 1));
                        t.specialise(lo, hi)
                    }));
                }
            }
            blocks.layers.push((bz, fields));
        }
    }
}
