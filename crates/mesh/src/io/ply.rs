//! PLY: the binary little-endian writer, with float positions and normals, byte colours and
//! triangle faces as `list uchar int`.

use std::io::Write;

use super::{clamped, validate, Format, Output};
use crate::{Error, Mesh};

pub fn write_ply<W: Write>(mesh: &Mesh, writer: W) -> Result<u64, Error> {
    validate(mesh)?;
    // Indices go out as `int`, so the largest must fit an i32.
    if mesh.vertex_count() > i32::MAX as usize {
        return Err(Error::TooLargeFor { format: Format::Ply, what: "vertices", count: mesh.vertex_count() as u64 });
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::io::testing::{assert_same_corners, bare, cube, icosphere};

    fn written(mesh: &Mesh) -> Vec<u8> {
        let mut bytes = Vec::new();
        write_ply(mesh, &mut bytes).unwrap();
        bytes
    }

    /// A test-only reader of binary little-endian PLY with `float` and `uchar` vertex
    /// properties and `list uchar int` faces, driven by the header rather than by what the
    /// writer is known to do.
    fn parse(bytes: &[u8]) -> Mesh {
        const END: &[u8] = b"end_header\n";
        let end = bytes.windows(END.len()).position(|w| w == END).unwrap() + END.len();
        let header = std::str::from_utf8(&bytes[..end]).unwrap();
        let mut lines = header.lines();
        assert_eq!(lines.next(), Some("ply"));
        assert_eq!(lines.next(), Some("format binary_little_endian 1.0"));
        /// An element's name, count, and properties as (type, name).
        type Element<'h> = (&'h str, usize, Vec<(&'h str, &'h str)>);
        let mut elements: Vec<Element> = Vec::new();
        for line in lines {
            let words: Vec<&str> = line.split(' ').collect();
            match *words.as_slice() {
                ["comment", ..] | ["end_header"] => {}
                ["element", name, count] => elements.push((name, count.parse().unwrap(), vec![])),
                ["property", kind, name] => elements.last_mut().unwrap().2.push((kind, name)),
                ["property", "list", "uchar", "int", name] => elements.last_mut().unwrap().2.push(("list", name)),
                _ => panic!("unexpected header line {line:?}"),
            }
        }
        let mut body = &bytes[end..];
        let mut take = |n: usize| {
            let (head, rest) = body.split_at(n);
            body = rest;
            head
        };
        let mut mesh = Mesh::default();
        for (element, count, properties) in &elements {
            for _ in 0..*count {
                let mut values = std::collections::HashMap::new();
                for &(kind, name) in properties {
                    match kind {
                        "float" => {
                            values.insert(name, f32::from_le_bytes(take(4).try_into().unwrap()));
                        }
                        "uchar" => {
                            values.insert(name, f32::from(take(1)[0]) / 255.0);
                        }
                        "list" => {
                            assert_eq!(take(1)[0], 3);
                            let index = |b: &[u8]| i32::from_le_bytes(b.try_into().unwrap()) as u32;
                            let corners = take(12);
                            mesh.triangles.push([0, 1, 2].map(|i| index(&corners[4 * i..4 * i + 4])));
                        }
                        _ => panic!("unexpected property type {kind}"),
                    }
                }
                if *element == "vertex" {
                    let vector = |names: [&str; 3]| names.map(|name| values.get(name).copied());
                    mesh.positions.push(vector(["x", "y", "z"]).map(Option::unwrap));
                    if let [Some(x), Some(y), Some(z)] = vector(["nx", "ny", "nz"]) {
                        mesh.normals.push([x, y, z]);
                    }
                    if let [Some(r), Some(g), Some(b)] = vector(["red", "green", "blue"]) {
                        mesh.colors.push([r, g, b]);
                    }
                }
            }
        }
        assert!(body.is_empty(), "{} bytes after the last element", body.len());
        mesh
    }

    #[test]
    fn round_trips_to_colour_quantisation() {
        for mesh in [cube(), icosphere(2), bare(icosphere(1))] {
            let back = parse(&written(&mesh));
            assert_eq!(back.vertex_count(), mesh.vertex_count());
            assert_eq!(back.positions, mesh.positions);
            assert_eq!(back.normals, mesh.normals);
            assert_eq!(back.has_colors(), mesh.has_colors());
            assert_same_corners(&mesh, &back, 1.0 / 255.0);
        }
    }

    #[test]
    fn declares_the_documented_header() {
        let bytes = written(&cube());
        let header = String::from_utf8_lossy(&bytes[..bytes.windows(10).position(|w| w == b"end_header").unwrap()]);
        let expected = "element vertex 8\nproperty float x\nproperty float y\nproperty float z\n\
                        property float nx\nproperty float ny\nproperty float nz\nproperty uchar red\n\
                        property uchar green\nproperty uchar blue\nelement face 12\n\
                        property list uchar int vertex_indices\n";
        assert!(header.ends_with(expected), "{header}");
        let header_length = header.len() + "end_header\n".len();
        assert_eq!(bytes.len(), header_length + 8 * (24 + 3) + 12 * 13);
    }

    #[test]
    fn empty_meshes_have_empty_elements() {
        let bytes = written(&Mesh::default());
        let text = std::str::from_utf8(&bytes).unwrap();
        assert!(text.contains("element vertex 0\n") && text.contains("element face 0\n"));
        assert!(text.ends_with("end_header\n"));
        assert_eq!(parse(&bytes), Mesh::default());
    }
}
