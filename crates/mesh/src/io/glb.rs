//! glTF 2.0 binary (`.glb`): the writer, one mesh with one indexed triangle primitive carrying
//! POSITION, NORMAL and COLOR_0 as float vectors, in a single-node scene.

use std::io::{self, Write};

use serde_json::{json, Value};

use super::{clamped, normalized, validate, Output};
use crate::io::Format;
use crate::{Error, Mesh};

const MAGIC: &[u8; 4] = b"glTF";
const VERSION: u32 = 2;
const JSON_CHUNK: &[u8; 4] = b"JSON";
const BIN_CHUNK: &[u8; 4] = b"BIN\0";
const HEADER_BYTES: usize = 12;
const CHUNK_HEADER_BYTES: usize = 8;

const FLOAT: u32 = 5126;
const UNSIGNED_INT: u32 = 5125;
const ARRAY_BUFFER: u32 = 34962;
const ELEMENT_ARRAY_BUFFER: u32 = 34963;

/// Writes a `.glb`. glTF forbids empty accessors, so a mesh without triangles becomes a valid
/// document whose scene has one node without a mesh, and no binary chunk.
pub fn write_glb<W: Write>(mesh: &Mesh, writer: W) -> Result<u64, Error> {
    validate(mesh)?;
    let (document, binary_length) = document(mesh);
    let mut json = serde_json::to_vec(&document).map_err(io::Error::from)?;
    json.resize(json.len().next_multiple_of(4), b' ');
    // Every view holds 4-byte components, so the binary data needs no padding at all.
    debug_assert_eq!(binary_length % 4, 0);
    let binary_chunk = if binary_length > 0 { CHUNK_HEADER_BYTES + binary_length } else { 0 };
    let total = HEADER_BYTES + CHUNK_HEADER_BYTES + json.len() + binary_chunk;
    let total = u32::try_from(total).map_err(|_| Error::TooLargeFor {
        format: Format::Glb,
        what: "bytes",
        count: total as u64,
    })?;

    let mut out = Output::new(writer);
    out.write_all(MAGIC)?;
    out.write_all(&VERSION.to_le_bytes())?;
    out.write_all(&total.to_le_bytes())?;
    write_chunk_header(&mut out, json.len(), JSON_CHUNK)?;
    out.write_all(&json)?;
    if binary_length > 0 {
        write_chunk_header(&mut out, binary_length, BIN_CHUNK)?;
        let normals = mesh.normals.iter().copied().map(normalized);
        let colors = mesh.colors.iter().copied().map(clamped);
        for vector in mesh.positions.iter().copied().chain(normals).chain(colors) {
            for component in vector {
                out.write_all(&component.to_le_bytes())?;
            }
        }
        for index in mesh.triangles.iter().flatten() {
            out.write_all(&index.to_le_bytes())?;
        }
    }
    out.finish()
}

fn write_chunk_header<W: Write>(out: &mut Output<W>, length: usize, kind: &[u8; 4]) -> io::Result<()> {
    // The caller has bounded the whole file, and so every chunk, by u32.
    out.write_all(&(length as u32).to_le_bytes())?;
    out.write_all(kind)
}

/// The JSON document and the length of the binary buffer it describes, which holds the
/// positions, normals, colours and indices one after another.
fn document(mesh: &Mesh) -> (Value, usize) {
    let asset = json!({ "version": "2.0", "generator": "wrmr" });
    let Some((min, max)) = mesh.bounds().filter(|_| !mesh.triangles.is_empty()) else {
        // Loaders differ on scenes without nodes, so the empty scene holds one empty node.
        return (json!({ "asset": asset, "scene": 0, "scenes": [{ "nodes": [0] }], "nodes": [{}] }), 0);
    };
    let mut buffer = Buffer::default();
    let vec3 = |count: usize| json!({ "componentType": FLOAT, "count": count, "type": "VEC3" });
    let n = mesh.vertex_count();
    let mut attributes = serde_json::Map::new();
    let mut position = vec3(n);
    position["min"] = json!(min);
    position["max"] = json!(max);
    attributes.insert("POSITION".into(), buffer.add(12 * n, ARRAY_BUFFER, position));
    if mesh.has_normals() {
        attributes.insert("NORMAL".into(), buffer.add(12 * n, ARRAY_BUFFER, vec3(n)));
    }
    if mesh.has_colors() {
        attributes.insert("COLOR_0".into(), buffer.add(12 * n, ARRAY_BUFFER, vec3(n)));
    }
    let index_count = 3 * mesh.triangle_count();
    let indices = json!({ "componentType": UNSIGNED_INT, "count": index_count, "type": "SCALAR" });
    let indices = buffer.add(4 * index_count, ELEMENT_ARRAY_BUFFER, indices);
    // Vertex colours multiply the base colour, so a coloured mesh takes white.
    let base = if mesh.has_colors() { [1.0, 1.0, 1.0, 1.0] } else { [0.8, 0.8, 0.8, 1.0] };
    let document = json!({
        "asset": asset,
        "scene": 0,
        "scenes": [{ "nodes": [0] }],
        "nodes": [{ "mesh": 0 }],
        "meshes": [{
            "primitives": [{ "attributes": attributes, "indices": indices, "material": 0, "mode": 4 }],
        }],
        "materials": [{
            "pbrMetallicRoughness": { "baseColorFactor": base, "metallicFactor": 0.0, "roughnessFactor": 1.0 },
        }],
        "accessors": buffer.accessors,
        "bufferViews": buffer.views,
        "buffers": [{ "byteLength": buffer.length }],
    });
    (document, buffer.length)
}

/// The buffer views and accessors laid out so far, one view per accessor.
#[derive(Default)]
struct Buffer {
    views: Vec<Value>,
    accessors: Vec<Value>,
    length: usize,
}

impl Buffer {
    /// Appends a view of `byte_length` bytes for `accessor`, returning the accessor's index.
    fn add(&mut self, byte_length: usize, target: u32, mut accessor: Value) -> Value {
        let index = self.accessors.len();
        self.views.push(json!({
            "buffer": 0,
            "byteOffset": self.length,
            "byteLength": byte_length,
            "target": target,
        }));
        accessor["bufferView"] = json!(index);
        self.accessors.push(accessor);
        self.length += byte_length;
        json!(index)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::io::testing::{assert_same_corners, bare, cube, icosphere};

    fn written(mesh: &Mesh) -> Vec<u8> {
        let mut bytes = Vec::new();
        write_glb(mesh, &mut bytes).unwrap();
        bytes
    }

    fn u32_at(bytes: &[u8], offset: usize) -> u32 {
        u32::from_le_bytes(bytes[offset..offset + 4].try_into().unwrap())
    }

    /// Reads the mesh back with the `gltf` crate, which validates the document as it loads.
    fn parse(bytes: &[u8]) -> Mesh {
        let gltf = gltf::Gltf::from_slice(bytes).unwrap();
        let mut meshes = gltf.meshes();
        let Some(mesh) = meshes.next() else { return Mesh::default() };
        assert!(meshes.next().is_none());
        let primitive = mesh.primitives().next().unwrap();
        assert_eq!(primitive.mode(), gltf::mesh::Mode::Triangles);
        let position = primitive.get(&gltf::Semantic::Positions).unwrap();
        let reader = primitive.reader(|buffer| match buffer.source() {
            gltf::buffer::Source::Bin => gltf.blob.as_deref(),
            gltf::buffer::Source::Uri(_) => None,
        });
        let indices: Vec<u32> = reader.read_indices().unwrap().into_u32().collect();
        let read = Mesh {
            positions: reader.read_positions().unwrap().collect(),
            normals: reader.read_normals().map(|n| n.collect()).unwrap_or_default(),
            colors: reader.read_colors(0).map(|c| c.into_rgb_f32().collect()).unwrap_or_default(),
            triangles: indices.chunks(3).map(|t| [t[0], t[1], t[2]]).collect(),
        };
        let (min, max) = read.bounds().unwrap();
        assert_eq!(position.min(), Some(serde_json::json!(min)));
        assert_eq!(position.max(), Some(serde_json::json!(max)));
        read
    }

    #[test]
    fn round_trips_through_the_gltf_crate() {
        for mesh in [cube(), icosphere(2), bare(icosphere(1))] {
            let back = parse(&written(&mesh));
            assert_eq!(back.vertex_count(), mesh.vertex_count());
            assert_eq!(back.has_normals(), mesh.has_normals());
            assert_eq!(back.has_colors(), mesh.has_colors());
            assert_same_corners(&mesh, &back, 0.0);
        }
    }

    #[test]
    fn chunks_are_padded_and_lengths_add_up() {
        for mesh in [cube(), icosphere(1), Mesh::default()] {
            let bytes = written(&mesh);
            assert_eq!(&bytes[..4], MAGIC);
            assert_eq!(u32_at(&bytes, 4), VERSION);
            assert_eq!(u32_at(&bytes, 8) as usize, bytes.len());
            let json_length = u32_at(&bytes, 12) as usize;
            assert_eq!(json_length % 4, 0);
            assert_eq!(&bytes[16..20], JSON_CHUNK);
            let json = &bytes[20..20 + json_length];
            let document: Value = serde_json::from_slice(json).unwrap();
            assert_eq!(document["asset"]["version"], "2.0");
            let binary = &bytes[20 + json_length..];
            if mesh.triangles.is_empty() {
                assert!(binary.is_empty());
                continue;
            }
            let binary_length = u32_at(binary, 0) as usize;
            assert_eq!(&binary[4..8], BIN_CHUNK);
            assert_eq!(binary.len(), 8 + binary_length);
            assert_eq!(binary_length % 4, 0);
            assert_eq!(document["buffers"][0]["byteLength"], binary_length);
            let views = document["bufferViews"].as_array().unwrap();
            assert!(views.iter().all(|view| view["byteOffset"].as_u64().unwrap() % 4 == 0));
        }
    }

    #[test]
    fn json_padding_is_spaces() {
        // One to three trailing spaces appear for some document lengths; find one.
        let bytes = (0..4)
            .map(|levels| written(&icosphere(levels)))
            .find(|bytes| bytes[20 + u32_at(bytes, 12) as usize - 1] == b' ')
            .expect("no document needed padding");
        let json = &bytes[20..20 + u32_at(&bytes, 12) as usize];
        let text = std::str::from_utf8(json).unwrap();
        assert!(text.trim_end().ends_with('}'));
    }

    #[test]
    fn meshes_without_triangles_are_valid_empty_scenes() {
        let points = Mesh { triangles: vec![], ..cube() };
        for mesh in [Mesh::default(), points] {
            let bytes = written(&mesh);
            let gltf = gltf::Gltf::from_slice(&bytes).unwrap();
            assert_eq!(gltf.meshes().count(), 0);
            assert_eq!(gltf.scenes().count(), 1);
            assert!(gltf.blob.is_none());
        }
    }

    #[test]
    fn normals_go_out_unit_length() {
        let mut mesh = cube();
        mesh.normals.iter_mut().for_each(|n| *n = n.map(|c| 3.0 * c));
        let back = parse(&written(&mesh));
        for normal in back.normals {
            assert!((normal.iter().map(|c| c * c).sum::<f32>() - 1.0).abs() < 1e-6);
        }
    }
}
