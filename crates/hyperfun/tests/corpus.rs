//! Real HyperFun files by others (`../shared/hyperfun/corpus/`, never copied into the
//! repository) compile and evaluate, with values checked against hand computations.

use std::path::PathBuf;

use hyperfun::interp::{evaluate, Evaluation, Limits};
use hyperfun::{compile, SourceFile};

fn corpus_dir() -> Option<PathBuf> {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../../shared/hyperfun/corpus");
    if let Ok(dir) = dir.canonicalize() {
        Some(dir)
    } else {
        eprintln!("skipping: the corpus folder {} is absent", dir.display());
        None
    }
}

fn corpus_files() -> Vec<PathBuf> {
    let Some(dir) = corpus_dir() else { return Vec::new() };
    let mut files: Vec<PathBuf> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "hf"))
        .collect();
    files.sort();
    assert_eq!(files.len(), 17, "the corpus has 17 models");
    files
}

/// Evaluates the corpus file whose name ends with `suffix` at `x`.
fn eval(suffix: &str, x: [f64; 3]) -> Option<Evaluation> {
    let path = corpus_files().into_iter().find(|p| p.to_string_lossy().ends_with(suffix))?;
    let source = SourceFile::new(path.display().to_string(), std::fs::read_to_string(&path).unwrap());
    let program = compile(&source).program.expect("compiles");
    let object = program.select(None).unwrap();
    Some(evaluate(&program, object, &x, &[], Limits::default()))
}

#[test]
fn every_corpus_file_compiles_and_evaluates_on_a_grid() {
    for path in corpus_files() {
        let source = SourceFile::new(path.display().to_string(), std::fs::read_to_string(&path).unwrap());
        let compiled = compile(&source);
        let program = compiled.program.unwrap_or_else(|| panic!("{}", source.render_all(&compiled.diagnostics)));
        let object = program.select(None).unwrap();
        let (mut faults, mut points) = (0, 0);
        for i in 0..7 {
            for j in 0..7 {
                for k in 0..7 {
                    let x = [i, j, k].map(|n| -1.5 + 0.5 * n as f64);
                    let e = evaluate(&program, object, &x, &[], Limits::default());
                    points += 1;
                    match &e.fault {
                        Some(_) => faults += 1,
                        None => assert!(!e.f.is_nan(), "{}: NaN without a fault at {x:?}", path.display()),
                    }
                }
            }
        }
        let name = path.file_name().unwrap().to_string_lossy();
        // The files upstream removed as degenerate fault; the others evaluate cleanly.
        let degenerate = ["architecture", "hello_world", "involute_gear", "prospero"].iter().any(|d| name.contains(d));
        if degenerate {
            assert!(faults > 0, "{name}: expected runtime faults");
        } else {
            assert_eq!(faults, 0, "{name}: {faults} of {points} points faulted");
        }
    }
}

#[test]
fn hand_written_models_give_hand_computed_values() {
    let Some(_) = corpus_dir() else { return };
    let f = |suffix: &str, x: [f64; 3]| eval(suffix, x).unwrap().f;
    // my_sphere, found by the first-object fallback: 25 - |x|^2.
    assert_eq!(f("report__sphere.hf", [0.0, 0.0, 0.0]), 25.0);
    assert_eq!(f("report__sphere.hf", [3.0, 4.0, 0.0]), 0.0);
    assert_eq!(f("report__plane.hf", [-2.5, 1.0, 1.0]), -2.5);
    // x[2] - (x[1]/2)^2 - (x[3]/2)^2
    assert_eq!(f("report__paraboloid.hf", [2.0, 3.0, 4.0]), 3.0 - 1.0 - 4.0);
    // The block [-6, 6]^3 minus the sphere of radius 7: the corner is inside, the centre not.
    assert!(f("report__csg.hf", [5.5, 5.5, 5.5]) > 0.0);
    assert!(f("report__csg.hf", [0.0, 0.0, 0.0]) < 0.0);
    assert!(f("report__csg.hf", [6.5, 0.0, 0.0]) < 0.0);
    assert_eq!(f("s1_sphere.hf", [0.6, 0.0, 0.8]), 0.0);
    assert_eq!(f("s1_sphere.hf", [0.0, 0.0, 0.0]), 1.0);
    // min(0.9 - max|xi|, |x| - 1.1) at (0.85, 0.85, 0.85): box 0.05, sphere term 1.472 - 1.1.
    let r = (3.0f64 * 0.85 * 0.85).sqrt();
    assert!((f("s2_csg.hf", [0.85, 0.85, 0.85]) - (0.9f64 - 0.85).min(r - 1.1)).abs() < 1e-12);
    // The twisted bar at z = 0 is the square |x|, |y| < 0.35.
    assert_eq!(f("s5_twist.hf", [0.0, 0.0, 0.0]), 0.35);
    assert!((f("s5_twist.hf", [0.3, 0.0, 0.0]) - 0.05).abs() < 1e-12);
}

#[test]
fn the_capitalised_adda_model_compiles_and_has_its_spheroid_inside() {
    let Some(e) = eval("adda__misc_hyperfun_example.hf", [0.0, 0.0, 0.0]) else { return };
    // hfEllipsoid is 1 at the centre; the Gardner noise at the origin is 0 (sin(0) factors).
    assert!(e.fault.is_none());
    assert!((e.f - 1.0).abs() < 1e-12, "{}", e.f);
}
