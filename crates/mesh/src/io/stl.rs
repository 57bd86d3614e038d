//! STL: binary and ASCII writers, and a reader for both that tells them apart by the binary
//! size formula and merges the copies of each vertex that STL stores per facet.

use std::collections::HashMap;
use std::io::Write;

use super::Format;
use super::{check_limit, excerpt, facet_normal, number, validate, Output, ReadLimits};
use crate::{Error, Location, Mesh};

const HEADER_BYTES: usize = 80;
/// The header and the triangle count.
const PREAMBLE_BYTES: usize = HEADER_BYTES + 4;
/// A normal and three vertices of three `f32`s each, and a 16-bit attribute.
const FACET_BYTES: usize = 50;
const SOLID_NAME: &str = "wrmr";

/// Writes binary STL: facet normals computed from the triangles, attributes zero.
pub fn write_stl_binary<W: Write>(mesh: &Mesh, writer: W) -> Result<u64, Error> {
    validate(mesh)?;
    let count = u32::try_from(mesh.triangle_count()).map_err(|_| Error::TooLargeFor {
        format: Format::StlBinary,
        what: "triangles",
        count: mesh.triangle_count() as u64,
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
pub fn write_stl_ascii<W: Write>(mesh: &Mesh, writer: W) -> Result<u64, Error> {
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
pub fn read_stl(bytes: &[u8], limits: &ReadLimits) -> Result<Mesh, Error> {
    limits.check_input(bytes)?;
    let binary_size = declared_binary_size(bytes);
    if binary_size == Some(bytes.len() as u64) {
        return read_binary(bytes, limits);
    }
    if starts_with_keyword(bytes.trim_ascii_start(), b"solid") {
        return read_ascii(bytes, limits).map_err(|error| match (error, binary_size) {
            // Text that is not text hints at a binary file with a wrong count.
            (Error::Malformed { format, at, message }, Some(size)) if !bytes.is_ascii() => {
                let message = format!(
                    "{message} (nor is this binary STL: its triangle count needs {size} bytes, \
                     it has {})",
                    bytes.len()
                );
                Error::Malformed { format, at, message }
            }
            (error, _) => error,
        });
    }
    let at = Location::Byte(bytes.len().min(PREAMBLE_BYTES));
    Err(super::malformed(
        "STL",
        at,
        match binary_size {
            None => format!(
                "neither ASCII STL (which begins with `solid`) nor binary STL (at least {PREAMBLE_BYTES} \
             bytes): {} bytes",
                bytes.len()
            ),
            Some(size) => {
                format!("binary STL whose triangle count needs {size} bytes, but the file has {}", bytes.len())
            }
        },
    ))
}

/// The length a binary STL file must have for the triangle count in its preamble.
fn declared_binary_size(bytes: &[u8]) -> Option<u64> {
    let count = bytes.get(HEADER_BYTES..PREAMBLE_BYTES)?;
    let count = u32::from_le_bytes(count.try_into().ok()?);
    Some(PREAMBLE_BYTES as u64 + FACET_BYTES as u64 * u64::from(count))
}

fn read_binary(bytes: &[u8], limits: &ReadLimits) -> Result<Mesh, Error> {
    let facets = bytes[PREAMBLE_BYTES..].chunks_exact(FACET_BYTES);
    // The count matched the length, so it is no larger than the input.
    check_limit(facets.len(), limits.max_triangles, "triangles")?;
    let mut welder = Welder::new(limits, facets.len());
    for (index, facet) in facets.enumerate() {
        let mut corners = [[0.0; 3]; 3];
        let vertices = facet[12..48].chunks_exact(4).map(|b| f32::from_le_bytes([b[0], b[1], b[2], b[3]]));
        for (component, value) in corners.iter_mut().flatten().zip(vertices) {
            *component = value;
        }
        let at = Location::Byte(PREAMBLE_BYTES + index * FACET_BYTES + 12);
        welder.add(corners, at)?;
    }
    Ok(welder.mesh)
}

fn read_ascii(bytes: &[u8], limits: &ReadLimits) -> Result<Mesh, Error> {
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
    limits: &'a ReadLimits,
    mesh: Mesh,
    /// Vertex indices by the bits of their position.
    vertices: HashMap<[u32; 3], u32>,
}

impl<'a> Welder<'a> {
    /// `triangles` is how many facets the input has been checked to hold (0 if unknown).
    fn new(limits: &'a ReadLimits, triangles: usize) -> Self {
        let mesh = Mesh { triangles: Vec::with_capacity(triangles), ..Mesh::default() };
        Welder { limits, mesh, vertices: HashMap::new() }
    }

    fn add(&mut self, corners: [[f32; 3]; 3], at: Location) -> Result<(), Error> {
        check_limit(self.mesh.triangles.len() + 1, self.limits.max_triangles, "triangles")?;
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
                    let count = self.mesh.positions.len() + 1;
                    check_limit(count, self.limits.indexable_vertices(), "vertices")?;
                    let index = self.mesh.positions.len() as u32;
                    self.mesh.positions.push(position);
                    self.vertices.insert(key, index);
                    index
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

    fn next_or_end(&mut self, expected: &str) -> Result<(Location, &'a [u8]), Error> {
        self.next().ok_or_else(|| self.ended(expected))
    }

    fn expect(&mut self, keyword: &str) -> Result<(), Error> {
        match self.next() {
            Some((_, word)) if word.eq_ignore_ascii_case(keyword.as_bytes()) => Ok(()),
            Some((at, word)) => Err(unexpected(at, &format!("`{keyword}`"), word)),
            None => Err(self.ended(&format!("`{keyword}`"))),
        }
    }

    fn ended(&self, expected: &str) -> Error {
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

fn malformed(at: Location, message: String) -> Error {
    super::malformed("STL", at, message)
}

fn unexpected(at: Location, expected: &str, word: &[u8]) -> Error {
    malformed(at, format!("expected {expected}, found `{}`", excerpt(word)))
}

#[cfg(test)]
mod tests {
    use std::io::Cursor;

    use proptest::prelude::*;

    use super::*;
    use crate::io::testing::{assert_same_corners, bare, cube, edits, icosphere, mutated};

    fn binary(mesh: &Mesh) -> Vec<u8> {
        let mut bytes = Vec::new();
        write_stl_binary(mesh, &mut bytes).unwrap();
        bytes
    }

    fn ascii(mesh: &Mesh) -> Vec<u8> {
        let mut bytes = Vec::new();
        write_stl_ascii(mesh, &mut bytes).unwrap();
        bytes
    }

    fn read(bytes: &[u8]) -> Result<Mesh, Error> {
        read_stl(bytes, &ReadLimits::default())
    }

    fn error_offset(bytes: &[u8]) -> (usize, String) {
        match read(bytes) {
            Err(Error::Malformed { at: Location::Byte(offset), message, .. }) => (offset, message),
            other => panic!("expected a malformed-byte error, got {other:?}"),
        }
    }

    /// Checks a file against `mesh` with the independent `stl_io` parser.
    fn assert_stl_io_agrees(bytes: &[u8], mesh: &Mesh) {
        let parsed = stl_io::read_stl(&mut Cursor::new(bytes)).unwrap();
        parsed.validate().unwrap();
        assert_eq!(parsed.faces.len(), mesh.triangle_count());
        assert_eq!(parsed.vertices.len(), mesh.vertex_count());
        for (face, triangle) in parsed.faces.iter().zip(&mesh.triangles) {
            let corners = triangle.map(|i| mesh.positions[i as usize]);
            let parsed_corners = face.vertices.map(|i| parsed.vertices[i].0);
            assert_eq!(parsed_corners, corners);
            let [a, b, c] = corners;
            assert_eq!(face.normal.0, facet_normal(a, b, c));
        }
    }

    #[test]
    fn binary_round_trips() {
        for mesh in [cube(), icosphere(2)] {
            let bytes = binary(&mesh);
            assert_eq!(bytes.len(), PREAMBLE_BYTES + FACET_BYTES * mesh.triangle_count());
            assert!(!bytes.starts_with(b"solid"));
            assert_eq!(u32::from_le_bytes(bytes[80..84].try_into().unwrap()) as usize, mesh.triangle_count());
            assert!(bytes[PREAMBLE_BYTES..].chunks(FACET_BYTES).all(|facet| facet[48..] == [0, 0]));
            assert_stl_io_agrees(&bytes, &mesh);
            let back = read(&bytes).unwrap();
            assert!(!back.has_normals() && !back.has_colors());
            assert_eq!(back.vertex_count(), mesh.vertex_count());
            assert_same_corners(&bare(mesh), &back, 0.0);
        }
    }

    #[test]
    fn ascii_round_trips() {
        for mesh in [cube(), icosphere(2)] {
            let bytes = ascii(&mesh);
            let text = std::str::from_utf8(&bytes).unwrap();
            assert!(text.starts_with("solid wrmr\n") && text.ends_with("endsolid wrmr\n"));
            assert_eq!(text.matches("endfacet").count(), mesh.triangle_count());
            assert_stl_io_agrees(&bytes, &mesh);
            let back = read(&bytes).unwrap();
            assert_eq!(back.vertex_count(), mesh.vertex_count());
            assert_same_corners(&bare(mesh), &back, 0.0);
        }
    }

    #[test]
    fn empty_meshes_round_trip() {
        let empty = binary(&Mesh::default());
        assert_eq!(empty.len(), PREAMBLE_BYTES);
        assert_eq!(stl_io::read_stl(&mut Cursor::new(&empty)).unwrap().faces.len(), 0);
        for bytes in [empty, ascii(&Mesh::default())] {
            assert_eq!(read(&bytes).unwrap(), Mesh::default());
        }
    }

    #[test]
    fn binary_headers_may_begin_with_solid() {
        let mut bytes = binary(&cube());
        bytes[..12].copy_from_slice(b"solid cube  ");
        assert_eq!(read(&bytes).unwrap().triangle_count(), 12);
    }

    #[test]
    fn welds_negative_and_positive_zero() {
        let text = "solid t\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\nvertex 0 1 0\n\
                    endloop\nendfacet\nfacet normal 0 0 1\nouter loop\nvertex -0 0 0\nvertex 0 1 0\n\
                    vertex -1 0 0\nendloop\nendfacet\nendsolid t\n";
        let mesh = read(text.as_bytes()).unwrap();
        assert_eq!(mesh.vertex_count(), 4);
        assert_eq!(mesh.triangles, [[0, 1, 2], [0, 2, 3]]);
    }

    #[test]
    fn reads_loose_ascii_several_solids_and_any_case() {
        let facet = "FACET NORMAL 0 0 0 OUTER LOOP VERTEX 0 0 0 VERTEX 1 0 0 VERTEX 0 1 0 ENDLOOP ENDFACET";
        let text = format!("  SOLID\r\n{facet}\r\nENDSOLID\r\nsolid second one\n{facet}\nendsolid second one");
        let mesh = read(text.as_bytes()).unwrap();
        assert_eq!((mesh.vertex_count(), mesh.triangle_count()), (3, 2));
    }

    #[test]
    fn errors_name_the_byte() {
        let good = ascii(&cube());
        let text = std::str::from_utf8(&good).unwrap();
        let vertex = text.find("vertex").unwrap();
        let bad_number = text.replacen("vertex -1e0", "vertex -1q0", 1);
        let (at, message) = error_offset(bad_number.as_bytes());
        assert_eq!((at, message.as_str()), (vertex + 7, "`-1q0` is not a finite number"));

        let missing_end = &text[..text.find("endsolid").unwrap()];
        let (at, message) = error_offset(missing_end.as_bytes());
        assert_eq!(at, missing_end.len());
        assert!(message.contains("expected `facet` or `endsolid`, found the end"), "{message}");

        let four_corners = text.replacen("endloop", "vertex 0 0 0 endloop", 1);
        let (_, message) = error_offset(four_corners.as_bytes());
        assert!(message.contains("expected `endloop`, found `vertex`"), "{message}");

        let (at, message) = error_offset(&binary(&cube())[..300]);
        assert_eq!(at, PREAMBLE_BYTES);
        assert!(message.contains("needs 684 bytes, but the file has 300"), "{message}");

        let (at, message) = error_offset(b"ply\n");
        assert_eq!(at, 4);
        assert!(message.contains("neither ASCII STL"), "{message}");

        let mut solid_binary = binary(&cube());
        solid_binary[..6].copy_from_slice(b"solid ");
        solid_binary.pop();
        let (_, message) = error_offset(&solid_binary);
        assert!(message.contains("nor is this binary STL"), "{message}");

        let mut infinite = binary(&cube());
        let second_facet = PREAMBLE_BYTES + FACET_BYTES;
        infinite[second_facet + 16..second_facet + 20].copy_from_slice(&f32::INFINITY.to_le_bytes());
        let (at, message) = error_offset(&infinite);
        assert_eq!(at, second_facet + 12);
        assert!(message.contains("not finite"), "{message}");
        assert!(read(b"ply\n").unwrap_err().to_string().starts_with("STL byte 4: "));
    }

    #[test]
    fn enforces_the_limits() {
        let mesh = icosphere(1);
        for bytes in [binary(&mesh), ascii(&mesh)] {
            let few_vertices = ReadLimits { max_vertices: 41, ..ReadLimits::default() };
            let few_triangles = ReadLimits { max_triangles: 79, ..ReadLimits::default() };
            let few_bytes = ReadLimits { max_input_bytes: bytes.len() as u64 - 1, ..ReadLimits::default() };
            for (limits, what) in [(few_vertices, "vertices"), (few_triangles, "triangles"), (few_bytes, "input bytes")]
            {
                match read_stl(&bytes, &limits) {
                    Err(Error::TooLarge { what: found, .. }) => assert_eq!(found, what),
                    other => panic!("expected {what} to be too many, got {other:?}"),
                }
            }
            let exact = ReadLimits { max_vertices: 42, max_triangles: 80, max_input_bytes: bytes.len() as u64 };
            assert!(read_stl(&bytes, &exact).is_ok());
        }
    }

    #[test]
    fn a_huge_declared_count_allocates_nothing() {
        let mut bytes = vec![0; PREAMBLE_BYTES];
        bytes[80..84].copy_from_slice(&u32::MAX.to_le_bytes());
        let (_, message) = error_offset(&bytes);
        assert!(message.contains("needs 214748364834 bytes"), "{message}");
    }

    proptest! {
        #[test]
        fn never_panics_on_random_bytes(mut bytes in prop::collection::vec(any::<u8>(), 0..512), solid: bool) {
            if solid {
                bytes.splice(0..0, *b"solid ");
            }
            if let Ok(mesh) = read(&bytes) {
                prop_assert!(validate(&mesh).is_ok());
            }
        }

        #[test]
        fn never_panics_on_mutated_files(edits in edits(), as_ascii: bool) {
            let file = if as_ascii { ascii(&cube()) } else { binary(&cube()) };
            if let Ok(mesh) = read(&mutated(&file, &edits)) {
                prop_assert!(validate(&mesh).is_ok());
            }
        }

        #[test]
        fn never_panics_on_sized_binary(facets in prop::collection::vec(any::<[u8; FACET_BYTES]>(), 0..16)) {
            let mut bytes = vec![0; HEADER_BYTES];
            bytes.extend((facets.len() as u32).to_le_bytes());
            bytes.extend(facets.iter().flatten());
            if let Ok(mesh) = read(&bytes) {
                prop_assert_eq!(mesh.triangle_count(), facets.len());
                prop_assert!(validate(&mesh).is_ok());
            }
        }
    }
}
