//! The compact binary formats the viewer reads (docs/API.md): meshes (`WRMS`) and plane slices
//! (`WRSL`). Little-endian throughout, every array 4-byte aligned.

use mesh::Mesh;

const MESH_MAGIC: &[u8; 4] = b"WRMS";
const SLICE_MAGIC: &[u8; 4] = b"WRSL";
const FORMAT_VERSION: u32 = 1;
/// The mesh header: magic, version, vertex and triangle counts, flags, bounds.
pub(crate) const MESH_HEADER_BYTES: usize = 44;
const FLAG_NORMALS: u32 = 1;
const FLAG_COLOURS: u32 = 2;

/// A mesh as positions, then normals and colours when it has them, then indices.
pub(crate) fn encode_mesh(mesh: &Mesh) -> Vec<u8> {
    let n = mesh.vertex_count();
    let flags = if mesh.has_normals() { FLAG_NORMALS } else { 0 } | if mesh.has_colors() { FLAG_COLOURS } else { 0 };
    let size = MESH_HEADER_BYTES
        + 12 * n
        + if mesh.has_normals() { 12 * n } else { 0 }
        + if mesh.has_colors() { 4 * n } else { 0 }
        + 12 * mesh.triangle_count();
    let mut out = Vec::with_capacity(size);
    out.extend_from_slice(MESH_MAGIC);
    for word in [FORMAT_VERSION, n as u32, mesh.triangle_count() as u32, flags] {
        out.extend_from_slice(&word.to_le_bytes());
    }
    let (lo, hi) = mesh.bounds().unwrap_or(([0.0; 3], [0.0; 3]));
    floats(&mut out, lo.iter().chain(&hi));
    floats(&mut out, mesh.positions.iter().flatten());
    floats(&mut out, mesh.normals.iter().flatten());
    for c in &mesh.colors {
        out.extend(c.iter().map(|&v| unit_byte(v)));
        out.push(255);
    }
    for index in mesh.triangles.iter().flatten() {
        out.extend_from_slice(&index.to_le_bytes());
    }
    debug_assert_eq!(out.len(), size);
    out
}

/// The slice header: magic, version, size, and the plane's in-plane axes; the RGBA pixels
/// follow.
pub(crate) fn slice_header(size: u32, u: [f32; 3], v: [f32; 3]) -> Vec<u8> {
    let mut out = Vec::with_capacity(36 + 4 * (size as usize).pow(2));
    out.extend_from_slice(SLICE_MAGIC);
    out.extend_from_slice(&FORMAT_VERSION.to_le_bytes());
    out.extend_from_slice(&size.to_le_bytes());
    floats(&mut out, u.iter().chain(&v));
    out
}

/// A colour channel in 0..1 as a byte; out-of-range values clamp, NaN is 0.
pub(crate) fn unit_byte(v: f32) -> u8 {
    (v.clamp(0.0, 1.0) * 255.0).round() as u8
}

fn floats<'a>(out: &mut Vec<u8>, values: impl Iterator<Item = &'a f32>) {
    for v in values {
        out.extend_from_slice(&v.to_le_bytes());
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_triangle_with_colours_and_no_normals() {
        let mesh = Mesh {
            positions: vec![[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 2.0, -1.0]],
            normals: vec![],
            colors: vec![[1.0, 0.5, -1.0]; 3],
            triangles: vec![[0, 1, 2]],
        };
        let bytes = encode_mesh(&mesh);
        assert_eq!(bytes.len(), 44 + 36 + 12 + 12);
        assert_eq!(&bytes[..4], b"WRMS");
        let word = |i: usize| u32::from_le_bytes(bytes[i..i + 4].try_into().unwrap());
        assert_eq!([word(4), word(8), word(12), word(16)], [1, 3, 1, FLAG_COLOURS]);
        let float = |i: usize| f32::from_le_bytes(bytes[i..i + 4].try_into().unwrap());
        assert_eq!([float(20), float(28), float(36), float(40)], [0.0, -1.0, 2.0, 0.0]);
        assert_eq!(&bytes[80..84], &[255, 128, 0, 255]);
        assert_eq!([word(92), word(96), word(100)], [0, 1, 2]);
    }

    #[test]
    fn an_empty_mesh_is_a_header_of_zeros() {
        let bytes = encode_mesh(&Mesh::default());
        assert_eq!(bytes.len(), MESH_HEADER_BYTES);
        assert!(bytes[4..8] == [1, 0, 0, 0] && bytes[8..].iter().all(|&b| b == 0));
    }
}
