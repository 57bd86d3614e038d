//! 2-D sign images (the Prospero task): which pixels of an N x N grid over [-1, 1]^2 are inside
//! a shape, by interval pruning on nested tiles and batch evaluation of what is left.
//!
//! The grid is the reference script's: `x = linspace(-1, 1, N)` across and
//! `y = -linspace(-1, 1, N)` down, so row 0 is y = +1; a pixel is 255 inside, 0 outside. A
//! tile is bounded by interval evaluation over the box of its pixel centres: entirely inside
//! or outside, it is filled; otherwise its tape is simplified by the choices made over it and
//! its sub-tiles are treated the same way, and the pixels of the smallest undecided tiles are
//! evaluated by the batch evaluator on the shortest tape. Intervals bound the f32 values the
//! batch evaluator computes, and a simplified tape computes exactly those values, so the
//! image is the one evaluating every pixel gives ([`render_brute_force`]).

use rayon::prelude::*;
use rayon::ThreadPool;

use crate::interval::{Interval, IntervalEval};
use crate::simplify::Simplifier;
use crate::tape::{Op, Tape};

/// Tile edges from the top level down; each divides the one before. Fidget's 2-D default.
const TILE_SIZES: [usize; 3] = [64, 16, 4];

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

    /// Whether every value of `v` is inside (`Some(true)`) or outside (`Some(false)`); NaN
    /// is outside.
    fn decide(self, v: Interval) -> Option<bool> {
        let (all_negative, none_negative) = (!v.maybe_nan && v.hi < 0.0, v.lo >= 0.0);
        let (all_non_negative, none_non_negative) = (!v.maybe_nan && v.lo >= 0.0, v.hi < 0.0);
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

/// The N coordinates `linspace(-1, 1, N)` (as NumPy computes them, then in f32); rows use
/// their negations.
pub fn coordinates(size: usize) -> Vec<f32> {
    let step = 2.0 / (size.max(2) - 1) as f64;
    (0..size).map(|i| if i + 1 == size && size > 1 { 1.0 } else { (-1.0 + i as f64 * step) as f32 }).collect()
}

/// A rectangle of pixels: columns `x..x + w`, rows `y..y + h`.
#[derive(Clone, Copy, Debug)]
struct Rect {
    x: usize,
    y: usize,
    w: usize,
    h: usize,
}

/// The sign image of `tape`'s first output, by interval pruning, on `pool`'s threads; row-major
/// `size * size` bytes.
pub fn render(tape: &Tape, size: usize, inside: Inside, pool: &ThreadPool) -> Vec<u8> {
    let coords = coordinates(size);
    let top = TILE_SIZES[0];
    let per_row = size.div_ceil(top);
    let root = IntervalEval::new(tape);
    let tiles: Vec<(Rect, Vec<u8>)> = pool.install(|| {
        (0..per_row * per_row)
            .into_par_iter()
            .map_init(
                || {
                    let worker = Worker { coords: &coords, inside, simplifier: Simplifier::new(), xs: Vec::new(), ys: Vec::new(), fs: Vec::new() };
                    (root.clone(), worker)
                },
                |(root, worker), t| {
                    let (x, y) = ((t % per_row) * top, (t / per_row) * top);
                    let rect = Rect { x, y, w: top.min(size - x), h: top.min(size - y) };
                    let mut pixels = vec![OUTSIDE; rect.w * rect.h];
                    let mut tile = TileImage { origin: rect, pixels: &mut pixels };
                    worker.tile(0, tape, root, rect, &mut tile);
                    (rect, pixels)
                },
            )
            .collect()
    });
    let mut image = vec![OUTSIDE; size * size];
    for (rect, pixels) in tiles {
        for (row, line) in pixels.chunks(rect.w).enumerate() {
            let start = (rect.y + row) * size + rect.x;
            image[start..start + rect.w].copy_from_slice(line);
        }
    }
    image
}

/// The sign image evaluating every pixel with the whole tape, no pruning: the reference for
/// [`render`] and the baseline of its speed-up.
pub fn render_brute_force(tape: &Tape, size: usize, inside: Inside, pool: &ThreadPool) -> Vec<u8> {
    let coords = coordinates(size);
    let mut image = vec![OUTSIDE; size * size];
    pool.install(|| {
        image.par_chunks_mut(size.max(1)).enumerate().for_each_init(
            || (PixelEval::new(tape), vec![0.0f32; size], vec![0.0f32; size]),
            |(eval, ys, fs), (row, line)| {
                ys.fill(-coords[row]);
                eval.eval(&[&coords, ys], &[], &mut [fs]);
                for (p, &f) in line.iter_mut().zip(fs.iter()) {
                    *p = inside.pixel(f);
                }
            },
        )
    });
    image
}

/// The pixels of one top-level tile.
struct TileImage<'a> {
    origin: Rect,
    pixels: &'a mut [u8],
}

impl TileImage<'_> {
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

/// One thread's work space.
struct Worker<'a> {
    coords: &'a [f32],
    inside: Inside,
    simplifier: Simplifier,
    xs: Vec<f32>,
    ys: Vec<f32>,
    fs: Vec<f32>,
}

impl Worker<'_> {
    fn tile(&mut self, level: usize, tape: &Tape, eval: &mut IntervalEval, r: Rect, image: &mut TileImage) {
        let (x, y) = (self.coords, self.coords);
        // Rows go down from y = +1.
        let area = [Interval::new(x[r.x], x[r.x + r.w - 1]), Interval::new(-y[r.y], -y[r.y + r.h - 1])];
        let Some(&f) = eval.eval(&area, &[]).first() else { return };
        if let Some(inside) = self.inside.decide(f) {
            image.fill(r, if inside { INSIDE } else { OUTSIDE });
            return;
        }
        let simplified;
        let tape = if eval.decided() > 0 {
            simplified = self.simplifier.simplify(tape, eval.choices());
            &simplified
        } else {
            tape
        };
        let Some(&size) = TILE_SIZES.get(level + 1) else {
            self.pixels(tape, r, image);
            return;
        };
        let mut sub_eval = IntervalEval::new(tape);
        for sy in (r.y..r.y + r.h).step_by(size) {
            for sx in (r.x..r.x + r.w).step_by(size) {
                let sub = Rect { x: sx, y: sy, w: size.min(r.x + r.w - sx), h: size.min(r.y + r.h - sy) };
                self.tile(level + 1, tape, &mut sub_eval, sub, image);
            }
        }
    }

    /// Evaluates every pixel of `r`.
    fn pixels(&mut self, tape: &Tape, r: Rect, image: &mut TileImage) {
        self.xs.clear();
        self.ys.clear();
        for row in r.y..r.y + r.h {
            self.xs.extend_from_slice(&self.coords[r.x..r.x + r.w]);
            self.ys.extend(std::iter::repeat_n(-self.coords[row], r.w));
        }
        self.fs.resize(self.xs.len(), 0.0);
        PixelEval::new(tape).eval(&[&self.xs, &self.ys], &[], &mut [&mut self.fs]);
        for row in 0..r.h {
            let inside = self.inside;
            let fs = &self.fs[row * r.w..(row + 1) * r.w];
            for (p, &f) in image.row(r, row).iter_mut().zip(fs) {
                *p = inside.pixel(f);
            }
        }
    }
}

/// f32 point evaluation of a tape, standing in for the batch evaluator: every operation
/// through its f64 meaning, rounded to f32.
struct PixelEval {
    tape: Tape,
    regs: Vec<f32>,
}

impl PixelEval {
    fn new(tape: &Tape) -> PixelEval {
        PixelEval { tape: tape.clone(), regs: vec![f32::NAN; tape.num_regs] }
    }

    fn eval(&mut self, vars: &[&[f32]], params: &[f32], out: &mut [&mut [f32]]) {
        let n = vars.first().map_or(0, |v| v.len());
        for i in 0..n {
            let regs = &mut self.regs;
            for instr in &self.tape.instrs {
                let v = match instr.op {
                    Op::Var(k) => vars.get(k as usize).map_or(0.0, |v| v[i]),
                    Op::Param(k) => params.get(k as usize).copied().unwrap_or(0.0),
                    Op::Const(c) => c as f32,
                    Op::Unary(op, a) => op.apply(regs[a as usize] as f64) as f32,
                    Op::Binary(op, a, b) => op.apply(regs[a as usize] as f64, regs[b as usize] as f64) as f32,
                    Op::Select(c, a, b) => {
                        if regs[c as usize] != 0.0 {
                            regs[a as usize]
                        } else {
                            regs[b as usize]
                        }
                    }
                    Op::Call(c) => {
                        let call = &self.tape.calls[c as usize];
                        let values = call.eval(|k| regs[call.inputs[k] as usize] as f64);
                        for (k, r) in call.outputs.iter().enumerate() {
                            if let Some(r) = r {
                                regs[*r as usize] = values.as_ref().map_or(f32::NAN, |v| v[k] as f32);
                            }
                        }
                        continue;
                    }
                };
                regs[instr.out as usize] = v;
            }
            for (o, &r) in out.iter_mut().zip(&self.tape.outputs) {
                o[i] = regs[r as usize];
            }
        }
    }
}
