//! Pruning: the grid is split into blocks of [`super::BLOCK`]³ cells, and [`Field::classify`]
//! bounds the field over them (recursively, from the whole grid down). Samples of blocks that
//! are all inside or all outside are not evaluated: their sign is known. Cells are meshed from
//! the grid's signs whatever their source, so a wrong classification could cost accuracy but
//! never closedness; with a correct one the mesh equals the dense mesh exactly.
//!
//! A field whose tape a box simplifies (a model of `min` and `max`, see [`Field::specialise`])
//! is specialised to each mixed tile of [`TILE`]³ blocks, and each range of blocks inside is
//! classified on the field of the range it was split from, so tapes shrink level by level
//! (Fidget's scheme). The tiles' fields are kept for [`super::block_fields`].

use super::bits::set_bits;
use super::{Grid, Part, TILE};
use crate::field::{Field, Region};

/// A range of blocks `b0..b1` and what they hold.
type Leaf = ([usize; 3], [usize; 3], Region);

impl<'f> Grid<'f> {
    /// Classifies every block into the masks, and keeps the field specialised to each mixed
    /// tile.
    pub(super) fn classify_blocks<F: Field + ?Sized>(&mut self, field: &'f F) {
        let (mut leaves, mut tiles) = (Vec::new(), Vec::new());
        self.classify_tiles(field, [0; 3], self.tile_counts, &mut leaves, &mut tiles);
        let rows = self.blocks[1] * self.blocks[2] * self.block_words;
        let (mut mixed, mut inside) = (vec![0u64; rows], vec![0u64; rows]);
        for (b0, b1, r) in leaves {
            let mask = match r {
                Region::Mixed => &mut mixed,
                Region::Inside => &mut inside,
                Region::Outside => continue,
            };
            for z in b0[2]..b1[2] {
                for y in b0[1]..b1[1] {
                    let at = (z * self.blocks[1] + y) * self.block_words;
                    set_bits(&mut mask[at..at + self.block_words], b0[0], b1[0], true);
                }
            }
        }
        (self.mixed, self.inside) = (mixed, inside);
        if !tiles.is_empty() {
            self.tiles = (0..self.tile_counts.iter().product()).map(|_| None).collect();
            for (t, part) in tiles {
                self.tiles[t] = Some(part);
            }
        }
    }

    /// Classifies tiles `t0..t1` on the whole field, splitting mixed ranges in two along
    /// their longest axis; a mixed tile's field is specialised to it (into `tiles`, by
    /// index), and its blocks are classified on that.
    fn classify_tiles<F: Field + ?Sized>(
        &self,
        field: &'f F,
        t0: [usize; 3],
        t1: [usize; 3],
        leaves: &mut Vec<Leaf>,
        tiles: &mut Vec<(usize, Part<'f>)>,
    ) {
        let blocks = |t: [usize; 3]| std::array::from_fn(|a| (t[a] * TILE).min(self.blocks[a]));
        let (b0, b1) = (blocks(t0), blocks(t1));
        let (lo, hi) = self.box_of(b0, b1);
        let size: [usize; 3] = std::array::from_fn(|a| t1[a] - t0[a]);
        let (region, tile) = if size == [1, 1, 1] {
            field.classify_and_specialise(lo, hi, self.iso)
        } else {
            (field.classify(lo, hi, self.iso), None)
        };
        if region != Region::Mixed || b1 == b0.map(|b| b + 1) {
            leaves.push((b0, b1, region));
        } else if size == [1, 1, 1] {
            match &tile {
                Some(part) => self.split(&**part, b0, b1, leaves),
                None => self.split(field, b0, b1, leaves),
            }
            if let Some(part) = tile {
                tiles.push(((t0[2] * self.tile_counts[1] + t0[1]) * self.tile_counts[0] + t0[0], part));
            }
        } else {
            let ((a0, a1), (c0, c1)) = halves(t0, t1);
            let (mut other, mut other_tiles) = (Vec::new(), Vec::new());
            rayon::join(
                || self.classify_tiles(field, a0, a1, leaves, tiles),
                || self.classify_tiles(field, c0, c1, &mut other, &mut other_tiles),
            );
            leaves.append(&mut other);
            tiles.append(&mut other_tiles);
        }
    }

    /// Classifies the halves of the mixed blocks `b0..b1` (more than one) on `field`, which is
    /// exact over them.
    fn split<G: Field + ?Sized>(&self, field: &G, b0: [usize; 3], b1: [usize; 3], out: &mut Vec<Leaf>) {
        let ((a0, a1), (c0, c1)) = halves(b0, b1);
        if (0..3).map(|a| b1[a] - b0[a]).product::<usize>() > 16 {
            let mut other = Vec::new();
            rayon::join(|| self.descend(field, a0, a1, out), || self.descend(field, c0, c1, &mut other));
            out.append(&mut other);
        } else {
            self.descend(field, a0, a1, out);
            self.descend(field, c0, c1, out);
        }
    }

    /// Classifies blocks `b0..b1` on `field`, and a mixed range's halves on `field`
    /// specialised to it, so tapes shrink at each level.
    fn descend<G: Field + ?Sized>(&self, field: &G, b0: [usize; 3], b1: [usize; 3], out: &mut Vec<Leaf>) {
        let (lo, hi) = self.box_of(b0, b1);
        if b1 == b0.map(|b| b + 1) {
            out.push((b0, b1, field.classify(lo, hi, self.iso)));
            return;
        }
        let (region, part) = field.classify_and_specialise(lo, hi, self.iso);
        if region != Region::Mixed {
            out.push((b0, b1, region));
            return;
        }
        match part {
            Some(part) => self.split(&*part, b0, b1, out),
            None => self.split(field, b0, b1, out),
        }
    }
}

/// The halves of the range `r0..r1` (more than one along some axis), split across its
/// longest axis.
#[allow(clippy::type_complexity)]
fn halves(r0: [usize; 3], r1: [usize; 3]) -> (([usize; 3], [usize; 3]), ([usize; 3], [usize; 3])) {
    let axis = (0..3).max_by_key(|&a| r1[a] - r0[a]).unwrap_or(0);
    let mid = (r0[axis] + r1[axis]) / 2;
    let (mut m1, mut m0) = (r1, r0);
    m1[axis] = mid;
    m0[axis] = mid;
    ((r0, m1), (m0, r1))
}
