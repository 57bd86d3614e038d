//! STL: binary and ASCII writers, and a reader for both that tells them apart by the binary
//! size formula and merges the copies of each vertex that STL stores per facet.

use std::collections::HashMap;
use std::io::{self, Write};

use super::{
    check_limit, excerpt, facet_normal, invalid, number, validate, Limits, Location, Output,
    ReadError,
};
use crate::Mesh;

const HEADER_BYTES: usize = 80;
/// The header and the triangle count.
const PREAMBLE_BYTES: usize = HEADER_BYTES + 4;
/// A normal and three vertices of three `f32`s each, and a 16-bit attribute.
const FACET_BYTES: usize = 50;
const SOLID_NAME: &str = "wrmr";

/// Writes binary STL: facet normals computed from the triangles, attributes zero.
pub fn write_stl_binary<W: Write>(mesh: &Mesh, writer: W) -> io::Result<u64> {
    validate(mesh)?;
    let count = u32::try_from(mesh.triangle_count()).map_err(|_| {
        invalid(format!("{} triangles are more than STL can count", mesh.triangle_count()))
    })?;
    let mut out = Output::new(writer);
    // Padded with spaces, and not starting with `solid`, so no reader takes it for ASCII.
    let mut header = [b' '; HEADER_BYTES];
    let title = b"binary STL written by wrmr";
    header[..title.len()].copy_from_slice(title);
    out.write_all(&header)?;
    out.write_all(&count.to_le_bytes())?;
    for corners in facets(mesh) {
        let [a, b, c] = corners;
        for vector in [facet_normal(a, b, c), a, b, c] {
            for component in vector {
                out.write_all(&component.to_le_bytes())?;
            }
        }
        out.write_all(&[0, 0])?;
    }
    out.finish()
}

/// Writes ASCII STL, numbers in the exponent notation the format describes.
pub fn write_stl_ascii<W: Write>(mesh: &Mesh, writer: W) -> io::Result<u64> {
    validate(mesh)?;
    let mut out = Output::new(writer);
    writeln!(out, "solid {SOLID_NAME}")?;
    for corners in facets(mesh) {
        let [a, b, c] = corners;
        let [x, y, z] = facet_normal(a, b, c);
        writeln!(out, "  facet normal {x:e} {y:e} {z:e}")?;
        writeln!(out, "    outer loop")?;
        for [x, y, z] in corners {
            writeln!(out, "      vertex {x:e} {y:e} {z:e}")?;
        }
        writeln!(out, "    endloop")?;
        writeln!(out, "  endfacet")?;
    }
    writeln!(out, "endsolid {SOLID_NAME}")?;
    out.finish()
}

fn facets(mesh: &Mesh) -> impl Iterator<Item = [[f32; 3]; 3]> + '_ {
    mesh.triangles.iter().map(|t| t.map(|i| mesh.positions[i as usize]))
}

/// Reads binary or ASCII STL into a mesh without normals or colours, vertices at the same
/// position merged. Binary is recognised by its size (84 + 50 × the triangle count), which
/// comes first because some binary headers also begin with `solid`. Errors name the byte.
pub fn read_stl(bytes: &[u8], limits: &Limits) -> Result<Mesh, ReadError> {
    limits.check_input(bytes)?;
    let binary_size = declared_binary_size(bytes);
    if binary_size == Some(bytes.len() as u64) {
        return read_binary(bytes, limits);
    }
    if starts_with_keyword(bytes.trim_ascii_start(), b"solid") {
        return read_ascii(bytes, limits).map_err(|error| match (error, binary_size) {
            // Text that is not text hints at a binary file with a wrong count.
            (ReadError::Malformed { format, at, message }, Some(size)) if !bytes.is_ascii() => {
                let message = format!(
                    "{message} (nor is this binary STL: its triangle count needs {size} bytes, \
                     it has {})",
                    bytes.len()
                );
                ReadError::Malformed { format, at, message }
            }
            (error, _) => error,
        });
    }
    let at = Location::Byte(bytes.len().min(PREAMBLE_BYTES));
    Err(ReadError::malformed("STL", at, match binary_size {
        None => format!(
            "neither ASCII STL (which begins with `solid`) nor binary STL (at least {PREAMBLE_BYTES} \
             bytes): {} bytes",
            bytes.len()
        ),
        Some(size) => format!(
            "binary STL whose triangle count needs {size} bytes, but the file has {}",
            bytes.len()
        ),
    }))
}

/// The length a binary STL file must have for the triangle count in its preamble.
fn declared_binary_size(bytes: &[u8]) -> Option<u64> {
    let count = bytes.get(HEADER_BYTES..PREAMBLE_BYTES)?;
    let count = u32::from_le_bytes(count.try_into().ok()?);
    Some(PREAMBLE_BYTES as u64 + FACET_BYTES as u64 * u64::from(count))
}

fn read_binary(bytes: &[u8], limits: &Limits) -> Result<Mesh, ReadError> {
    let facets = bytes[PREAMBLE_BYTES..].chunks_exact(FACET_BYTES);
    // The count matched the length, so it is no larger than the input.
    check_limit(facets.len() as u64, limits.max_triangles as u64, "triangles")?;
    let mut welder = Welder::new(limits, facets.len());
    for (index, facet) in facets.enumerate() {
        let mut corners = [[0.0; 3]; 3];
        let vertices =
            facet[12..48].chunks_exact(4).map(|b| f32::from_le_bytes([b[0], b[1], b[2], b[3]]));
        for (component, value) in corners.iter_mut().flatten().zip(vertices) {
            *component = value;
        }
        let at = Location::Byte(PREAMBLE_BYTES + index * FACET_BYTES + 12);
        welder.add(corners, at)?;
    }
    Ok(welder.mesh)
}

fn read_ascii(bytes: &[u8], limits: &Limits) -> Result<Mesh, ReadError> {
    let mut tokens = Tokens { bytes, at: 0 };
    let mut welder = Welder::new(limits, 0);
    // A file may hold several solids one after another; they become one mesh.
    while tokens.peek().is_some() {
        tokens.expect("solid")?;
        tokens.skip_line();
        loop {
            let (at, word) = tokens.next_or_end("`facet` or `endsolid`")?;
            if word.eq_ignore_ascii_case(b"endsolid") {
                tokens.skip_line();
                break;
            }
            if !word.eq_ignore_ascii_case(b"facet") {
                return Err(unexpected(at, "`facet` or `endsolid`", word));
            }
            tokens.expect("normal")?;
            // Facet normals are often wrong or zero; the winding says the same, so skip them.
            for _ in 0..3 {
                tokens.next_or_end("a normal component")?;
            }
            tokens.expect("outer")?;
            tokens.expect("loop")?;
            let mut corners = [[0.0; 3]; 3];
            let at = Location::Byte(tokens.at);
            for corner in &mut corners {
                tokens.expect("vertex")?;
                for component in corner {
                    let (at, word) = tokens.next_or_end("a coordinate")?;
                    *component = number(word).map_err(|message| malformed(at, message))?;
                }
            }
            tokens.expect("endloop")?;
            tokens.expect("endfacet")?;
            welder.add(corners, at)?;
        }
    }
    Ok(welder.mesh)
}

/// Builds the mesh from facets, giving each distinct position one vertex.
struct Welder<'a> {
    limits: &'a Limits,
    mesh: Mesh,
    /// Vertex indices by the bits of their position.
    vertices: HashMap<[u32; 3], u32>,
}

impl<'a> Welder<'a> {
    /// `triangles` is how many facets the input has been checked to hold (0 if unknown).
    fn new(limits: &'a Limits, triangles: usize) -> Self {
        let mesh = Mesh { triangles: Vec::with_capacity(triangles), ..Mesh::default() };
        Welder { limits, mesh, vertices: HashMap::new() }
    }

    fn add(&mut self, corners: [[f32; 3]; 3], at: Location) -> Result<(), ReadError> {
        let count = self.mesh.triangles.len() as u64 + 1;
        check_limit(count, self.limits.max_triangles as u64, "triangles")?;
        let mut triangle = [0; 3];
        for (index, position) in triangle.iter_mut().zip(corners) {
            if position.iter().any(|c| !c.is_finite()) {
                return Err(malformed(at, format!("vertex {position:?} is not finite")));
            }
            // Adding zero turns -0 into +0, so the two weld.
            let key = position.map(|c| (c + 0.0).to_bits());
            *index = match self.vertices.get(&key) {
                Some(&index) => index,
                None => {
                    let index = self.mesh.positions.len();
                    check_limit(index as u64 + 1, self.limits.max_vertices as u64, "vertices")?;
                    self.mesh.positions.push(position);
                    self.vertices.insert(key, index as u32);
                    index as u32
                }
            };
        }
        self.mesh.triangles.push(triangle);
        Ok(())
    }
}

/// Whitespace-separated words of ASCII STL with their byte offsets.
struct Tokens<'a> {
    bytes: &'a [u8],
    at: usize,
}

impl<'a> Tokens<'a> {
    fn peek(&mut self) -> Option<usize> {
        let skipped = self.bytes[self.at..].iter().take_while(|b| b.is_ascii_whitespace()).count();
        self.at += skipped;
        (self.at < self.bytes.len()).then_some(self.at)
    }

    fn next(&mut self) -> Option<(Location, &'a [u8])> {
        let start = self.peek()?;
        let length = self.bytes[start..].iter().take_while(|b| !b.is_ascii_whitespace()).count();
        self.at = start + length;
        Some((Location::Byte(start), &self.bytes[start..self.at]))
    }

    fn next_or_end(&mut self, expected: &str) -> Result<(Location, &'a [u8]), ReadError> {
        self.next().ok_or_else(|| self.ended(expected))
    }

    fn expect(&mut self, keyword: &str) -> Result<(), ReadError> {
        match self.next() {
            Some((_, word)) if word.eq_ignore_ascii_case(keyword.as_bytes()) => Ok(()),
            Some((at, word)) => Err(unexpected(at, &format!("`{keyword}`"), word)),
            None => Err(self.ended(&format!("`{keyword}`"))),
        }
    }

    fn ended(&self, expected: &str) -> ReadError {
        let at = Location::Byte(self.bytes.len());
        malformed(at, format!("expected {expected}, found the end of the file"))
    }

    /// Moves past the end of the line, over a solid's name.
    fn skip_line(&mut self) {
        self.at = match self.bytes[self.at..].iter().position(|&b| b == b'\n') {
            Some(newline) => self.at + newline + 1,
            None => self.bytes.len(),
        };
    }
}

fn starts_with_keyword(bytes: &[u8], keyword: &[u8]) -> bool {
    bytes.len() >= keyword.len()
        && bytes[..keyword.len()].eq_ignore_ascii_case(keyword)
        && bytes.get(keyword.len()).is_none_or(|b| b.is_ascii_whitespace())
}

fn malformed(at: Location, message: String) -> ReadError {
    ReadError::malformed("STL", at, message)
}

fn unexpected(at: Location, expected: &str, word: &[u8]) -> ReadError {
    malformed(at, format!("expected {expected}, found `{}`", excerpt(word)))
}
