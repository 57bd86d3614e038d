//! The bundled examples: each compiles without any diagnostic, documents its parameters, and
//! evaluates without a fault on a grid over its box, with the documented defaults and with
//! `a` all zeros, containing both inside and outside points.

use std::path::PathBuf;

use hyperfun::interp::{evaluate, Limits};
use hyperfun::{compile, params, SourceFile};

fn examples() -> Vec<PathBuf> {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../examples");
    let mut files: Vec<PathBuf> = std::fs::read_dir(dir)
        .expect("examples/ exists")
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "hf"))
        .collect();
    files.sort();
    files
}

#[test]
fn the_required_models_are_there() {
    let names: Vec<String> = examples().iter().map(|p| p.file_stem().unwrap().to_string_lossy().into_owned()).collect();
    for required in
        ["hemisphere_lattice", "sake_pot", "android", "double_helix", "faucet", "infinity", "spiral", "rabbit", "sand"]
    {
        assert!(names.iter().any(|n| n == required), "examples/{required}.hf is missing");
    }
}

#[test]
fn every_example_compiles_cleanly_and_evaluates_without_faults() {
    for path in examples() {
        let text = std::fs::read_to_string(&path).unwrap();
        let source = SourceFile::new(path.display().to_string(), text.clone());
        let compiled = compile(&source);
        assert!(compiled.diagnostics.is_empty(), "{}", source.render_all(&compiled.diagnostics));
        let program = compiled.program.unwrap();
        let object = program.select(None).unwrap();
        let model = &program.objects[object];
        let (specs, problems) = params::parse(&text);
        assert!(problems.is_empty(), "{}: {problems:?}", path.display());
        for spec in &specs {
            assert!(
                spec.index <= model.a_dim(),
                "{}: a[{}] is beyond a[{}]",
                path.display(),
                spec.index,
                model.a_dim()
            );
        }
        for a in [params::defaults(&specs, model.a_dim()), vec![0.0; model.a_dim()]] {
            let (mut inside, mut outside) = (0, 0);
            let n = 24;
            for i in 0..n {
                for j in 0..n {
                    for k in 0..n {
                        let x = [i, j, k].map(|c| -10.0 + 20.0 * (c as f64 + 0.5) / n as f64);
                        let e = evaluate(&program, object, &x, &a, Limits::default());
                        if let Some(fault) = &e.fault {
                            let at = source.line_col(fault.span.start);
                            panic!(
                                "{}:{}:{}: {} at {x:?} with a = {a:?}",
                                path.display(),
                                at.line,
                                at.col,
                                fault.fault
                            );
                        }
                        if e.f >= 0.0 {
                            inside += 1;
                        } else {
                            outside += 1;
                        }
                        assert!(e.s.iter().all(|c| c.is_finite()), "{}: s = {:?}", path.display(), e.s);
                    }
                }
            }
            if a.iter().any(|v| *v != 0.0) || specs.is_empty() {
                assert!(
                    inside > 0 && outside > 0,
                    "{}: {inside} inside, {outside} outside with a = {a:?}",
                    path.display()
                );
            }
        }
    }
}

#[test]
fn coloured_examples_write_rgb_in_range_inside() {
    let mut coloured = 0;
    for path in examples() {
        let source = SourceFile::new(path.display().to_string(), std::fs::read_to_string(&path).unwrap());
        let program = compile(&source).program.unwrap();
        let object = program.select(None).unwrap();
        let model = &program.objects[object];
        if model.s_dim() < 3 {
            continue;
        }
        coloured += 1;
        let (specs, _) = params::parse(&source.text);
        let a = params::defaults(&specs, model.a_dim());
        let mut seen_colour = false;
        for i in 0..2000 {
            // A deterministic scatter of points over the box.
            let t = i as f64;
            let x = [(t * 0.618).fract(), (t * 0.414).fract(), (t * 0.732).fract()].map(|u| -10.0 + 20.0 * u);
            let e = evaluate(&program, object, &x, &a, Limits::default());
            if e.f >= 0.0 {
                assert!(
                    e.s.iter().take(3).all(|c| (0.0..=1.0).contains(c)),
                    "{}: s = {:?} at {x:?}",
                    path.display(),
                    e.s
                );
                seen_colour |= e.s.iter().take(3).any(|c| *c > 0.0);
            }
        }
        assert!(seen_colour, "{}: no colour inside", path.display());
    }
    assert!(coloured >= 5, "at least five examples carry colour");
}
