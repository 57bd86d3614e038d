//! Dual contouring on the marching-cubes grid: a mesh whose vertices sit inside the cells, so
//! it keeps a model's sharp edges and corners where marching cubes cuts them off.
//!
//! **Scheme.** The pass over the interval-pruned grid (`crate::grid`), which marching cubes
//! ([`crate::mc`]) runs too, places a vertex on each crossing edge (the Hermite data: a point on
//! the surface, and the normal from the field's gradient) and finds each crossing cell's
//! surface loops, which this module records as [`CellLoops`]; instead of triangulating the
//! loops, it gives every loop one vertex and every crossing edge one quad, joining the vertices
//! of the loops that contain the edge in the four cells around it. A cell holding
//! two sheets of the surface has two loops, so it gets two vertices: one vertex per cell would
//! pinch them together.
//!
//! **Vertices.** A loop's vertex minimises the quadratic error to the tangent planes at its
//! edges' points, solved by an eigendecomposition of the 3x3 normal equations with the
//! directions of eigenvalues under [`TRUNCATION`] of the largest left at the points' mean (a
//! flat patch gives the mean moved onto its plane, a crease a point on the crease nearest the
//! mean, a corner the corner), then clamped into the box of the edges' points, which keeps a
//! bad fit near its data, and a vertex margin inside the cell's faces. Two loops of one cell
//! whose vertices come within [`SHEET_GAP`] of a cell (sheets meeting near a saddle) take their
//! points' means instead, so the sheets stay apart. The normal is the mean of the loop's edge
//! normals; the colour is sampled a sixteenth of a cell inside along it, or is the mean of the
//! loop's edge colours (sampled inside by marching cubes) where that point is not inside.
//!
//! **Guarantees.** The mesh is the dual of the marching-cubes mesh, which is a closed oriented
//! 2-manifold for any samples: each crossing edge's quad winds around the edge with the normal
//! pointing from its inside corner to its outside one, and every side of a quad is shared with
//! exactly one other quad. The one exception is a face whose two surface segments belong to
//! the same loop in both cells that share it (a tunnel through both cells): the two vertices
//! would be joined by one side of four quads, so each segment there gets a vertex of its own on
//! the face, at its middle, and the four quads become pentagons, fanned from it. Each quad is
//! split along the diagonal whose triangles both face the quad's outward axis; as its vertices
//! lie strictly inside the four cells around the edge, one always does, so no triangle of a
//! quad has zero area. What dual contouring does not promise: triangles may fold or intersect
//! near features thinner than a cell, since vertices are placed per cell (the tests check the
//! connectivity alone on random samples, and everything on smooth and sharp models).

use std::collections::HashMap;
use std::ops::Range;

use rayon::prelude::*;

use crate::field::Field;
use crate::grid::cells::{CellLoop, Surface};
use crate::grid::cube::{EDGE_CORNERS, EDGE_FACES};
use crate::grid::join::{concat, joined_id, joined_vertices, offsets, EdgeVertices};
use crate::grid::pass::Chunk;
use crate::grid::vertices::{normalize, Vertices};
use crate::{Error, Mesh};

/// Eigenvalues of the quadratic error below this fraction of the largest are treated as zero.
pub const TRUNCATION: f64 = 0.05;

/// The least distance, in cells, between the vertices of two sheets in one cell before they
/// are moved apart.
pub const SHEET_GAP: f64 = 0.1;

/// Flags, in a loop edge's number, an edge whose lower corner is inside.
const LOWER_INSIDE: u8 = 16;

/// The surface loops of the crossing cells, as the pass finds them, loop after loop.
#[derive(Default)]
pub(crate) struct CellLoops {
    /// The marching-cubes vertex on each loop edge.
    ids: Vec<u32>,
    /// The cell edge number of each loop edge, with [`LOWER_INSIDE`].
    edges: Vec<u8>,
    /// Where each loop's edges end.
    ends: Vec<u32>,
    /// Each loop's cell, by its lowest grid point in padded indices.
    cells: Vec<[u32; 3]>,
}

impl Surface for CellLoops {
    fn add(&mut self, l: &CellLoop, _: &EdgeVertices) {
        self.ids.extend_from_slice(l.ids);
        let lower_inside = |e: u8| l.case >> EDGE_CORNERS[e as usize][0] & 1 == 1;
        self.edges.extend(l.edges.iter().map(|&e| if lower_inside(e) { e | LOWER_INSIDE } else { e }));
        self.ends.push(self.ids.len() as u32);
        self.cells.push(l.cell.map(|c| c as u32));
    }

    /// The triangles the loops will make: a quad per edge, and each edge is in four loops.
    fn triangles(&self) -> usize {
        self.ids.len() / 2
    }
}

impl CellLoops {
    fn len(&self) -> usize {
        self.ends.len()
    }

    fn range(&self, k: usize) -> Range<usize> {
        let start = if k == 0 { 0 } else { self.ends[k - 1] as usize };
        start..self.ends[k] as usize
    }

    /// The parts' loops in order, vertex ids mapped by `id(part, id)`.
    fn concat(parts: &[&CellLoops], id: impl Fn(usize, u32) -> u32 + Sync) -> CellLoops {
        let mut offsets = Vec::with_capacity(parts.len());
        let mut total = 0u32;
        for p in parts {
            offsets.push(total);
            total += p.ids.len() as u32;
        }
        CellLoops {
            ids: concat(&parts.iter().map(|p| &p.ids[..]).collect::<Vec<_>>(), id),
            edges: concat(&parts.iter().map(|p| &p.edges[..]).collect::<Vec<_>>(), |_, e| e),
            ends: concat(&parts.iter().map(|p| &p.ends[..]).collect::<Vec<_>>(), |c, end| offsets[c] + end),
            cells: concat(&parts.iter().map(|p| &p.cells[..]).collect::<Vec<_>>(), |_, c| c),
        }
    }
}

/// The grid's geometry as far as vertex placement needs it.
pub(crate) struct Cells<'a> {
    /// Grid point coordinates per axis, in padded indices.
    pub(crate) coords: &'a [Vec<f32>; 3],
    /// The least distance of a vertex from a cell face, in cells.
    pub(crate) margin: f64,
    pub(crate) cell: f64,
    pub(crate) iso: f32,
}

impl Cells<'_> {
    /// `x` clamped into the box of the loop's edge points, which lies in `cell`, and a vertex
    /// margin inside the cell's faces.
    fn clamp(&self, cell: [u32; 3], points: &[[f64; 3]], x: [f64; 3]) -> [f32; 3] {
        let inset = self.margin * self.cell;
        std::array::from_fn(|a| {
            let c = cell[a] as usize;
            let lo = points.iter().map(|p| p[a]).fold(f64::INFINITY, f64::min).max(self.coords[a][c] as f64 + inset);
            let hi =
                points.iter().map(|p| p[a]).fold(f64::NEG_INFINITY, f64::max).min(self.coords[a][c + 1] as f64 - inset);
            x[a].clamp(lo.min(hi), hi) as f32
        })
    }
}

/// Where a cell holds several loops (sheets of the surface passing close by, as at a saddle)
/// and two of their vertices fall within [`SHEET_GAP`] of a cell, they move to their loops'
/// mean points, so the sheets do not touch.
fn separate_sheets(hermite: &Mesh, loops: &CellLoops, cells: &Cells, positions: &mut [[f32; 3]]) {
    let gap = SHEET_GAP * cells.cell;
    let mut start = 0;
    while start < loops.len() {
        // A cell's loops are consecutive.
        let end = (start..loops.len()).find(|&k| loops.cells[k] != loops.cells[start]).unwrap_or(loops.len());
        for i in start..end {
            for j in i + 1..end {
                let d = (0..3).map(|a| (positions[i][a] as f64 - positions[j][a] as f64).powi(2)).sum::<f64>();
                if d.sqrt() < gap {
                    for k in [i, j] {
                        let points: Vec<[f64; 3]> = loops.ids[loops.range(k)]
                            .iter()
                            .map(|&v| hermite.positions[v as usize].map(|c| c as f64))
                            .collect();
                        let mean =
                            std::array::from_fn(|a| points.iter().map(|p| p[a]).sum::<f64>() / points.len() as f64);
                        positions[k] = cells.clamp(loops.cells[k], &points, mean);
                    }
                }
            }
        }
        start = end;
    }
}

/// The four loops around a crossing edge, counter-clockwise seen from the edge's upper end.
#[derive(Clone, Copy, Default)]
struct Around {
    loops: [u32; 4],
    axis: u8,
    lower_inside: bool,
}

/// The chunks' edge vertices as one mesh without triangles (the Hermite data), and their loops
/// in one list, with vertex ids numbered as in that mesh.
pub(crate) fn join(parts: &[Chunk<CellLoops>]) -> (Mesh, CellLoops) {
    let own: Vec<&Vertices> = parts.iter().map(|p| &p.vertices.own).collect();
    let offsets = offsets(own.iter().copied());
    let loops = CellLoops::concat(&parts.iter().map(|p| &p.surface).collect::<Vec<_>>(), |c, v| {
        joined_id(&offsets, c, v) as u32
    });
    (joined_vertices(&own), loops)
}

/// Dual contouring from the pass's edge vertices (`hermite`: points and outward
/// normals, numbered as `loops` refers to them) and cell loops.
pub(crate) fn contour<F: Field + ?Sized>(
    field: &F,
    hermite: &Mesh,
    loops: &CellLoops,
    cells: &Cells,
    limit: usize,
) -> Result<Mesh, Error> {
    let n = hermite.positions.len();
    if 2 * n > limit {
        return Err(Error::TooManyTriangles { limit });
    }
    let mut around = vec![Around::default(); n];
    for k in 0..loops.len() {
        for i in loops.range(k) {
            let e = loops.edges[i];
            let a = &mut around[loops.ids[i] as usize];
            a.loops[slot(e & !LOWER_INSIDE)] = k as u32;
            a.axis = (e & !LOWER_INSIDE) / 4;
            a.lower_inside = e & LOWER_INSIDE != 0;
        }
    }
    let mut mesh = dual_vertices(field, hermite, loops, cells);
    let doubled: Vec<u8> =
        (0..loops.len()).into_par_iter().map(|k| doubled_faces(&loops.edges[loops.range(k)])).collect();
    let quads: Vec<Option<[[u32; 3]; 2]>> = around
        .par_iter()
        .map(|a| {
            let tunnel = (0..4).any(|i| tunnel_side(a, i, &doubled));
            (!tunnel).then(|| split_quad(&mesh.positions, a))
        })
        .collect();
    let mut triangles = Vec::with_capacity(2 * n);
    let mut tunnels = Vec::new();
    for (id, q) in quads.iter().enumerate() {
        match q {
            Some(pair) => triangles.extend_from_slice(pair),
            None => tunnels.push(id as u32),
        }
    }
    let mut face_vertices = HashMap::new();
    for id in tunnels {
        let a = &around[id as usize];
        let mut polygon = Vec::with_capacity(8);
        for i in 0..4 {
            polygon.push(a.loops[i]);
            if tunnel_side(a, i, &doubled) {
                let other = segment_end(loops, a.loops[i], id, side_faces(a.axis, i).0);
                let key = (id.min(other), id.max(other));
                let v = *face_vertices.entry(key).or_insert_with(|| {
                    push_midpoint(&mut mesh, hermite, key);
                    mesh.positions.len() as u32 - 1
                });
                polygon.push(v);
            }
        }
        if !a.lower_inside {
            polygon.reverse();
        }
        // A fan from a face vertex: no triangle joins the two loops the face vertex separates.
        let first = polygon.iter().position(|&v| v as usize >= loops.len()).unwrap_or(0);
        polygon.rotate_left(first);
        triangles.extend((1..polygon.len() - 1).map(|j| [polygon[0], polygon[j], polygon[j + 1]]));
    }
    if triangles.len() > limit {
        return Err(Error::TooManyTriangles { limit });
    }
    mesh.triangles = triangles;
    Ok(mesh)
}

/// Where a cell lies around its edge `e`, as an index into [`Around::loops`]: the quadrants
/// (+,+), (-,+), (-,-), (+,-) of the two other axes, taken in cyclic order after the edge's.
fn slot(e: u8) -> usize {
    let axis = (e / 4) as usize;
    let corner = EDGE_CORNERS[e as usize][0];
    // The cell is on the + side of an axis where the edge is on the cell's lower face.
    let plus = |a: usize| corner >> a & 1 == 0;
    match (plus((axis + 1) % 3), plus((axis + 2) % 3)) {
        (true, true) => 0,
        (false, true) => 1,
        (false, false) => 2,
        (true, false) => 3,
    }
}

/// The faces between the cells at slots `i` and `i + 1` around an edge on `axis`: the first
/// cell's, then the second's.
fn side_faces(axis: u8, i: usize) -> (u8, u8) {
    let (u, v) = ((axis + 1) % 3, (axis + 2) % 3);
    [(2 * u, 2 * u + 1), (2 * v, 2 * v + 1), (2 * u + 1, 2 * u), (2 * v + 1, 2 * v)][i]
}

/// The faces a loop crosses twice (a face holds two segments at most).
fn doubled_faces(edges: &[u8]) -> u8 {
    let (mut seen, mut doubled) = (0u8, 0u8);
    for (i, &e) in edges.iter().enumerate() {
        let next = edges[(i + 1) % edges.len()];
        let face = EDGE_FACES[(e & !LOWER_INSIDE) as usize] & EDGE_FACES[(next & !LOWER_INSIDE) as usize];
        doubled |= seen & face;
        seen |= face;
    }
    doubled
}

/// Whether both segments of the face between slots `i` and `i + 1` belong to the same loop on
/// both sides, so that the side would be shared by four quads.
fn tunnel_side(a: &Around, i: usize, doubled: &[u8]) -> bool {
    let (f0, f1) = side_faces(a.axis, i);
    doubled[a.loops[i] as usize] >> f0 & 1 == 1 && doubled[a.loops[(i + 1) % 4] as usize] >> f1 & 1 == 1
}

/// The vertex at the other end of the segment of loop `k` on `face` that starts or ends at
/// vertex `id`.
fn segment_end(loops: &CellLoops, k: u32, id: u32, face: u8) -> u32 {
    let r = loops.range(k as usize);
    let (ids, edges) = (&loops.ids[r.clone()], &loops.edges[r]);
    let n = ids.len();
    let j = ids.iter().position(|&v| v == id).unwrap_or(0);
    let on_face = |o: usize| {
        let shared = EDGE_FACES[(edges[j] & !LOWER_INSIDE) as usize] & EDGE_FACES[(edges[o] & !LOWER_INSIDE) as usize];
        shared >> face & 1 == 1
    };
    let (prev, next) = ((j + n - 1) % n, (j + 1) % n);
    if on_face(next) {
        ids[next]
    } else {
        ids[prev]
    }
}

/// Appends the vertex halfway along the segment between marching-cubes vertices `ends`.
fn push_midpoint(mesh: &mut Mesh, hermite: &Mesh, ends: (u32, u32)) {
    let (a, b) = (ends.0 as usize, ends.1 as usize);
    let mid = |v: &[[f32; 3]]| -> [f64; 3] { std::array::from_fn(|k| 0.5 * (v[a][k] as f64 + v[b][k] as f64)) };
    mesh.positions.push(mid(&hermite.positions).map(|c| c as f32));
    mesh.normals.push(normalize(mid(&hermite.normals)).unwrap_or(hermite.normals[a]));
    if hermite.has_colors() {
        mesh.colors.push(mid(&hermite.colors).map(|c| c as f32));
    }
}

/// The quad of an edge as two triangles, outward: along the diagonal whose triangles both face
/// the edge's outward direction, or the better of the two.
fn split_quad(positions: &[[f32; 3]], a: &Around) -> [[u32; 3]; 2] {
    let mut q = a.loops;
    if !a.lower_inside {
        q.reverse();
    }
    let p = q.map(|v| positions[v as usize].map(|c| c as f64));
    let axis = a.axis as usize;
    let sign = if a.lower_inside { 1.0 } else { -1.0 };
    // Twice the triangle's area projected on the plane across the edge, signed outward.
    let facing = |i: usize, j: usize, k: usize| {
        let (u, v) = ((axis + 1) % 3, (axis + 2) % 3);
        let (b, c) = (sub(p[j], p[i]), sub(p[k], p[i]));
        sign * (b[u] * c[v] - b[v] * c[u])
    };
    let along_02 = facing(0, 1, 2).min(facing(0, 2, 3));
    let along_13 = facing(0, 1, 3).min(facing(1, 2, 3));
    if along_02 >= along_13 {
        [[q[0], q[1], q[2]], [q[0], q[2], q[3]]]
    } else {
        [[q[0], q[1], q[3]], [q[1], q[2], q[3]]]
    }
}

/// One vertex per loop: positions, normals and (where the field has them) colours.
fn dual_vertices<F: Field + ?Sized>(field: &F, hermite: &Mesh, loops: &CellLoops, cells: &Cells) -> Mesh {
    let placed: Vec<([f32; 3], [f32; 3])> = (0..loops.len())
        .into_par_iter()
        .map(|k| {
            let ids = &loops.ids[loops.range(k)];
            let points: Vec<[f64; 3]> = ids.iter().map(|&v| hermite.positions[v as usize].map(|c| c as f64)).collect();
            let normals: Vec<[f64; 3]> = ids.iter().map(|&v| hermite.normals[v as usize].map(|c| c as f64)).collect();
            let x = qef_minimiser(&points, &normals);
            let at = cells.clamp(loops.cells[k], &points, x);
            let sum = normals.iter().fold([0.0; 3], |s, n| std::array::from_fn(|a| s[a] + n[a]));
            (at, normalize(sum).unwrap_or(hermite.normals[ids[0] as usize]))
        })
        .collect();
    let (mut positions, normals): (Vec<_>, Vec<_>) = placed.into_iter().unzip();
    separate_sheets(hermite, loops, cells, &mut positions);
    let colors =
        if field.has_color() { dual_colors(field, hermite, loops, cells, &positions, &normals) } else { Vec::new() };
    Mesh { positions, normals, colors, triangles: Vec::new() }
}

/// Colours a sixteenth of a cell inside each vertex, or the mean of its loop's edge colours
/// where that point is not inside.
fn dual_colors<F: Field + ?Sized>(
    field: &F,
    hermite: &Mesh,
    loops: &CellLoops,
    cells: &Cells,
    positions: &[[f32; 3]],
    normals: &[[f32; 3]],
) -> Vec<[f32; 3]> {
    const BATCH: usize = 4096;
    let depth = (cells.cell / 16.0) as f32;
    let mut colors = vec![[0f32; 3]; positions.len()];
    colors.par_chunks_mut(BATCH).enumerate().for_each(|(b, out)| {
        let range = b * BATCH..b * BATCH + out.len();
        let inner = |a: usize| -> Vec<f32> { range.clone().map(|k| positions[k][a] - normals[k][a] * depth).collect() };
        let (xs, ys, zs) = (inner(0), inner(1), inner(2));
        let mut f = vec![0f32; out.len()];
        field.eval_batch(&xs, &ys, &zs, &mut f);
        field.color_batch(&xs, &ys, &zs, out);
        for (i, (c, &f)) in out.iter_mut().zip(&f).enumerate() {
            if f < cells.iso || f.is_nan() {
                let ids = &loops.ids[loops.range(range.start + i)];
                *c = std::array::from_fn(|a| {
                    ids.iter().map(|&v| hermite.colors[v as usize][a]).sum::<f32>() / ids.len() as f32
                });
            }
            *c = c.map(|v| if v.is_nan() { 0.0 } else { v.clamp(0.0, 1.0) });
        }
    });
    colors
}

/// The point nearest the planes through `points` with `normals` in the least-squares sense,
/// with the directions the planes leave free (eigenvalues under [`TRUNCATION`] of the largest)
/// at the points' mean.
fn qef_minimiser(points: &[[f64; 3]], normals: &[[f64; 3]]) -> [f64; 3] {
    let count = points.len().max(1) as f64;
    let mean: [f64; 3] = std::array::from_fn(|a| points.iter().map(|p| p[a]).sum::<f64>() / count);
    // Normal equations about the mean: (sum n n^T) d = sum n (n . (p - mean)).
    let (mut m, mut rhs) = ([[0.0; 3]; 3], [0.0; 3]);
    for (p, n) in points.iter().zip(normals) {
        let offset = dot(*n, sub(*p, mean));
        for i in 0..3 {
            rhs[i] += n[i] * offset;
            for j in 0..3 {
                m[i][j] += n[i] * n[j];
            }
        }
    }
    let (values, vectors) = symmetric_eigen(m);
    let largest = values.iter().cloned().fold(0.0, f64::max);
    let mut x = mean;
    for (k, &value) in values.iter().enumerate() {
        if value > TRUNCATION * largest && value > 0.0 {
            let e = [vectors[0][k], vectors[1][k], vectors[2][k]];
            let t = dot(e, rhs) / value;
            for a in 0..3 {
                x[a] += t * e[a];
            }
        }
    }
    x
}

/// Eigenvalues and eigenvectors (the columns) of a symmetric 3x3 matrix, by Jacobi rotations.
fn symmetric_eigen(mut a: [[f64; 3]; 3]) -> ([f64; 3], [[f64; 3]; 3]) {
    let mut v = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
    let scale: f64 = a.iter().flatten().map(|x| x * x).sum();
    for _ in 0..32 {
        let off = a[0][1] * a[0][1] + a[0][2] * a[0][2] + a[1][2] * a[1][2];
        if off <= 1e-30 * scale || off == 0.0 {
            break;
        }
        for (p, q) in [(0, 1), (0, 2), (1, 2)] {
            if a[p][q] == 0.0 {
                continue;
            }
            // The rotation that zeroes a[p][q]: t = tan of its angle, the smaller root.
            let theta = (a[q][q] - a[p][p]) / (2.0 * a[p][q]);
            let t = theta.signum() / (theta.abs() + (theta * theta + 1.0).sqrt());
            let c = 1.0 / (t * t + 1.0).sqrt();
            let s = t * c;
            // A J, then J^T (A J), and V J.
            for row in a.iter_mut().chain(v.iter_mut()) {
                let (kp, kq) = (row[p], row[q]);
                row[p] = c * kp - s * kq;
                row[q] = s * kp + c * kq;
            }
            let (rp, rq) = (a[p], a[q]);
            a[p] = std::array::from_fn(|k| c * rp[k] - s * rq[k]);
            a[q] = std::array::from_fn(|k| s * rp[k] + c * rq[k]);
        }
    }
    ([a[0][0], a[1][1], a[2][2]], v)
}

fn sub(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    std::array::from_fn(|k| a[k] - b[k])
}

fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::field::FnField;
    use crate::mc::{polygonise, McOptions, Method};
    use crate::testing::{assert_near, assert_solid, block, mesh_with, sample_value, sphere, Counted, Lattice};
    use crate::topology::{area, check_finite, euler_characteristic, is_closed_manifold_surface};
    use frep::Cancel;
    use proptest::prelude::*;
    use std::f64::consts::PI;
    use std::sync::atomic::AtomicUsize;

    fn dc_of<F: Field + ?Sized>(field: &F, lo: [f64; 3], hi: [f64; 3], res: usize) -> Mesh {
        mesh_with(field, lo, hi, res, Method::Dc)
    }

    fn close(a: [f64; 3], b: [f64; 3], tol: f64) -> bool {
        (0..3).all(|k| (a[k] - b[k]).abs() <= tol)
    }

    #[test]
    fn qef_finds_corners_creases_and_planes() {
        let x = [1.0, 0.0, 0.0];
        let (y, z) = ([0.0, 1.0, 0.0], [0.0, 0.0, 1.0]);
        // Three faces of the corner (1, 2, 3), a point on each.
        let corner = qef_minimiser(&[[1.0, 0.5, 0.2], [0.3, 2.0, 0.9], [0.1, 1.7, 3.0]], &[x, y, z]);
        assert!(close(corner, [1.0, 2.0, 3.0], 1e-12), "{corner:?}");
        // Two faces: the point of the crease x = 1, y = 2 nearest the points' mean.
        let crease = qef_minimiser(&[[1.0, 0.5, 0.2], [1.0, 0.7, 0.4], [0.3, 2.0, 0.9]], &[x, x, y]);
        assert!(close(crease, [1.0, 2.0, 0.5], 1e-12), "{crease:?}");
        // One tilted plane through the origin: the mean moved onto it.
        let n = [0.6, 0.0, 0.8];
        let flat = qef_minimiser(&[[0.8, 0.0, -0.6], [0.8, 1.0, -0.6], [1.6, 0.0, -1.2]], &[n, n, n]);
        assert!(close(flat, [16.0 / 15.0, 1.0 / 3.0, -0.8], 1e-12), "{flat:?}");
        // Nearly parallel normals are one plane: no vertex thrown far along the crease.
        let m = [0.0, 0.001f64.sin(), 0.001f64.cos()];
        let shallow = qef_minimiser(&[[0.0, 0.0, 0.0], [1.0, 0.0, 0.0]], &[z, m]);
        assert!(close(shallow, [0.5, 0.0, 0.0], 1e-3), "{shallow:?}");
    }

    #[test]
    fn eigen_decomposes_symmetric_matrices() {
        let a = [[4.0, 1.0, -2.0], [1.0, 3.0, 0.5], [-2.0, 0.5, 1.0]];
        let (values, v) = symmetric_eigen(a);
        for k in 0..3 {
            let e = [v[0][k], v[1][k], v[2][k]];
            let ae: [f64; 3] = std::array::from_fn(|i| dot(a[i], e));
            assert!(close(ae, e.map(|c| c * values[k]), 1e-12), "eigenpair {k}");
            assert!((dot(e, e) - 1.0).abs() < 1e-12);
        }
        assert!((values.iter().sum::<f64>() - 8.0).abs() < 1e-12);
    }

    /// Distance from a point to the surface of the box |x| <= 4, |y| <= 3, |z| <= 2.
    fn block_distance(p: [f64; 3]) -> f64 {
        let q: [f64; 3] = std::array::from_fn(|k| p[k].abs() - [4.0, 3.0, 2.0][k]);
        let outside = q.map(|c| c.max(0.0));
        let inside = q[0].max(q[1]).max(q[2]).min(0.0);
        dot(outside, outside).sqrt() - inside
    }

    /// The largest distance from the surface of the triangles' corners, edge midpoints and
    /// centroids.
    fn farthest(m: &Mesh, distance: impl Fn([f64; 3]) -> f64) -> f64 {
        let mut worst: f64 = 0.0;
        for t in &m.triangles {
            let p = t.map(|v| m.positions[v as usize].map(|c| c as f64));
            let mix = |w: [f64; 3]| std::array::from_fn(|k| w[0] * p[0][k] + w[1] * p[1][k] + w[2] * p[2][k]);
            for w in [[1.0, 0.0, 0.0], [0.5, 0.5, 0.0], [0.0, 0.5, 0.5], [0.5, 0.0, 0.5], [1.0 / 3.0; 3]] {
                worst = worst.max(distance(mix(w)).abs());
            }
        }
        worst
    }

    /// Marching cubes cuts a block's edges and corners off by a fair part of a cell; dual
    /// contouring keeps them.
    #[test]
    fn block_keeps_its_edges_and_corners() {
        // A box that keeps the block's faces off the grid points.
        let (lo, hi, res) = ([-4.3, -3.3, -2.3], [4.6, 3.6, 2.6], 64);
        let cell = 8.9 / 64.0;
        let field = FnField::new(block);
        let dc = dc_of(&field, lo, hi, res);
        assert_near(assert_solid(&dc), 192.0, 1e-3, "volume");
        assert_near(area(&dc), 208.0, 1e-3, "area");
        assert_eq!(euler_characteristic(&dc), 2);
        let mc = mesh_with(&field, lo, hi, res, Method::Mc);
        let (dc_off, mc_off) = (farthest(&dc, block_distance), farthest(&mc, block_distance));
        assert!(mc_off > 0.2 * cell, "marching cubes is {mc_off} off");
        assert!(dc_off < 1e-3 * cell, "dual contouring is {dc_off} off, marching cubes {mc_off}");
        for corner in 0..8 {
            let c: [f64; 3] =
                std::array::from_fn(|k| if corner >> k & 1 == 1 { 1.0 } else { -1.0 } * [4.0, 3.0, 2.0][k]);
            let nearest = dc
                .positions
                .iter()
                .map(|p| (0..3).map(|k| (p[k] as f64 - c[k]).powi(2)).sum::<f64>().sqrt())
                .fold(f64::INFINITY, f64::min);
            assert!(nearest < 1e-3 * cell, "corner {c:?}: nearest vertex {nearest} away");
        }
    }

    #[test]
    fn sphere_is_accurate() {
        let m = dc_of(&FnField::new(sphere), [-6.0; 3], [6.0; 3], 128);
        assert_near(assert_solid(&m), 4.0 / 3.0 * PI * 125.0, 0.01, "volume");
        assert_near(area(&m), 4.0 * PI * 25.0, 0.01, "area");
        assert_eq!(euler_characteristic(&m), 2);
        let cell = 12.0 / 128.0;
        assert!(m.positions.iter().all(|&p| sphere(p).abs() < 0.05 * cell));
    }

    #[test]
    fn pruning_and_threads_do_not_change_the_mesh() {
        let (lo, hi, res) = ([-4.0, -5.5, -3.0], [4.5, 5.5, 6.0], 77);
        let run = |prune, threads| {
            let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
            pool.install(|| dc_of(&Counted { prune, evals: AtomicUsize::new(0) }, lo, hi, res))
        };
        let dense = run(false, 1);
        assert_solid(&dense);
        assert!(dense == run(true, 1) && dense == run(true, 2) && dense == run(false, 3));
    }

    /// Two cells stacked on a face whose two segments belong to one loop in each: the tunnel
    /// case, where the face's segments get vertices of their own.
    #[test]
    fn tunnels_through_a_face_stay_manifold() {
        let mut v = vec![-1.0f32; 27];
        for (x, y) in [(0, 0), (1, 0), (0, 1), (1, 1)] {
            v[y * 3 + x] = 1.0;
            v[18 + y * 3 + x] = 1.0;
            // The middle face: inside corners diagonal, kept apart by the decider.
            v[9 + y * 3 + x] = if x == y { 1.0 } else { -2.0 };
        }
        let m = dc_of(&Lattice { n: 3, v }, [0.0; 3], [2.0; 3], 2);
        assert_solid(&m);
        let on_face = m.positions.iter().filter(|p| p[2] == 1.0 && p[0] < 1.0 + 1e-6 && p[1] < 1.0 + 1e-6).count();
        assert_eq!(on_face, 2, "{:?}", m.positions);
    }

    #[test]
    fn colours_come_from_inside() {
        const RED: [f32; 3] = [1.0, 0.0, 0.0];
        let f = FnField::new(block).with_color(|p| if block(p) >= 0.0 { RED } else { [0.0, 7.0, -3.0] });
        let m = dc_of(&f, [-4.3, -3.3, -2.3], [4.6, 3.6, 2.6], 40);
        assert_solid(&m);
        assert_eq!(m.colors.len(), m.positions.len());
        assert!(m.colors.iter().all(|&c| c == RED));
    }

    #[test]
    fn box_cuts_empty_fields_and_budgets() {
        let m = dc_of(&FnField::new(sphere), [-4.0; 3], [4.0; 3], 48);
        let v = assert_solid(&m);
        assert!(v < 512.0 && v > 400.0, "volume {v}");
        let full = dc_of(&FnField::new(|_| 1.0), [0.0; 3], [1.0, 2.0, 3.0], 12);
        assert_near(assert_solid(&full), 6.0, 1e-3, "full box");
        for f in [|_: [f32; 3]| -1.0, |_: [f32; 3]| f32::NAN] {
            assert!(dc_of(&FnField::new(f), [-1.0; 3], [1.0; 3], 16).positions.is_empty());
        }
        let half = |p: [f32; 3]| if p[0] > 0.3 { f32::NAN } else { sphere(p) };
        assert_solid(&dc_of(&FnField::new(half), [-6.0; 3], [6.0; 3], 32));
        let opts = McOptions { method: Method::Dc, max_triangles: 1000, ..McOptions::new([-6.0; 3], [6.0; 3], 64) };
        let budget = polygonise(&FnField::new(sphere), &opts, &Cancel::never());
        assert!(matches!(budget, Err(Error::TooManyTriangles { limit: 1000 })), "{budget:?}");
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(64))]

        /// Arbitrary samples, exact iso-values, NaN and infinities included: features under a
        /// cell everywhere, so the surface may fold, but it stays a closed manifold.
        #[test]
        fn random_lattices_are_manifold(v in proptest::collection::vec(sample_value(), 125)) {
            let m = mesh_with(&Lattice { n: 5, v }, [0.0; 3], [4.0; 3], 4, Method::Dc);
            is_closed_manifold_surface(&m).unwrap();
            check_finite(&m).unwrap();
        }
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(8))]

        #[test]
        fn checkerboards_are_manifold(res in 4usize..40, k in 0.5f32..3.0) {
            let f = move |p: [f32; 3]| (k * p[0]).sin() * (k * p[1]).sin() * (k * p[2]).sin();
            assert_solid(&dc_of(&FnField::new(f), [0.3; 3], [10.3; 3], res));
        }
    }
}
