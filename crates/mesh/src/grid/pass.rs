//! The pass over the grid. Z slabs are split into chunks run in parallel, starting on layers
//! of blocks so that no two make the same layer's block fields; the planes where chunks meet
//! are evaluated once, before, and shared, and vertices are numbered in slab order, so the
//! result is the same for any number of threads. Each chunk samples its planes, places the
//! vertices of their crossing edges, and hands its cells' loops to the mesher's [`Surface`].
//! Cancellation is checked between slabs, and a [`Progress`] counts the slabs done.

use std::sync::atomic::{AtomicUsize, Ordering};

use frep::Cancel;
use rayon::prelude::*;

use super::bits::{for_each_bit, row_bit_shift};
use super::block_fields::BlockFields;
use super::cells::{EdgeIndex, Slab, Surface};
use super::join::{EdgeVertices, NEXT_CHUNK};
use super::plane::{Plane, PlaneScratch};
use super::vertices::{Job, PlaceScratch};
use super::{Grid, BLOCK};
use crate::field::Field;
use crate::Error;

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

    pub(crate) fn start(&self, total: usize) {
        self.done.store(0, Ordering::Relaxed);
        self.total.store(total, Ordering::Relaxed);
    }

    pub(crate) fn advance(&self) {
        self.done.fetch_add(1, Ordering::Relaxed);
    }
}

/// What one chunk of slabs produced: its vertices and what its surface made of its loops.
#[derive(Default)]
pub(crate) struct Chunk<S> {
    pub(crate) vertices: EdgeVertices,
    pub(crate) surface: S,
}

/// Buffers a chunk reuses from slab to slab, and the fields of its current layers' blocks.
#[derive(Default)]
struct Scratch<'g> {
    blocks: BlockFields<'g>,
    plane: PlaneScratch,
    place: PlaceScratch,
}

/// Runs the pass of `field` over `grid`, giving each chunk's vertices and surface in slab
/// order. Fails once the surfaces' triangles exceed `limit` or `cancel` is raised: it is polled
/// between slabs and once all are done, so a cancellation raised before then always gives
/// [`Error::Cancelled`]. Runs on the current rayon pool.
pub(crate) fn run<F: Field + ?Sized, S: Surface>(
    field: &F,
    grid: &Grid,
    cancel: &Cancel,
    limit: usize,
    progress: Option<&Progress>,
) -> Result<Vec<Chunk<S>>, Error> {
    let slabs = grid.slabs();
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
                grid.sample_plane(field, z, &mut plane, &BlockFields::default(), &mut PlaneScratch::default());
            }
            plane
        })
        .collect();
    cancel.check()?;
    let triangles = AtomicUsize::new(0);
    let ctx = Ctx { field, grid, cancel, triangles: &triangles, limit, progress };
    let parts: Vec<Chunk<S>> = (0..chunks)
        .into_par_iter()
        .map(|c| ctx.chunk(start(c), start(c + 1), &planes[c], &planes[c + 1]))
        .collect::<Result<_, _>>()?;
    drop(planes);
    // A field may stop evaluating once cancelled (reading NaN); the last slabs must not pass.
    cancel.check()?;
    Ok(parts)
}

struct Ctx<'a, F: ?Sized> {
    field: &'a F,
    grid: &'a Grid<'a>,
    cancel: &'a Cancel,
    triangles: &'a AtomicUsize,
    limit: usize,
    progress: Option<&'a Progress>,
}

impl<F: Field + ?Sized> Ctx<'_, F> {
    /// Meshes the cells of slabs `za..zb`, given their bounding planes.
    fn chunk<S: Surface>(&self, za: usize, zb: usize, first: &Plane, last: &Plane) -> Result<Chunk<S>, Error> {
        let g = self.grid;
        let n = g.points[0] * g.points[1];
        let index = || EdgeIndex { x: vec![0; n], y: vec![0; n] };
        let (mut lo_idx, mut hi_idx, mut z_idx) = (index(), index(), vec![0u32; n]);
        let mut out = Chunk::<S>::default();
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
        g.place(self.field, &scratch.blocks, &jobs, &mut out.vertices.own, &mut scratch.place);
        for z in za..zb {
            self.cancel.check()?;
            g.prepare(&mut scratch.blocks, layers(z.max(1) - 1, z));
            if z + 1 == zb {
                hi = last.clone();
            } else {
                g.sample_plane(self.field, z + 1, &mut hi, &scratch.blocks, &mut scratch.plane);
            }
            jobs.clear();
            let base = out.vertices.own.positions.len() as u32;
            self.z_edges(&lo, &hi, z, &mut z_idx, base, &mut jobs);
            if z + 1 < zb {
                self.plane_edges(&hi, z + 1, &mut hi_idx, base + jobs.len() as u32, &mut jobs);
                g.place(self.field, &scratch.blocks, &jobs, &mut out.vertices.own, &mut scratch.place);
            } else {
                // The next chunk owns the last plane's vertices; place copies for this chunk's cells.
                g.place(self.field, &scratch.blocks, &jobs, &mut out.vertices.own, &mut scratch.place);
                jobs.clear();
                self.plane_edges(&hi, z + 1, &mut hi_idx, NEXT_CHUNK, &mut jobs);
                g.place(self.field, &scratch.blocks, &jobs, &mut out.vertices.next, &mut scratch.place);
            }
            let before = out.surface.triangles();
            let slab = Slab { z, planes: [&lo, &hi], idx: [&lo_idx, &hi_idx], z_idx: &z_idx };
            g.cells(&slab, &out.vertices, &mut out.surface);
            let added = out.surface.triangles() - before;
            if self.triangles.fetch_add(added, Ordering::Relaxed) + added > self.limit {
                return Err(Error::TooManyTriangles { limit: self.limit });
            }
            if let Some(p) = self.progress {
                p.advance();
            }
            std::mem::swap(&mut lo, &mut hi);
            std::mem::swap(&mut lo_idx, &mut hi_idx);
        }
        out.surface.finish(self.field, g, &out.vertices);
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
                    jobs.push(Job::new(g, plane.value(g, x, y), plane.value(g, x + 1, y), [x, y, z], 0, padding));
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
                        jobs.push(Job::new(g, plane.value(g, x, y), plane.value(g, x, y + 1), [x, y, z], 1, padding));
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
                    jobs.push(Job::new(g, lo.value(g, x, y), hi.value(g, x, y), [x, y, z], 2, padding));
                },
            );
        }
    }
}
