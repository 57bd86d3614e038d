//! Meshes and exports against a real server: the binary mesh parses and fits the model, every
//! export format comes back as its file, and bad requests are refused.

mod common;

use common::{start, WireMesh, BALL};
use serde_json::{json, Value};

#[test]
fn a_ball_meshes_with_normals_and_colours() {
    let server = start();
    let reply = server.post("/api/mesh", &json!({ "source": BALL, "resolution": 24 }));
    assert_eq!(reply.status, 200, "{}", String::from_utf8_lossy(&reply.body));
    assert_eq!(reply.content_type, "application/octet-stream");
    let mesh = WireMesh::parse(&reply.body);
    assert_eq!(mesh.flags, 3);
    assert!(mesh.triangles.len() > 100);
    let n = mesh.positions.len() as u32;
    assert!(mesh.triangles.iter().flatten().all(|&i| i < n));
    for p in &mesh.positions {
        let r = p.iter().map(|c| c * c).sum::<f32>().sqrt();
        assert!((r - 3.0).abs() < 0.1, "a vertex at radius {r}");
    }
    for (p, normal) in mesh.positions.iter().zip(&mesh.normals) {
        let outward: f32 = p.iter().zip(normal).map(|(a, b)| a * b).sum::<f32>() / 3.0;
        assert!(outward > 0.95, "a normal not pointing out: {normal:?} at {p:?}");
    }
    assert!(mesh.colours.iter().all(|&c| c == [255, 0, 0, 255]));
    for k in 0..3 {
        assert!((mesh.bounds[k] + 3.0).abs() < 0.1 && (mesh.bounds[k + 3] - 3.0).abs() < 0.1, "{:?}", mesh.bounds);
    }

    // Parameters and bounds: a ball of radius 1 in a small box.
    let small = server.post(
        "/api/mesh",
        &json!({ "source": BALL, "resolution": 16, "params": [1], "bounds": [-2, -2, -2, 2, 2, 2] }),
    );
    let small = WireMesh::parse(&small.body);
    assert!((small.bounds[3] - 1.0).abs() < 0.05);
}

#[test]
fn models_without_colour_or_surface() {
    let server = start();
    let plain = "m(x[3], a[1]) { m = 4 - x[1]*x[1] - x[2]*x[2] - x[3]*x[3]; }";
    let mesh = WireMesh::parse(&server.post("/api/mesh", &json!({ "source": plain, "resolution": 8 })).body);
    assert_eq!(mesh.flags, 1);
    assert!(mesh.colours.is_empty() && !mesh.triangles.is_empty());
    let nothing = "m(x[3], a[1]) { m = -1; }";
    let empty = WireMesh::parse(&server.post("/api/mesh", &json!({ "source": nothing, "resolution": 8 })).body);
    assert!(empty.positions.is_empty() && empty.triangles.is_empty());
    assert_eq!(empty.bounds, [0.0; 6]);
}

#[test]
fn every_export_format() {
    let server = start();
    let export =
        |format: &str| server.post("/api/export", &json!({ "source": BALL, "resolution": 12, "format": format }));
    let mesh = WireMesh::parse(&server.post("/api/mesh", &json!({ "source": BALL, "resolution": 12 })).body);
    let (n, t) = (mesh.positions.len(), mesh.triangles.len());

    let obj = export("obj");
    assert_eq!((obj.status, obj.content_type.as_str()), (200, "model/obj"));
    assert_eq!(obj.disposition, "attachment; filename=\"model.obj\"");
    let text = String::from_utf8(obj.body).unwrap();
    assert_eq!(text.lines().filter(|l| l.starts_with("v ")).count(), n);
    assert_eq!(text.lines().filter(|l| l.starts_with("f ")).count(), t);

    let stl = export("stl");
    assert_eq!(
        (stl.content_type.as_str(), stl.disposition.as_str()),
        ("model/stl", "attachment; filename=\"model.stl\"")
    );
    assert_eq!(u32::from_le_bytes(stl.body[80..84].try_into().unwrap()) as usize, t);
    assert_eq!(stl.body.len(), 84 + 50 * t);
    let ascii = String::from_utf8(export("stl-ascii").body).unwrap();
    assert!(ascii.starts_with("solid") && ascii.matches("facet normal").count() == t);

    let ply = export("ply");
    assert_eq!(ply.disposition, "attachment; filename=\"model.ply\"");
    assert!(ply.body.starts_with(b"ply\nformat binary_little_endian 1.0\n"));
    let x3d = export("x3d");
    assert_eq!(x3d.content_type, "model/x3d+xml");
    assert!(String::from_utf8(x3d.body).unwrap().contains("<X3D"));

    let glb = export("glb");
    assert_eq!(
        (glb.content_type.as_str(), glb.disposition.as_str()),
        ("model/gltf-binary", "attachment; filename=\"model.glb\"")
    );
    let (gltf, binary) = parse_glb(&glb.body);
    assert_eq!(gltf["asset"]["version"], "2.0");
    let primitive = &gltf["meshes"][0]["primitives"][0];
    let position = &gltf["accessors"][primitive["attributes"]["POSITION"].as_u64().unwrap() as usize];
    assert_eq!(position["count"].as_u64(), Some(n as u64));
    let indices = &gltf["accessors"][primitive["indices"].as_u64().unwrap() as usize];
    assert_eq!(indices["count"].as_u64(), Some(3 * t as u64));
    assert!(binary.len() as u64 >= gltf["buffers"][0]["byteLength"].as_u64().unwrap());

    let unknown = export("dxf");
    assert_eq!(unknown.status, 422);
    assert!(unknown.json()["detail"]["formats"].as_array().unwrap().len() == 6);
}

/// The JSON and binary chunks of a glTF binary file, checking its framing.
fn parse_glb(bytes: &[u8]) -> (Value, &[u8]) {
    let word = |i: usize| u32::from_le_bytes(bytes[i..i + 4].try_into().unwrap()) as usize;
    assert_eq!(&bytes[..4], b"glTF");
    assert_eq!((word(4), word(8)), (2, bytes.len()));
    let json_len = word(12);
    assert_eq!(&bytes[16..20], b"JSON");
    let gltf = serde_json::from_slice(&bytes[20..20 + json_len]).unwrap();
    let bin = 20 + json_len;
    assert_eq!(&bytes[bin + 4..bin + 8], b"BIN\0");
    (gltf, &bytes[bin + 8..bin + 8 + word(bin)])
}

#[test]
fn bad_mesh_requests_are_422() {
    let server = start();
    for bad in [
        json!({ "source": BALL, "resolution": 3 }),
        json!({ "source": BALL, "resolution": 513 }),
        json!({ "source": BALL }),
        json!({ "source": BALL, "resolution": 8, "bounds": [0, 0, 0, 0, 1, 1] }),
        json!({ "source": BALL, "resolution": 8, "bounds": [0, 0, 0, 1, 1] }),
        json!({ "source": BALL, "resolution": 8, "params": ["big"] }),
        json!({ "source": BALL, "resolution": 8, "object": "other" }),
    ] {
        let reply = server.post("/api/mesh", &bad);
        assert_eq!(reply.status, 422, "{bad}");
        reply.error();
    }
    assert_eq!(server.post_raw("/api/mesh", b"resolution=8").status, 400);
}
