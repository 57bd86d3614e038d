//! Checks and measures of meshes: closed-manifold validity, finite values, volume, area,
//! Euler characteristic and connected components.

use std::collections::HashMap;

use crate::{Defect, Error, Mesh};

/// Checks that the mesh bounds a solid: [`is_closed_manifold_surface`], no triangle of zero
/// area and no two vertices at the same position. Fails with the first [`Defect`] found.
pub fn is_closed_manifold(mesh: &Mesh) -> Result<(), Error> {
    is_closed_manifold_surface(mesh)?;
    if let Some((t, tri)) = mesh.triangles.iter().enumerate().find(|(_, tri)| triangle_area(mesh, tri) == 0.0) {
        return Err(Defect::NoArea { triangle: t, corners: *tri }.into());
    }
    let mut at: HashMap<[u32; 3], usize> = HashMap::with_capacity(mesh.positions.len());
    for (v, p) in mesh.positions.iter().enumerate() {
        // +0.0 and -0.0 are the same position.
        let key = p.map(|c| (c + 0.0).to_bits());
        if let Some(w) = at.insert(key, v) {
            return Err(Defect::Coincident { first: w, second: v, at: *p }.into());
        }
    }
    Ok(())
}

/// Checks the mesh's connectivity alone, whatever the positions: indices in range, no
/// triangle repeating a vertex, every vertex used, every edge used by exactly two triangles
/// in opposite directions, and the triangles around each vertex forming a single fan (no
/// pinched vertices). Fails with the first [`Defect`] found.
pub fn is_closed_manifold_surface(mesh: &Mesh) -> Result<(), Error> {
    check_indices(mesh)?;
    let n = mesh.positions.len();
    let mut used = vec![false; n];
    for (t, tri) in mesh.triangles.iter().enumerate() {
        if tri[0] == tri[1] || tri[1] == tri[2] || tri[0] == tri[2] {
            return Err(Defect::RepeatedVertex { triangle: t, corners: *tri }.into());
        }
        tri.iter().for_each(|&v| used[v as usize] = true);
    }
    if let Some(v) = used.iter().position(|u| !u) {
        return Err(Defect::UnusedVertex(v).into());
    }
    // Each directed edge once, so each vertex's outgoing edges name its fan's triangles.
    let mut next: HashMap<(u32, u32), u32> = HashMap::with_capacity(3 * mesh.triangles.len());
    for tri in &mesh.triangles {
        for k in 0..3 {
            let (a, b, c) = (tri[k], tri[(k + 1) % 3], tri[(k + 2) % 3]);
            if next.insert((a, b), c).is_some() {
                return Err(Defect::EdgeUsedTwice { from: a, to: b }.into());
            }
        }
    }
    if let Some(&(a, b)) = next.keys().find(|&&(a, b)| !next.contains_key(&(b, a))) {
        return Err(Defect::OpenEdge { from: a, to: b }.into());
    }
    // Around vertex a, triangle (a, b, c) is followed by the triangle on edge a->c.
    let mut fan_size = vec![0usize; n];
    for &(a, _) in next.keys() {
        fan_size[a as usize] += 1;
    }
    let mut visited = vec![false; n];
    for &(a, first) in next.keys() {
        if std::mem::replace(&mut visited[a as usize], true) {
            continue;
        }
        let (mut b, mut steps) = (first, 0);
        loop {
            b = next[&(a, b)];
            steps += 1;
            if b == first {
                break;
            }
        }
        if steps != fan_size[a as usize] {
            return Err(Defect::Pinched(a).into());
        }
    }
    Ok(())
}

/// Checks that every position, normal and colour is finite, and that normals and colours are
/// empty or one per vertex.
pub fn check_finite(mesh: &Mesh) -> Result<(), Error> {
    let n = mesh.positions.len();
    for (what, values) in [("normals", &mesh.normals), ("colors", &mesh.colors)] {
        if !values.is_empty() && values.len() != n {
            return Err(Defect::AttributeCount { what, count: values.len(), vertices: n }.into());
        }
    }
    for (what, values) in [("position", &mesh.positions), ("normal", &mesh.normals), ("color", &mesh.colors)] {
        if let Some(vertex) = values.iter().position(|v| v.iter().any(|c| !c.is_finite())) {
            return Err(Defect::NotFinite { what, vertex, value: values[vertex] }.into());
        }
    }
    Ok(())
}

/// Checks that every triangle's vertices exist.
pub fn check_indices(mesh: &Mesh) -> Result<(), Error> {
    let vertices = mesh.positions.len();
    for (triangle, tri) in mesh.triangles.iter().enumerate() {
        if let Some(&vertex) = tri.iter().find(|&&v| v as usize >= vertices) {
            return Err(Defect::VertexOutOfRange { triangle, vertex, vertices }.into());
        }
    }
    Ok(())
}

fn corners(mesh: &Mesh, tri: &[u32; 3]) -> [[f64; 3]; 3] {
    tri.map(|v| mesh.positions[v as usize].map(|c| c as f64))
}

fn sub(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

fn cross(u: [f64; 3], v: [f64; 3]) -> [f64; 3] {
    [u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0]]
}

fn dot(u: [f64; 3], v: [f64; 3]) -> f64 {
    u[0] * v[0] + u[1] * v[1] + u[2] * v[2]
}

fn triangle_area(mesh: &Mesh, tri: &[u32; 3]) -> f64 {
    let [a, b, c] = corners(mesh, tri);
    let n = cross(sub(b, a), sub(c, a));
    0.5 * dot(n, n).sqrt()
}

/// The signed volume enclosed (divergence theorem): positive when triangles wind
/// counter-clockwise seen from outside. Meaningful for closed meshes.
pub fn volume(mesh: &Mesh) -> f64 {
    mesh.triangles
        .iter()
        .map(|tri| {
            let [a, b, c] = corners(mesh, tri);
            dot(a, cross(b, c))
        })
        .sum::<f64>()
        / 6.0
}

pub fn area(mesh: &Mesh) -> f64 {
    mesh.triangles.iter().map(|tri| triangle_area(mesh, tri)).sum()
}

/// V - E + F, counting each edge once whatever its direction: 2 for a sphere, 0 for a torus,
/// 2 - 2g summed over the components of a closed mesh.
pub fn euler_characteristic(mesh: &Mesh) -> i64 {
    let mut edges = std::collections::HashSet::with_capacity(3 * mesh.triangles.len() / 2);
    for tri in &mesh.triangles {
        for k in 0..3 {
            let (a, b) = (tri[k], tri[(k + 1) % 3]);
            edges.insert((a.min(b), a.max(b)));
        }
    }
    mesh.positions.len() as i64 - edges.len() as i64 + mesh.triangles.len() as i64
}

/// The number of connected pieces, vertices joined by triangles (unused vertices count alone).
pub fn components(mesh: &Mesh) -> usize {
    let mut parent: Vec<usize> = (0..mesh.positions.len()).collect();
    fn root(parent: &mut [usize], mut v: usize) -> usize {
        while parent[v] != v {
            parent[v] = parent[parent[v]];
            v = parent[v];
        }
        v
    }
    let n = parent.len();
    for tri in mesh.triangles.iter().filter(|t| t.iter().all(|&v| (v as usize) < n)) {
        for k in 1..3 {
            let (a, b) = (root(&mut parent, tri[0] as usize), root(&mut parent, tri[k] as usize));
            parent[a] = b;
        }
    }
    (0..n).filter(|&v| root(&mut parent, v) == v).count()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The defect a check found.
    fn defect(checked: Result<(), Error>) -> Defect {
        match checked {
            Err(Error::Invalid(defect)) => defect,
            other => panic!("expected a defect, got {other:?}"),
        }
    }

    /// The unit cube, outward.
    fn cube() -> Mesh {
        let positions = (0..8).map(|c| [(c & 1) as f32, (c >> 1 & 1) as f32, (c >> 2 & 1) as f32]).collect();
        let quads = [[0, 2, 3, 1], [4, 5, 7, 6], [0, 1, 5, 4], [2, 6, 7, 3], [0, 4, 6, 2], [1, 3, 7, 5]];
        let triangles = quads.iter().flat_map(|q| [[q[0], q[1], q[2]], [q[0], q[2], q[3]]]).collect();
        Mesh { positions, triangles, ..Mesh::default() }
    }

    #[test]
    fn cube_measures() {
        let m = cube();
        is_closed_manifold(&m).unwrap();
        check_finite(&m).unwrap();
        assert!((volume(&m) - 1.0).abs() < 1e-12);
        assert!((area(&m) - 6.0).abs() < 1e-12);
        assert_eq!(euler_characteristic(&m), 2);
        assert_eq!(components(&m), 1);
    }

    #[test]
    fn inward_cube_has_negative_volume() {
        let mut m = cube();
        m.triangles.iter_mut().for_each(|t| t.swap(1, 2));
        assert!((volume(&m) + 1.0).abs() < 1e-12);
        is_closed_manifold(&m).unwrap();
    }

    #[test]
    fn defects_are_found() {
        let mut open = cube();
        open.triangles.pop();
        assert!(matches!(defect(is_closed_manifold(&open)), Defect::OpenEdge { .. }));

        let mut flipped = cube();
        flipped.triangles[0].swap(1, 2);
        assert!(is_closed_manifold(&flipped).is_err());

        let mut out_of_range = cube();
        out_of_range.triangles[0][0] = 99;
        assert!(matches!(defect(is_closed_manifold(&out_of_range)), Defect::VertexOutOfRange { vertex: 99, .. }));

        let mut duplicate = cube();
        duplicate.positions.push([0.0, 0.0, 0.0]);
        duplicate.triangles.push([8, 8, 8]);
        assert!(matches!(defect(is_closed_manifold(&duplicate)), Defect::RepeatedVertex { .. }));

        // Positions alone: the connectivity is still a closed manifold.
        let mut flat = cube();
        flat.positions[1] = [0.0, 1.0, 0.0];
        assert!(matches!(defect(is_closed_manifold(&flat)), Defect::Coincident { .. }));
        is_closed_manifold_surface(&flat).unwrap();
        flat.positions[1] = [0.5, 0.5, 0.0];
        assert!(matches!(defect(is_closed_manifold(&flat)), Defect::NoArea { .. }));

        let mut nan = cube();
        nan.positions[3][1] = f32::NAN;
        assert!(matches!(defect(check_finite(&nan)), Defect::NotFinite { what: "position", vertex: 3, .. }));
        nan.positions[3][1] = 1.0;
        nan.normals = vec![[0.0; 3]; 7];
        assert!(check_finite(&nan).is_err());
    }

    /// Two cubes sharing one corner: every edge is fine, the shared vertex is pinched.
    #[test]
    fn pinched_vertex_is_found() {
        let a = cube();
        let mut m = a.clone();
        let shift = a.positions.len() as u32 - 1;
        // The second cube's corner 0 is the first's corner 7.
        m.positions.extend(a.positions[1..].iter().map(|p| p.map(|c| c + 1.0)));
        m.triangles.extend(a.triangles.iter().map(|t| t.map(|v| if v == 0 { 7 } else { v + shift })));
        assert!(matches!(defect(is_closed_manifold(&m)), Defect::Pinched(_)));
        assert_eq!(components(&m), 1);
    }
}
