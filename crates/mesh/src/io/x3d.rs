//! X3D: the XML-encoded writer, one Shape holding an IndexedFaceSet with its Coordinate and,
//! when the mesh has them, per-vertex Normal and Color nodes.

use std::io::{self, Write};

use super::{clamped, validate, Output};
use crate::Mesh;

/// Writes an X3D 3.3 document in the Interchange profile.
pub fn write_x3d<W: Write>(mesh: &Mesh, writer: W) -> io::Result<u64> {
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
