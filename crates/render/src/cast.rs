//! The ray caster. Every pixel's ray is clipped to the model's box and to the kept side of the
//! cross-section plane, then sampled at depths `t_in + j * dz` (`dz` = the box's diagonal over
//! `steps`); the first sample inside (`f >= 0`, no fault) is the hit, refined by bisection
//! between it and the sample before. A ray whose very first sample is inside hits the clipping
//! face there: the cut face, or a cap where the solid leaves the box.
//!
//! [`render`] skips empty space: the image is cut into 16 x 16 pixel tiles and each tile's
//! depth range into segments; the rays of a tile through a segment lie in a frustum piece whose
//! corners' bounding box (clipped to the model's box) is conservative, so interval evaluation
//! over it tells segments that are all outside, which are not sampled. An undecided segment
//! gets the tape simplified by the choices made over it and is split into sub-segments, culled
//! the same way with the simplified tape, and so are the 4 x 4 pixel quads of the tile in each
//! sub-segment left; the simplified tape evaluates the samples of the quads left.
//! Intervals bound the f32 values the batch evaluator computes and a simplified tape computes
//! exactly those values in its box, so the samples that decide a pixel have the values
//! [`render_dense`] (every sample, the whole tape) gives them, and the two images agree.
//!
//! Where a model's intervals are too wide to cull much (HyperFun's R-functions often are), the
//! intervals cost more than they save; a thread that finds pruning leaves over half of the
//! samples marches its tiles densely instead, pruning every eighth tile to look again.
//!
//! Normals come from the gradient evaluator at the hit (the clipping face's at a cap); the
//! colour is `s[1..3]` a quarter step inside the surface (at the hit where that point is not
//! inside), clamped to 0..1 with NaN as 0, as the mesher colours its vertices.

use rayon::prelude::*;

use frep::eval::{IntervalEval, IntervalEvaluator};
use frep::interval::{Interval, LANES};
use frep::model::Model;
use frep::shape::{Bounds, Shape, SimplifiedBatch};
use frep::tape::Tape;
use frep::Cancel;

use crate::camera::{dot, length, normalize, View};
use crate::shade::Lights;
use crate::{Error, Settings, DEFAULT_COLOUR};

/// The edge of a tile, in pixels.
const TILE: usize = 16;
/// Depth segments per tile, bounded [`LANES`] at a time.
const SEGMENTS: usize = 4 * LANES;
/// Sub-segments of an undecided segment.
const SPLIT: usize = LANES;
/// The edge of the squares of pixels whose rays through a sub-segment are culled together.
const QUAD: usize = 4;
/// Quads a thread bounds before it judges whether bounding them pays.
const PROBE: usize = 256;
/// Tiles a thread prunes before it judges whether pruning pays, and how often it looks again.
const PROBE_TILES: usize = 8;
/// Bisection steps of a hit: the depth is known to `dz / 2^14`.
const BISECTIONS: usize = 14;
/// The nearest depth drawn (the viewer's near plane).
const NEAR: f64 = 0.05;
/// The largest image side.
pub const MAX_SIDE: usize = 8192;
/// The most samples along the box's diagonal.
pub const MAX_STEPS: usize = 8192;

/// A rendered image: RGB bytes, row-major from the top left, and the depth of each pixel's
/// hit along the view axis (infinite where the ray hits nothing).
#[derive(Clone, Debug)]
pub struct Frame {
    pub width: usize,
    pub height: usize,
    pub rgb: Vec<u8>,
    pub depth: Vec<f32>,
}

impl Frame {
    /// Whether each pixel shows the model.
    pub fn mask(&self) -> Vec<bool> {
        self.depth.iter().map(|d| d.is_finite()).collect()
    }

    pub fn pixel(&self, col: usize, row: usize) -> [u8; 3] {
        let i = 3 * (row * self.width + col);
        [self.rgb[i], self.rgb[i + 1], self.rgb[i + 2]]
    }
}

/// The image of `model` with interval-pruned tiles, on the current rayon pool's threads;
/// [`Error::Stopped`] once `cancel` stops.
pub fn render(model: &Model, settings: &Settings, cancel: &Cancel) -> Result<Frame, Error> {
    Tracer::new(model, settings, cancel)?.run(true)
}

/// The same image sampling every ray everywhere with the whole tape: the reference that
/// [`render`] is tested and measured against.
pub fn render_dense(model: &Model, settings: &Settings, cancel: &Cancel) -> Result<Frame, Error> {
    Tracer::new(model, settings, cancel)?.run(false)
}

/// What every tile shares: the frame, the clipping, the sample spacing and the model's shape
/// (with its pooled evaluators and the token that tiles check before each evaluation).
struct Tracer {
    view: View,
    lights: Lights,
    bounds: [[f64; 3]; 2],
    /// The unit normal `n` and offset `d` of the cut: points with `n . x > d` are cut away.
    cut: Option<([f64; 3], f64)>,
    dz: f64,
    always_prune: bool,
    background: [u8; 3],
    /// `f` and `fault`, with the attributes `s[1..3]`, `f` and `fault` for models with
    /// colours.
    shape: Shape,
}

/// A tile's pixels, row by row: colour and depth.
type TilePixels = Vec<([u8; 3], f32)>;

/// A pixel's ray: its direction, the depths where it enters and leaves what is drawn, the
/// outward normal of the face it enters through, and what it hit.
#[derive(Clone, Copy)]
struct Ray {
    dir: [f64; 3],
    t_in: f64,
    t_out: f64,
    face: [f64; 3],
    hit: Hit,
}

#[derive(Clone, Copy, PartialEq)]
enum Hit {
    /// Still to be sampled (a miss if it is still so at the end).
    Pending,
    Miss,
    /// Inside at its entry: the clipping face.
    Cap,
    /// Outside at the first depth, inside at the second.
    Bracket(f64, f64),
}

impl Ray {
    fn sample(&self, dz: f64, j: usize) -> f64 {
        self.t_in + j as f64 * dz
    }

    /// The first sample at or after depth `za`.
    fn first_from(&self, dz: f64, za: f64) -> usize {
        let mut j = if za <= self.t_in { 0 } else { ((za - self.t_in) / dz).ceil() as usize };
        while j > 0 && self.sample(dz, j - 1) >= za {
            j -= 1;
        }
        while self.sample(dz, j) < za {
            j += 1;
        }
        j
    }
}

/// A thread's evaluators and buffers.
struct Scratch {
    root: IntervalEval,
    segments: [IntervalEval; LANES],
    cached: SimplifiedBatch,
    rays: Vec<Ray>,
    quads: Vec<Quad>,
    selected: Vec<bool>,
    /// Quads bounded and culled so far by this thread, to stop bounding them where models'
    /// intervals are too wide to cull (as HyperFun's R-functions often are).
    quads_bounded: usize,
    quads_culled: usize,
    /// Tiles this thread has drawn, and of those it pruned, the samples a dense march would
    /// have taken and the samples it did take: pruning is given up where it saves too little
    /// to pay for its intervals.
    tiles: usize,
    dense_samples: usize,
    pruned_samples: usize,
    samples: Samples,
}

/// A square of a tile's rays (their indices in the tile), culled together, and its corner
/// rays.
struct Quad {
    rays: Vec<usize>,
    corners: [[f64; 3]; 4],
}

/// Points to evaluate and, for each, the ray and sample index it belongs to.
#[derive(Default)]
struct Samples {
    /// How many ray samples have been evaluated.
    taken: usize,
    owners: Vec<(usize, usize)>,
    xyz: [Vec<f32>; 3],
    /// `f`, NaN where the model faults.
    f: Vec<f32>,
}

impl Samples {
    fn clear(&mut self) {
        self.owners.clear();
        self.xyz.iter_mut().for_each(Vec::clear);
    }

    fn push(&mut self, owner: (usize, usize), p: [f64; 3]) {
        self.owners.push(owner);
        for (axis, c) in self.xyz.iter_mut().zip(p) {
            axis.push(c as f32);
        }
    }

    /// Evaluates the shape at every point with `values` (`f`, NaN where the model faults, as
    /// [`Shape::values`] gives it): whether each is inside.
    fn evaluate(
        &mut self,
        values: impl FnOnce(&[&[f32]], &mut [f32]),
    ) -> impl Iterator<Item = ((usize, usize), bool)> + '_ {
        self.f.resize(self.owners.len(), 0.0);
        let [x, y, z] = &self.xyz;
        values(&[x, y, z], &mut self.f);
        self.owners.iter().zip(&self.f).map(|(&o, &f)| (o, inside(f)))
    }
}

/// Whether a value of the shape is inside (NaN, a fault, is not).
fn inside(f: f32) -> bool {
    f >= 0.0
}

/// Whether bounds over a box show no point of it inside.
fn outside(bounds: Bounds) -> bool {
    bounds.f.hi < 0.0 || bounds.always_faults()
}

/// The f32 just below (`down`) or above an f64, with room for its rounding.
fn outward(v: f64, down: bool) -> f32 {
    let slack = 1e-9 * (1.0 + v.abs());
    let v = if down { v - slack } else { v + slack };
    let f = v as f32;
    match (down, (f as f64).partial_cmp(&v)) {
        (true, Some(std::cmp::Ordering::Greater)) => f.next_down(),
        (false, Some(std::cmp::Ordering::Less)) => f.next_up(),
        _ => f,
    }
}

impl Tracer {
    fn new(model: &Model, s: &Settings, cancel: &Cancel) -> Result<Tracer, Error> {
        let invalid = |m: &str| Error::Invalid(m.to_string());
        if s.width > MAX_SIDE || s.height > MAX_SIDE {
            return Err(Error::Invalid(format!("the image may be at most {MAX_SIDE} pixels on a side")));
        }
        if !(1..=MAX_STEPS).contains(&s.steps) {
            return Err(Error::Invalid(format!("the samples along a ray must be 1 to {MAX_STEPS}")));
        }
        let view = s.camera.view(s.width, s.height).map_err(Error::Invalid)?;
        let [lo, hi] = s.bounds;
        if !(lo.iter().chain(&hi).all(|v| v.is_finite()) && (0..3).all(|k| lo[k] < hi[k])) {
            return Err(invalid("the box must be finite with each min below its max"));
        }
        let cut = match s.cut {
            None => None,
            Some(cut) => {
                let n = normalize(cut.normal)
                    .ok_or_else(|| invalid("the plane's normal must be a finite, non-zero vector"))?;
                if !cut.point.iter().all(|c| c.is_finite()) {
                    return Err(invalid("the plane's point must be finite"));
                }
                Some((n, dot(n, cut.point)))
            }
        };
        let tape = |roots: &[frep::ir::NodeId]| Tape::new(&model.ctx, roots);
        let mut shape =
            Shape::new(tape(&[model.f(), model.fault()])).with_params(&s.params).with_cancel(cancel.clone());
        if model.s_dim >= 3 {
            let attributes = model.s();
            shape =
                shape.with_attributes(tape(&[attributes[0], attributes[1], attributes[2], model.f(), model.fault()]));
        }
        Ok(Tracer {
            view,
            lights: Lights::new(&view),
            bounds: s.bounds,
            cut,
            dz: length(std::array::from_fn(|k| hi[k] - lo[k])) / s.steps as f64,
            always_prune: s.always_prune,
            background: s.background,
            shape,
        })
    }

    /// Whether the render's token has stopped.
    fn stopped(&self) -> bool {
        self.shape.cancel().is_cancelled()
    }

    fn run(&self, prune: bool) -> Result<Frame, Error> {
        let (w, h) = (self.view.width, self.view.height);
        let tiles: Vec<[usize; 4]> = (0..h.div_ceil(TILE))
            .flat_map(|ty| (0..w.div_ceil(TILE)).map(move |tx| (tx * TILE, ty * TILE)))
            .map(|(x, y)| [x, y, TILE.min(w - x), TILE.min(h - y)])
            .collect();
        let scratch = || Scratch {
            root: self.shape.interval(),
            segments: Default::default(),
            cached: SimplifiedBatch::default(),
            rays: Vec::new(),
            quads: Vec::new(),
            selected: Vec::new(),
            quads_bounded: 0,
            quads_culled: 0,
            tiles: 0,
            dense_samples: 0,
            pruned_samples: 0,
            samples: Samples::default(),
        };
        let pieces: Vec<Option<TilePixels>> = tiles
            .par_iter()
            .map_init(scratch, |s, &tile| (!self.stopped()).then(|| self.tile(s, tile, prune)))
            .collect();
        // A tile stopped part way is unfinished too.
        if self.stopped() {
            return Err(Error::Stopped);
        }
        let mut frame = Frame { width: w, height: h, rgb: vec![0; 3 * w * h], depth: vec![f32::INFINITY; w * h] };
        for (&[x, y, tw, _], piece) in tiles.iter().zip(pieces) {
            for (i, (rgb, depth)) in piece.ok_or(Error::Stopped)?.into_iter().enumerate() {
                let at = (y + i / tw) * w + x + i % tw;
                frame.rgb[3 * at..3 * at + 3].copy_from_slice(&rgb);
                frame.depth[at] = depth;
            }
        }
        Ok(frame)
    }

    /// The pixels of the tile at (`x`, `y`) of `w` x `h` pixels, row by row.
    fn tile(&self, s: &mut Scratch, [x, y, w, h]: [usize; 4], prune: bool) -> TilePixels {
        s.rays.clear();
        for row in y..y + h {
            for col in x..x + w {
                s.rays.push(self.clip(self.view.ray(col, row)));
            }
        }
        let drawn = s.rays.iter().filter(|r| r.hit == Hit::Pending);
        let (zmin, zmax) = drawn.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), r| (a.min(r.t_in), b.max(r.t_out)));
        if zmin <= zmax {
            // Pruning is worth its intervals where it leaves under half of the samples; a
            // thread that finds otherwise marches densely, looking again every few tiles.
            let pays = self.always_prune
                || s.tiles < PROBE_TILES
                || 2 * s.pruned_samples < s.dense_samples
                || s.tiles.is_multiple_of(PROBE_TILES);
            s.tiles += 1;
            if prune && pays {
                let dense: f64 =
                    s.rays.iter().filter(|r| r.hit == Hit::Pending).map(|r| (r.t_out - r.t_in) / self.dz + 1.0).sum();
                s.dense_samples += dense as usize;
                let before = s.samples.taken;
                self.prune(s, [x, y, w, h], zmin, zmax);
                s.pruned_samples += s.samples.taken - before;
            } else {
                self.march(
                    &mut s.rays,
                    None,
                    &mut s.samples,
                    |vars, out| self.shape.values(vars, out),
                    zmin,
                    zmax,
                    true,
                );
            }
        }
        self.finish(s)
    }

    /// The ray along `dir` clipped to the box and to the kept side of the cut.
    fn clip(&self, dir: [f64; 3]) -> Ray {
        let eye = self.view.eye;
        let [lo, hi] = self.bounds;
        let mut ray = Ray {
            dir,
            t_in: NEAR,
            t_out: f64::INFINITY,
            face: normalize(dir.map(|c| -c)).unwrap_or([0.0; 3]),
            hit: Hit::Pending,
        };
        for k in 0..3 {
            if dir[k] == 0.0 {
                if eye[k] < lo[k] || eye[k] > hi[k] {
                    ray.hit = Hit::Miss;
                }
                continue;
            }
            let (a, b) = ((lo[k] - eye[k]) / dir[k], (hi[k] - eye[k]) / dir[k]);
            if a.min(b) > ray.t_in {
                ray.t_in = a.min(b);
                ray.face = [0.0; 3];
                ray.face[k] = -dir[k].signum();
            }
            ray.t_out = ray.t_out.min(a.max(b));
        }
        if let Some((n, d)) = self.cut {
            let (a, b) = (dot(n, dir), d - dot(n, eye));
            if a > 0.0 {
                ray.t_out = ray.t_out.min(b / a);
            } else if a < 0.0 && b / a > ray.t_in {
                ray.t_in = b / a;
                ray.face = n;
            } else if a == 0.0 && b < 0.0 {
                ray.hit = Hit::Miss;
            }
        }
        // NaN depths (a degenerate ray) miss too.
        if ray.t_in.is_nan() || ray.t_out.is_nan() || ray.t_in > ray.t_out {
            ray.hit = Hit::Miss;
        }
        ray
    }

    /// The box of the points of rays between the tile's `corners` at depths `za..=zb`, within
    /// the model's box; `None` if there are none.
    fn piece(&self, corners: &[[f64; 3]; 4], za: f64, zb: f64) -> Option<[Interval; 3]> {
        let [blo, bhi] = self.bounds;
        let mut bounds = [[f64::INFINITY, f64::NEG_INFINITY]; 3];
        for dir in corners {
            for z in [za, zb] {
                let p = self.view.at(*dir, z);
                for k in 0..3 {
                    bounds[k] = [bounds[k][0].min(p[k]), bounds[k][1].max(p[k])];
                }
            }
        }
        let mut out = [Interval::new(0.0, 0.0); 3];
        for k in 0..3 {
            let (lo, hi) = (bounds[k][0].max(blo[k]), bounds[k][1].min(bhi[k]));
            if lo > hi {
                return None;
            }
            out[k] = Interval::new(outward(lo, true), outward(hi, false));
        }
        Some(out)
    }

    /// Depth segment `k` of `n` between `za` and `zb`, as its two ends.
    fn split(za: f64, zb: f64, k: usize, n: usize) -> (f64, f64) {
        let at = |i: usize| if i == n { zb } else { za + (zb - za) * i as f64 / n as f64 };
        (at(k), at(k + 1))
    }

    /// Samples the tile's rays over the segments that intervals leave undecided, front to
    /// back, until every ray has hit or left.
    fn prune(&self, s: &mut Scratch, [x, y, w, h]: [usize; 4], zmin: f64, zmax: f64) {
        let corners = |x0: usize, y0: usize, x1: usize, y1: usize| {
            [(x0, y0), (x1, y0), (x0, y1), (x1, y1)].map(|(c, r)| self.view.ray(c, r))
        };
        let tile = corners(x, y, x + w - 1, y + h - 1);
        s.quads.clear();
        for qy in (0..h).step_by(QUAD) {
            for qx in (0..w).step_by(QUAD) {
                let (qw, qh) = (QUAD.min(w - qx), QUAD.min(h - qy));
                let rays = (qy..qy + qh).flat_map(|r| (qx..qx + qw).map(move |c| r * w + c)).collect();
                s.quads.push(Quad { rays, corners: corners(x + qx, y + qy, x + qx + qw - 1, y + qy + qh - 1) });
            }
        }
        for group in (0..SEGMENTS).step_by(LANES) {
            if self.stopped() || !s.rays.iter().any(|r| r.hit == Hit::Pending) {
                return;
            }
            let ends: [(f64, f64); LANES] = std::array::from_fn(|lane| Self::split(zmin, zmax, group + lane, SEGMENTS));
            let undecided = self.bound(&mut s.root, ends.map(|(a, b)| self.piece(&tile, a, b)));
            let mut targets: Vec<(usize, &mut IntervalEval)> =
                s.segments.iter_mut().enumerate().filter(|(lane, _)| undecided[*lane]).collect();
            s.root.simplify_lanes(&mut targets);
            for lane in (0..LANES).filter(|&lane| undecided[lane]) {
                let (za, zb) = ends[lane];
                let subs: [(f64, f64); SPLIT] = std::array::from_fn(|m| Self::split(za, zb, m, SPLIT));
                let segment = &mut s.segments[lane];
                let left = self.bound(segment, subs.map(|(a, b)| self.piece(&tile, a, b)));
                for (m, &(a, b)) in subs.iter().enumerate().filter(|(m, _)| left[*m]) {
                    // Quads are bounded while they pay: at first, where a tenth of them were
                    // culled, and now and then to look again.
                    let (bounded, culled) = (s.quads_bounded, s.quads_culled);
                    let bound_quads = bounded < PROBE || culled * 10 >= bounded || (bounded / PROBE).is_multiple_of(16);
                    if !bound_quads {
                        s.quads_bounded += 1;
                    } else if !self.select(
                        segment,
                        &s.quads,
                        &s.rays,
                        a,
                        b,
                        &mut s.selected,
                        (&mut s.quads_bounded, &mut s.quads_culled),
                    ) {
                        continue;
                    }
                    let last = group + lane == SEGMENTS - 1 && m == SPLIT - 1;
                    let selected = bound_quads.then_some(s.selected.as_slice());
                    let cached = &mut s.cached;
                    let values =
                        |vars: &[&[f32]], out: &mut [f32]| self.shape.simplified_values(segment, cached, vars, out);
                    self.march(&mut s.rays, selected, &mut s.samples, values, a, b, last);
                }
            }
        }
    }

    /// Bounds the model with `eval` over each box (a lane each): whether each may hold a
    /// point inside (`false` for no box).
    fn bound(&self, eval: &mut IntervalEval, boxes: [Option<[Interval; 3]>; LANES]) -> [bool; LANES] {
        let Some(any) = boxes.iter().flatten().next().copied() else { return [false; LANES] };
        // Lanes without a box are evaluated over another and ignored.
        let filled = boxes.map(|b| b.unwrap_or(any));
        let views: [&[Interval]; LANES] = filled.each_ref().map(|b| b.as_slice());
        self.shape.bound_lanes(eval, &views);
        std::array::from_fn(|lane| boxes[lane].is_some() && !outside(self.shape.lane_bounds(eval, lane)))
    }

    /// Marks in `selected` the pending rays of the quads whose frustum pieces at depths
    /// `za..=zb` `eval` cannot show empty, counting the quads bounded and culled; whether
    /// there are any.
    #[allow(clippy::too_many_arguments)]
    fn select(
        &self,
        eval: &mut IntervalEval,
        quads: &[Quad],
        rays: &[Ray],
        za: f64,
        zb: f64,
        selected: &mut Vec<bool>,
        (bounded, culled): (&mut usize, &mut usize),
    ) -> bool {
        selected.clear();
        selected.resize(rays.len(), false);
        let live: Vec<&Quad> = quads.iter().filter(|q| q.rays.iter().any(|&i| rays[i].hit == Hit::Pending)).collect();
        let mut any = false;
        for chunk in live.chunks(LANES) {
            let boxes = std::array::from_fn(|lane| chunk.get(lane).and_then(|q| self.piece(&q.corners, za, zb)));
            for (quad, kept) in chunk.iter().zip(self.bound(eval, boxes)) {
                *bounded += 1;
                *culled += !kept as usize;
                if kept {
                    quad.rays.iter().for_each(|&i| selected[i] = true);
                    any = true;
                }
            }
        }
        any
    }

    /// Evaluates with `values` the samples of the pending rays (those `selected`, if given) at
    /// depths `za..zb` (`..=zb` if `closed`), and records the hits.
    #[allow(clippy::too_many_arguments)]
    fn march(
        &self,
        rays: &mut [Ray],
        selected: Option<&[bool]>,
        samples: &mut Samples,
        values: impl FnOnce(&[&[f32]], &mut [f32]),
        za: f64,
        zb: f64,
        closed: bool,
    ) {
        samples.clear();
        if self.stopped() {
            return;
        }
        let chosen = |i: usize| selected.is_none_or(|s| s[i]);
        for (i, ray) in rays.iter().enumerate().filter(|(i, r)| r.hit == Hit::Pending && chosen(*i)) {
            let mut j = ray.first_from(self.dz, za);
            loop {
                let z = ray.sample(self.dz, j);
                if z > ray.t_out || z > zb || (z == zb && !closed) {
                    break;
                }
                samples.push((i, j), self.view.at(ray.dir, z));
                j += 1;
            }
        }
        if samples.owners.is_empty() {
            return;
        }
        samples.taken += samples.owners.len();
        for ((i, j), hit) in samples.evaluate(values) {
            let ray = &mut rays[i];
            if hit && ray.hit == Hit::Pending {
                ray.hit =
                    if j == 0 { Hit::Cap } else { Hit::Bracket(ray.sample(self.dz, j - 1), ray.sample(self.dz, j)) };
            }
        }
    }

    /// Refines the hits, takes their normals and colours, and shades the tile's pixels.
    fn finish(&self, s: &mut Scratch) -> TilePixels {
        let samples = &mut s.samples;
        for _ in 0..BISECTIONS {
            samples.clear();
            for (i, ray) in s.rays.iter().enumerate() {
                if let Hit::Bracket(a, b) = ray.hit {
                    samples.push((i, 0), self.view.at(ray.dir, (a + b) / 2.0));
                }
            }
            if samples.owners.is_empty() || self.stopped() {
                break;
            }
            for ((i, _), hit) in samples.evaluate(|vars, out| self.shape.values(vars, out)) {
                if let Hit::Bracket(a, b) = &mut s.rays[i].hit {
                    let mid = (*a + *b) / 2.0;
                    if hit {
                        *b = mid;
                    } else {
                        *a = mid;
                    }
                }
            }
        }
        let depth = |r: &Ray| match r.hit {
            Hit::Cap => Some(r.t_in),
            Hit::Bracket(_, b) => Some(b),
            _ => None,
        };
        let hits: Vec<usize> = (0..s.rays.len()).filter(|&i| depth(&s.rays[i]).is_some()).collect();
        let points: Vec<[f64; 3]> =
            hits.iter().map(|&i| self.view.at(s.rays[i].dir, depth(&s.rays[i]).unwrap())).collect();
        let coords =
            |pts: &[[f64; 3]]| -> [Vec<f32>; 3] { std::array::from_fn(|k| pts.iter().map(|p| p[k] as f32).collect()) };
        let xyz = coords(&points);
        let mut grads = vec![[0f32; 3]; hits.len()];
        self.shape.gradients(&[&xyz[0], &xyz[1], &xyz[2]], &mut grads);
        let normals: Vec<[f64; 3]> = hits
            .iter()
            .zip(&grads)
            .map(|(&i, g)| {
                let ray = &s.rays[i];
                let surface = normalize(g.map(|d| -d as f64));
                match (ray.hit, surface) {
                    (Hit::Bracket(..), Some(n)) => n,
                    _ => ray.face,
                }
            })
            .collect();
        let albedo = self.colours(s, &hits, &points, &normals);
        let mut out = vec![(self.background, f32::INFINITY); s.rays.len()];
        for (k, &i) in hits.iter().enumerate() {
            let ray = &s.rays[i];
            out[i] = (self.lights.shade(albedo[k], normals[k], ray.dir), depth(ray).unwrap() as f32);
        }
        out
    }

    /// The sRGB colour (0..1) of each hit: `s[1..3]` a little inside, else at the hit.
    fn colours(&self, s: &mut Scratch, hits: &[usize], points: &[[f64; 3]], normals: &[[f64; 3]]) -> Vec<[f32; 3]> {
        if !self.shape.has_attributes() {
            return vec![DEFAULT_COLOUR.map(|c| c as f32 / 255.0); hits.len()];
        }
        let n = hits.len();
        let inset = self.dz / 4.0;
        let mut xyz: [Vec<f32>; 3] = Default::default();
        for (k, &i) in hits.iter().enumerate() {
            let ray = &s.rays[i];
            // Into the solid: against the outward normal, or on along the ray behind a face.
            let along =
                if ray.hit == Hit::Cap { normalize(ray.dir).unwrap_or([0.0; 3]) } else { normals[k].map(|c| -c) };
            for axis in 0..3 {
                xyz[axis].push((points[k][axis] + inset * along[axis]) as f32);
            }
        }
        for p in points {
            for axis in 0..3 {
                xyz[axis].push(p[axis] as f32);
            }
        }
        let mut out: [Vec<f32>; 5] = std::array::from_fn(|_| vec![0.0; 2 * n]);
        let [r, g, b, f, fault] = &mut out;
        self.shape.attributes(&[&xyz[0], &xyz[1], &xyz[2]], &mut [r, g, b, f, fault]);
        (0..n)
            .map(|k| {
                let at = if out[3][k] >= 0.0 && out[4][k] == 0.0 { k } else { n + k };
                std::array::from_fn(|c| {
                    let v = out[c][at];
                    if v.is_nan() {
                        0.0
                    } else {
                        v.clamp(0.0, 1.0)
                    }
                })
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn outward_rounding_contains_the_value() {
        for v in [0.1f64, -0.1, 3.0, -7.25, 1e-30, 12345.678] {
            assert!((outward(v, true) as f64) < v && (outward(v, false) as f64) > v, "{v}");
        }
    }

    #[test]
    fn the_first_sample_from_a_depth() {
        let ray = Ray { dir: [0.0, 0.0, 1.0], t_in: 1.0, t_out: 9.0, face: [0.0; 3], hit: Hit::Pending };
        assert_eq!(ray.first_from(0.5, 0.0), 0);
        assert_eq!(ray.first_from(0.5, 2.0), 2);
        assert_eq!(ray.first_from(0.5, 2.1), 3);
        assert_eq!(ray.first_from(0.1, 1.3), 3);
        assert!(ray.sample(0.1, ray.first_from(0.1, 1.3)) >= 1.3);
    }
}
