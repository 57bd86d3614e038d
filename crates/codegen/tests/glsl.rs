//! The generated shaders of every example and corpus model, readable and compact, compile
//! as GLSL ES 3.00 fragment shaders under glslangValidator (from Debian's glslang-tools;
//! skipped with a message where it is missing, unless CI is set). Examples may not call
//! a function the GLSL back end lacks; corpus models that do are listed.

mod common;

use std::process::Command;

use common::*;

#[test]
fn generated_shaders_compile() {
    if !tool_available("glslangValidator", "--version") {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let mut unsupported = Vec::new();
    for case in cases() {
        let scene = codegen::glsl::Scene {
            bbox: [-case.scale, -case.scale, -case.scale, case.scale, case.scale, case.scale],
            params: case.specs.clone(),
        };
        let settings = codegen::lipschitz::settings(&case.specs, case.model.a_dim);
        let estimate = codegen::lipschitz::estimate(&case.model, scene.bbox, &settings);
        for compact in [false, true] {
            let options = codegen::Options { compact, source: Some(case.name.clone()), ..Default::default() };
            let shader = match codegen::glsl::shader(&case.model, &options, &scene, &estimate) {
                Ok(shader) => shader,
                Err(e @ codegen::Error::Unsupported { .. }) if !case.is_example => {
                    unsupported.push(format!("{}: {e}", case.name));
                    break;
                }
                Err(e) => panic!("{}: {e}", case.name),
            };
            let path = dir.path().join(format!("{}{}.frag", case.name, if compact { ".compact" } else { "" }));
            std::fs::write(&path, &shader).unwrap();
            let output = Command::new("glslangValidator").arg("-S").arg("frag").arg(&path).output().unwrap();
            assert!(
                output.status.success(),
                "{} (compact: {compact}) does not compile:\n{}",
                case.name,
                String::from_utf8_lossy(&output.stdout)
            );
        }
    }
    eprintln!("corpus models with functions the GLSL back end lacks: {unsupported:?}");
}

#[test]
fn the_step_bound_covers_the_field() {
    // A sphere of radius 2 as 4 - r²: |grad f| = 2r, largest at the corners of -3..3.
    let source = hyperfun::SourceFile::new("ball.hf", "ball(x[3], a[1]) { ball = 4 - x[1]^2 - x[2]^2 - x[3]^2; }");
    let program = hyperfun::compile(&source).program.unwrap();
    let model = lower::compile::compile_model(&program, 0).unwrap();
    let estimate = codegen::lipschitz::estimate(&model, [-3.0, -3.0, -3.0, 3.0, 3.0, 3.0], &[vec![0.0]]);
    let corner = 2.0 * 27f64.sqrt();
    assert!((estimate.largest_gradient - corner).abs() < 1e-4, "{estimate:?}");
    assert!((estimate.bound - codegen::lipschitz::SAFETY * corner).abs() < 1e-3, "{estimate:?}");
    // The centre cells see |grad f| = 2r up to r = √3 · 3/4 · 3/2 (their neighbours' corners).
    let centre = estimate.cells[(3 * 8 + 3) * 8 + 3];
    assert!((centre - codegen::lipschitz::SAFETY * 2.0 * 3f64.sqrt() * 1.5).abs() < 1e-3, "{centre}");
    let scene = codegen::glsl::Scene { bbox: [-3.0, -3.0, -3.0, 3.0, 3.0, 3.0], params: Vec::new() };
    let shader = codegen::glsl::generate(&model, &Default::default(), &scene).unwrap();
    assert!(shader.contains("const float CELL_LIPSCHITZ[512] = float[512]("), "{shader}");
    assert!(shader.contains("float model(vec3 p, out vec3 colour)") && shader.contains("uniform float u_a[1];"));
}

#[test]
fn every_library_function_left_as_a_call_compiles_in_glsl() {
    if !tool_available("glslangValidator", "--version") {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let scene = codegen::glsl::Scene { bbox: [-2.0, -2.0, -2.0, 2.0, 2.0, 2.0], params: Vec::new() };
    for name in codegen::js::runtime::functions() {
        let model = model_calling(hyperfun::library::lookup(name).unwrap());
        let shader = codegen::glsl::generate(&model, &Default::default(), &scene).unwrap_or_else(|e| panic!("{e}"));
        let path = dir.path().join(format!("{name}.frag"));
        std::fs::write(&path, &shader).unwrap();
        let output = Command::new("glslangValidator").arg("-S").arg("frag").arg(&path).output().unwrap();
        assert!(
            output.status.success(),
            "{name} does not compile:\n{}\n{shader}",
            String::from_utf8_lossy(&output.stdout)
        );
    }
}

#[test]
fn unported_functions_are_named() {
    // hfSphere is always expanded into IR, so neither back end ports it as a call.
    let model = model_calling(hyperfun::library::lookup("hfSphere").unwrap());
    let scene = codegen::glsl::Scene { bbox: [-1.0, -1.0, -1.0, 1.0, 1.0, 1.0], params: Vec::new() };
    let glsl = codegen::glsl::generate(&model, &Default::default(), &scene).unwrap_err();
    assert_eq!(glsl.to_string(), "hfSphere is not available in GLSL yet");
    let js = codegen::js::generate(&model, &Default::default()).unwrap_err();
    assert_eq!(js.to_string(), "hfSphere is not available in JavaScript yet");
}
