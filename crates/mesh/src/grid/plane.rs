//! Samples: a [`Plane`] of the grid's points, evaluated where its blocks are mixed and known by
//! sign elsewhere, and the [`Points`] batches every evaluation goes through. A field that does
//! not specialise is sampled plane by plane in one batch per plane, as a dense pass would be.

use std::ops::Range;

use super::bits::{for_each_run, set_bits};
use super::block_fields::BlockFields;
use super::{Grid, BLOCK};
use crate::field::Field;

/// One plane of samples. `values` holds the evaluated points (`known`); the others are known
/// by sign only: inside reads as +inf, outside as NaN, so every reader sees the same value.
#[derive(Clone)]
pub(crate) struct Plane {
    values: Vec<f32>,
    pub(crate) inside: Vec<u64>,
    known: Vec<u64>,
}

impl Plane {
    pub(crate) fn bit(bits: &[u64], words: usize, x: usize, y: usize) -> bool {
        bits[y * words + x / 64] >> (x % 64) & 1 == 1
    }

    pub(crate) fn value(&self, grid: &Grid, x: usize, y: usize) -> f32 {
        if Plane::bit(&self.known, grid.words, x, y) {
            self.values[y * grid.points[0] + x]
        } else if Plane::bit(&self.inside, grid.words, x, y) {
            f32::INFINITY
        } else {
            f32::NAN
        }
    }

    pub(crate) fn row(&self, words: usize, y: usize) -> &[u64] {
        &self.inside[y * words..(y + 1) * words]
    }
}

/// Points gathered for one batch evaluation.
#[derive(Default)]
pub(crate) struct Points {
    pub(crate) xs: Vec<f32>,
    pub(crate) ys: Vec<f32>,
    pub(crate) zs: Vec<f32>,
    pub(crate) values: Vec<f32>,
}

impl Points {
    pub(crate) fn clear(&mut self) {
        self.xs.clear();
        self.ys.clear();
        self.zs.clear();
    }

    pub(crate) fn push(&mut self, p: [f32; 3]) {
        self.xs.push(p[0]);
        self.ys.push(p[1]);
        self.zs.push(p[2]);
    }

    pub(crate) fn point(&self, i: usize) -> [f32; 3] {
        [self.xs[i], self.ys[i], self.zs[i]]
    }

    pub(crate) fn eval<F: Field + ?Sized>(&mut self, field: &F) {
        self.values.resize(self.xs.len(), 0.0);
        field.eval_batch(&self.xs, &self.ys, &self.zs, &mut self.values);
    }

    /// Evaluates points `r` into `values[r]` (which must be long enough).
    pub(crate) fn eval_range<F: Field + ?Sized>(&mut self, field: &F, r: Range<usize>) {
        field.eval_batch(&self.xs[r.clone()], &self.ys[r.clone()], &self.zs[r.clone()], &mut self.values[r]);
    }
}

/// Buffers a chunk reuses from plane to plane.
#[derive(Default)]
pub(crate) struct PlaneScratch {
    pts: Points,
    /// Evaluated runs of a plane: (row, first x, end x).
    runs: Vec<(usize, usize, usize)>,
    /// A plane's points evaluated in blocks: which have been, one block's points, and where
    /// each of those and of `pts` goes in the plane.
    claimed: Vec<bool>,
    block_pts: Points,
    block_slots: Vec<usize>,
    slots: Vec<usize>,
}

impl Grid<'_> {
    /// An empty plane: all outside, nothing evaluated.
    pub(crate) fn plane(&self) -> Plane {
        let bits = self.words * self.points[1];
        Plane { values: Vec::new(), inside: vec![0; bits], known: vec![0; bits] }
    }

    /// Samples plane `z` (not padding): evaluates the points of mixed blocks and marks the
    /// others by their block's sign.
    pub(crate) fn sample_plane<F: Field + ?Sized>(
        &self,
        field: &F,
        z: usize,
        plane: &mut Plane,
        blocks: &BlockFields,
        s: &mut PlaneScratch,
    ) {
        let nx = self.cells[0];
        let bw = self.block_words;
        plane.values.resize(self.points[0] * self.points[1], 0.0);
        plane.inside.fill(0);
        plane.known.fill(0);
        s.pts.clear();
        s.runs.clear();
        let by_block = !self.tiles.is_empty();
        // Grid points of block runs b0..b1 in a row: b0 * BLOCK ..= b1 * BLOCK (or the last).
        let points = |b0: usize, b1: usize| (b0 * BLOCK, (b1 * BLOCK).min(nx) + 1);
        let [mut mixed, mut inside] = [vec![0u64; bw], vec![0u64; bw]];
        for iy in 0..=self.cells[1] {
            mixed.fill(0);
            inside.fill(0);
            for bz in self.blocks_at(2, z - 1) {
                for by in self.blocks_at(1, iy) {
                    let at = (bz * self.blocks[1] + by) * bw;
                    for w in 0..bw {
                        mixed[w] |= self.mixed[at + w];
                        inside[w] |= self.inside[at + w];
                    }
                }
            }
            let y = iy + 1;
            for_each_run(&mixed, |b0, b1| {
                let (x0, x1) = points(b0, b1);
                // Padded points x0 + 1 .. x1 + 1, one run each.
                if !by_block {
                    s.pts.xs.extend_from_slice(&self.coords[0][x0 + 1..x1 + 1]);
                    s.pts.ys.resize(s.pts.xs.len(), self.coords[1][y]);
                    s.pts.zs.resize(s.pts.xs.len(), self.coords[2][z]);
                }
                s.runs.push((y, x0 + 1, x1 + 1));
            });
            let row = &mut plane.inside[y * self.words..(y + 1) * self.words];
            for w in 0..bw {
                inside[w] &= !mixed[w];
            }
            for_each_run(&inside, |b0, b1| {
                let (x0, x1) = points(b0, b1);
                set_bits(row, x0 + 1, x1 + 1, true);
            });
        }
        if by_block {
            self.eval_by_block(field, z, plane, blocks, s);
        } else {
            // One batch of the whole tape: the field does not specialise.
            s.pts.eval(field);
            let mut values = s.pts.values.iter();
            for &(y, x0, x1) in &s.runs {
                for (x, &v) in (x0..x1).zip(&mut values) {
                    plane.values[y * self.points[0] + x] = v;
                }
            }
        }
        for &(y, x0, x1) in &s.runs {
            let row = y * self.words..(y + 1) * self.words;
            set_bits(&mut plane.known[row.clone()], x0, x1, true);
            // An evaluated point's sign is its value's, whatever a neighbouring block says.
            set_bits(&mut plane.inside[row.clone()], x0, x1, false);
            for x in x0..x1 {
                if plane.values[y * self.points[0] + x] >= self.iso {
                    plane.inside[row.start + x / 64] |= 1 << (x % 64);
                }
            }
        }
    }

    /// Evaluates the points of plane `z` in its layers' mixed blocks (exactly the points of
    /// the plane's mixed runs) into `plane.values`: each block's on the block's field, once
    /// (a point on blocks' faces for the first of them), and those of blocks whose field is
    /// the model's in one batch.
    fn eval_by_block<F: Field + ?Sized>(
        &self,
        field: &F,
        z: usize,
        plane: &mut Plane,
        blocks: &BlockFields,
        s: &mut PlaneScratch,
    ) {
        let width = self.points[0];
        s.claimed.clear();
        s.claimed.resize(width * self.points[1], false);
        s.pts.clear();
        s.slots.clear();
        for bz in self.blocks_at(2, z - 1) {
            for by in 0..self.blocks[1] {
                let at = (bz * self.blocks[1] + by) * self.block_words;
                for_each_run(&self.mixed[at..at + self.block_words], |b0, b1| {
                    for bx in b0..b1 {
                        let part = self.part(blocks, self.key([bx, by, bz]));
                        let (pts, slots) = match part {
                            Some(_) => (&mut s.block_pts, &mut s.block_slots),
                            None => (&mut s.pts, &mut s.slots),
                        };
                        if part.is_some() {
                            pts.clear();
                            slots.clear();
                        }
                        for y in self.block_points(1, by) {
                            for x in self.block_points(0, bx) {
                                let at = (y + 1) * width + x + 1;
                                if !s.claimed[at] {
                                    s.claimed[at] = true;
                                    pts.push(self.point(x + 1, y + 1, z));
                                    slots.push(at);
                                }
                            }
                        }
                        if let Some(part) = part {
                            s.block_pts.eval(part);
                            for (&at, &v) in s.block_slots.iter().zip(&s.block_pts.values) {
                                plane.values[at] = v;
                            }
                        }
                    }
                });
            }
        }
        s.pts.eval(field);
        for (&at, &v) in s.slots.iter().zip(&s.pts.values) {
            plane.values[at] = v;
        }
    }
}
