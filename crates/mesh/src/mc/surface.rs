//! Marching cubes' [`Surface`]: each cell loop becomes a polygon, triangulated with chords that
//! no other cell can use ([`super::triangulate`]), or fanned around a centre vertex of its own
//! where no such triangulation exists; and the joining of the chunks into the mesh.

use crate::field::Field;
use crate::grid::cells::{CellLoop, Surface};
use crate::grid::join::{concat, joined_id, joined_vertices, offsets, EdgeVertices};
use crate::grid::pass::Chunk;
use crate::grid::plane::Points;
use crate::grid::vertices::{normalize, Vertices, REFINE_STEPS};
use crate::grid::Grid;
use crate::Mesh;

use super::triangulate::triangulate;

/// Flags a vertex index as the chunk's `k`-th centre vertex.
const CENTRE: u32 = 1 << 30;

/// A chunk's triangles, numbered as its [`EdgeVertices`] and with [`CENTRE`], and the centre
/// vertices of its loops that could not be triangulated.
#[derive(Default)]
pub(crate) struct Triangles {
    triangles: Vec<[u32; 3]>,
    /// The vertex ids of loops that need a centre vertex, and their lengths.
    stuck: Vec<u32>,
    stuck_lens: Vec<usize>,
    centres: Vertices,
}

impl Surface for Triangles {
    fn add(&mut self, l: &CellLoop, vertices: &EdgeVertices) {
        let (ids, n) = (l.ids, l.ids.len());
        let mut pos = [[0f32; 3]; 12];
        for (p, &id) in pos.iter_mut().zip(ids) {
            let (v, k) = vertices.vertex(id);
            *p = v.positions[k];
        }
        let tris = &mut self.triangles;
        if !triangulate(l.edges, &pos[..n], |[a, b, c]| tris.push([ids[a], ids[b], ids[c]])) {
            let k = CENTRE | self.stuck_lens.len() as u32;
            tris.extend((0..n).map(|i| [k, ids[i], ids[(i + 1) % n]]));
            self.stuck.extend_from_slice(ids);
            self.stuck_lens.push(n);
        }
    }

    fn triangles(&self) -> usize {
        self.triangles.len()
    }

    /// Gives each stuck loop its centre vertex: at the loop's centroid, moved onto the surface
    /// by Newton steps kept within the loop's bounding box, with the loop's mean colour.
    fn finish<F: Field + ?Sized>(&mut self, field: &F, grid: &Grid, vertices: &EdgeVertices) {
        let loops: Vec<&[u32]> = {
            let mut start = 0;
            self.stuck_lens
                .iter()
                .map(|&n| {
                    start += n;
                    &self.stuck[start - n..start]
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
                        let (v, i) = vertices.vertex(id);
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
                    let (v, i) = vertices.vertex(id);
                    v.positions[i]
                };
                l.iter().fold((p(l[0]), p(l[0])), |(lo, hi), &id| {
                    (std::array::from_fn(|k| lo[k].min(p(id)[k])), std::array::from_fn(|k| hi[k].max(p(id)[k])))
                })
            })
            .collect();
        let mut at: Vec<[f32; 3]> = loops.iter().map(|l| mean(l, |v| &v.positions).map(|c| c as f32)).collect();
        let step = (grid.cell / 8.0) as f32;
        let (mut pts, mut vectors) = (Points::default(), vec![[0.0; 3]; loops.len()]);
        for newton in 0..=REFINE_STEPS {
            pts.clear();
            at.iter().for_each(|&p| pts.push(p));
            field.gradient_batch(&pts.xs, &pts.ys, &pts.zs, step, &mut vectors);
            if newton == REFINE_STEPS {
                break;
            }
            pts.eval(field);
            for (i, p) in at.iter_mut().enumerate() {
                let gr = vectors[i].map(|c| c as f64);
                let step = (pts.values[i] as f64 - grid.iso as f64) / gr.iter().map(|c| c * c).sum::<f64>();
                if step.is_finite() {
                    let (lo, hi) = bounds[i];
                    *p = std::array::from_fn(|k| ((p[k] as f64 - step * gr[k]) as f32).clamp(lo[k], hi[k]));
                }
            }
        }
        let mut centres = Vertices::default();
        for (i, l) in loops.iter().enumerate() {
            let n = normalize(vectors[i].map(|c| -(c as f64)))
                .or_else(|| normalize(mean(l, |v| &v.normals)))
                .unwrap_or([0.0, 0.0, 1.0]);
            centres.positions.push(at[i]);
            centres.normals.push(n);
            if field.has_color() {
                centres.colors.push(mean(l, |v| &v.colors).map(|c| c as f32));
            }
        }
        self.centres = centres;
    }
}

/// Joins the chunks into one mesh: their vertices in order, then their centre vertices.
pub(crate) fn assemble(parts: &[Chunk<Triangles>]) -> Mesh {
    let own = offsets(parts.iter().map(|p| &p.vertices.own));
    let total = own[parts.len()];
    let centre: Vec<usize> = offsets(parts.iter().map(|p| &p.surface.centres)).iter().map(|c| total + c).collect();
    let lists: Vec<&Vertices> =
        parts.iter().map(|p| &p.vertices.own).chain(parts.iter().map(|p| &p.surface.centres)).collect();
    let remap = |c: usize, t: [u32; 3]| {
        t.map(|v| (if v & CENTRE != 0 { centre[c] + (v & !CENTRE) as usize } else { joined_id(&own, c, v) }) as u32)
    };
    let triangles = concat(&parts.iter().map(|p| &p.surface.triangles[..]).collect::<Vec<_>>(), remap);
    Mesh { triangles, ..joined_vertices(&lists) }
}
