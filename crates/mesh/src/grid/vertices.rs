//! Vertices on crossing edges. Each crossing edge's vertex starts from a regula-falsi (Illinois)
//! search of [`REFINE_STEPS`] field evaluations along the edge, batched per slab and field, and
//! is kept a margin away from the edge's corners, so vertices never coincide (a sample exactly
//! at `iso` counts as inside): four f32 steps at the box's largest coordinate, about 1e-4 of a
//! cell for a box near the origin, and an error where that would exceed
//! [`super::MAX_EDGE_MARGIN`]. Normals are `-grad f`, normalised (the edge direction where the
//! gradient is zero or not finite). Colours, where the field has them, are evaluated a
//! sixteenth of a cell inside the surface along `+grad f`, or at the inside end of the edge's
//! last bracket where that point is not inside.

use std::ops::Range;

use super::block_fields::{BlockFields, Key};
use super::plane::Points;
use super::Grid;
use crate::field::Field;

/// Field evaluations spent placing each vertex along its edge.
pub const REFINE_STEPS: usize = 5;

/// Vertices with their normals and, where the field has them, colours.
#[derive(Default)]
pub(crate) struct Vertices {
    pub(crate) positions: Vec<[f32; 3]>,
    pub(crate) normals: Vec<[f32; 3]>,
    pub(crate) colors: Vec<[f32; 3]>,
}

/// A vertex to place on a crossing edge along `axis`: from its inside corner `a` to its
/// outside corner, whose coordinate on the axis is `b`, with `f - iso` at both.
pub(crate) struct Job {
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
    /// The job of the edge along `axis` from padded point `p` of `grid`, whose ends have
    /// values `va` and `vb`.
    pub(crate) fn new(grid: &Grid, va: f32, vb: f32, p: [usize; 3], axis: usize, padding: bool) -> Job {
        let g = grid;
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

/// `v` scaled to unit length, or `None` where it has no finite length.
pub(crate) fn normalize(v: [f64; 3]) -> Option<[f32; 3]> {
    let len = v.iter().map(|c| c * c).sum::<f64>().sqrt();
    (len > 0.0 && len.is_finite()).then(|| v.map(|c| (c / len) as f32))
}

/// Buffers a chunk reuses from one batch of vertices to the next.
#[derive(Default)]
pub(crate) struct PlaceScratch {
    pts: Points,
    at: Points,
    /// The jobs that are not padding with their fields' keys, and their groups by key.
    keyed: Vec<u64>,
    groups: Vec<(Key, Range<usize>)>,
    /// Each job's index in `inner`.
    slot: Vec<usize>,
    /// The jobs that are not padding, their brackets, and the points probed.
    inner: Vec<usize>,
    brackets: Vec<Bracket>,
    ts: Vec<f64>,
    /// Gradients, then colours.
    vectors: Vec<[f32; 3]>,
}

impl Grid<'_> {
    /// Places the vertices of `jobs` and appends them, with normals and colours, to `out`.
    /// The jobs that are not padding are refined in groups by the field they are evaluated
    /// on (see [`Grid::edge_key`]): its own block's where `blocks` holds it.
    pub(crate) fn place<F: Field + ?Sized>(
        &self,
        field: &F,
        blocks: &BlockFields,
        jobs: &[Job],
        out: &mut Vertices,
        s: &mut PlaceScratch,
    ) {
        let g = self;
        let iso = g.iso as f64;
        // Keys above, job indices below 32 bits, to sort by key.
        s.keyed.clear();
        for (j, job) in jobs.iter().enumerate().filter(|(_, job)| !job.padding) {
            let key = match g.edge_key(blocks, job.p, job.axis) {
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
                match g.part(blocks, *key) {
                    Some(part) => s.pts.eval_range(part, range.clone()),
                    None => s.pts.eval_range(field, range.clone()),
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
            match g.part(blocks, *key) {
                Some(part) => part.gradient_batch(xs, ys, zs, step, out),
                None => field.gradient_batch(xs, ys, zs, step, out),
            }
        }
        for (&j, grad) in s.inner.iter().zip(&s.vectors) {
            if let Some(n) = normalize(grad.map(|c| -(c as f64))) {
                out.normals[start + j] = n;
            }
        }
        if !field.has_color() {
            return;
        }
        // Colour just inside the surface, or at the bracket's inside end where that is not
        // inside; padding vertices take the colour of their inside corner.
        s.pts.clear();
        for &j in &s.inner {
            let (p, n) = (out.positions[start + j], out.normals[start + j]);
            s.pts.push(std::array::from_fn(|k| p[k] - n[k] * (g.cell / 16.0) as f32));
        }
        s.pts.eval(field);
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
        field.color_batch(&s.at.xs, &s.at.ys, &s.at.zs, &mut s.vectors);
        out.colors.extend(s.vectors.iter().map(|c| c.map(|v| if v.is_nan() { 0.0 } else { v.clamp(0.0, 1.0) })));
    }
}
