//! 2-D sign images (the Prospero task): which pixels of an N x N [`PixelGrid`] are inside a shape,
//! by interval pruning on nested tiles and batch evaluation of what is left.
//!
//! The Prospero grid is the reference script's: `x = linspace(-1, 1, N)` across and
//! `y = -linspace(-1, 1, N)` down, so row 0 is y = +1; a pixel is 255 inside, 0 outside.
//! Tiles halve from 256 pixels down to 16. Four sibling tiles are bounded at once by interval
//! evaluation over the boxes of their pixel centres: a tile entirely inside or outside is
//! filled; the others get the tape simplified by the choices made over them (all in one
//! pass) and their quarters are treated the same way, down to 32-pixel tiles, whose
//! undecided 16-pixel quarters are evaluated by the batch evaluator in one call on the
//! 32-pixel tile's tape. The top levels split the image into jobs that the threads share.
//!
//! Intervals bound the f32 values the batch evaluator computes, and a simplified tape
//! computes exactly those values in its box, so the image is the one evaluating every pixel
//! with the whole tape gives ([`render_brute_force`]).

use rayon::prelude::*;
use rayon::ThreadPool;

use frep::eval::{BackEnd, IntervalEvaluator};
use frep::interval::{Interval, LANES};
use frep::shape::{Bounds, Shape, SimplifiedBatch};

/// Tile edges from the top level down; each divides the one before. Halving keeps every
/// level's intervals tight for the tape its parent simplified.
const TILE_SIZES: [usize; 5] = [256, 128, 64, 32, 16];

/// The level whose undecided tiles are finished with one batch evaluation: below it, tiles
/// are only culled by intervals of its program, and the pixels left are evaluated together
/// (the batch evaluator runs 512 points at once, so fewer, larger batches pay).
const BATCH_LEVEL: usize = 3;

/// The edge of the top-level tiles, which the image is cut into first.
pub const TOP_TILE: usize = TILE_SIZES[0];

/// Which sign of the tape's first output is inside.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Inside {
    /// f < 0 (Fidget's `.vm` models).
    Negative,
    /// f >= 0 (HyperFun).
    NonNegative,
}

pub const INSIDE: u8 = 255;
pub const OUTSIDE: u8 = 0;

impl Inside {
    fn contains(self, f: f32) -> bool {
        match self {
            Inside::Negative => f < 0.0,
            Inside::NonNegative => f >= 0.0,
        }
    }

    /// Whether every value over a box is inside (`Some(true)`) or outside (`Some(false)`);
    /// NaN (a fault) is outside.
    fn decide(self, bounds: Bounds) -> Option<bool> {
        if bounds.always_faults() {
            return Some(false);
        }
        let (v, sure) = (bounds.f, bounds.never_faults() && !bounds.f.maybe_nan);
        let (all_negative, none_negative) = (sure && v.hi < 0.0, v.lo >= 0.0);
        let (all_non_negative, none_non_negative) = (sure && v.lo >= 0.0, v.hi < 0.0);
        match self {
            Inside::Negative if all_negative => Some(true),
            Inside::Negative if none_negative => Some(false),
            Inside::NonNegative if all_non_negative => Some(true),
            Inside::NonNegative if none_non_negative => Some(false),
            _ => None,
        }
    }

    fn pixel(self, f: f32) -> u8 {
        if self.contains(f) {
            INSIDE
        } else {
            OUTSIDE
        }
    }
}

/// The pixels of an image: `size` columns at x = `linspace(lo, hi, size)` and as many rows,
/// from y = `hi` down to `lo` (as NumPy computes them, then in f32). The Prospero task's is
/// [`PixelGrid::prospero`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PixelGrid {
    pub size: usize,
    pub lo: f64,
    pub hi: f64,
}

impl PixelGrid {
    /// The reference script's grid: `x = linspace(-1, 1, N)`, `y = -linspace(-1, 1, N)`.
    pub fn prospero(size: usize) -> PixelGrid {
        PixelGrid { size, lo: -1.0, hi: 1.0 }
    }

    /// `linspace(from, to, size)`: `from + i * step`, the last exactly `to`.
    fn linspace(&self, from: f64, to: f64) -> Vec<f32> {
        let step = (to - from) / (self.size.max(2) - 1) as f64;
        (0..self.size)
            .map(|i| if i + 1 == self.size && i > 0 { to as f32 } else { (from + i as f64 * step) as f32 })
            .collect()
    }

    pub fn columns(&self) -> Vec<f32> {
        self.linspace(self.lo, self.hi)
    }

    pub fn rows(&self) -> Vec<f32> {
        self.linspace(self.hi, self.lo)
    }
}

/// A rectangle of pixels: columns `x..x + w`, rows `y..y + h`.
#[derive(Clone, Copy, Debug)]
struct Rect {
    x: usize,
    y: usize,
    w: usize,
    h: usize,
}

/// Tiles of this level and below are rendered as independent jobs, spread over the threads;
/// the levels above split the image into them.
const JOB_LEVEL: usize = 2;

/// Part of the image: a tile found inside or outside, or a job for the threads: sibling tiles
/// (the quarters of `area`) and the program simplified for `area`.
enum Job<I> {
    Fill(Rect, u8),
    Tiles { area: Rect, tiles: Group, level: usize, eval: Box<I> },
}

/// The sign image of `shape` (in the plane of its first two coordinates), by interval pruning,
/// on `pool`'s threads; row-major `size * size` bytes. A shape without outputs is outside
/// everywhere.
pub fn render<B: BackEnd>(shape: &Shape<B>, grid: &PixelGrid, inside: Inside, pool: &ThreadPool) -> Vec<u8> {
    let size = grid.size;
    let mut image = vec![OUTSIDE; size * size];
    if shape.tape().outputs.is_empty() {
        return image;
    }
    let (columns, rows) = (grid.columns(), grid.rows());
    let per_row = size.div_ceil(TOP_TILE);
    let tops: Vec<Rect> = (0..per_row * per_row)
        .map(|t| {
            let (x, y) = ((t % per_row) * TOP_TILE, (t / per_row) * TOP_TILE);
            Rect { x, y, w: TOP_TILE.min(size - x), h: TOP_TILE.min(size - y) }
        })
        .collect();
    let root = shape.interval();
    let tiles = Tiles { shape, columns: &columns, rows: &rows, inside };
    let pieces: Vec<(Rect, Vec<u8>)> = pool.install(|| {
        let jobs: Vec<Job<B::Interval>> = tops
            .par_chunks(LANES)
            .map_init(
                || root.clone(),
                |root, tops| {
                    let mut jobs = Vec::new();
                    tiles.split(root, 0, &Group::of(tops), &mut jobs);
                    jobs
                },
            )
            .flatten()
            .collect();
        jobs.into_par_iter()
            .map_init(
                || {
                    // Evaluators for the programs simplified below a job's, a lane each per level.
                    let below: Vec<[B::Interval; LANES]> = (0..TILE_SIZES.len()).map(|_| Default::default()).collect();
                    (below, Pixels::<B>::default())
                },
                |(below, pixels), job| match job {
                    Job::Fill(rect, value) => (rect, vec![value; rect.w * rect.h]),
                    Job::Tiles { area, tiles: group, level, mut eval } => {
                        let mut image = TileImage { origin: area, pixels: vec![OUTSIDE; area.w * area.h] };
                        tiles.render(pixels, &mut eval, below, level, &group, &mut image);
                        (area, image.pixels)
                    }
                },
            )
            .collect()
    });
    for (rect, pixels) in pieces {
        for (row, line) in pixels.chunks(rect.w).enumerate() {
            let start = (rect.y + row) * size + rect.x;
            image[start..start + rect.w].copy_from_slice(line);
        }
    }
    image
}

/// The sign image evaluating every pixel with the whole tape, no pruning: the reference for
/// [`render`] and the baseline of its speed-up.
pub fn render_brute_force<B: BackEnd>(
    shape: &Shape<B>,
    grid: &PixelGrid,
    inside: Inside,
    pool: &ThreadPool,
) -> Vec<u8> {
    let size = grid.size;
    if shape.tape().outputs.is_empty() {
        return vec![OUTSIDE; size * size];
    }
    let (columns, rows) = (grid.columns(), grid.rows());
    let xs: Vec<f32> = (0..size).flat_map(|_| columns.iter().copied()).collect();
    let ys: Vec<f32> = rows.iter().flat_map(|&y| std::iter::repeat_n(y, size)).collect();
    let mut fs = vec![0.0f32; size * size];
    pool.install(|| shape.values_parallel(&[&xs, &ys], &mut fs));
    fs.iter().map(|&f| inside.pixel(f)).collect()
}

/// The pixels of one job's area.
struct TileImage {
    origin: Rect,
    pixels: Vec<u8>,
}

impl TileImage {
    fn row(&mut self, r: Rect, row: usize) -> &mut [u8] {
        let start = (r.y + row - self.origin.y) * self.origin.w + (r.x - self.origin.x);
        &mut self.pixels[start..start + r.w]
    }

    fn fill(&mut self, r: Rect, value: u8) {
        for row in 0..r.h {
            self.row(r, row).fill(value);
        }
    }
}

/// Up to [`LANES`] tiles evaluated together.
#[derive(Clone, Copy, Debug)]
struct Group {
    rects: [Rect; LANES],
    len: usize,
}

impl Group {
    fn of(rects: &[Rect]) -> Group {
        let mut group = Group { rects: [Rect { x: 0, y: 0, w: 0, h: 0 }; LANES], len: rects.len().min(LANES) };
        group.rects[..group.len].copy_from_slice(&rects[..group.len]);
        group
    }

    fn as_slice(&self) -> &[Rect] {
        &self.rects[..self.len]
    }
}

/// What every tile needs: the shape, the grid's coordinates and which sign is inside.
struct Tiles<'a, B: BackEnd> {
    shape: &'a Shape<B>,
    columns: &'a [f32],
    rows: &'a [f32],
    inside: Inside,
}

impl<B: BackEnd> Tiles<'_, B> {
    /// Bounds f over each tile of `group` with `eval` (a lane each): whether each is all
    /// inside (`Some(INSIDE)`), all outside, or undecided, with `eval`'s choices made for it.
    fn decide(&self, eval: &mut B::Interval, group: &Group) -> [Option<u8>; LANES] {
        if group.len == 0 {
            return [None; LANES];
        }
        let (x, y) = (self.columns, self.rows);
        let area = |r: &Rect| [Interval::new(x[r.x], x[r.x + r.w - 1]), Interval::new(y[r.y], y[r.y + r.h - 1])];
        let boxes: [[Interval; 2]; LANES] = std::array::from_fn(|i| area(&group.rects[i.min(group.len - 1)]));
        let views: [&[Interval]; LANES] = boxes.each_ref().map(|b| b.as_slice());
        self.shape.bound_lanes(eval, &views[..group.len]);
        std::array::from_fn(|lane| {
            let inside = self.inside.decide(self.shape.lane_bounds(eval, lane))?;
            Some(if inside { INSIDE } else { OUTSIDE })
        })
    }

    /// The quarters of `r`, of the next level's size; `None` below the last level.
    fn subtiles(r: Rect, level: usize) -> Option<Group> {
        let size = *TILE_SIZES.get(level + 1)?;
        let mut group = Group { rects: [r; LANES], len: 0 };
        for y in (r.y..r.y + r.h).step_by(size) {
            for x in (r.x..r.x + r.w).step_by(size) {
                group.rects[group.len] = Rect { x, y, w: size.min(r.x + r.w - x), h: size.min(r.y + r.h - y) };
                group.len += 1;
            }
        }
        Some(group)
    }

    /// Splits the tiles of `group` at `level` (above [`JOB_LEVEL`]) into decided tiles and
    /// jobs.
    fn split(&self, eval: &mut B::Interval, level: usize, group: &Group, jobs: &mut Vec<Job<B::Interval>>) {
        let outcomes = self.decide(eval, group);
        let mut simplified: [B::Interval; LANES] = Default::default();
        simplify_undecided(eval, &outcomes, group, &mut simplified);
        for ((lane, &r), mut simplified) in group.as_slice().iter().enumerate().zip(simplified) {
            if let Some(value) = outcomes[lane] {
                jobs.push(Job::Fill(r, value));
                continue;
            }
            match Self::subtiles(r, level) {
                Some(subtiles) if level + 1 < JOB_LEVEL => self.split(&mut simplified, level + 1, &subtiles, jobs),
                Some(subtiles) => {
                    jobs.push(Job::Tiles { area: r, tiles: subtiles, level: level + 1, eval: Box::new(simplified) })
                }
                None => jobs.push(Job::Tiles { area: r, tiles: Group::of(&[r]), level, eval: Box::new(simplified) }),
            }
        }
    }

    /// Renders the tiles of `group` at `level` with `eval`, whose program is the tape
    /// simplified for their parent; `below` holds evaluators for the programs simplified for
    /// each tile and the levels under them.
    fn render(
        &self,
        pixels: &mut Pixels<B>,
        eval: &mut B::Interval,
        below: &mut [[B::Interval; LANES]],
        level: usize,
        group: &Group,
        image: &mut TileImage,
    ) {
        let outcomes = self.decide(eval, group);
        let (simplified, below) = below.split_first_mut().expect("evaluators for every level");
        simplify_undecided(eval, &outcomes, group, simplified);
        for (lane, &r) in group.as_slice().iter().enumerate() {
            if let Some(value) = outcomes[lane] {
                image.fill(r, value);
                continue;
            }
            let simplified = &mut simplified[lane];
            match Self::subtiles(r, level) {
                Some(subtiles) if level < BATCH_LEVEL => {
                    self.render(pixels, simplified, below, level + 1, &subtiles, image)
                }
                Some(subtiles) => {
                    self.cull(pixels, simplified, level + 1, &subtiles, image);
                    pixels.evaluate(self, simplified, image);
                }
                None => {
                    pixels.add(self, r);
                    pixels.evaluate(self, simplified, image);
                }
            }
        }
    }

    /// Fills the parts of the tiles of `group` that `eval` decides and queues the pixels of
    /// the smallest tiles it leaves undecided.
    fn cull(&self, pixels: &mut Pixels<B>, eval: &mut B::Interval, level: usize, group: &Group, image: &mut TileImage) {
        let outcomes = self.decide(eval, group);
        for (lane, &r) in group.as_slice().iter().enumerate() {
            match (outcomes[lane], Self::subtiles(r, level)) {
                (Some(value), _) => image.fill(r, value),
                (None, Some(subtiles)) => self.cull(pixels, eval, level + 1, &subtiles, image),
                (None, None) => pixels.add(self, r),
            }
        }
    }
}

/// Loads into `simplified[lane]` the program of `eval` simplified for each undecided tile of
/// `group` (all in one pass).
fn simplify_undecided<I: IntervalEvaluator>(
    eval: &I,
    outcomes: &[Option<u8>; LANES],
    group: &Group,
    simplified: &mut [I; LANES],
) {
    let mut targets: Vec<(usize, &mut I)> =
        simplified.iter_mut().enumerate().take(group.len).filter(|(lane, _)| outcomes[*lane].is_none()).collect();
    eval.simplify_lanes(&mut targets);
}

/// Batch evaluation of the pixels of undecided tiles: the tiles queued, their coordinates, the
/// values, and the batch evaluator of the last simplified tape.
struct Pixels<B: BackEnd> {
    tiles: Vec<Rect>,
    xs: Vec<f32>,
    ys: Vec<f32>,
    fs: Vec<f32>,
    batch: SimplifiedBatch<B>,
}

impl<B: BackEnd> Default for Pixels<B> {
    fn default() -> Self {
        Pixels { tiles: Vec::new(), xs: Vec::new(), ys: Vec::new(), fs: Vec::new(), batch: SimplifiedBatch::default() }
    }
}

impl<B: BackEnd> Pixels<B> {
    fn add(&mut self, tiles: &Tiles<B>, r: Rect) {
        self.tiles.push(r);
        for row in r.y..r.y + r.h {
            self.xs.extend_from_slice(&tiles.columns[r.x..r.x + r.w]);
            self.ys.extend(std::iter::repeat_n(tiles.rows[row], r.w));
        }
    }

    /// Evaluates the queued pixels with `eval`'s program and empties the queue.
    fn evaluate(&mut self, tiles: &Tiles<B>, eval: &B::Interval, image: &mut TileImage) {
        if self.tiles.is_empty() {
            return;
        }
        self.fs.resize(self.xs.len(), 0.0);
        tiles.shape.simplified_values(eval, &mut self.batch, &[&self.xs, &self.ys], &mut self.fs);
        let mut values = self.fs.iter();
        for &r in &self.tiles {
            for row in 0..r.h {
                for (p, &f) in image.row(r, row).iter_mut().zip(values.by_ref()) {
                    *p = tiles.inside.pixel(f);
                }
            }
        }
        self.tiles.clear();
        self.xs.clear();
        self.ys.clear();
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use frep::ir::{BinaryOp, Context, UnaryOp};
    use frep::tape::Tape;
    use frep::vm::{self, VmModel};

    /// A Fidget benchmark model from shared/, or `None` (with a note) where it is absent.
    fn load_vm(name: &str) -> Option<VmModel> {
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../../shared/models/prospero").join(name);
        match std::fs::read_to_string(&path) {
            Ok(text) => Some(vm::parse(&text).unwrap()),
            Err(_) => {
                eprintln!("skipping: {} is absent", path.display());
                None
            }
        }
    }

    fn pool(threads: usize) -> ThreadPool {
        rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap()
    }

    fn inside_count(image: &[u8]) -> usize {
        image.iter().filter(|&&p| p == INSIDE).count()
    }

    #[test]
    fn pruning_gives_the_brute_force_image() {
        let pool = pool(2);
        for name in ["quarter.vm", "hi.vm", "prospero.vm"] {
            let Some(m) = load_vm(name) else { continue };
            let shape = Shape::new(Tape::new(&m.ctx, &[m.root]));
            let sizes: &[usize] = if name == "prospero.vm" { &[256] } else { &[256, 300, 100, 5, 1, 0] };
            for &size in sizes {
                let grid = PixelGrid::prospero(size);
                let pruned = render(&shape, &grid, Inside::Negative, &pool);
                let brute = render_brute_force(&shape, &grid, Inside::Negative, &pool);
                assert_eq!(pruned.len(), size * size);
                let differ = pruned.iter().zip(&brute).filter(|(a, b)| a != b).count();
                assert_eq!(differ, 0, "{name} at {size}: {differ} pixels differ");
                if size == 256 {
                    let count = inside_count(&pruned);
                    assert!(count > 100 && count < size * size / 2, "{name}: {count} pixels inside");
                }
            }
        }
    }

    #[test]
    fn the_quarter_disc_has_its_area() {
        let Some(m) = load_vm("quarter.vm") else { return };
        let shape = Shape::new(Tape::new(&m.ctx, &[m.root]));
        let size = 512;
        let image = render(&shape, &PixelGrid::prospero(size), Inside::Negative, &pool(1));
        // x < 0, y < 0, x^2 + y^2 < 0.5: a quarter of a disc of radius sqrt(0.5), in the
        // lower left. Pixel centres are 2 / (N - 1) apart; the count may be off by about the
        // boundary's length in pixels.
        let spacing = 2.0 / (size - 1) as f64;
        let radius = 0.5f64.sqrt();
        let area = std::f64::consts::PI * radius * radius / 4.0;
        let boundary = std::f64::consts::FRAC_PI_2 * radius + 2.0 * radius;
        let expected = area / (spacing * spacing);
        let count = inside_count(&image) as f64;
        assert!((count - expected).abs() <= boundary / spacing, "{count} pixels, expected {expected}");
        // Lower left: (-0.25, -0.25) is inside, (0.25, 0.25) and (-0.25, 0.25) are not.
        let at = |x: f64, y: f64| {
            image[((1.0 - y) / spacing).round() as usize * size + ((x + 1.0) / spacing).round() as usize]
        };
        assert_eq!((at(-0.25, -0.25), at(0.25, 0.25), at(-0.25, 0.25)), (INSIDE, OUTSIDE, OUTSIDE));
    }

    #[test]
    fn hyperfun_inside_is_non_negative() {
        // 0.25 - x^2 - y^2: a disc of radius 0.5, inside where f >= 0; the grid of 5 has its
        // centre (0, 0), and (0, +-0.5), (+-0.5, 0) on the boundary (f = 0, inside).
        let mut ctx = Context::new();
        let (x, y) = (ctx.var(0), ctx.var(1));
        let (xx, yy) = (ctx.unary(UnaryOp::Square, x), ctx.unary(UnaryOp::Square, y));
        let r = ctx.binary(BinaryOp::Add, xx, yy);
        let quarter = ctx.constant(0.25);
        let f = ctx.binary(BinaryOp::Sub, quarter, r);
        let shape = Shape::new(Tape::new(&ctx, &[f]));
        let pool = pool(2);
        #[rustfmt::skip]
        let expected = [
            0, 0, 0, 0, 0,
            0, 0, 255, 0, 0,
            0, 255, 255, 255, 0,
            0, 0, 255, 0, 0,
            0, 0, 0, 0, 0,
        ];
        let five = PixelGrid::prospero(5);
        assert_eq!(render(&shape, &five, Inside::NonNegative, &pool), expected);
        assert_eq!(render_brute_force(&shape, &five, Inside::NonNegative, &pool), expected);
        // Over [0, 1]^2 the disc covers the lower left corner: (0, 0), (0.25, 0), (0.5, 0),
        // (0, 0.25), (0.25, 0.25) and (0, 0.5), in the last three rows.
        let corner = PixelGrid { size: 5, lo: 0.0, hi: 1.0 };
        let image = render(&shape, &corner, Inside::NonNegative, &pool);
        assert_eq!(image, render_brute_force(&shape, &corner, Inside::NonNegative, &pool));
        #[rustfmt::skip]
        let expected = [
            0, 0, 0, 0, 0,
            0, 0, 0, 0, 0,
            255, 0, 0, 0, 0,
            255, 255, 0, 0, 0,
            255, 255, 255, 0, 0,
        ];
        assert_eq!(image, expected);
        let big = PixelGrid { size: 300, lo: -0.7, hi: 0.6 };
        assert_eq!(
            render(&shape, &big, Inside::NonNegative, &pool),
            render_brute_force(&shape, &big, Inside::NonNegative, &pool)
        );
        // No outputs: nothing is inside.
        let none = Shape::new(Tape::new(&ctx, &[]));
        let eight = PixelGrid::prospero(8);
        assert_eq!(inside_count(&render(&none, &eight, Inside::NonNegative, &pool)), 0);
        assert_eq!(inside_count(&render_brute_force(&none, &eight, Inside::NonNegative, &pool)), 0);
    }

    #[test]
    fn the_grid_is_linspace() {
        assert_eq!(PixelGrid::prospero(5).columns(), vec![-1.0, -0.5, 0.0, 0.5, 1.0]);
        assert_eq!(PixelGrid::prospero(5).rows(), vec![1.0, 0.5, 0.0, -0.5, -1.0]);
        assert_eq!((PixelGrid::prospero(1).columns(), PixelGrid::prospero(1).rows()), (vec![-1.0], vec![1.0]));
        assert!(PixelGrid::prospero(0).columns().is_empty());
        let grid = PixelGrid::prospero(1024);
        let (c, r) = (grid.columns(), grid.rows());
        assert_eq!((c[0], c[1023]), (-1.0, 1.0));
        assert_eq!(c[1], (-1.0 + 2.0 / 1023.0) as f32);
        // -linspace(-1, 1, N), exactly.
        assert!(c.iter().zip(&r).all(|(x, y)| *y == -*x));
        assert_eq!(PixelGrid { size: 3, lo: 2.0, hi: 4.0 }.rows(), vec![4.0, 3.0, 2.0]);
    }
}
