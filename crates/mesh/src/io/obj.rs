//! Wavefront OBJ: the writer, and a reader for the polygonal subset (`v` with optional colour,
//! `vn`, `f` in every index form), which ignores grouping, materials, texture coordinates and
//! free-form geometry.

use std::collections::HashMap;
use std::io::Write;

use super::{check_limit, clamped, excerpt, malformed, number, validate, Output, ReadLimits};
use crate::{Error, Location, Mesh};

/// Writes `v x y z [r g b]`, `vn` and `f a//a b//b c//c` (or `f a b c` without normals).
pub fn write_obj<W: Write>(mesh: &Mesh, writer: W) -> Result<u64, Error> {
    validate(mesh)?;
    let mut out = Output::new(writer);
    writeln!(out, "# Wavefront OBJ written by wrmr")?;
    writeln!(out, "# {} vertices, {} triangles", mesh.vertex_count(), mesh.triangle_count())?;
    for (i, [x, y, z]) in mesh.positions.iter().enumerate() {
        write!(out, "v {x} {y} {z}")?;
        if let Some(&color) = mesh.colors.get(i) {
            let [r, g, b] = clamped(color);
            write!(out, " {r} {g} {b}")?;
        }
        writeln!(out)?;
    }
    for [x, y, z] in &mesh.normals {
        writeln!(out, "vn {x} {y} {z}")?;
    }
    for triangle in &mesh.triangles {
        let [a, b, c] = triangle.map(|i| u64::from(i) + 1);
        if mesh.has_normals() {
            writeln!(out, "f {a}//{a} {b}//{b} {c}//{c}")?;
        } else {
            writeln!(out, "f {a} {b} {c}")?;
        }
    }
    out.finish()
}

/// Reads an OBJ file. Polygons are fan-triangulated; vertices are shared between faces
/// wherever the faces use the same position and normal. Normals are kept only when every face
/// corner has one, and colours only when every `v` has one (clamped into 0..1). Errors name
/// the line.
pub fn read_obj(bytes: &[u8], limits: &ReadLimits) -> Result<Mesh, Error> {
    limits.check_input(bytes)?;
    let mut parser = Parser {
        limits,
        positions: Vec::new(),
        colors: Vec::new(),
        all_colored: true,
        normals: Vec::new(),
        texture_coordinates: 0,
        triangles: Vec::new(),
        polygon: Vec::new(),
    };
    // A line ending in a backslash continues on the next; `joined` holds such a statement.
    let mut joined: Vec<u8> = Vec::new();
    let mut joined_from = 0;
    for (index, line) in bytes.split(|&b| b == b'\n').enumerate() {
        let code = match line.iter().position(|&b| b == b'#') {
            Some(hash) => &line[..hash],
            None => line,
        }
        .trim_ascii_end();
        if let Some(head) = code.strip_suffix(b"\\") {
            if joined.is_empty() {
                joined_from = index + 1;
            }
            joined.extend_from_slice(head);
            joined.push(b' ');
        } else if joined.is_empty() {
            parser.statement(index + 1, code)?;
        } else {
            joined.extend_from_slice(code);
            parser.statement(joined_from, &joined)?;
            joined.clear();
        }
    }
    if !joined.is_empty() {
        parser.statement(joined_from, &joined)?;
    }
    parser.finish()
}

/// Marks a face corner without a normal.
const NO_NORMAL: u32 = u32::MAX;

/// One face corner: a position index and a normal index (or [`NO_NORMAL`]), both 0-based.
type Corner = (u32, u32);

/// Statements that carry nothing a triangle mesh keeps.
#[rustfmt::skip]
const IGNORED: &[&[u8]] = &[
    b"vp", b"o", b"g", b"s", b"mg", b"usemtl", b"mtllib", b"usemap", b"maplib", b"l", b"p",
    b"cstype", b"deg", b"bmat", b"step", b"curv", b"curv2", b"surf", b"parm", b"trim", b"hole",
    b"scrv", b"sp", b"end", b"con", b"bevel", b"c_interp", b"d_interp", b"lod", b"shadow_obj",
    b"trace_obj", b"ctech", b"stech", b"call", b"csh",
];

struct Parser<'a> {
    limits: &'a ReadLimits,
    positions: Vec<[f32; 3]>,
    /// One per position while `all_colored`, emptied at the first `v` without a colour.
    colors: Vec<[f32; 3]>,
    all_colored: bool,
    normals: Vec<[f32; 3]>,
    texture_coordinates: usize,
    triangles: Vec<[Corner; 3]>,
    /// The corners of the face being read, kept to reuse its allocation.
    polygon: Vec<Corner>,
}

impl Parser<'_> {
    fn statement(&mut self, line: usize, code: &[u8]) -> Result<(), Error> {
        let mut words = code.split(|b| b.is_ascii_whitespace()).filter(|w| !w.is_empty());
        let Some(keyword) = words.next() else {
            return Ok(());
        };
        let at = |message: String| malformed("OBJ", Location::Line(line), message);
        match keyword {
            b"v" => {
                check_limit(self.positions.len() + 1, self.limits.max_vertices, "vertices")?;
                self.vertex(words).map_err(at)
            }
            b"vn" => {
                check_limit(self.normals.len() + 1, self.limits.max_vertices, "normals")?;
                let normal = numbers::<3>(words).map_err(|_| at("`vn` takes 3 numbers".into()))?;
                self.normals.push(normal);
                Ok(())
            }
            b"vt" => {
                self.texture_coordinates += 1;
                Ok(())
            }
            b"f" | b"fo" => {
                self.face(words).map_err(at)?;
                let count = self.triangles.len() + self.polygon.len() - 2;
                check_limit(count, self.limits.max_triangles, "triangles")?;
                let first = self.polygon[0];
                let fan = self.polygon.windows(2).skip(1).map(|pair| [first, pair[0], pair[1]]);
                self.triangles.extend(fan);
                Ok(())
            }
            _ if IGNORED.contains(&keyword) => Ok(()),
            _ => Err(at(format!("unknown statement `{}`", excerpt(keyword)))),
        }
    }

    fn vertex<'w>(&mut self, words: impl Iterator<Item = &'w [u8]>) -> Result<(), String> {
        let mut values = [0.0; 6];
        let mut count = 0;
        for word in words {
            *values.get_mut(count).ok_or("`v` takes at most 6 numbers")? = number(word)?;
            count += 1;
        }
        let [x, y, z, r, g, b] = values;
        self.positions.push([x, y, z]);
        match count {
            // The fourth number is a rational-curve weight, meaningless for polygons.
            3 | 4 => {
                self.all_colored = false;
                self.colors = Vec::new();
            }
            6 if self.all_colored => self.colors.push(clamped([r, g, b])),
            6 => {}
            _ => return Err(format!("`v` takes x y z, x y z w or x y z r g b, not {count} numbers")),
        }
        Ok(())
    }

    /// Reads the corners of a face into `polygon`.
    fn face<'w>(&mut self, words: impl Iterator<Item = &'w [u8]>) -> Result<(), String> {
        self.polygon.clear();
        for word in words {
            let mut parts = word.split(|&b| b == b'/');
            let position = parts.next().unwrap_or_default();
            let texture = parts.next();
            let normal = parts.next();
            if parts.next().is_some() {
                return Err(format!("`{}` is not a face corner", excerpt(word)));
            }
            let position = resolve(position, self.positions.len(), "vertex")?;
            match (texture, normal) {
                (Some(b""), None) => return Err(format!("`{}` lacks its texture index", excerpt(word))),
                (Some(b""), _) | (None, _) => {}
                (Some(texture), _) => {
                    resolve(texture, self.texture_coordinates, "texture coordinate")?;
                }
            }
            let normal = match normal {
                Some(normal) => resolve(normal, self.normals.len(), "normal")?,
                None => NO_NORMAL,
            };
            self.polygon.push((position, normal));
        }
        if self.polygon.len() < 3 {
            return Err(format!("a face needs at least 3 corners, not {}", self.polygon.len()));
        }
        Ok(())
    }

    fn finish(self) -> Result<Mesh, Error> {
        let with_normals = self.triangles.iter().flatten().all(|&(_, n)| n != NO_NORMAL);
        let with_colors = self.all_colored;
        let mut mesh = Mesh::default();
        let mut shared: HashMap<Corner, u32> = HashMap::new();
        let mut triangles = Vec::with_capacity(self.triangles.len());
        for triangle in &self.triangles {
            let mut indices = [0; 3];
            for (index, &(position, normal)) in indices.iter_mut().zip(triangle) {
                let key = (position, if with_normals { normal } else { NO_NORMAL });
                *index = match shared.get(&key) {
                    Some(&index) => index,
                    None => {
                        let count = mesh.positions.len() + 1;
                        check_limit(count, self.limits.indexable_vertices(), "vertices")?;
                        let index = mesh.positions.len() as u32;
                        mesh.positions.push(self.positions[position as usize]);
                        if with_normals {
                            mesh.normals.push(self.normals[normal as usize]);
                        }
                        if with_colors {
                            mesh.colors.push(self.colors[position as usize]);
                        }
                        shared.insert(key, index);
                        index
                    }
                };
            }
            triangles.push(indices);
        }
        mesh.triangles = triangles;
        Ok(mesh)
    }
}

/// The `N` numbers of a statement, and no more.
fn numbers<'w, const N: usize>(mut words: impl Iterator<Item = &'w [u8]>) -> Result<[f32; N], String> {
    let mut values = [0.0; N];
    for value in &mut values {
        *value = number(words.next().ok_or("too few numbers")?)?;
    }
    match words.next() {
        Some(_) => Err("too many numbers".into()),
        None => Ok(values),
    }
}

/// A 1-based or negative (counting back from the latest) index into the `count` items of a
/// kind defined so far, as a 0-based index.
fn resolve(word: &[u8], count: usize, what: &str) -> Result<u32, String> {
    let index: i64 = std::str::from_utf8(word)
        .ok()
        .and_then(|text| text.parse().ok())
        .ok_or_else(|| format!("`{}` is not a {what} index", excerpt(word)))?;
    let count = count as i64;
    let resolved = if index < 0 { count + index } else { index - 1 };
    if index == 0 || !(0..count).contains(&resolved) {
        return Err(format!("{what} index {index} is out of range: {count} defined so far"));
    }
    Ok(resolved as u32)
}

#[cfg(test)]
mod tests {
    use proptest::prelude::*;

    use super::*;
    use crate::io::testing::{assert_same_corners, bare, cube, edits, icosphere, mutated};

    fn read(text: &str) -> Result<Mesh, Error> {
        read_obj(text.as_bytes(), &ReadLimits::default())
    }

    fn written(mesh: &Mesh) -> Vec<u8> {
        let mut bytes = Vec::new();
        write_obj(mesh, &mut bytes).unwrap();
        bytes
    }

    fn error_line(text: &str) -> (usize, String) {
        match read(text) {
            Err(Error::Malformed { at: Location::Line(line), message, .. }) => (line, message),
            other => panic!("expected a malformed-line error, got {other:?}"),
        }
    }

    #[test]
    fn round_trips_with_normals_and_colours() {
        for mesh in [cube(), icosphere(2)] {
            let back = read_obj(&written(&mesh), &ReadLimits::default()).unwrap();
            assert!(back.has_normals() && back.has_colors());
            assert_eq!(back.vertex_count(), mesh.vertex_count());
            assert_same_corners(&mesh, &back, 0.0);
        }
    }

    #[test]
    fn round_trips_bare_and_empty_meshes() {
        for mesh in [bare(cube()), bare(icosphere(1)), Mesh::default()] {
            let bytes = written(&mesh);
            assert!(bytes.starts_with(b"# "));
            let back = read_obj(&bytes, &ReadLimits::default()).unwrap();
            assert!(!back.has_normals() && !back.has_colors());
            assert_same_corners(&mesh, &back, 0.0);
        }
    }

    #[test]
    fn writes_the_documented_lines() {
        let text = String::from_utf8(written(&cube())).unwrap();
        let lines: Vec<&str> = text.lines().collect();
        assert_eq!(lines[2], "v -1 -1 -1 0 0 0");
        assert!(lines.contains(&"f 1//1 5//5 7//7"));
        assert_eq!(lines.iter().filter(|l| l.starts_with("vn ")).count(), 8);
        let bare = String::from_utf8(written(&bare(cube()))).unwrap();
        assert!(bare.lines().any(|l| l == "f 1 5 7") && !bare.contains("vn"));
    }

    #[test]
    fn reads_every_corner_form_and_relative_indices() {
        let text = "# a square and a triangle\nmtllib x.mtl\no thing\ng group\ns 1\nusemtl red\n\
                    v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0 1.0\nvt 0 0\nvt 1 0\nvn 0 0 1\n\
                    f 1/1/1 2/2/1 3/1/1 4//1\nf -4 -3/-1 -2\nl 1 2\n";
        let mesh = read(text).unwrap();
        assert_eq!(mesh.triangles.len(), 3);
        // Fan triangulation of the square, then the triangle, whose corners lack normals.
        assert!(!mesh.has_normals() && !mesh.has_colors());
        assert_eq!(mesh.vertex_count(), 4);
        assert_eq!(mesh.triangles, [[0, 1, 2], [0, 2, 3], [0, 1, 2]]);
    }

    #[test]
    fn shares_vertices_only_where_position_and_normal_agree() {
        let text = "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nvn 0 0 1\nvn 1 0 0\n\
                    f 1//1 2//1 3//1\nf 1//2 3//2 4//2\n";
        let mesh = read(text).unwrap();
        assert_eq!(mesh.vertex_count(), 6);
        assert_eq!(mesh.normals[3], [1.0, 0.0, 0.0]);
    }

    #[test]
    fn keeps_colours_only_when_every_vertex_has_one() {
        let coloured = read("v 0 0 0 1 0 0\nv 1 0 0 0 2 0\nv 0 1 0 0 0 1\nf 1 2 3\n").unwrap();
        assert_eq!(coloured.colors, [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]);
        let partly = read("v 0 0 0 1 0 0\nv 1 0 0\nv 0 1 0 0 0 1\nf 1 2 3\n").unwrap();
        assert!(!partly.has_colors());
    }

    #[test]
    fn joins_continued_lines_and_handles_crlf() {
        let mesh = read("v 0 0 0\r\nv 1 0 0\r\nv 0 1 0\r\nf 1 \\\r\n 2 \\\n3\r\n").unwrap();
        assert_eq!(mesh.triangles, [[0, 1, 2]]);
    }

    #[test]
    fn errors_name_the_line() {
        let vertices = "v 0 0 0\nv 1 0 0\nv 0 1 0\n";
        for (text, line, fragment) in [
            ("v 0 0 0\nv 1 zero 0\n", 2, "`zero` is not a finite number"),
            ("v 0 0\n", 1, "not 2 numbers"),
            ("v 0 0 0 1 2 3 4\n", 1, "at most 6"),
            ("v nan 0 0\n", 1, "not a finite number"),
            ("vn 0 1\n", 1, "3 numbers"),
            (&format!("{vertices}f 1 2 4\n"), 4, "vertex index 4 is out of range: 3"),
            (&format!("{vertices}f 0 1 2\n"), 4, "vertex index 0"),
            (&format!("{vertices}f 1 2 -4\n"), 4, "vertex index -4"),
            (&format!("{vertices}f 1//1 2 3\n"), 4, "normal index 1 is out of range: 0"),
            (&format!("{vertices}f 1/1 2 3\n"), 4, "texture coordinate index 1"),
            (&format!("{vertices}f 1/ 2 3\n"), 4, "lacks its texture index"),
            (&format!("{vertices}f 1/2/3/4 2 3\n"), 4, "not a face corner"),
            (&format!("{vertices}f 1 2\n"), 4, "at least 3 corners"),
            (&format!("{vertices}f 1 2 x\n"), 4, "`x` is not a vertex index"),
            (&format!("{vertices}\n# comment\nfrobnicate 1\n"), 6, "unknown statement `frobnicate`"),
        ] {
            let (at, message) = error_line(text);
            assert_eq!(at, line, "{text:?}: {message}");
            assert!(message.contains(fragment), "{text:?}: {message}");
        }
        let display = read("v 1 2\n").unwrap_err().to_string();
        assert!(display.starts_with("OBJ line 1: "), "{display}");
    }

    #[test]
    fn enforces_the_limits() {
        let bytes = written(&icosphere(1));
        let few_vertices = ReadLimits { max_vertices: 41, ..ReadLimits::default() };
        let few_triangles = ReadLimits { max_triangles: 79, ..ReadLimits::default() };
        let few_bytes = ReadLimits { max_input_bytes: bytes.len() as u64 - 1, ..ReadLimits::default() };
        for (limits, what) in [(few_vertices, "vertices"), (few_triangles, "triangles"), (few_bytes, "input bytes")] {
            match read_obj(&bytes, &limits) {
                Err(Error::TooLarge { what: found, .. }) => assert_eq!(found, what),
                other => panic!("expected {what} to be too many, got {other:?}"),
            }
        }
        let exact = ReadLimits { max_vertices: 42, max_triangles: 80, max_input_bytes: bytes.len() as u64 };
        assert!(read_obj(&bytes, &exact).is_ok());
    }

    proptest! {
        #[test]
        fn never_panics_on_random_bytes(bytes in prop::collection::vec(any::<u8>(), 0..512)) {
            if let Ok(mesh) = read_obj(&bytes, &ReadLimits::default()) {
                prop_assert!(validate(&mesh).is_ok());
            }
        }

        #[test]
        fn never_panics_on_obj_like_text(text in "(v|vn|f|vt|[-0-9./ ]|\\\\|#|\n){0,300}") {
            if let Ok(mesh) = read(&text) {
                prop_assert!(validate(&mesh).is_ok());
            }
        }

        #[test]
        fn never_panics_on_mutated_files(edits in edits(), bare_mesh: bool) {
            let mesh = if bare_mesh { bare(cube()) } else { cube() };
            let bytes = mutated(&written(&mesh), &edits);
            if let Ok(mesh) = read_obj(&bytes, &ReadLimits::default()) {
                prop_assert!(validate(&mesh).is_ok());
            }
        }
    }
}
