//! Test meshes and helpers the format tests share: a cube, an icosphere, comparisons of
//! meshes through a format, and byte mutations for the robustness tests.

use std::collections::HashMap;

use proptest::prelude::*;

use crate::Mesh;

/// The cube [-1, 1]³ with a vertex per corner, corner normals and corner colours.
pub fn cube() -> Mesh {
    // Vertex i has x, y, z = +1 where bit 0, 1, 2 of i is set.
    let positions: Vec<[f32; 3]> =
        (0..8).map(|i| std::array::from_fn(|axis| if i >> axis & 1 == 1 { 1.0 } else { -1.0 })).collect();
    let quads = [[0, 4, 6, 2], [1, 3, 7, 5], [0, 1, 5, 4], [2, 6, 7, 3], [0, 2, 3, 1], [4, 5, 7, 6]];
    let triangles = quads.iter().flat_map(|&[a, b, c, d]| [[a, b, c], [a, c, d]]).collect();
    with_radial_attributes(positions, triangles)
}

/// An icosahedron subdivided `levels` times onto the unit sphere, with radial normals and
/// colours that vary smoothly with position.
pub fn icosphere(levels: u32) -> Mesh {
    let t = (1.0 + 5f32.sqrt()) / 2.0;
    let mut positions: Vec<[f32; 3]> = [
        [-1.0, t, 0.0],
        [1.0, t, 0.0],
        [-1.0, -t, 0.0],
        [1.0, -t, 0.0],
        [0.0, -1.0, t],
        [0.0, 1.0, t],
        [0.0, -1.0, -t],
        [0.0, 1.0, -t],
        [t, 0.0, -1.0],
        [t, 0.0, 1.0],
        [-t, 0.0, -1.0],
        [-t, 0.0, 1.0],
    ]
    .map(super::normalized)
    .to_vec();
    let mut triangles: Vec<[u32; 3]> = vec![
        [0, 11, 5],
        [0, 5, 1],
        [0, 1, 7],
        [0, 7, 10],
        [0, 10, 11],
        [1, 5, 9],
        [5, 11, 4],
        [11, 10, 2],
        [10, 7, 6],
        [7, 1, 8],
        [3, 9, 4],
        [3, 4, 2],
        [3, 2, 6],
        [3, 6, 8],
        [3, 8, 9],
        [4, 9, 5],
        [2, 4, 11],
        [6, 2, 10],
        [8, 6, 7],
        [9, 8, 1],
    ];
    for _ in 0..levels {
        let mut midpoints = HashMap::new();
        let mut midpoint = |a: u32, b: u32| {
            *midpoints.entry((a.min(b), a.max(b))).or_insert_with(|| {
                let (p, q) = (positions[a as usize], positions[b as usize]);
                positions.push(super::normalized(std::array::from_fn(|i| p[i] + q[i])));
                positions.len() as u32 - 1
            })
        };
        triangles = triangles
            .iter()
            .flat_map(|&[a, b, c]| {
                let (ab, bc, ca) = (midpoint(a, b), midpoint(b, c), midpoint(c, a));
                [[a, ab, ca], [b, bc, ab], [c, ca, bc], [ab, bc, ca]]
            })
            .collect();
    }
    with_radial_attributes(positions, triangles)
}

fn with_radial_attributes(positions: Vec<[f32; 3]>, triangles: Vec<[u32; 3]>) -> Mesh {
    Mesh {
        normals: positions.iter().map(|&p| super::normalized(p)).collect(),
        colors: positions.iter().map(|p| p.map(|c| (c + 1.0) / 2.0)).collect(),
        positions,
        triangles,
    }
}

/// `mesh` without its normals and colours.
pub fn bare(mut mesh: Mesh) -> Mesh {
    mesh.normals.clear();
    mesh.colors.clear();
    mesh
}

/// Asserts that `actual` has the triangles of `expected` in the same order, corner by corner,
/// with the same positions, and with normals and colours agreeing (colours to within
/// `color_tolerance`) wherever `actual` has them. Vertex numbering may differ.
pub fn assert_same_corners(expected: &Mesh, actual: &Mesh, color_tolerance: f32) {
    assert_eq!(actual.triangle_count(), expected.triangle_count());
    assert_eq!(actual.bounds(), expected.bounds());
    let close = |a: [f32; 3], b: [f32; 3], tolerance: f32| a.iter().zip(b).all(|(x, y)| (x - y).abs() <= tolerance);
    for (t, (e, a)) in expected.triangles.iter().zip(&actual.triangles).enumerate() {
        for (&ei, &ai) in e.iter().zip(a) {
            let (ei, ai) = (ei as usize, ai as usize);
            assert_eq!(actual.positions[ai], expected.positions[ei], "triangle {t}");
            if actual.has_normals() {
                assert!(close(actual.normals[ai], expected.normals[ei], 1e-6), "triangle {t}");
            }
            if actual.has_colors() {
                let (a, e) = (actual.colors[ai], expected.colors[ei]);
                assert!(close(a, e, color_tolerance), "triangle {t}: {a:?} vs {e:?}");
            }
        }
    }
}

/// Edits of a byte string: each `(position, kind, byte)` overwrites, inserts, deletes from or
/// truncates at `position` modulo the length.
pub fn edits() -> impl Strategy<Value = Vec<(usize, u8, u8)>> {
    prop::collection::vec((any::<usize>(), 0u8..4, any::<u8>()), 1..8)
}

pub fn mutated(bytes: &[u8], edits: &[(usize, u8, u8)]) -> Vec<u8> {
    let mut bytes = bytes.to_vec();
    for &(position, kind, byte) in edits {
        let at = position % (bytes.len() + 1);
        match kind {
            0 if at < bytes.len() => bytes[at] = byte,
            1 => bytes.insert(at, byte),
            2 if at < bytes.len() => drop(bytes.drain(at..(at + byte as usize).min(bytes.len()))),
            _ => bytes.truncate(at),
        }
    }
    bytes
}

#[test]
fn test_meshes_wind_outwards() {
    for mesh in [cube(), icosphere(2)] {
        for &[a, b, c] in &mesh.triangles {
            let [a, b, c] = [a, b, c].map(|i| mesh.positions[i as usize]);
            let n = super::facet_normal(a, b, c);
            let centroid: [f32; 3] = std::array::from_fn(|i| a[i] + b[i] + c[i]);
            assert!(n.iter().zip(centroid).map(|(n, c)| n * c).sum::<f32>() > 0.0);
        }
    }
    assert_eq!(icosphere(2).triangle_count(), 320);
    assert_eq!(icosphere(2).vertex_count(), 162);
}
