//! Wavefront OBJ: the writer, and a reader for the polygonal subset (`v` with optional colour,
//! `vn`, `f` in every index form), which ignores grouping, materials, texture coordinates and
//! free-form geometry.

use std::collections::HashMap;
use std::io::{self, Write};

use super::{check_limit, clamped, excerpt, number, validate, Limits, Location, Output, ReadError};
use crate::Mesh;

/// Writes `v x y z [r g b]`, `vn` and `f a//a b//b c//c` (or `f a b c` without normals).
pub fn write_obj<W: Write>(mesh: &Mesh, writer: W) -> io::Result<u64> {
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
pub fn read_obj(bytes: &[u8], limits: &Limits) -> Result<Mesh, ReadError> {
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
const IGNORED: &[&[u8]] = &[
    b"vp",
    b"o",
    b"g",
    b"s",
    b"mg",
    b"usemtl",
    b"mtllib",
    b"usemap",
    b"maplib",
    b"l",
    b"p",
    b"cstype",
    b"deg",
    b"bmat",
    b"step",
    b"curv",
    b"curv2",
    b"surf",
    b"parm",
    b"trim",
    b"hole",
    b"scrv",
    b"sp",
    b"end",
    b"con",
    b"bevel",
    b"c_interp",
    b"d_interp",
    b"lod",
    b"shadow_obj",
    b"trace_obj",
    b"ctech",
    b"stech",
    b"call",
    b"csh",
];

struct Parser<'a> {
    limits: &'a Limits,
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
    fn statement(&mut self, line: usize, code: &[u8]) -> Result<(), ReadError> {
        let mut words = code.split(|b| b.is_ascii_whitespace()).filter(|w| !w.is_empty());
        let Some(keyword) = words.next() else {
            return Ok(());
        };
        let at = |message: String| ReadError::malformed("OBJ", Location::Line(line), message);
        match keyword {
            b"v" => {
                check_limit(
                    self.positions.len() as u64 + 1,
                    self.limits.max_vertices as u64,
                    "vertices",
                )?;
                self.vertex(words).map_err(at)
            }
            b"vn" => {
                check_limit(
                    self.normals.len() as u64 + 1,
                    self.limits.max_vertices as u64,
                    "normals",
                )?;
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
                let count = self.triangles.len() as u64 + self.polygon.len() as u64 - 2;
                check_limit(count, self.limits.max_triangles as u64, "triangles")?;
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
            _ => {
                return Err(format!("`v` takes x y z, x y z w or x y z r g b, not {count} numbers"))
            }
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
                (Some(b""), None) => {
                    return Err(format!("`{}` lacks its texture index", excerpt(word)))
                }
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

    fn finish(self) -> Result<Mesh, ReadError> {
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
                        let index = mesh.positions.len() as u32;
                        check_limit(index as u64 + 1, self.limits.max_vertices as u64, "vertices")?;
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
fn numbers<'w, const N: usize>(
    mut words: impl Iterator<Item = &'w [u8]>,
) -> Result<[f32; N], String> {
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
