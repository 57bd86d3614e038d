//! X3D: the XML-encoded writer, one Shape holding an IndexedFaceSet with its Coordinate and,
//! when the mesh has them, per-vertex Normal and Color nodes.

use std::io::{self, Write};

use super::{clamped, validate, Output};
use crate::{Error, Mesh};

/// Writes an X3D 3.3 document in the Interchange profile.
pub fn write_x3d<W: Write>(mesh: &Mesh, writer: W) -> Result<u64, Error> {
    validate(mesh)?;
    let mut out = Output::new(writer);
    writeln!(out, r#"<?xml version="1.0" encoding="UTF-8"?>"#)?;
    writeln!(
        out,
        r#"<!DOCTYPE X3D PUBLIC "ISO//Web3D//DTD X3D 3.3//EN" "http://www.web3d.org/specifications/x3d-3.3.dtd">"#
    )?;
    writeln!(
        out,
        r#"<X3D profile="Interchange" version="3.3" xmlns:xsd="http://www.w3.org/2001/XMLSchema-instance" xsd:noNamespaceSchemaLocation="http://www.web3d.org/specifications/x3d-3.3.xsd">"#
    )?;
    writeln!(out, "  <head>")?;
    writeln!(out, r#"    <meta name="generator" content="wrmr"/>"#)?;
    writeln!(out, "  </head>")?;
    writeln!(out, "  <Scene>")?;
    writeln!(out, "    <Shape>")?;
    writeln!(out, "      <Appearance>")?;
    writeln!(out, r#"        <Material diffuseColor="0.8 0.8 0.8"/>"#)?;
    writeln!(out, "      </Appearance>")?;
    write!(
        out,
        r#"      <IndexedFaceSet solid="true" ccw="true" convex="true" colorPerVertex="true" normalPerVertex="true" coordIndex=""#
    )?;
    for (i, [a, b, c]) in mesh.triangles.iter().enumerate() {
        let separator = if i == 0 { "" } else { " " };
        write!(out, "{separator}{a} {b} {c} -1")?;
    }
    writeln!(out, r#"">"#)?;
    write_vectors(&mut out, "Coordinate", "point", mesh.positions.iter().copied())?;
    if mesh.has_normals() {
        write_vectors(&mut out, "Normal", "vector", mesh.normals.iter().copied())?;
    }
    if mesh.has_colors() {
        write_vectors(&mut out, "Color", "color", mesh.colors.iter().copied().map(clamped))?;
    }
    writeln!(out, "      </IndexedFaceSet>")?;
    writeln!(out, "    </Shape>")?;
    writeln!(out, "  </Scene>")?;
    writeln!(out, "</X3D>")?;
    out.finish()
}

/// Writes `<node field="x y z x y z …"/>`.
fn write_vectors<W: Write>(
    out: &mut Output<W>,
    node: &str,
    field: &str,
    vectors: impl Iterator<Item = [f32; 3]>,
) -> io::Result<()> {
    write!(out, r#"        <{node} {field}=""#)?;
    for (i, [x, y, z]) in vectors.enumerate() {
        let separator = if i == 0 { "" } else { " " };
        write!(out, "{separator}{x} {y} {z}")?;
    }
    writeln!(out, r#""/>"#)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::io::testing::{assert_same_corners, bare, cube, icosphere};

    fn written(mesh: &Mesh) -> String {
        let mut bytes = Vec::new();
        write_x3d(mesh, &mut bytes).unwrap();
        String::from_utf8(bytes).unwrap()
    }

    /// The element names in document order, after checking that every tag closes in order.
    fn balanced_elements(xml: &str) -> Vec<String> {
        let mut open: Vec<String> = Vec::new();
        let mut seen = Vec::new();
        for tag in xml.split('<').skip(1) {
            let tag = &tag[..tag.find('>').expect("an unclosed tag")];
            if tag.starts_with('?') || tag.starts_with('!') {
                continue;
            }
            if let Some(name) = tag.strip_prefix('/') {
                assert_eq!(open.pop().as_deref(), Some(name));
                continue;
            }
            let name = tag.split_whitespace().next().unwrap().trim_end_matches('/').to_string();
            seen.push(name.clone());
            if !tag.ends_with('/') {
                open.push(name);
            }
        }
        assert!(open.is_empty(), "unclosed {open:?}");
        seen
    }

    fn attribute<'a>(xml: &'a str, element: &str, name: &str) -> Option<&'a str> {
        let start = xml.find(&format!("<{element} "))?;
        let tag = &xml[start..start + xml[start..].find('>')?];
        let value_start = tag.find(&format!(" {name}=\""))? + name.len() + 3;
        Some(&tag[value_start..value_start + tag[value_start..].find('"')?])
    }

    fn vectors(xml: &str, element: &str, name: &str) -> Vec<[f32; 3]> {
        let Some(value) = attribute(xml, element, name) else { return vec![] };
        let numbers: Vec<f32> = value.split_whitespace().map(|n| n.parse().unwrap()).collect();
        assert_eq!(numbers.len() % 3, 0);
        numbers.chunks(3).map(|v| [v[0], v[1], v[2]]).collect()
    }

    /// Rebuilds the mesh from the IndexedFaceSet, checking each face has three corners.
    fn parse(xml: &str) -> Mesh {
        let indices: Vec<i64> = attribute(xml, "IndexedFaceSet", "coordIndex")
            .unwrap()
            .split_whitespace()
            .map(|n| n.parse().unwrap())
            .collect();
        assert_eq!(indices.len() % 4, 0);
        let triangles = indices
            .chunks(4)
            .map(|face| {
                assert_eq!(face[3], -1);
                [face[0], face[1], face[2]].map(|i| u32::try_from(i).unwrap())
            })
            .collect();
        Mesh {
            positions: vectors(xml, "Coordinate", "point"),
            normals: vectors(xml, "Normal", "vector"),
            colors: vectors(xml, "Color", "color"),
            triangles,
        }
    }

    #[test]
    fn round_trips() {
        for mesh in [cube(), icosphere(2), bare(cube())] {
            let back = parse(&written(&mesh));
            assert_eq!(back, mesh);
            assert_same_corners(&mesh, &back, 0.0);
        }
    }

    #[test]
    fn is_a_complete_x3d_document() {
        let xml = written(&cube());
        assert!(xml.starts_with("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<!DOCTYPE X3D PUBLIC"));
        let elements = balanced_elements(&xml);
        let expected = [
            "X3D",
            "head",
            "meta",
            "Scene",
            "Shape",
            "Appearance",
            "Material",
            "IndexedFaceSet",
            "Coordinate",
            "Normal",
            "Color",
        ];
        assert_eq!(elements, expected);
        assert_eq!(attribute(&xml, "X3D", "version"), Some("3.3"));
        for (name, value) in [("ccw", "true"), ("solid", "true"), ("colorPerVertex", "true")] {
            assert_eq!(attribute(&xml, "IndexedFaceSet", name), Some(value));
        }
        let bare = written(&bare(cube()));
        assert_eq!(balanced_elements(&bare).len(), expected.len() - 2);
    }

    #[test]
    fn empty_meshes_write_empty_fields() {
        let xml = written(&Mesh::default());
        assert_eq!(balanced_elements(&xml).len(), 9);
        assert_eq!(attribute(&xml, "IndexedFaceSet", "coordIndex"), Some(""));
        assert_eq!(parse(&xml), Mesh::default());
    }
}
