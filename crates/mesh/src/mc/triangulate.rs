//! The triangulation of one cell loop. Loops are triangulated with chords that no other cell
//! can use, so with the loops' guarantees ([`crate::grid::cells`]) the mesh is a closed oriented
//! 2-manifold for any samples, by construction. Marching tetrahedra would be as sound but makes
//! about twice the triangles and puts vertices on cell diagonals.

use crate::grid::cube::EDGE_FACES;

/// The low faces (-x, -y, -z) as a mask over face numbers.
const LOW_FACES: u8 = 0b010101;

/// Whether loop vertices `i < j` may be joined by a side of a triangle. Consecutive vertices
/// are joined by a face segment. A chord between two vertices of one face lies on that face,
/// and the cell on the face's other side could choose the same chord, giving its edge four
/// triangles; so such chords are allowed only where the face is the cell's high face (+x, +y
/// or +z), which makes the lower of the two cells the only one that may use them. Chords
/// between vertices that share no face run through the cell's interior and are always allowed.
fn chord_allowed(edges: &[u8], i: usize, j: usize) -> bool {
    let n = edges.len();
    j == i + 1
        || (i == 0 && j == n - 1)
        || EDGE_FACES[edges[i] as usize] & EDGE_FACES[edges[j] as usize] & LOW_FACES == 0
}

/// Triangulates one loop, given its cell edges and its vertex positions in loop order, calling
/// `emit` with each triangle's loop positions. Keeps the loop's orientation, uses allowed
/// chords only, and among those triangulations takes one of least total chord length (for a
/// quad, the shorter diagonal), which avoids long thin triangles. Returns false, emitting
/// nothing, where no triangulation uses allowed chords alone: that depends on the loop's edges
/// only, and happens for 12 of the table's loop variants (nine-sided loops around a corner
/// through its three ambiguous faces, all low or all high).
pub(crate) fn triangulate(edges: &[u8], pos: &[[f32; 3]], mut emit: impl FnMut([usize; 3])) -> bool {
    let n = pos.len();
    let len = |a: usize, b: usize| {
        let d: [f32; 3] = std::array::from_fn(|k| pos[b][k] - pos[a][k]);
        (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt()
    };
    match n {
        3 => {
            emit([0, 1, 2]);
            return true;
        }
        4 => {
            // Both diagonals of a quad cross the cell's interior, as a quad's vertices share
            // faces only with their neighbours.
            if len(0, 2) <= len(1, 3) {
                emit([0, 1, 2]);
                emit([0, 2, 3]);
            } else {
                emit([1, 2, 3]);
                emit([1, 3, 0]);
            }
            return true;
        }
        _ => {}
    }
    // cost[i][j]: the least chord length of a triangulation of the sub-polygon i..=j, whose
    // closing side (i, j) must be allowed (infinite where there is none).
    let mut cost = [[f32::INFINITY; 12]; 12];
    let mut split = [[0u8; 12]; 12];
    for i in 0..n - 1 {
        cost[i][i + 1] = 0.0;
    }
    for span in 2..n {
        for i in 0..n - span {
            let j = i + span;
            if !chord_allowed(edges, i, j) {
                continue;
            }
            let side = if span == n - 1 { 0.0 } else { len(i, j) };
            for k in i + 1..j {
                let c = cost[i][k] + cost[k][j] + side;
                if c < cost[i][j] {
                    cost[i][j] = c;
                    split[i][j] = k as u8;
                }
            }
        }
    }
    if cost[0][n - 1] == f32::INFINITY {
        return false;
    }
    // Each sub-polygon on the stack has a triangle; a loop has at most 10.
    let mut stack = [(0, 0); 12];
    stack[0] = (0, n - 1);
    let mut top = 1;
    while top > 0 {
        top -= 1;
        let (i, j) = stack[top];
        let k = split[i][j] as usize;
        emit([i, k, j]);
        for (a, b) in [(i, k), (k, j)] {
            if b > a + 1 {
                stack[top] = (a, b);
                top += 1;
            }
        }
    }
    true
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::grid::cube::tables;

    /// Every loop of the table triangulates with allowed chords, except the 12 nine-sided
    /// variants that the mesher gives a centre vertex.
    #[test]
    fn loops_triangulate_with_allowed_chords() {
        let t = tables();
        let positions: Vec<[f32; 3]> = (0..12).map(|i| [i as f32, (i * i) as f32, (i * i * i) as f32]).collect();
        let mut untriangulable = 0;
        for case in 0..=255u8 {
            for joined in (0..64u8).filter(|j| j & !t.ambiguous[case as usize] == 0) {
                for l in t.loops(case, joined).iter() {
                    let mut out = Vec::new();
                    if l.len() == 4 {
                        // The quad shortcut takes either diagonal: both must cross the cell.
                        assert_eq!(EDGE_FACES[l[0] as usize] & EDGE_FACES[l[2] as usize], 0);
                        assert_eq!(EDGE_FACES[l[1] as usize] & EDGE_FACES[l[3] as usize], 0);
                    }
                    if triangulate(l, &positions[..l.len()], |t| out.push(t)) {
                        assert_eq!(out.len(), l.len() - 2);
                    } else {
                        assert!(out.is_empty());
                        assert_eq!(l.len(), 9, "case {case} joined {joined} loop {l:?}");
                        untriangulable += 1;
                    }
                }
            }
        }
        assert_eq!(untriangulable, 12);
    }
}
