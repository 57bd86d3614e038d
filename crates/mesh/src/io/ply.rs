//! PLY: the binary little-endian writer, with float positions and normals, byte colours and
//! triangle faces as `list uchar int`.

use std::io::{self, Write};

use super::{clamped, invalid, validate, Output};
use crate::Mesh;

pub fn write_ply<W: Write>(mesh: &Mesh, writer: W) -> io::Result<u64> {
    validate(mesh)?;
    // Indices go out as `int`, so the largest must fit an i32.
    if mesh.vertex_count() > i32::MAX as usize {
        return Err(invalid(format!(
            "{} vertices are more than PLY indices reach",
            mesh.vertex_count()
        )));
    }
    let mut out = Output::new(writer);
    writeln!(out, "ply")?;
    writeln!(out, "format binary_little_endian 1.0")?;
    writeln!(out, "comment written by wrmr")?;
    writeln!(out, "element vertex {}", mesh.vertex_count())?;
    let mut properties = vec!["x", "y", "z"];
    if mesh.has_normals() {
        properties.extend(["nx", "ny", "nz"]);
    }
    for name in properties {
        writeln!(out, "property float {name}")?;
    }
    if mesh.has_colors() {
        for name in ["red", "green", "blue"] {
            writeln!(out, "property uchar {name}")?;
        }
    }
    writeln!(out, "element face {}", mesh.triangle_count())?;
    writeln!(out, "property list uchar int vertex_indices")?;
    writeln!(out, "end_header")?;
    for (i, position) in mesh.positions.iter().enumerate() {
        for vector in std::iter::once(position).chain(mesh.normals.get(i)) {
            for component in vector {
                out.write_all(&component.to_le_bytes())?;
            }
        }
        if let Some(&color) = mesh.colors.get(i) {
            out.write_all(&clamped(color).map(|c| (c * 255.0).round() as u8))?;
        }
    }
    for triangle in &mesh.triangles {
        out.write_all(&[3])?;
        for &index in triangle {
            // In range: validation bounded indices by the vertex count checked above.
            out.write_all(&(index as i32).to_le_bytes())?;
        }
    }
    out.finish()
}
