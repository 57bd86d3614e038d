//! The sampled grid both meshers work on, and the pass over it that finds the surface's Hermite
//! data (a vertex and a normal on each crossing edge) and its loops in each crossing cell.
//! Marching cubes ([`crate::mc`]) triangulates the loops, dual contouring ([`crate::dc`]) puts a
//! vertex in each; this module knows neither.
//!
//! **Grid.** The cells are cubes whose side is the box's longest side over the resolution; the
//! other axes get as many cells as cover the box, so the grid may reach past the box's upper
//! faces by less than a cell. Around the grid lies one layer of padding samples that count as
//! outside and are never evaluated, so a solid that reaches the grid's faces is closed there by
//! caps lying a vertex margin (see [`vertices`]) outside the grid. NaN counts as outside.
//!
//! The parts: [`classify`] prunes the grid by blocks, [`block_fields`] chooses the field that
//! evaluates each block's points, [`plane`] samples a plane of points, [`vertices`] places the
//! vertices on crossing edges, [`cells`] finds each crossing cell's loops from the [`cube`]'s
//! tables, [`pass`] runs them slab by slab in parallel chunks, and [`join`] numbers the chunks'
//! vertices as one list. [`bits`] holds the bit-row helpers the masks share.

pub(crate) mod bits;
pub(crate) mod block_fields;
pub(crate) mod cells;
pub(crate) mod classify;
pub(crate) mod cube;
pub(crate) mod join;
pub(crate) mod pass;
pub(crate) mod plane;
pub(crate) mod vertices;

use crate::field::Field;
use crate::Error;

/// The most cells along the box's longest side.
pub const MAX_RESOLUTION: usize = 1024;
/// The side of a pruning block, in cells.
pub const BLOCK: usize = 8;
/// The side of a tile, in blocks: the field is specialised to each mixed tile once, and the
/// chunks specialise each mixed block's field from its tile's.
const TILE: usize = 4;
/// The largest margin, in edges, that vertices may have to keep from their edge's corners for
/// f32 coordinates to tell them apart.
pub const MAX_EDGE_MARGIN: f64 = 1.0 / 64.0;

/// A field specialised to a box, borrowing the field it was specialised from.
type Part<'f> = Box<dyn Field + Send + 'f>;

/// The sample grid, in padded indices: point `p` on an axis is grid point `p - 1`, and points
/// `0` and `points - 1` are the padding.
pub(crate) struct Grid<'f> {
    cells: [usize; 3],
    points: [usize; 3],
    pub(crate) cell: f64,
    /// The least distance of a vertex from its edge's corners, in edges.
    pub(crate) margin: f64,
    pub(crate) coords: [Vec<f32>; 3],
    pub(crate) iso: f32,
    blocks: [usize; 3],
    /// Per row of blocks (by z, then y), bit masks over x of the mixed and the inside blocks.
    mixed: Vec<u64>,
    inside: Vec<u64>,
    block_words: usize,
    /// u64 words in a bit row of a plane.
    words: usize,
    /// Tiles along each axis, and the field specialised to each mixed tile (by z, y, x),
    /// where the field specialises; empty where it specialised none.
    tile_counts: [usize; 3],
    tiles: Vec<Option<Part<'f>>>,
}

impl<'f> Grid<'f> {
    /// Checks the box, resolution and iso-value, and classifies the blocks.
    pub(crate) fn new<F: Field + ?Sized>(
        field: &'f F,
        lo: [f64; 3],
        hi: [f64; 3],
        res: usize,
        iso: f32,
    ) -> Result<Grid<'f>, Error> {
        if res == 0 || res > MAX_RESOLUTION {
            return Err(Error::Resolution(res));
        }
        let len: [f64; 3] = std::array::from_fn(|a| hi[a] - lo[a]);
        let finite = lo.iter().chain(&hi).chain(&len).all(|v| v.is_finite());
        if !finite || !iso.is_finite() || len.iter().any(|&l| l <= 0.0) {
            return Err(Error::BadBox);
        }
        let longest = len.iter().cloned().fold(0.0, f64::max);
        let cell = longest / res as f64;
        // The tolerance keeps rounding in the ratio from adding a cell.
        let cells: [usize; 3] =
            std::array::from_fn(|a| ((len[a] / longest * res as f64) * (1.0 - 1e-12)).ceil().max(1.0) as usize);
        let points = cells.map(|n| n + 3);
        let coords: [Vec<f32>; 3] =
            std::array::from_fn(|a| (0..points[a]).map(|p| (lo[a] + (p as f64 - 1.0) * cell) as f32).collect());
        let magnitude = coords.iter().flat_map(|c| [c[0], c[c.len() - 1]]).map(f32::abs).fold(0.0, f32::max);
        if !magnitude.is_finite() {
            return Err(Error::BadBox);
        }
        // Vertices this far along an edge from a corner differ from it by four f32 steps.
        let ulp = f32::from_bits(magnitude.to_bits() + 1) - magnitude;
        let margin = 4.0 * ulp as f64 / cell;
        if margin > MAX_EDGE_MARGIN {
            return Err(Error::Precision { cell, magnitude: magnitude as f64 });
        }
        let blocks = cells.map(|n| n.div_ceil(BLOCK));
        let mut grid = Grid {
            cells,
            points,
            cell,
            margin,
            coords,
            iso,
            blocks,
            mixed: Vec::new(),
            inside: Vec::new(),
            block_words: blocks[0].div_ceil(64),
            words: points[0].div_ceil(64),
            tile_counts: blocks.map(|n| n.div_ceil(TILE)),
            tiles: Vec::new(),
        };
        grid.classify_blocks(field);
        Ok(grid)
    }

    /// The z slabs of cells, padding included: the pass's units of work.
    pub(crate) fn slabs(&self) -> usize {
        self.points[2] - 1
    }

    /// The closed box of blocks `b0..b1`.
    fn box_of(&self, b0: [usize; 3], b1: [usize; 3]) -> ([f32; 3], [f32; 3]) {
        let lo = std::array::from_fn(|a| self.coords[a][b0[a] * BLOCK + 1]);
        let hi = std::array::from_fn(|a| self.coords[a][(b1[a] * BLOCK).min(self.cells[a]) + 1]);
        (lo, hi)
    }

    /// The blocks along one axis that contain grid point `i`: one, or two on a block boundary.
    fn blocks_at(&self, axis: usize, i: usize) -> std::ops::RangeInclusive<usize> {
        let last = self.blocks[axis] - 1;
        let hi = (i / BLOCK).min(last);
        let lo = if i.is_multiple_of(BLOCK) && i > 0 { i / BLOCK - 1 } else { hi };
        lo..=hi
    }

    /// The grid points block `b` spans along `axis`.
    fn block_points(&self, axis: usize, b: usize) -> std::ops::RangeInclusive<usize> {
        b * BLOCK..=(b * BLOCK + BLOCK).min(self.cells[axis])
    }

    /// Whether block `b` is mixed.
    fn is_mixed(&self, b: [usize; 3]) -> bool {
        let at = (b[2] * self.blocks[1] + b[1]) * self.block_words;
        self.mixed[at + b[0] / 64] >> (b[0] % 64) & 1 == 1
    }

    /// The index of block `b`.
    fn block_index(&self, b: [usize; 3]) -> usize {
        (b[2] * self.blocks[1] + b[1]) * self.blocks[0] + b[0]
    }

    fn point(&self, x: usize, y: usize, z: usize) -> [f32; 3] {
        [self.coords[0][x], self.coords[1][y], self.coords[2][z]]
    }

    fn is_padding(&self, axis: usize, p: usize) -> bool {
        p == 0 || p == self.points[axis] - 1
    }
}
