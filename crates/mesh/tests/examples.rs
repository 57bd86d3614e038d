//! Every bundled example meshes into a closed, consistently oriented manifold with no NaN,
//! coloured exactly when the model has colour attributes, by marching cubes and by dual
//! contouring.

use std::path::Path;

use hyperfun::{compile, params, SourceFile};
use lower::compile::compile_model;
use mesh::field::ModelField;
use mesh::mc::{polygonise, McOptions, Method};
use mesh::topology::{check_finite, is_closed_manifold, volume};

#[test]
fn every_example_meshes_into_a_closed_manifold() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples");
    let mut files: Vec<_> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "hf"))
        .collect();
    files.sort();
    assert!(files.len() >= 9);
    for path in files {
        let source = SourceFile::new(path.display().to_string(), std::fs::read_to_string(&path).unwrap());
        let program = compile(&source).program.unwrap();
        let object = program.select(None).unwrap();
        let model = compile_model(&program, object).unwrap();
        let a: Vec<f32> =
            params::defaults(&params::parse(&source.text).0, model.a_dim).iter().map(|&v| v as f32).collect();
        let field = ModelField::new(&model, &a);
        for method in [Method::Mc, Method::Dc] {
            let options = McOptions { method, ..McOptions::new([-10.0; 3], [10.0; 3], 40) };
            let mesh = polygonise(&field, &options, &frep::Cancel::never()).unwrap();
            let name = format!("{} ({method:?})", path.display());
            assert!(mesh.triangle_count() > 50, "{name}: {} triangles", mesh.triangle_count());
            is_closed_manifold(&mesh).unwrap_or_else(|e| panic!("{name}: {e}"));
            check_finite(&mesh).unwrap_or_else(|e| panic!("{name}: {e}"));
            assert!(volume(&mesh) > 0.0, "{name}: the mesh is inside out");
            assert_eq!(mesh.has_colors(), model.s_dim >= 3, "{name}");
            assert!(mesh.colors.iter().flatten().all(|c| (0.0..=1.0).contains(c)), "{name}");
        }
    }
}
