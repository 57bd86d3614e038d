//! Joining the chunks of the pass: each chunk numbers its vertices from 0, refers to the next
//! chunk's first vertices with [`NEXT_CHUNK`], and the joined mesh lists the chunks' vertices
//! one after the other; [`concat`] copies the parts in parallel.

use rayon::prelude::*;

use super::vertices::Vertices;
use crate::Mesh;

/// Flags a vertex index as the next chunk's `k`-th vertex (from its first plane).
pub(crate) const NEXT_CHUNK: u32 = 1 << 31;

/// A chunk's vertices: its own, the first of which are those of its first plane's in-plane
/// edges in scan order (which is how the chunk before refers to them), and copies of the next
/// chunk's first, for the cells of its last slab.
#[derive(Default)]
pub(crate) struct EdgeVertices {
    pub(crate) own: Vertices,
    pub(crate) next: Vertices,
}

impl EdgeVertices {
    /// The list holding vertex `id` of the chunk, and its index there.
    pub(crate) fn vertex(&self, id: u32) -> (&Vertices, usize) {
        if id & NEXT_CHUNK != 0 {
            (&self.next, (id & !NEXT_CHUNK) as usize)
        } else {
            (&self.own, id as usize)
        }
    }
}

/// Where each of `lists` starts when they are joined, then the total.
pub(crate) fn offsets<'a>(lists: impl Iterator<Item = &'a Vertices>) -> Vec<usize> {
    let mut out = vec![0];
    for l in lists {
        out.push(out[out.len() - 1] + l.positions.len());
    }
    out
}

/// Vertex `id` of chunk `c` (not a flagged one but [`NEXT_CHUNK`]'s) in the joined list whose
/// chunks start at `own` ([`offsets`] of their own vertices).
pub(crate) fn joined_id(own: &[usize], c: usize, id: u32) -> usize {
    if id & NEXT_CHUNK != 0 {
        own[c + 1] + (id & !NEXT_CHUNK) as usize
    } else {
        own[c] + id as usize
    }
}

/// The vertices of `lists` one after the other, as a mesh without triangles yet.
pub(crate) fn joined_vertices(lists: &[&Vertices]) -> Mesh {
    let gather = |of: fn(&Vertices) -> &[[f32; 3]]| -> Vec<[f32; 3]> {
        concat(&lists.iter().map(|v| of(v)).collect::<Vec<_>>(), |_, x| x)
    };
    Mesh {
        positions: gather(|v| &v.positions),
        normals: gather(|v| &v.normals),
        colors: gather(|v| &v.colors),
        triangles: Vec::new(),
    }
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
