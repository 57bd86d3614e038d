//! The surface loops of the crossing cells. Each cell's surface is built from its faces rather
//! than looked up in Lorensen's tables, which can disagree with the neighbouring cell on an
//! ambiguous face and leave a crack. On each face the surface crosses, it runs in segments
//! between the face's crossing edges; an ambiguous face (inside corners diagonal) is decided by
//! the asymptotic decider, which reads the face's four samples only, so the two cells sharing
//! the face always decide alike. The segments of a cell's faces chain into disjoint directed
//! loops ([`super::cube`]). Every segment is shared by exactly the two cells of its face, run in
//! opposite directions, and every vertex (one per crossing grid edge, shared by the four cells
//! around the edge) lies on exactly one loop in each of those cells. What becomes of the loops
//! is the mesher's [`Surface`].

use super::bits::for_each_word;
use super::cube::{tables, EDGE_CORNERS, FACE_CORNERS};
use super::join::EdgeVertices;
use super::plane::Plane;
use super::Grid;
use crate::field::Field;

/// Vertex indices of a plane's in-plane edges (x and y) by point index; meaningful only on
/// crossing edges.
pub(crate) struct EdgeIndex {
    pub(crate) x: Vec<u32>,
    pub(crate) y: Vec<u32>,
}

/// A slab of cells between two sampled planes, with the vertex indices of their crossing edges.
pub(crate) struct Slab<'a> {
    /// The slab's z, in padded indices: it lies between planes `z` and `z + 1`.
    pub(crate) z: usize,
    pub(crate) planes: [&'a Plane; 2],
    /// The in-plane edges of both planes, and the z edges between them (by point index).
    pub(crate) idx: [&'a EdgeIndex; 2],
    pub(crate) z_idx: &'a [u32],
}

/// One surface loop of a crossing cell.
pub(crate) struct CellLoop<'a> {
    /// The cell, by its lowest grid point in padded indices.
    pub(crate) cell: [usize; 3],
    /// Bit `c` is set where the cell's corner `c` is inside.
    pub(crate) case: u8,
    /// The loop's cell edges in order, numbered as in [`super::cube`].
    pub(crate) edges: &'a [u8],
    /// The vertex on each edge, numbered as in the chunk's [`EdgeVertices`].
    pub(crate) ids: &'a [u32],
}

/// What a mesher makes of the cell loops of one chunk of slabs.
pub(crate) trait Surface: Default + Send {
    /// Takes the chunk's next loop; `vertices` holds every vertex its ids name.
    fn add(&mut self, l: &CellLoop, vertices: &EdgeVertices);

    /// The triangles the loops taken so far make, for the triangle budget.
    fn triangles(&self) -> usize;

    /// Completes the chunk once its last slab's loops are in.
    fn finish<F: Field + ?Sized>(&mut self, _field: &F, _grid: &Grid, _vertices: &EdgeVertices) {}
}

impl Grid<'_> {
    /// Finds the loops of the crossing cells of `slab`, deciding their ambiguous faces, and
    /// hands them to `surface`.
    pub(crate) fn cells<S: Surface>(&self, slab: &Slab, vertices: &EdgeVertices, surface: &mut S) {
        let g = self;
        let (w, width) = (g.words, g.points[0]);
        let t = tables();
        let iso = g.iso as f64;
        let Slab { z, planes, idx, z_idx } = *slab;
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
                    for (i, &e) in l.iter().enumerate() {
                        let [c0, _] = EDGE_CORNERS[e as usize];
                        let (cx, cy, _) = corner(c0);
                        let at = cy * width + cx;
                        ids[i] = match e / 4 {
                            0 => idx[(c0 >> 2) as usize].x[at],
                            1 => idx[(c0 >> 2) as usize].y[at],
                            _ => z_idx[at],
                        };
                    }
                    surface.add(&CellLoop { cell: [x, y, z], case, edges: l, ids: &ids[..l.len()] }, vertices);
                }
            });
        }
    }
}
