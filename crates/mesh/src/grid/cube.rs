//! The tables of a grid cell, derived once from the cube's geometry rather than typed in: its
//! corners, edges and faces, and the surface loops of every case.
//!
//! Corner `c` of a cell sits at offset `(c & 1, c >> 1 & 1, c >> 2 & 1)`. Edge `4a + k` runs
//! along axis `a`, and `k` packs the other two coordinates of its corners, lower axis first.
//! Face `2a + s` is the face at offset `s` on axis `a`.
//!
//! The surface meets each face of a cell in segments joining the face's crossing edges (edges
//! whose corners differ in sign). Walking a face's corners counter-clockwise as seen from
//! outside the cell, a segment runs from an edge that enters the inside to one that leaves it.
//! The two cells sharing a face see its corners in opposite orders, so they run the same
//! segments in opposite directions. Each crossing edge of a cell lies on two faces, and it
//! starts the segment on one and ends the segment on the other (the faces traverse the edge in
//! opposite directions), so the segments chain into directed loops: each loop, read as a
//! polygon, winds counter-clockwise seen from outside the solid.
//!
//! A face whose two inside corners are diagonal is ambiguous: its segments either cut off the
//! inside corners (*separate*) or the outside ones (*joined*). The mesher decides it from the
//! face's four values alone, so both cells that share the face decide alike; the table holds
//! the loops for every case and every choice on its ambiguous faces.

use std::sync::OnceLock;

/// The faces (a bit mask over face numbers) that contain each edge.
pub(crate) const EDGE_FACES: [u8; 12] = edge_faces();

/// The cube corners of a face, counter-clockwise seen from outside the cell.
pub(crate) const FACE_CORNERS: [[u8; 4]; 6] = face_corners();

/// The two corners of each edge, lower corner first.
pub(crate) const EDGE_CORNERS: [[u8; 2]; 12] = edge_corners();

const fn edge_corners() -> [[u8; 2]; 12] {
    let mut out = [[0u8; 2]; 12];
    let mut e = 0;
    while e < 12 {
        let axis = e / 4;
        let k = e % 4;
        // The two other axes in increasing order take the bits of k.
        let (u, v) = match axis {
            0 => (1, 2),
            1 => (0, 2),
            _ => (0, 1),
        };
        let base = ((k & 1) << u) | ((k >> 1) << v);
        out[e] = [base as u8, (base | (1 << axis)) as u8];
        e += 1;
    }
    out
}

const fn edge_of(a: u8, b: u8) -> u8 {
    let lo = if a < b { a } else { b };
    let axis = (a ^ b).trailing_zeros() as u8;
    let (u, v) = match axis {
        0 => (1, 2),
        1 => (0, 2),
        _ => (0, 1),
    };
    4 * axis + ((lo >> u) & 1) + (((lo >> v) & 1) << 1)
}

const fn face_corners() -> [[u8; 4]; 6] {
    let mut out = [[0u8; 4]; 6];
    let mut f = 0;
    while f < 6 {
        let axis = f / 2;
        let side = (f % 2) as u8;
        // u x v = axis, so (0,0), (1,0), (1,1), (0,1) in (u, v) is counter-clockwise about
        // +axis; the low face, whose outward normal is -axis, takes the reverse order.
        let (u, v) = ((axis + 1) % 3, (axis + 2) % 3);
        let uv: [(u8, u8); 4] =
            if side == 1 { [(0, 0), (1, 0), (1, 1), (0, 1)] } else { [(0, 0), (0, 1), (1, 1), (1, 0)] };
        let mut i = 0;
        while i < 4 {
            out[f][i] = (side << axis) | (uv[i].0 << u) | (uv[i].1 << v);
            i += 1;
        }
        f += 1;
    }
    out
}

const fn edge_faces() -> [u8; 12] {
    let corners = face_corners();
    let mut out = [0u8; 12];
    let mut f = 0;
    while f < 6 {
        let mut i = 0;
        while i < 4 {
            out[edge_of(corners[f][i], corners[f][(i + 1) % 4]) as usize] |= 1 << f;
            i += 1;
        }
        f += 1;
    }
    out
}

/// The loops of one case under one choice on its ambiguous faces: `lens[..count]` split
/// `edges` into consecutive loops. A cell has at most 12 crossing edges and every loop has at
/// least three, so four loops at most.
#[derive(Clone, Copy, Debug, Default)]
pub(crate) struct Loops {
    edges: [u8; 12],
    lens: [u8; 4],
    count: u8,
}

impl Loops {
    pub(crate) fn iter(&self) -> impl Iterator<Item = &[u8]> {
        let mut start = 0;
        self.lens[..self.count as usize].iter().map(move |&len| {
            let s = &self.edges[start..start + len as usize];
            start += len as usize;
            s
        })
    }
}

pub(crate) struct Tables {
    /// The ambiguous faces of each case, as a mask over face numbers.
    pub(crate) ambiguous: [u8; 256],
    /// `case * 64 + joined`, where `joined` is a mask over the case's ambiguous faces.
    loops: Vec<Loops>,
}

impl Tables {
    pub(crate) fn loops(&self, case: u8, joined: u8) -> &Loops {
        &self.loops[case as usize * 64 + (joined & self.ambiguous[case as usize]) as usize]
    }
}

pub(crate) fn tables() -> &'static Tables {
    static TABLES: OnceLock<Tables> = OnceLock::new();
    TABLES.get_or_init(|| {
        let mut ambiguous = [0u8; 256];
        let mut loops = vec![Loops::default(); 256 * 64];
        for case in 0..256usize {
            ambiguous[case] = (0..6).filter(|&f| face_is_ambiguous(case as u8, f)).fold(0, |m, f| m | 1 << f);
            for joined in 0..64u8 {
                if joined & !ambiguous[case] == 0 {
                    loops[case * 64 + joined as usize] = build_loops(case as u8, joined);
                }
            }
        }
        Tables { ambiguous, loops }
    })
}

fn inside(case: u8, corner: u8) -> bool {
    case >> corner & 1 == 1
}

fn face_is_ambiguous(case: u8, face: usize) -> bool {
    let c = FACE_CORNERS[face].map(|k| inside(case, k));
    c[0] == c[2] && c[1] == c[3] && c[0] != c[1]
}

fn build_loops(case: u8, joined: u8) -> Loops {
    // succ[e] is the edge that the segment starting at edge e ends at.
    let mut succ = [u8::MAX; 12];
    for (f, corners) in FACE_CORNERS.iter().enumerate() {
        let inn = corners.map(|k| inside(case, k));
        // Face edge i joins corners i and i + 1.
        let edge = |i: usize| edge_of(corners[i % 4], corners[(i + 1) % 4]);
        if face_is_ambiguous(case, f) {
            for (i, &corner_inside) in inn.iter().enumerate() {
                let (prev, next) = (edge(i + 3), edge(i));
                if joined >> f & 1 == 0 && corner_inside {
                    // Cut off inside corner i: enter on the edge before it, leave after it.
                    succ[prev as usize] = next;
                } else if joined >> f & 1 == 1 && !corner_inside {
                    // Cut off outside corner i: enter on the edge after it, leave before it.
                    succ[next as usize] = prev;
                }
            }
        } else {
            let enter = (0..4).find(|&i| !inn[i] && inn[(i + 1) % 4]);
            let leave = (0..4).find(|&i| inn[i] && !inn[(i + 1) % 4]);
            if let (Some(a), Some(b)) = (enter, leave) {
                succ[edge(a) as usize] = edge(b);
            }
        }
    }
    let mut out = Loops::default();
    let mut used = 0;
    let mut seen = [false; 12];
    for start in 0..12u8 {
        if succ[start as usize] == u8::MAX || seen[start as usize] {
            continue;
        }
        let mut e = start;
        let mut len = 0;
        while !seen[e as usize] {
            seen[e as usize] = true;
            out.edges[used + len] = e;
            len += 1;
            e = succ[e as usize];
        }
        out.lens[out.count as usize] = len as u8;
        out.count += 1;
        used += len;
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn faces_wind_counter_clockwise_outward() {
        for (f, c) in FACE_CORNERS.iter().enumerate() {
            let p = |k: u8| [(k & 1) as i32, (k >> 1 & 1) as i32, (k >> 2 & 1) as i32];
            let (a, b, d) = (p(c[0]), p(c[1]), p(c[3]));
            let u = [b[0] - a[0], b[1] - a[1], b[2] - a[2]];
            let v = [d[0] - a[0], d[1] - a[1], d[2] - a[2]];
            let normal = [u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0]];
            let mut want = [0; 3];
            want[f / 2] = if f % 2 == 1 { 1 } else { -1 };
            assert_eq!(normal, want, "face {f}");
        }
        for (e, c) in EDGE_CORNERS.iter().enumerate() {
            assert_eq!(edge_of(c[0], c[1]) as usize, e);
            assert_eq!(EDGE_FACES[e].count_ones(), 2);
        }
    }

    /// Every crossing edge is on exactly one loop, every loop has at least three edges, and
    /// consecutive edges of a loop share a face.
    #[test]
    fn loops_cover_crossing_edges_once() {
        let t = tables();
        for case in 0..=255u8 {
            for joined in 0..64u8 {
                let loops = t.loops(case, joined);
                let mut count = [0; 12];
                for l in loops.iter() {
                    assert!(l.len() >= 3, "case {case} joined {joined}");
                    for (i, &e) in l.iter().enumerate() {
                        count[e as usize] += 1;
                        let next = l[(i + 1) % l.len()];
                        assert_ne!(EDGE_FACES[e as usize] & EDGE_FACES[next as usize], 0);
                    }
                }
                for (e, c) in EDGE_CORNERS.iter().enumerate() {
                    let crossing = inside(case, c[0]) != inside(case, c[1]);
                    assert_eq!(count[e], crossing as i32, "case {case} joined {joined} edge {e}");
                }
            }
        }
    }

    /// A single inside corner gives one triangle whose normal points away from the corner.
    #[test]
    fn one_corner_winds_outward() {
        let loops = tables().loops(1, 0);
        let l: Vec<&[u8]> = loops.iter().collect();
        assert_eq!(l.len(), 1);
        let mid = |e: u8| {
            let [a, b] = EDGE_CORNERS[e as usize];
            std::array::from_fn::<f32, 3, _>(|k| ((a >> k & 1) + (b >> k & 1)) as f32 / 2.0)
        };
        let [p, q, r] = [mid(l[0][0]), mid(l[0][1]), mid(l[0][2])];
        let u = [q[0] - p[0], q[1] - p[1], q[2] - p[2]];
        let v = [r[0] - p[0], r[1] - p[1], r[2] - p[2]];
        let n = [u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0]];
        assert!(n.iter().all(|&c| c > 0.0), "{n:?}");
    }
}
