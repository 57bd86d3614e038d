//! Marching cubes over a [`Field`]: a closed, consistently oriented manifold mesh of the solid
//! `f >= iso` inside a box.
//!
//! **Grid.** The cells are cubes whose side is the box's longest side over the resolution; the
//! other axes get as many cells as cover the box, so the grid may reach past the box's upper
//! faces by less than a cell. Around the grid lies one layer of padding samples that count as
//! outside and are never evaluated, so a solid that reaches the grid's faces is closed there by
//! caps lying a vertex margin (below) outside the grid. NaN counts as outside.
//!
//! **Why this scheme.** Each cell's surface is built from its faces rather than looked up in
//! Lorensen's tables, which can disagree with the neighbouring cell on an ambiguous face and
//! leave a crack. On each face the surface crosses, it runs in segments between the face's
//! crossing edges; an ambiguous face (inside corners diagonal) is decided by the asymptotic
//! decider, which reads the face's four samples only, so the two cells sharing the face always
//! decide alike. The segments of a cell's faces chain into disjoint directed loops
//! (the `mc_tables` module), and each loop becomes a polygon. Every segment is shared by exactly
//! the two cells of its face, run in opposite directions; every vertex (one per crossing grid
//! edge, shared by the four cells around the edge) lies on exactly one loop in each of those
//! cells; loops are triangulated with chords that no other cell can use. So the mesh is a
//! closed oriented 2-manifold for any samples, by construction. Marching tetrahedra would be
//! as sound but makes about twice the triangles and puts vertices on cell diagonals. The 12
//! loop variants that cannot be triangulated under the chord rule get a centre vertex.
//!
//! **Vertices.** Each crossing edge's vertex starts from a regula-falsi (Illinois) search of
//! [`REFINE_STEPS`] field evaluations along the edge, batched per slab and field, and is kept a margin
//! away from the edge's corners, so vertices never coincide (a sample exactly at `iso` counts
//! as inside): four f32 steps at the box's largest coordinate, about 1e-4 of a cell for a box
//! near the origin, and an error where that would exceed [`MAX_EDGE_MARGIN`]. Normals are `-grad f`, normalised (the edge direction where the
//! gradient is zero or not finite). Colours, where the field has them, are evaluated a
//! sixteenth of a cell inside the surface along `+grad f`, or at the inside end of the edge's
//! last bracket where that point is not inside.
//!
//! **Pruning.** The grid is split into blocks of [`BLOCK`]³ cells, and [`Field::classify`]
//! bounds the field over them (recursively, from the whole grid down). Samples of blocks that
//! are all inside or all outside are not evaluated: their sign is known. Cells are meshed from
//! the grid's signs whatever their source, so a wrong classification could cost accuracy but
//! never closedness; with a correct one the mesh equals the dense mesh exactly.
//!
//! **Specialised fields.** A field whose tape a box simplifies (a model of `min` and `max`,
//! see [`Field::specialise`]) is specialised to each mixed tile of 4³ blocks, and
//! each range of blocks inside is classified on the field of the range it was split from,
//! so tapes shrink level by level (Fidget's scheme). Each chunk specialises the fields of its
//! current layers' mixed blocks from their tiles' (making them as it goes keeps only two
//! layers of them alive), and evaluates every sample, refinement probe and gradient of a
//! block on the block's field, in small batches. Those fields are exact in their boxes, bit
//! for bit, so the mesh is again the dense one. A field that does not specialise is sampled
//! plane by plane in one batch per plane, as the dense pass is.
//!
//! **Parallelism.** Z slabs are split into chunks run in parallel, starting on layers of
//! blocks so that no two make the same layer's block fields; the planes where chunks meet
//! are evaluated once, before, and shared, and vertices are numbered in slab order, so the mesh
//! is the same for any number of threads. Cancellation is checked between slabs, and a
//! [`Progress`] in the options counts the slabs done.
//!
//! **Dual contouring.** With [`Method::Dc`] the same pass records each cell's loops instead of
//! triangulating them, and [`crate::dc`] builds the dual mesh from them and the edge vertices.

use std::fmt;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::Arc;

use rayon::prelude::*;

use crate::dc;
use crate::field::{Field, Region};
use crate::mc_tables::{tables, triangulate, EDGE_CORNERS, FACE_CORNERS};
use crate::Mesh;

/// The most cells along the box's longest side.
pub const MAX_RESOLUTION: usize = 1024;
/// The most triangles a mesh may have (about 50 bytes each while meshing); beyond, meshing
/// stops with [`McError::TooManyTriangles`].
pub const MAX_TRIANGLES: usize = 1 << 27;
/// The side of a pruning block, in cells.
pub const BLOCK: usize = 8;
/// The side of a tile, in blocks: the field is specialised to each mixed tile once, and the
/// chunks specialise each mixed block's field from its tile's.
const TILE: usize = 4;
/// Field evaluations spent placing each vertex along its edge.
pub const REFINE_STEPS: usize = 5;
/// The largest margin, in edges, that vertices may have to keep from their edge's corners for
/// f32 coordinates to tell them apart.
pub const MAX_EDGE_MARGIN: f64 = 1.0 / 64.0;

/// What to mesh: the box, the resolution (cells along its longest side), the iso-value, a
/// triangle budget (capped at [`MAX_TRIANGLES`]), the method, and where to report progress.
#[derive(Clone, Debug)]
pub struct McOptions {
    pub lo: [f64; 3],
    pub hi: [f64; 3],
    pub resolution: usize,
    pub iso: f32,
    pub max_triangles: usize,
    pub method: Method,
    pub progress: Option<Arc<Progress>>,
}

impl McOptions {
    pub fn new(lo: [f64; 3], hi: [f64; 3], resolution: usize) -> Self {
        McOptions { lo, hi, resolution, iso: 0.0, max_triangles: MAX_TRIANGLES, method: Method::Mc, progress: None }
    }
}

/// How the surface is built from the grid.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Method {
    /// Marching cubes: vertices on the grid's edges (this module).
    #[default]
    Mc,
    /// Dual contouring: vertices inside the cells, keeping sharp edges ([`crate::dc`]).
    Dc,
}

/// How far a meshing run has got, for a progress display: [`Progress::done`] of
/// [`Progress::total`] units, one per z slab of cells (its samples, vertices and cells) and
/// one for joining the slabs into the mesh. The total is 0 until the blocks are classified,
/// which comes first; `done` only grows, and reaches `total` when the mesh is made.
#[derive(Debug, Default)]
pub struct Progress {
    done: AtomicUsize,
    total: AtomicUsize,
}

impl Progress {
    pub fn done(&self) -> usize {
        self.done.load(Ordering::Relaxed)
    }

    pub fn total(&self) -> usize {
        self.total.load(Ordering::Relaxed)
    }

    fn start(&self, total: usize) {
        self.done.store(0, Ordering::Relaxed);
        self.total.store(total, Ordering::Relaxed);
    }

    fn advance(&self) {
        self.done.fetch_add(1, Ordering::Relaxed);
    }
}

#[derive(Clone, Debug, PartialEq)]
pub enum McError {
    Cancelled,
    /// The resolution is 0 or above [`MAX_RESOLUTION`].
    Resolution(usize),
    /// A box corner or the iso-value is not finite, or the box is empty on some axis.
    BadBox,
    /// The cells are too small for f32 coordinates this far from the origin to keep vertices
    /// apart.
    Precision {
        cell: f64,
        magnitude: f64,
    },
    TooManyTriangles {
        limit: usize,
    },
}

impl fmt::Display for McError {
    fn fmt(&self, f: &mut fmt::Formatter) -> fmt::Result {
        match self {
            McError::Cancelled => write!(f, "meshing was cancelled"),
            McError::Resolution(r) => {
                write!(f, "resolution {r} is not between 1 and {MAX_RESOLUTION} cells")
            }
            McError::BadBox => {
                write!(f, "the box must be finite and non-empty on every axis, and the iso-value finite")
            }
            McError::Precision { cell, magnitude } => write!(
                f,
                "cells of {cell:e} are too small for f32 coordinates of magnitude {magnitude:e}: \
                 lower the resolution or move the box nearer the origin"
            ),
            McError::TooManyTriangles { limit } => {
                write!(f, "the mesh would have more than {limit} triangles: lower the resolution")
            }
        }
    }
}

impl std::error::Error for McError {}

/// Meshes `field >= opts.iso` over the box at the given resolution by marching cubes,
/// whatever `opts.method` says.
pub fn marching_cubes<F: Field + ?Sized>(field: &F, opts: &McOptions, cancel: &AtomicBool) -> Result<Mesh, McError> {
    polygonise(field, &McOptions { method: Method::Mc, ..opts.clone() }, cancel)
}

/// Meshes `field >= opts.iso` over the box at the given resolution by `opts.method`. `cancel`
/// is polled between slabs and once all are done, so a cancellation raised before then always
/// gives [`McError::Cancelled`]. Runs on the current rayon pool.
pub fn polygonise<F: Field + ?Sized>(field: &F, opts: &McOptions, cancel: &AtomicBool) -> Result<Mesh, McError> {
    let grid = Grid::new(field, opts)?;
    let limit = opts.max_triangles.min(MAX_TRIANGLES);
    let slabs = grid.points[2] - 1;
    // Chunks start on layers of blocks, so each layer's block fields are made once.
    let layers = grid.blocks[2];
    let chunks = (4 * rayon::current_num_threads()).clamp(1, layers);
    let start = |c: usize| match c {
        0 => 0,
        c if c == chunks => slabs,
        c => 1 + BLOCK * (c * layers / chunks),
    };
    // The planes where chunks meet, evaluated once; the first and last are padding.
    let planes: Vec<Plane> = (0..=chunks)
        .into_par_iter()
        .map(|c| {
            let z = start(c);
            let mut plane = grid.plane();
            if z > 0 && z < slabs {
                grid.sample_plane(field, z, &mut plane, &mut Scratch::default());
            }
            plane
        })
        .collect();
    check(cancel)?;
    let triangles = AtomicUsize::new(0);
    let progress = opts.progress.as_deref();
    let dual = opts.method == Method::Dc;
    let ctx = Ctx { field, grid: &grid, cancel, triangles: &triangles, limit, progress, dual };
    let parts: Vec<Chunk> = (0..chunks)
        .into_par_iter()
        .map(|c| ctx.chunk(start(c), start(c + 1), &planes[c], &planes[c + 1]))
        .collect::<Result<_, _>>()?;
    drop(planes);
    // A field may stop evaluating once cancelled (reading NaN); the last slabs must not pass.
    check(cancel)?;
    let mesh = ctx.assemble(&parts);
    let mesh = if dual {
        let loops = assemble_loops(&parts);
        drop(parts);
        let cells = dc::Cells { coords: &grid.coords, margin: grid.margin, cell: grid.cell, iso: grid.iso };
        dc::contour(field, &mesh, &loops, &cells, limit)?
    } else {
        mesh
    };
    if let Some(p) = progress {
        p.advance();
    }
    Ok(mesh)
}

fn check(cancel: &AtomicBool) -> Result<(), McError> {
    if cancel.load(Ordering::Relaxed) {
        Err(McError::Cancelled)
    } else {
        Ok(())
    }
}

/// A range of blocks `b0..b1` and what they hold.
type Leaf = ([usize; 3], [usize; 3], Region);

/// A field specialised to a box, borrowing the field it was specialised from.
type Part<'f> = Box<dyn Field + Send + 'f>;

/// The sample grid, in padded indices: point `p` on an axis is grid point `p - 1`, and points
/// `0` and `points - 1` are the padding.
struct Grid<'f> {
    cells: [usize; 3],
    points: [usize; 3],
    cell: f64,
    /// The least distance of a vertex from its edge's corners, in edges.
    margin: f64,
    coords: [Vec<f32>; 3],
    iso: f32,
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
    /// Checks the options and classifies the blocks; starts `opts.progress` once they are.
    fn new<F: Field + ?Sized>(field: &'f F, opts: &McOptions) -> Result<Grid<'f>, McError> {
        let res = opts.resolution;
        if res == 0 || res > MAX_RESOLUTION {
            return Err(McError::Resolution(res));
        }
        let len: [f64; 3] = std::array::from_fn(|a| opts.hi[a] - opts.lo[a]);
        let finite = opts.lo.iter().chain(&opts.hi).chain(&len).all(|v| v.is_finite());
        if !finite || !opts.iso.is_finite() || len.iter().any(|&l| l <= 0.0) {
            return Err(McError::BadBox);
        }
        let longest = len.iter().cloned().fold(0.0, f64::max);
        let cell = longest / res as f64;
        // The tolerance keeps rounding in the ratio from adding a cell.
        let cells: [usize; 3] =
            std::array::from_fn(|a| ((len[a] / longest * res as f64) * (1.0 - 1e-12)).ceil().max(1.0) as usize);
        let points = cells.map(|n| n + 3);
        let coords: [Vec<f32>; 3] =
            std::array::from_fn(|a| (0..points[a]).map(|p| (opts.lo[a] + (p as f64 - 1.0) * cell) as f32).collect());
        let magnitude = coords.iter().flat_map(|c| [c[0], c[c.len() - 1]]).map(f32::abs).fold(0.0, f32::max);
        if !magnitude.is_finite() {
            return Err(McError::BadBox);
        }
        // Vertices this far along an edge from a corner differ from it by four f32 steps.
        let ulp = f32::from_bits(magnitude.to_bits() + 1) - magnitude;
        let margin = 4.0 * ulp as f64 / cell;
        if margin > MAX_EDGE_MARGIN {
            return Err(McError::Precision { cell, magnitude: magnitude as f64 });
        }
        let blocks = cells.map(|n| n.div_ceil(BLOCK));
        let mut grid = Grid {
            cells,
            points,
            cell,
            margin,
            coords,
            iso: opts.iso,
            blocks,
            mixed: Vec::new(),
            inside: Vec::new(),
            block_words: blocks[0].div_ceil(64),
            words: points[0].div_ceil(64),
            tile_counts: blocks.map(|n| n.div_ceil(TILE)),
            tiles: Vec::new(),
        };
        grid.classify_blocks(field);
        if let Some(p) = &opts.progress {
            p.start(points[2] - 1 + 1);
        }
        Ok(grid)
    }

    /// Classifies every block into the masks, and keeps the field specialised to each mixed
    /// tile.
    fn classify_blocks<F: Field + ?Sized>(&mut self, field: &'f F) {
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

    /// An empty plane: all outside, nothing evaluated.
    fn plane(&self) -> Plane {
        let bits = self.words * self.points[1];
        Plane { values: Vec::new(), inside: vec![0; bits], known: vec![0; bits] }
    }

    /// Samples plane `z` (not padding): evaluates the points of mixed blocks and marks the
    /// others by their block's sign.
    fn sample_plane<F: Field + ?Sized>(&self, field: &F, z: usize, plane: &mut Plane, s: &mut Scratch) {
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
            self.eval_by_block(field, z, plane, s);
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
    fn eval_by_block<F: Field + ?Sized>(&self, field: &F, z: usize, plane: &mut Plane, s: &mut Scratch) {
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
                        let part = self.part(&s.blocks, self.key([bx, by, bz]));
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

    /// The field of tile `t`'s specialisation, if the field made one.
    fn tile(&self, b: [usize; 3]) -> Option<&Part<'f>> {
        let t = b.map(|b| b / TILE);
        self.tiles.get((t[2] * self.tile_counts[1] + t[1]) * self.tile_counts[0] + t[0])?.as_ref()
    }

    /// Which field evaluates points of block `b` with the fields in `blocks`.
    fn key(&self, b: [usize; 3]) -> Key {
        match self.tile(b) {
            Some(_) => Key::Block(self.block_index(b)),
            None => Key::Model,
        }
    }

    /// The field of `key`: the block's own where `blocks` holds it, else its tile's; `None`
    /// for the model's.
    fn part<'a>(&'a self, blocks: &'a BlockFields<'_>, key: Key) -> Option<&'a dyn Field> {
        let Key::Block(i) = key else { return None };
        let layer = self.blocks[0] * self.blocks[1];
        let own = blocks.layers.iter().find(|(bz, _)| *bz == i / layer).and_then(|(_, fields)| fields[i % layer].as_ref());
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
    fn edge_key(&self, blocks: &BlockFields<'_>, p: [u32; 3], axis: usize) -> Key {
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
    fn prepare<'a>(&'a self, blocks: &mut BlockFields<'a>, layers: std::ops::RangeInclusive<usize>) {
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

    fn point(&self, x: usize, y: usize, z: usize) -> [f32; 3] {
        [self.coords[0][x], self.coords[1][y], self.coords[2][z]]
    }

    fn is_padding(&self, axis: usize, p: usize) -> bool {
        p == 0 || p == self.points[axis] - 1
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

/// Sets or clears bits `from..to`.
fn set_bits(bits: &mut [u64], from: usize, to: usize, on: bool) {
    let mut i = from;
    while i < to {
        let n = (64 - i % 64).min(to - i);
        let mask = (!0u64 >> (64 - n)) << (i % 64);
        if on {
            bits[i / 64] |= mask;
        } else {
            bits[i / 64] &= !mask;
        }
        i += n;
    }
}

/// Calls `f(b0, b1)` for each maximal run `b0..b1` of set bits.
fn for_each_run(bits: &[u64], mut f: impl FnMut(usize, usize)) {
    let mut run: Option<(usize, usize)> = None;
    for_each_word(
        bits.len(),
        |i| bits[i],
        |b| match &mut run {
            Some((_, end)) if *end == b => *end = b + 1,
            _ => {
                if let Some((b0, b1)) = run.replace((b, b + 1)) {
                    f(b0, b1);
                }
            }
        },
    );
    if let Some((b0, b1)) = run {
        f(b0, b1);
    }
}

/// One plane of samples. `values` holds the evaluated points (`known`); the others are known
/// by sign only: inside reads as +inf, outside as NaN, so every reader sees the same value.
#[derive(Clone)]
struct Plane {
    values: Vec<f32>,
    inside: Vec<u64>,
    known: Vec<u64>,
}

impl Plane {
    fn bit(bits: &[u64], words: usize, x: usize, y: usize) -> bool {
        bits[y * words + x / 64] >> (x % 64) & 1 == 1
    }

    fn value(&self, grid: &Grid, x: usize, y: usize) -> f32 {
        if Plane::bit(&self.known, grid.words, x, y) {
            self.values[y * grid.points[0] + x]
        } else if Plane::bit(&self.inside, grid.words, x, y) {
            f32::INFINITY
        } else {
            f32::NAN
        }
    }

    fn row(&self, words: usize, y: usize) -> &[u64] {
        &self.inside[y * words..(y + 1) * words]
    }
}

/// Points gathered for one batch evaluation.
#[derive(Default)]
struct Points {
    xs: Vec<f32>,
    ys: Vec<f32>,
    zs: Vec<f32>,
    values: Vec<f32>,
}

impl Points {
    fn clear(&mut self) {
        self.xs.clear();
        self.ys.clear();
        self.zs.clear();
    }

    fn push(&mut self, p: [f32; 3]) {
        self.xs.push(p[0]);
        self.ys.push(p[1]);
        self.zs.push(p[2]);
    }

    fn point(&self, i: usize) -> [f32; 3] {
        [self.xs[i], self.ys[i], self.zs[i]]
    }

    fn eval<F: Field + ?Sized>(&mut self, field: &F) {
        self.values.resize(self.xs.len(), 0.0);
        field.eval_batch(&self.xs, &self.ys, &self.zs, &mut self.values);
    }

    /// Evaluates points `r` into `values[r]` (which must be long enough).
    fn eval_range<F: Field + ?Sized>(&mut self, field: &F, r: std::ops::Range<usize>) {
        field.eval_batch(&self.xs[r.clone()], &self.ys[r.clone()], &self.zs[r.clone()], &mut self.values[r]);
    }
}

/// A vertex to place on a crossing edge along `axis`: from its inside corner `a` to its
/// outside corner, whose coordinate on the axis is `b`, with `f - iso` at both.
struct Job {
    a: [f32; 3],
    axis: usize,
    b: f32,
    ga: f64,
    gb: f64,
    /// The outside corner is padding: the vertex closes the solid at the grid's face.
    padding: bool,
    /// The edge's lower end, in padded grid indices.
    p: [u32; 3],
}

impl Job {
    /// The edge's coordinate on its axis at `t` from the inside corner.
    fn coord(&self, t: f64) -> f32 {
        let a = self.a[self.axis] as f64;
        (a + t * (self.b as f64 - a)) as f32
    }

    fn at(&self, t: f64) -> [f32; 3] {
        let mut p = self.a;
        p[self.axis] = self.coord(t);
        p
    }

    /// The unit vector from the inside corner to the outside one.
    fn outward(&self) -> [f32; 3] {
        let mut d = [0.0; 3];
        d[self.axis] = if self.b > self.a[self.axis] { 1.0 } else { -1.0 };
        d
    }
}

/// The search bracket `t_in..t_out` along an edge, with `f - iso` at its ends.
#[derive(Clone, Copy)]
struct Bracket {
    t_in: f64,
    t_out: f64,
    g_in: f64,
    g_out: f64,
    /// The end that moved last: +1 inside, -1 outside (for the Illinois halving).
    last: i8,
}

impl Bracket {
    /// The regula-falsi point, or the midpoint where the ends give no usable line.
    fn estimate(&self) -> f64 {
        let (g_in, g_out) = (self.g_in, self.g_out);
        if g_in.is_finite() && g_out.is_finite() && g_in - g_out > 0.0 {
            (self.t_in + (self.t_out - self.t_in) * g_in / (g_in - g_out)).clamp(self.t_in, self.t_out)
        } else {
            0.5 * (self.t_in + self.t_out)
        }
    }

    /// The next point to evaluate: strictly inside the bracket.
    fn probe(&self) -> f64 {
        let t = self.estimate();
        if t > self.t_in && t < self.t_out {
            t
        } else {
            0.5 * (self.t_in + self.t_out)
        }
    }

    fn update(&mut self, t: f64, g: f64) {
        if g >= 0.0 {
            if self.last == 1 {
                self.g_out *= 0.5;
            }
            (self.t_in, self.g_in, self.last) = (t, g, 1);
        } else {
            if self.last == -1 {
                self.g_in *= 0.5;
            }
            (self.t_out, self.g_out, self.last) = (t, g, -1);
        }
    }
}

pub(crate) fn normalize(v: [f64; 3]) -> Option<[f32; 3]> {
    let len = v.iter().map(|c| c * c).sum::<f64>().sqrt();
    (len > 0.0 && len.is_finite()).then(|| v.map(|c| (c / len) as f32))
}

/// Vertex indices of a plane's in-plane edges (x and y) by point index; meaningful only on
/// crossing edges.
struct EdgeIndex {
    x: Vec<u32>,
    y: Vec<u32>,
}

/// Flags a vertex index as the next chunk's `k`-th vertex (from its first plane).
const NEXT_CHUNK: u32 = 1 << 31;
/// Flags a vertex index as the chunk's `k`-th centre vertex.
const CENTRE: u32 = 1 << 30;

/// Which field evaluates a group of points.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Key {
    /// Block `i`'s (by [`Grid::block_index`]), or its tile's if the chunk holds none of its own.
    Block(usize),
    /// The field being meshed.
    Model,
}

/// The fields of the mixed blocks of a chunk's current layers of blocks (at most two, by
/// layer, then [`Grid::block_index`] within the layer), each specialised from its tile's;
/// `None` where that did not simplify it further.
#[derive(Default)]
struct BlockFields<'g> {
    layers: Vec<(usize, Vec<Option<Part<'g>>>)>,
}

/// Buffers a chunk reuses from slab to slab, and the fields of its current layers' blocks.
#[derive(Default)]
struct Scratch<'g> {
    blocks: BlockFields<'g>,
    pts: Points,
    at: Points,
    /// Evaluated runs of a plane: (row, first x, end x).
    runs: Vec<(usize, usize, usize)>,
    /// A plane's points evaluated in blocks: which have been, one block's points, and where
    /// each of those and of `pts` goes in the plane.
    claimed: Vec<bool>,
    block_pts: Points,
    block_slots: Vec<usize>,
    slots: Vec<usize>,
    /// The jobs that are not padding with their fields' keys, and their groups by key.
    keyed: Vec<u64>,
    groups: Vec<(Key, std::ops::Range<usize>)>,
    /// Each job's index in `inner`.
    slot: Vec<usize>,
    /// The jobs that are not padding, their brackets, and the points probed.
    inner: Vec<usize>,
    brackets: Vec<Bracket>,
    ts: Vec<f64>,
    /// Gradients, then colours.
    vectors: Vec<[f32; 3]>,
}

#[derive(Default)]
struct Vertices {
    positions: Vec<[f32; 3]>,
    normals: Vec<[f32; 3]>,
    colors: Vec<[f32; 3]>,
}

/// What one chunk of slabs produced.
#[derive(Default)]
struct Chunk {
    /// Its vertices; the first are those of its first plane's in-plane edges, in scan order,
    /// which is how the chunk before refers to them.
    own: Vertices,
    /// Copies of the next chunk's first vertices, for triangulating the last slab.
    next: Vertices,
    centres: Vertices,
    triangles: Vec<[u32; 3]>,
    /// The vertex ids of loops that need a centre vertex, and their lengths.
    stuck: Vec<u32>,
    stuck_lens: Vec<usize>,
    /// For dual contouring, the cells' loops instead of triangles.
    loops: dc::CellLoops,
}

impl Chunk {
    fn vertex(&self, id: u32) -> (&Vertices, usize) {
        if id & NEXT_CHUNK != 0 {
            (&self.next, (id & !NEXT_CHUNK) as usize)
        } else {
            (&self.own, id as usize)
        }
    }
}

struct Ctx<'a, F: ?Sized> {
    field: &'a F,
    grid: &'a Grid<'a>,
    cancel: &'a AtomicBool,
    triangles: &'a AtomicUsize,
    limit: usize,
    progress: Option<&'a Progress>,
    /// Record the cells' loops for dual contouring rather than triangulate them.
    dual: bool,
}

impl<F: Field + ?Sized> Ctx<'_, F> {
    /// Meshes the cells of slabs `za..zb`, given their bounding planes.
    fn chunk(&self, za: usize, zb: usize, first: &Plane, last: &Plane) -> Result<Chunk, McError> {
        let g = self.grid;
        let n = g.points[0] * g.points[1];
        let index = || EdgeIndex { x: vec![0; n], y: vec![0; n] };
        let (mut lo_idx, mut hi_idx, mut z_idx) = (index(), index(), vec![0u32; n]);
        let mut out = Chunk::default();
        let mut jobs = Vec::new();
        let mut scratch = Scratch::default();
        let mut lo = first.clone();
        let mut hi = g.plane();
        // The layers of blocks of the chunk's slabs (slab z lies between grid planes z - 1
        // and z), the only ones it makes block fields for.
        let slab_layer = |z: usize| (z.clamp(1, g.cells[2]) - 1) / BLOCK;
        let (own_lo, own_hi) = (slab_layer(za), slab_layer(zb - 1));
        // The layers that grid planes z0..=z1 lie in, of the chunk's.
        let layers = |z0: usize, z1: usize| {
            let (a, b) = (g.blocks_at(2, z0.min(g.cells[2])), g.blocks_at(2, z1.min(g.cells[2])));
            (*a.start()).max(own_lo)..=(*b.end()).min(own_hi)
        };
        if za > 0 {
            g.prepare(&mut scratch.blocks, layers(za - 1, za - 1));
        }
        self.plane_edges(&lo, za, &mut lo_idx, 0, &mut jobs);
        self.place(&jobs, &mut out.own, &mut scratch);
        for z in za..zb {
            check(self.cancel)?;
            g.prepare(&mut scratch.blocks, layers(z.max(1) - 1, z));
            if z + 1 == zb {
                hi = last.clone();
            } else {
                g.sample_plane(self.field, z + 1, &mut hi, &mut scratch);
            }
            jobs.clear();
            let base = out.own.positions.len() as u32;
            self.z_edges(&lo, &hi, z, &mut z_idx, base, &mut jobs);
            if z + 1 < zb {
                self.plane_edges(&hi, z + 1, &mut hi_idx, base + jobs.len() as u32, &mut jobs);
                self.place(&jobs, &mut out.own, &mut scratch);
            } else {
                // The next chunk owns the last plane's vertices; place copies to triangulate with.
                self.place(&jobs, &mut out.own, &mut scratch);
                jobs.clear();
                self.plane_edges(&hi, z + 1, &mut hi_idx, NEXT_CHUNK, &mut jobs);
                self.place(&jobs, &mut out.next, &mut scratch);
            }
            let before = out.triangles.len() + out.loops.triangles();
            self.cells([&lo, &hi], [&lo_idx, &hi_idx], &z_idx, z, &mut out);
            let added = out.triangles.len() + out.loops.triangles() - before;
            if self.triangles.fetch_add(added, Ordering::Relaxed) + added > self.limit {
                return Err(McError::TooManyTriangles { limit: self.limit });
            }
            if let Some(p) = self.progress {
                p.advance();
            }
            std::mem::swap(&mut lo, &mut hi);
            std::mem::swap(&mut lo_idx, &mut hi_idx);
        }
        self.add_centres(&mut out, &mut scratch);
        Ok(out)
    }

    /// Numbers the crossing in-plane edges of plane `z` from `first`, in scan order (rows, and
    /// in each the x edges, then the y edges to the next row, by x), with a job each.
    fn plane_edges(&self, plane: &Plane, z: usize, idx: &mut EdgeIndex, first: u32, jobs: &mut Vec<Job>) {
        let g = self.grid;
        let (w, width) = (g.words, g.points[0]);
        let start = jobs.len();
        for y in 0..g.points[1] {
            let row = plane.row(w, y);
            for_each_bit(
                row,
                |i| row_bit_shift(row, i),
                |x| {
                    idx.x[y * width + x] = first + (jobs.len() - start) as u32;
                    let padding = g.is_padding(0, x) || g.is_padding(0, x + 1);
                    jobs.push(self.job(plane.value(g, x, y), plane.value(g, x + 1, y), [x, y, z], 0, padding));
                },
            );
            if y + 1 < g.points[1] {
                let next = plane.row(w, y + 1);
                for_each_bit(
                    row,
                    |i| next[i],
                    |x| {
                        idx.y[y * width + x] = first + (jobs.len() - start) as u32;
                        let padding = g.is_padding(1, y) || g.is_padding(1, y + 1);
                        jobs.push(self.job(plane.value(g, x, y), plane.value(g, x, y + 1), [x, y, z], 1, padding));
                    },
                );
            }
        }
    }

    /// Numbers the crossing z edges between planes `z` and `z + 1` from `first`, with a job each.
    fn z_edges(&self, lo: &Plane, hi: &Plane, z: usize, idx: &mut [u32], first: u32, jobs: &mut Vec<Job>) {
        let g = self.grid;
        let padding = g.is_padding(2, z) || g.is_padding(2, z + 1);
        let start = jobs.len();
        for y in 0..g.points[1] {
            let next = hi.row(g.words, y);
            for_each_bit(
                lo.row(g.words, y),
                |i| next[i],
                |x| {
                    idx[y * g.points[0] + x] = first + (jobs.len() - start) as u32;
                    jobs.push(self.job(lo.value(g, x, y), hi.value(g, x, y), [x, y, z], 2, padding));
                },
            );
        }
    }

    /// The job of the edge along `axis` from padded point `p`, whose ends have values `va`
    /// and `vb`.
    fn job(&self, va: f32, vb: f32, p: [usize; 3], axis: usize, padding: bool) -> Job {
        let g = self.grid;
        let iso = g.iso as f64;
        let (ga, gb) = (va as f64 - iso, vb as f64 - iso);
        let (pa, mut q) = (g.point(p[0], p[1], p[2]), p);
        q[axis] += 1;
        let pb = g.point(q[0], q[1], q[2]);
        let p = p.map(|v| v as u32);
        if ga >= 0.0 {
            Job { a: pa, axis, b: pb[axis], ga, gb, padding, p }
        } else {
            Job { a: pb, axis, b: pa[axis], ga: gb, gb: ga, padding, p }
        }
    }

    /// Places the vertices of `jobs` and appends them, with normals and colours, to `out`.
    /// The jobs that are not padding are refined in groups by the field they are evaluated
    /// on (see [`Grid::edge_key`]).
    fn place(&self, jobs: &[Job], out: &mut Vertices, s: &mut Scratch) {
        let g = self.grid;
        let iso = g.iso as f64;
        // Keys above, job indices below 32 bits, to sort by key.
        s.keyed.clear();
        for (j, job) in jobs.iter().enumerate().filter(|(_, job)| !job.padding) {
            let key = match g.edge_key(&s.blocks, job.p, job.axis) {
                Key::Block(i) => i as u64,
                Key::Model => u32::MAX as u64,
            };
            s.keyed.push(key << 32 | j as u64);
        }
        s.keyed.sort_unstable();
        s.inner.clear();
        s.inner.extend(s.keyed.iter().map(|&k| k as u32 as usize));
        s.groups.clear();
        for (i, &k) in s.keyed.iter().enumerate() {
            let key = match (k >> 32) as u32 {
                u32::MAX => Key::Model,
                b => Key::Block(b as usize),
            };
            match s.groups.last_mut() {
                Some((k, range)) if *k == key => range.end = i + 1,
                _ => s.groups.push((key, i..i + 1)),
            }
        }
        s.brackets.clear();
        s.brackets.extend(s.inner.iter().map(|&j| Bracket {
            t_in: 0.0,
            t_out: 1.0,
            g_in: jobs[j].ga,
            g_out: jobs[j].gb,
            last: 0,
        }));
        s.ts.resize(s.inner.len(), 0.0);
        // Probes move along each edge's axis only.
        s.pts.clear();
        s.inner.iter().for_each(|&j| s.pts.push(jobs[j].a));
        let set = |pts: &mut Points, i: usize, job: &Job, t: f64| {
            let c = job.coord(t);
            match job.axis {
                0 => pts.xs[i] = c,
                1 => pts.ys[i] = c,
                _ => pts.zs[i] = c,
            }
        };
        for _ in 0..REFINE_STEPS {
            for (i, (&j, b)) in s.inner.iter().zip(&s.brackets).enumerate() {
                s.ts[i] = b.probe();
                set(&mut s.pts, i, &jobs[j], s.ts[i]);
            }
            s.pts.values.resize(s.inner.len(), 0.0);
            for (key, range) in &s.groups {
                match g.part(&s.blocks, *key) {
                    Some(part) => s.pts.eval_range(part, range.clone()),
                    None => s.pts.eval_range(self.field, range.clone()),
                }
            }
            for ((b, &t), &v) in s.brackets.iter_mut().zip(&s.ts).zip(&s.pts.values) {
                b.update(t, v as f64 - iso);
            }
        }
        let start = out.positions.len();
        for job in jobs {
            // Padding vertices stay the margin outside the grid; inner ones are set below.
            out.positions.push(job.at(g.margin));
            out.normals.push(job.outward());
        }
        for (i, (&j, b)) in s.inner.iter().zip(&s.brackets).enumerate() {
            let t = b.estimate().clamp(g.margin, 1.0 - g.margin);
            set(&mut s.pts, i, &jobs[j], t);
            out.positions[start + j] = s.pts.point(i);
        }
        s.vectors.resize(s.inner.len(), [0.0; 3]);
        let step = (g.cell / 8.0) as f32;
        for (key, r) in &s.groups {
            let (p, out) = (&s.pts, &mut s.vectors[r.clone()]);
            let [xs, ys, zs] = [&p.xs[r.clone()], &p.ys[r.clone()], &p.zs[r.clone()]];
            match g.part(&s.blocks, *key) {
                Some(part) => part.gradient_batch(xs, ys, zs, step, out),
                None => self.field.gradient_batch(xs, ys, zs, step, out),
            }
        }
        for (&j, grad) in s.inner.iter().zip(&s.vectors) {
            if let Some(n) = normalize(grad.map(|c| -(c as f64))) {
                out.normals[start + j] = n;
            }
        }
        if !self.field.has_color() {
            return;
        }
        // Colour just inside the surface, or at the bracket's inside end where that is not
        // inside; padding vertices take the colour of their inside corner.
        s.pts.clear();
        for &j in &s.inner {
            let (p, n) = (out.positions[start + j], out.normals[start + j]);
            s.pts.push(std::array::from_fn(|k| p[k] - n[k] * (g.cell / 16.0) as f32));
        }
        s.pts.eval(self.field);
        s.at.clear();
        // Each job's place in `inner`, if it has one.
        s.slot.clear();
        s.slot.resize(jobs.len(), usize::MAX);
        for (i, &j) in s.inner.iter().enumerate() {
            s.slot[j] = i;
        }
        for (job, &i) in jobs.iter().zip(&s.slot) {
            match i {
                usize::MAX => s.at.push(job.a),
                i if s.pts.values[i] < g.iso => s.at.push(job.at(s.brackets[i].t_in)),
                i => s.at.push(s.pts.point(i)),
            }
        }
        s.vectors.resize(jobs.len(), [0.0; 3]);
        self.field.color_batch(&s.at.xs, &s.at.ys, &s.at.zs, &mut s.vectors);
        out.colors.extend(s.vectors.iter().map(|c| c.map(|v| if v.is_nan() { 0.0 } else { v.clamp(0.0, 1.0) })));
    }

    /// Meshes the crossing cells of slab `z`, between `planes`: decides their ambiguous faces,
    /// and triangulates their loops, or fans the loops that need a centre vertex around it;
    /// for dual contouring, records the loops instead.
    fn cells(&self, planes: [&Plane; 2], idx: [&EdgeIndex; 2], z_idx: &[u32], z: usize, out: &mut Chunk) {
        let g = self.grid;
        let (w, width) = (g.words, g.points[0]);
        let t = tables();
        let iso = g.iso as f64;
        let [lo, hi] = planes;
        for y in 0..g.points[1] - 1 {
            let rows = [lo.row(w, y), lo.row(w, y + 1), hi.row(w, y), hi.row(w, y + 1)];
            // Per word: points where all four rows are inside, and where any is.
            let all = |i: usize| if i < w { rows.iter().fold(!0u64, |m, r| m & r[i]) } else { 0 };
            let any = |i: usize| if i < w { rows.iter().fold(0u64, |m, r| m | r[i]) } else { 0 };
            // Cell x is crossing unless its corners at x and x + 1 all agree.
            let mixed = |i: usize| {
                let all_in = all(i) & (all(i) >> 1 | all(i + 1) << 63);
                let any_in = any(i) | any(i) >> 1 | any(i + 1) << 63;
                !all_in & any_in
            };
            for_each_word(w, mixed, |x| {
                let corner = |c: u8| (x + (c & 1) as usize, y + (c >> 1 & 1) as usize, planes[(c >> 2) as usize]);
                let case = (0..8).fold(0u8, |m, c| {
                    let (cx, cy, p) = corner(c);
                    m | (Plane::bit(&p.inside, w, cx, cy) as u8) << c
                });
                let gv = |c: u8| {
                    let (cx, cy, p) = corner(c);
                    p.value(g, cx, cy) as f64 - iso
                };
                let mut joined = 0u8;
                let amb = t.ambiguous[case as usize];
                for (f, k) in FACE_CORNERS.iter().enumerate().filter(|(f, _)| amb >> f & 1 == 1) {
                    // The asymptotic decider: the inside corners join across the face where
                    // the bilinear saddle is inside, i.e. where g_a g_c >= g_b g_d.
                    let [a, b, c, d] = if case >> k[0] & 1 == 1 { *k } else { [k[1], k[2], k[3], k[0]] };
                    if gv(a) * gv(c) >= gv(b) * gv(d) {
                        joined |= 1 << f;
                    }
                }
                for l in t.loops(case, joined).iter() {
                    let mut ids = [0u32; 12];
                    let mut pos = [[0f32; 3]; 12];
                    for (i, &e) in l.iter().enumerate() {
                        let [c0, _] = EDGE_CORNERS[e as usize];
                        let (cx, cy, _) = corner(c0);
                        let at = cy * width + cx;
                        ids[i] = match e / 4 {
                            0 => idx[(c0 >> 2) as usize].x[at],
                            1 => idx[(c0 >> 2) as usize].y[at],
                            _ => z_idx[at],
                        };
                        if !self.dual {
                            let (v, k) = out.vertex(ids[i]);
                            pos[i] = v.positions[k];
                        }
                    }
                    let n = l.len();
                    if self.dual {
                        let lower_inside = l.iter().map(|&e| case >> EDGE_CORNERS[e as usize][0] & 1 == 1);
                        out.loops.push([x, y, z], &ids[..n], l, lower_inside);
                        continue;
                    }
                    let tris = &mut out.triangles;
                    if !triangulate(l, &pos[..n], |[a, b, c]| tris.push([ids[a], ids[b], ids[c]])) {
                        let k = CENTRE | out.stuck_lens.len() as u32;
                        tris.extend((0..n).map(|i| [k, ids[i], ids[(i + 1) % n]]));
                        out.stuck.extend_from_slice(&ids[..n]);
                        out.stuck_lens.push(n);
                    }
                }
            });
        }
    }

    /// Gives each stuck loop its centre vertex: at the loop's centroid, moved onto the surface
    /// by Newton steps kept within the loop's bounding box, with the loop's mean colour.
    fn add_centres(&self, out: &mut Chunk, s: &mut Scratch) {
        let loops: Vec<&[u32]> = {
            let mut start = 0;
            out.stuck_lens
                .iter()
                .map(|&n| {
                    start += n;
                    &out.stuck[start - n..start]
                })
                .collect()
        };
        if loops.is_empty() {
            return;
        }
        let mean = |l: &[u32], of: fn(&Vertices) -> &Vec<[f32; 3]>| -> [f64; 3] {
            std::array::from_fn(|k| {
                l.iter()
                    .map(|&id| {
                        let (v, i) = out.vertex(id);
                        of(v)[i][k] as f64
                    })
                    .sum::<f64>()
                    / l.len() as f64
            })
        };
        let bounds: Vec<([f32; 3], [f32; 3])> = loops
            .iter()
            .map(|l| {
                let p = |id: u32| {
                    let (v, i) = out.vertex(id);
                    v.positions[i]
                };
                l.iter().fold((p(l[0]), p(l[0])), |(lo, hi), &id| {
                    (std::array::from_fn(|k| lo[k].min(p(id)[k])), std::array::from_fn(|k| hi[k].max(p(id)[k])))
                })
            })
            .collect();
        let mut at: Vec<[f32; 3]> = loops.iter().map(|l| mean(l, |v| &v.positions).map(|c| c as f32)).collect();
        let step = (self.grid.cell / 8.0) as f32;
        s.vectors.resize(loops.len(), [0.0; 3]);
        for newton in 0..=REFINE_STEPS {
            s.pts.clear();
            at.iter().for_each(|&p| s.pts.push(p));
            self.field.gradient_batch(&s.pts.xs, &s.pts.ys, &s.pts.zs, step, &mut s.vectors);
            if newton == REFINE_STEPS {
                break;
            }
            s.pts.eval(self.field);
            for (i, p) in at.iter_mut().enumerate() {
                let gr = s.vectors[i].map(|c| c as f64);
                let step = (s.pts.values[i] as f64 - self.grid.iso as f64) / gr.iter().map(|c| c * c).sum::<f64>();
                if step.is_finite() {
                    let (lo, hi) = bounds[i];
                    *p = std::array::from_fn(|k| ((p[k] as f64 - step * gr[k]) as f32).clamp(lo[k], hi[k]));
                }
            }
        }
        let mut centres = Vertices::default();
        for (i, l) in loops.iter().enumerate() {
            let n = normalize(s.vectors[i].map(|c| -(c as f64)))
                .or_else(|| normalize(mean(l, |v| &v.normals)))
                .unwrap_or([0.0, 0.0, 1.0]);
            centres.positions.push(at[i]);
            centres.normals.push(n);
            if self.field.has_color() {
                centres.colors.push(mean(l, |v| &v.colors).map(|c| c as f32));
            }
        }
        out.centres = centres;
    }

    /// Joins the chunks into one mesh: their vertices in order, then their centre vertices.
    fn assemble(&self, parts: &[Chunk]) -> Mesh {
        let mut own = Vec::with_capacity(parts.len() + 1);
        let mut total = 0usize;
        for p in parts {
            own.push(total);
            total += p.own.positions.len();
        }
        own.push(total);
        let mut centre = Vec::with_capacity(parts.len());
        for p in parts {
            centre.push(total);
            total += p.centres.positions.len();
        }
        let vertices: Vec<&Vertices> = parts.iter().map(|p| &p.own).chain(parts.iter().map(|p| &p.centres)).collect();
        let gather = |of: fn(&Vertices) -> &[[f32; 3]]| -> Vec<[f32; 3]> {
            concat(&vertices.iter().map(|v| of(v)).collect::<Vec<_>>(), |_, x| x)
        };
        let remap = |c: usize, t: [u32; 3]| {
            t.map(|v| {
                (if v & NEXT_CHUNK != 0 {
                    own[c + 1] + (v & !NEXT_CHUNK) as usize
                } else if v & CENTRE != 0 {
                    centre[c] + (v & !CENTRE) as usize
                } else {
                    own[c] + v as usize
                }) as u32
            })
        };
        Mesh {
            positions: gather(|v| &v.positions),
            normals: gather(|v| &v.normals),
            colors: gather(|v| &v.colors),
            triangles: concat(&parts.iter().map(|p| &p.triangles[..]).collect::<Vec<_>>(), remap),
        }
    }
}

/// The chunks' loops in one list, their vertex ids numbered as in [`Ctx::assemble`]'s mesh
/// (dual contouring makes no centre vertices).
fn assemble_loops(parts: &[Chunk]) -> dc::CellLoops {
    let mut own = Vec::with_capacity(parts.len() + 1);
    let mut total = 0u32;
    for p in parts {
        own.push(total);
        total += p.own.positions.len() as u32;
    }
    own.push(total);
    let remap = |c: usize, v: u32| if v & NEXT_CHUNK != 0 { own[c + 1] + (v & !NEXT_CHUNK) } else { own[c] + v };
    dc::CellLoops::concat(&parts.iter().map(|p| &p.loops).collect::<Vec<_>>(), remap)
}

/// The parts one after the other, each item mapped by `f(part, item)`, copied in parallel.
pub(crate) fn concat<T: Copy + Default + Send + Sync>(parts: &[&[T]], f: impl Fn(usize, T) -> T + Sync) -> Vec<T> {
    let mut out = vec![T::default(); parts.iter().map(|p| p.len()).sum()];
    let mut slices = Vec::with_capacity(parts.len());
    let mut rest = &mut out[..];
    for p in parts {
        let (head, tail) = rest.split_at_mut(p.len());
        slices.push(head);
        rest = tail;
    }
    slices.into_par_iter().zip(parts).enumerate().for_each(|(c, (dst, src))| {
        for (d, &s) in dst.iter_mut().zip(src.iter()) {
            *d = f(c, s);
        }
    });
    out
}

/// The bits of `row` shifted down by one, word `i`: bit x says whether point x + 1 is inside.
fn row_bit_shift(row: &[u64], i: usize) -> u64 {
    row[i] >> 1 | row.get(i + 1).map_or(0, |v| v << 63)
}

/// Calls `f(x)` for each bit x where `row` and `other` differ.
fn for_each_bit(row: &[u64], other: impl Fn(usize) -> u64, mut f: impl FnMut(usize)) {
    for_each_word(row.len(), |i| row[i] ^ other(i), &mut f);
}

/// Calls `f(x)` for each set bit x of the words `word(0..words)`.
fn for_each_word(words: usize, word: impl Fn(usize) -> u64, mut f: impl FnMut(usize)) {
    for i in 0..words {
        let mut bits = word(i);
        while bits != 0 {
            f(i * 64 + bits.trailing_zeros() as usize);
            bits &= bits - 1;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::field::FnField;
    use crate::testing::{assert_near, assert_solid, block, len, mesh_lattice, mesh_of, sample_value, sphere, Counted, Lattice};
    use crate::topology::{area, components, euler_characteristic};
    use proptest::prelude::*;
    use std::f64::consts::PI;

    #[test]
    fn sphere_is_accurate() {
        let m = mesh_of(&FnField::new(sphere), [-6.0; 3], [6.0; 3], 128);
        let v = assert_solid(&m);
        assert_near(v, 4.0 / 3.0 * PI * 125.0, 0.01, "volume");
        assert_near(area(&m), 4.0 * PI * 25.0, 0.01, "area");
        assert_eq!(euler_characteristic(&m), 2);
        let cell = 12.0 / 128.0;
        for (p, n) in m.positions.iter().zip(&m.normals) {
            assert!(sphere(*p).abs() < 1e-3 * cell, "vertex {p:?} is {} off", sphere(*p));
            let r = len(*p);
            let radial = (p[0] * n[0] + p[1] * n[1] + p[2] * n[2]) / r;
            assert!(radial > 0.999, "normal {n:?} at {p:?}");
        }
    }

    /// Vertices lie on the surface of fields that are far from linear along cell edges: their
    /// distance from it, |f| / |grad f|, is under 1/500 of a cell, even on the blobs' edges where
    /// f barely enters the inside and humps before crossing. (The boxes keep grid points off the
    /// surface, where vertices would sit a margin away.)
    #[test]
    fn vertices_lie_on_curved_fields() {
        let quadric = |p: [f32; 3]| 25.0 - p[0] * p[0] - 2.0 * p[1] * p[1] - 0.5 * p[2] * p[2];
        let blobs = |p: [f32; 3]| {
            let g = |c: [f32; 3], s: f32| {
                (-((p[0] - c[0]).powi(2) + (p[1] - c[1]).powi(2) + (p[2] - c[2]).powi(2)) / (s * s)).exp()
            };
            g([-1.0, 0.0, 0.0], 1.0) + g([1.2, 0.3, 0.0], 0.8) + g([0.0, 1.0, 1.0], 0.6) - 0.4
        };
        type Scalar<'a> = &'a (dyn Fn([f32; 3]) -> f32 + Sync);
        let fields: [(Scalar, f64); 2] = [(&quadric, 8.1), (&blobs, 3.1)];
        for (f, r) in fields {
            let field = FnField::new(f);
            let res = 64;
            let m = mesh_of(&field, [-r; 3], [r; 3], res);
            assert_solid(&m);
            let cell = 2.0 * r / res as f64;
            for p in &m.positions {
                let at = |d: [f64; 3]| f(std::array::from_fn(|k| (p[k] as f64 + d[k]) as f32)) as f64;
                let h = 1e-3;
                let grad: f64 = (0..3)
                    .map(|k| {
                        let e: [f64; 3] = std::array::from_fn(|j| if j == k { h } else { 0.0 });
                        ((at(e) - at(e.map(|c| -c))) / (2.0 * h)).powi(2)
                    })
                    .sum::<f64>()
                    .sqrt();
                let distance = at([0.0; 3]).abs() / grad;
                assert!(distance < 2e-3 * cell, "vertex {p:?} is {:.2e} cells off", distance / cell);
            }
        }
    }

    #[test]
    fn block_is_accurate() {
        let m = mesh_of(&FnField::new(block), [-4.5, -3.5, -2.5], [4.5, 3.5, 2.5], 128);
        let v = assert_solid(&m);
        assert_near(v, 192.0, 0.01, "volume");
        assert_near(area(&m), 208.0, 0.01, "area");
        assert_eq!(euler_characteristic(&m), 2);
    }

    #[test]
    fn torus_is_accurate() {
        let torus = |p: [f32; 3]| 2.0 - (((p[0] * p[0] + p[1] * p[1]).sqrt() - 5.0).powi(2) + p[2] * p[2]).sqrt();
        let m = mesh_of(&FnField::new(torus), [-7.5, -7.5, -2.5], [7.5, 7.5, 2.5], 128);
        let v = assert_solid(&m);
        assert_near(v, 2.0 * PI * PI * 5.0 * 4.0, 0.01, "volume");
        assert_near(area(&m), 4.0 * PI * PI * 10.0, 0.01, "area");
        assert_eq!(euler_characteristic(&m), 0);
        assert_eq!(components(&m), 1);
    }

    #[test]
    fn touching_spheres() {
        let two = |p: [f32; 3]| sphere([p[0] - 5.0, p[1], p[2]]).max(sphere([p[0] + 5.0, p[1], p[2]]));
        let m = mesh_of(&FnField::new(two), [-10.5, -5.5, -5.5], [10.5, 5.5, 5.5], 128);
        let v = assert_solid(&m);
        assert_near(v, 2.0 * 4.0 / 3.0 * PI * 125.0, 0.01, "volume");
        assert_near(area(&m), 2.0 * 4.0 * PI * 25.0, 0.01, "area");
    }

    #[test]
    fn thin_plates() {
        let (lo, hi) = ([-4.5, -4.5, -0.5], [4.5, 4.5, 0.5]);
        // The square [-4, 4]^2 grown by r = 0.125 (under two cells): Steiner's formulas.
        let r = 0.125f32;
        let rounded = move |p: [f32; 3]| {
            let (dx, dy) = ((p[0].abs() - 4.0).max(0.0), (p[1].abs() - 4.0).max(0.0));
            r - (dx * dx + dy * dy + p[2] * p[2]).sqrt()
        };
        let m = mesh_of(&FnField::new(rounded), lo, hi, 128);
        let r = r as f64;
        assert_near(assert_solid(&m), 128.0 * r + 16.0 * PI * r * r + 4.0 / 3.0 * PI * r.powi(3), 0.01, "volume");
        assert_near(area(&m), 128.0 + 32.0 * PI * r + 4.0 * PI * r * r, 0.01, "area");
        // Sharp-edged, and thinner than a cell: one layer of samples inside, still closed.
        let sharp = |p: [f32; 3]| (4.0 - p[0].abs()).min(4.0 - p[1].abs()).min(0.015 - p[2].abs());
        let m = mesh_of(&FnField::new(sharp), lo, hi, 128);
        assert_solid(&m);
        assert_eq!(components(&m), 1);
        assert_eq!(euler_characteristic(&m), 2);
    }

    #[test]
    fn block_with_a_hole() {
        let holed = |p: [f32; 3]| {
            let b = (4.0 - p[0].abs()).min(4.0 - p[1].abs()).min(2.0 - p[2].abs());
            b.min((p[0] * p[0] + p[1] * p[1]).sqrt() - 2.0)
        };
        let m = mesh_of(&FnField::new(holed), [-4.5, -4.5, -2.5], [4.5, 4.5, 2.5], 128);
        let v = assert_solid(&m);
        assert_near(v, 256.0 - 16.0 * PI, 0.01, "volume");
        assert_near(area(&m), 2.0 * (64.0 - 4.0 * PI) + 128.0 + 16.0 * PI, 0.01, "area");
        assert_eq!(euler_characteristic(&m), 0);
    }

    /// Period shorter than a few cells: ambiguous faces everywhere.
    #[test]
    fn checkerboard_fields_stay_manifold() {
        let f = |p: [f32; 3]| p[0].sin() * p[1].sin() * p[2].sin();
        for res in [5, 8, 13, 29, 64] {
            let m = mesh_of(&FnField::new(f), [0.3; 3], [20.3; 3], res);
            assert_solid(&m);
        }
        let g = |p: [f32; 3]| (3.0 * p[0]).sin() + (3.1 * p[1]).sin() * (2.9 * p[2]).cos() - 0.2;
        assert_solid(&mesh_of(&FnField::new(g), [-3.0; 3], [3.0, 2.0, 3.0], 17));
    }

    #[test]
    fn colours_come_from_inside() {
        const RED: [f32; 3] = [1.0, 0.0, 0.0];
        let f = FnField::new(sphere).with_color(|p| if sphere(p) >= 0.0 { RED } else { [0.0, 7.0, -3.0] });
        for (lo, hi) in [([-6.0; 3], [6.0; 3]), ([-4.0; 3], [4.0; 3])] {
            let m = mesh_of(&f, lo, hi, 40);
            assert_solid(&m);
            assert_eq!(m.colors.len(), m.positions.len());
            assert!(m.colors.iter().all(|&c| c == RED));
        }
    }

    /// A sphere cut by the box is closed by caps on the box faces, just outside them.
    #[test]
    fn box_cuts_are_capped() {
        let m = mesh_of(&FnField::new(sphere), [-4.0; 3], [4.0; 3], 64);
        let v = assert_solid(&m);
        assert!(v < 512.0 && v > 400.0, "volume {v}");
        let cell = 8.0 / 64.0;
        assert!(m.positions.iter().any(|p| p[0] > 4.0 && p[0] - 4.0 < 1e-3 * cell));
        let full = mesh_of(&FnField::new(|_| 1.0), [0.0; 3], [1.0, 2.0, 3.0], 12);
        assert_near(assert_solid(&full), 6.0, 0.01, "full box");
        assert_eq!(euler_characteristic(&full), 2);
    }

    #[test]
    fn empty_and_nan_fields() {
        for f in [|_: [f32; 3]| -1.0, |_: [f32; 3]| f32::NAN] {
            let m = mesh_of(&FnField::new(f), [-1.0; 3], [1.0; 3], 16);
            assert!(m.positions.is_empty() && m.triangles.is_empty());
        }
        // NaN over half of a sphere: the other half is closed where NaN begins.
        let half = |p: [f32; 3]| if p[0] > 0.3 { f32::NAN } else { sphere(p) };
        assert_solid(&mesh_of(&FnField::new(half), [-6.0; 3], [6.0; 3], 32));
        let inf = |p: [f32; 3]| if p[0] > 0.0 { f32::INFINITY } else { sphere(p) };
        assert_solid(&mesh_of(&FnField::new(inf), [-6.0; 3], [6.0; 3], 32));
    }

    #[test]
    fn bad_options_are_errors() {
        let f = FnField::new(sphere);
        let run = |o: McOptions| marching_cubes(&f, &o, &AtomicBool::new(false)).map(|_| ());
        let ok = McOptions::new([-6.0; 3], [6.0; 3], 8);
        assert_eq!(run(McOptions { resolution: 0, ..ok.clone() }), Err(McError::Resolution(0)));
        assert_eq!(run(McOptions { resolution: 1025, ..ok.clone() }), Err(McError::Resolution(1025)));
        assert_eq!(run(McOptions { lo: [6.0; 3], hi: [-6.0; 3], ..ok.clone() }), Err(McError::BadBox));
        assert_eq!(run(McOptions { hi: [6.0, -6.0, 6.0], ..ok.clone() }), Err(McError::BadBox));
        assert_eq!(run(McOptions { lo: [f64::NAN; 3], ..ok.clone() }), Err(McError::BadBox));
        assert_eq!(run(McOptions { hi: [f64::INFINITY; 3], ..ok.clone() }), Err(McError::BadBox));
        assert_eq!(run(McOptions { hi: [1e300; 3], ..ok.clone() }), Err(McError::BadBox));
        assert_eq!(run(McOptions { iso: f32::NAN, ..ok.clone() }), Err(McError::BadBox));
        let far = McOptions::new([1e6; 3], [1e6 + 1.0; 3], 1024);
        assert!(matches!(run(far), Err(McError::Precision { .. })));
        let budget = McOptions { resolution: 64, max_triangles: 1000, ..ok.clone() };
        assert_eq!(run(budget), Err(McError::TooManyTriangles { limit: 1000 }));
        assert!(run(McOptions { resolution: 1, ..ok.clone() }).is_ok());
        let cancelled = marching_cubes(&f, &ok, &AtomicBool::new(true));
        assert_eq!(cancelled, Err(McError::Cancelled));
    }

    /// The progress counter only grows, and reaches its total, a slab of cells at a time plus
    /// one for the assembly, by either method.
    #[test]
    fn progress_is_monotone_and_reaches_its_total() {
        for method in [Method::Mc, Method::Dc] {
            let progress = Arc::new(Progress::default());
            let opts = McOptions { method, progress: Some(progress.clone()), ..McOptions::new([-6.0; 3], [6.0; 3], 48) };
            let finished = AtomicBool::new(false);
            let readings = std::thread::scope(|s| {
                let watcher = s.spawn(|| {
                    let mut seen = Vec::new();
                    while !finished.load(Ordering::Acquire) {
                        seen.push((progress.done(), progress.total()));
                        std::thread::yield_now();
                    }
                    seen
                });
                polygonise(&FnField::new(sphere), &opts, &AtomicBool::new(false)).unwrap();
                finished.store(true, Ordering::Release);
                watcher.join().unwrap()
            });
            // 48 cells, the padding's two, and the assembly.
            assert_eq!((progress.done(), progress.total()), (51, 51));
            assert!(readings.windows(2).all(|w| w[0].0 <= w[1].0), "{method:?}: not monotone");
            assert!(readings.iter().all(|&(done, total)| total == 0 || (total == 51 && done <= total)));
        }
    }

    /// Raises `cancel` once it has evaluated `after` points.
    struct CancelAfter<'a> {
        cancel: &'a AtomicBool,
        after: usize,
        done: AtomicUsize,
    }

    impl Field for CancelAfter<'_> {
        fn eval_batch(&self, xs: &[f32], ys: &[f32], zs: &[f32], out: &mut [f32]) {
            if self.done.fetch_add(xs.len(), Ordering::Relaxed) + xs.len() >= self.after {
                self.cancel.store(true, Ordering::Relaxed);
            }
            FnField::new(sphere).eval_batch(xs, ys, zs, out);
        }
    }

    /// However late the flag goes up, while meshing runs, the answer is Cancelled.
    #[test]
    fn late_cancellation_is_reported() {
        let opts = McOptions::new([-6.0; 3], [6.0; 3], 24);
        let count = |after| {
            let cancel = AtomicBool::new(false);
            let field = CancelAfter { cancel: &cancel, after, done: AtomicUsize::new(0) };
            (marching_cubes(&field, &opts, &cancel), field.done.into_inner())
        };
        let (full, total) = count(usize::MAX);
        assert!(full.is_ok());
        for after in [1, total / 2, total] {
            assert_eq!(count(after).0, Err(McError::Cancelled), "cancelled after {after} of {total}");
        }
    }

    #[test]
    fn pruning_gives_the_dense_mesh() {
        for (lo, hi, res) in [([-6.0; 3], [6.0; 3], 100), ([-4.0, -5.5, -3.0], [4.5, 5.5, 6.0], 77)] {
            let run = |prune| {
                let field = Counted { prune, evals: AtomicUsize::new(0) };
                let m = mesh_of(&field, lo, hi, res);
                (m, field.evals.into_inner())
            };
            let ((dense, all), (pruned, some)) = (run(false), run(true));
            assert_solid(&dense);
            assert!(dense == pruned, "meshes differ");
            // Each vertex costs the same evaluations either way: the refinement and the
            // gradient's six; the rest are grid samples.
            let refined = dense.positions.iter().filter(|&&p| sphere(p).abs() < 1e-3).count();
            let per_vertex = (REFINE_STEPS + 6) * refined;
            let (some, all) = (some - per_vertex, all - per_vertex);
            assert!(some < all / 2, "{some} samples of {all}");
        }
    }

    #[test]
    fn threads_do_not_change_the_mesh() {
        let f = FnField::new(|p: [f32; 3]| p[0].sin() * p[1].sin() * p[2].sin() + 0.1);
        let run = |threads| {
            let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
            pool.install(|| mesh_of(&f, [0.3; 3], [12.3, 9.0, 10.0], 40))
        };
        let one = run(1);
        assert_solid(&one);
        assert!(one == run(2) && one == run(3));
    }

    /// Every loop that cannot be triangulated gets a centre vertex, and stays manifold.
    #[test]
    fn centre_vertices_close_untriangulable_loops() {
        let t = tables();
        let mut seed = 12345u64;
        let mut rand = || {
            seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            ((seed >> 33) as f32 / (1u64 << 31) as f32) * 0.99 + 0.01
        };
        let mut found = 0;
        for case in 0..=255u8 {
            for joined in (0..64u8).filter(|j| j & !t.ambiguous[case as usize] == 0) {
                let stuck = t.loops(case, joined).iter().any(|l| !triangulate(l, &[[0.0; 3]; 12][..l.len()], |_| ()));
                if !stuck {
                    continue;
                }
                // Corner magnitudes that make the decider choose `joined`.
                let values = (0..10000).find_map(|_| {
                    let v: Vec<f32> = (0..8).map(|c| if case >> c & 1 == 1 { rand() } else { -rand() }).collect();
                    let decided = (0..6).filter(|&f| t.ambiguous[case as usize] >> f & 1 == 1).fold(0u8, |m, f| {
                        let k = FACE_CORNERS[f].map(|c| v[c as usize] as f64);
                        let (a, b, c, d) = if case >> FACE_CORNERS[f][0] & 1 == 1 {
                            (k[0], k[1], k[2], k[3])
                        } else {
                            (k[1], k[2], k[3], k[0])
                        };
                        m | ((a * c >= b * d) as u8) << f
                    });
                    (decided == joined).then_some(v)
                });
                let Some(v) = values else { continue };
                found += 1;
                let m = mesh_lattice(&Lattice { n: 2, v });
                assert_solid(&m);
                // A vertex per crossing edge of the cell, three per inside corner on the
                // padding around it, and the centre.
                let crossing = EDGE_CORNERS.iter().filter(|[a, b]| (case >> a & 1) != (case >> b & 1)).count();
                let padding = 3 * case.count_ones() as usize;
                assert_eq!(m.positions.len(), crossing + padding + 1, "case {case} joined {joined}");
            }
        }
        assert!(found > 0);
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(64))]

        /// Arbitrary samples, exact iso-values, NaN and infinities included.
        #[test]
        fn random_lattices_are_manifold(v in proptest::collection::vec(sample_value(), 125)) {
            let m = mesh_lattice(&Lattice { n: 5, v });
            assert_solid(&m);
        }
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(6))]

        #[test]
        fn random_blobs_are_manifold(
            blobs in proptest::collection::vec((-2.0f32..2.0, -2.0f32..2.0, -2.0f32..2.0, 0.3f32..1.2), 1..6),
        ) {
            let f = move |p: [f32; 3]| {
                blobs.iter().map(|&(x, y, z, s)| {
                    let d2 = (p[0] - x).powi(2) + (p[1] - y).powi(2) + (p[2] - z).powi(2);
                    (-d2 / (s * s)).exp()
                }).sum::<f32>() - 0.5
            };
            let m = mesh_of(&FnField::new(f), [-3.5; 3], [3.5; 3], 48);
            assert_solid(&m);
            prop_assert!(!m.triangles.is_empty());
        }
    }
}
