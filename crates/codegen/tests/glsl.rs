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
        let scene = codegen::glsl::Scene { bbox: [-case.scale, -case.scale, -case.scale, case.scale, case.scale, case.scale], params: case.specs.clone() };
        for compact in [false, true] {
            let options = codegen::Options { compact, source: Some(case.name.clone()), ..Default::default() };
            let shader = match codegen::glsl::generate(&case.model, &options, &scene) {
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
    let model = frep::compile::compile_model(&program, 0).unwrap();
    let estimate = codegen::lipschitz::estimate(&model, [-3.0, -3.0, -3.0, 3.0, 3.0, 3.0], &[vec![0.0]], 16);
    let corner = 2.0 * 27f64.sqrt();
    assert!((estimate.largest_gradient - corner).abs() < 1e-4, "{estimate:?}");
    assert!((estimate.bound - codegen::lipschitz::SAFETY * corner).abs() < 1e-3, "{estimate:?}");
    let scene = codegen::glsl::Scene { bbox: [-3.0, -3.0, -3.0, 3.0, 3.0, 3.0], params: Vec::new() };
    let shader = codegen::glsl::generate(&model, &Default::default(), &scene).unwrap();
    assert!(shader.contains("const float LIPSCHITZ = "), "{shader}");
    assert!(shader.contains("float model(vec3 p, out vec3 colour)") && shader.contains("uniform float u_a[1];"));
}
