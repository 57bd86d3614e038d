//! Checks and measures of meshes: closed-manifold validity, finite values, volume, area,
//! Euler characteristic and connected components.

use std::collections::HashMap;

use crate::Mesh;

/// Checks that the mesh bounds a solid: [`is_closed_manifold_surface`], no triangle of zero
/// area and no two vertices at the same position. Says what is wrong first.
pub fn is_closed_manifold(mesh: &Mesh) -> Result<(), String> {
    is_closed_manifold_surface(mesh)?;
    if let Some((t, tri)) = mesh.triangles.iter().enumerate().find(|(_, tri)| triangle_area(mesh, tri) == 0.0) {
        return Err(format!("triangle {t} {tri:?} has no area"));
    }
    let mut at: HashMap<[u32; 3], usize> = HashMap::with_capacity(mesh.positions.len());
    for (v, p) in mesh.positions.iter().enumerate() {
        // +0.0 and -0.0 are the same position.
        let key = p.map(|c| (c + 0.0).to_bits());
        if let Some(w) = at.insert(key, v) {
            return Err(format!("vertices {w} and {v} are both at {p:?}"));
        }
    }
    Ok(())
}

/// Checks the mesh's connectivity alone, whatever the positions: indices in range, no
/// triangle repeating a vertex, every vertex used, every edge used by exactly two triangles
/// in opposite directions, and the triangles around each vertex forming a single fan (no
/// pinched vertices). Says what is wrong first.
pub fn is_closed_manifold_surface(mesh: &Mesh) -> Result<(), String> {
    let n = mesh.positions.len();
    let mut used = vec![false; n];
    for (t, tri) in mesh.triangles.iter().enumerate() {
        if let Some(&v) = tri.iter().find(|&&v| v as usize >= n) {
            return Err(format!("triangle {t} uses vertex {v}, but there are {n}"));
        }
        if tri[0] == tri[1] || tri[1] == tri[2] || tri[0] == tri[2] {
            return Err(format!("triangle {t} {tri:?} repeats a vertex"));
        }
        tri.iter().for_each(|&v| used[v as usize] = true);
    }
    if let Some(v) = used.iter().position(|u| !u) {
        return Err(format!("vertex {v} is used by no triangle"));
    }
    // Each directed edge once, so each vertex's outgoing edges name its fan's triangles.
    let mut next: HashMap<(u32, u32), u32> = HashMap::with_capacity(3 * mesh.triangles.len());
    for tri in &mesh.triangles {
        for k in 0..3 {
            let (a, b, c) = (tri[k], tri[(k + 1) % 3], tri[(k + 2) % 3]);
            if next.insert((a, b), c).is_some() {
                return Err(format!("edge {a}->{b} is used twice in the same direction"));
            }
        }
    }
    if let Some(&(a, b)) = next.keys().find(|&&(a, b)| !next.contains_key(&(b, a))) {
        return Err(format!("edge {a}->{b} has no triangle on its other side"));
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
            return Err(format!("vertex {a} is pinched: its triangles form more than one fan"));
        }
    }
    Ok(())
}

/// Checks that every position, normal and colour is finite, and that normals and colours are
/// empty or one per vertex.
pub fn check_finite(mesh: &Mesh) -> Result<(), String> {
    let n = mesh.positions.len();
    for (name, values) in [("normals", &mesh.normals), ("colors", &mesh.colors)] {
        if !values.is_empty() && values.len() != n {
            return Err(format!("{} {name} for {n} vertices", values.len()));
        }
    }
    for (name, values) in [("position", &mesh.positions), ("normal", &mesh.normals), ("color", &mesh.colors)] {
        if let Some(i) = values.iter().position(|v| v.iter().any(|c| !c.is_finite())) {
            return Err(format!("{name} {i} is {:?}", values[i]));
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
        assert_eq!(is_closed_manifold(&m), Ok(()));
        assert_eq!(check_finite(&m), Ok(()));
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
        assert_eq!(is_closed_manifold(&m), Ok(()));
    }

    #[test]
    fn defects_are_found() {
        let mut open = cube();
        open.triangles.pop();
        assert!(is_closed_manifold(&open).unwrap_err().contains("other side"));

        let mut flipped = cube();
        flipped.triangles[0].swap(1, 2);
        assert!(is_closed_manifold(&flipped).is_err());

        let mut out_of_range = cube();
        out_of_range.triangles[0][0] = 99;
        assert!(is_closed_manifold(&out_of_range).unwrap_err().contains("99"));

        let mut duplicate = cube();
        duplicate.positions.push([0.0, 0.0, 0.0]);
        duplicate.triangles.push([8, 8, 8]);
        assert!(is_closed_manifold(&duplicate).unwrap_err().contains("repeats"));

        // Positions alone: the connectivity is still a closed manifold.
        let mut flat = cube();
        flat.positions[1] = [0.0, 1.0, 0.0];
        assert!(is_closed_manifold(&flat).unwrap_err().contains("both at"));
        assert_eq!(is_closed_manifold_surface(&flat), Ok(()));
        flat.positions[1] = [0.5, 0.5, 0.0];
        assert!(is_closed_manifold(&flat).unwrap_err().contains("no area"));

        let mut nan = cube();
        nan.positions[3][1] = f32::NAN;
        assert!(check_finite(&nan).unwrap_err().contains("position 3"));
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
        assert!(is_closed_manifold(&m).unwrap_err().contains("pinched"));
        assert_eq!(components(&m), 1);
    }
}
