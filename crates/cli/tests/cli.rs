//! The `wrmr check` and `wrmr eval` commands as other tools use them: exit codes, the
//! diagnostic format, and the text and JSON output.

use std::path::PathBuf;
use std::process::{Command, Output};

use serde_json::Value;

fn wrmr(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_wrmr")).args(args).output().expect("wrmr runs")
}

fn write(dir: &tempfile::TempDir, name: &str, text: &str) -> String {
    let path: PathBuf = dir.path().join(name);
    std::fs::write(&path, text).unwrap();
    path.display().to_string()
}

const BALL: &str = "-- a coloured ball\nball(x[3], a[2], s[3])\n{\n  array c[3];\n  c = [0, 0, 0];\n  s = [1, 0.5, 0];\n  ball = hfSphere(x, c, a[1]) + a[2];\n}\n";

#[test]
fn check_exits_0_for_good_models_and_1_with_diagnostics_for_bad_ones() {
    let dir = tempfile::tempdir().unwrap();
    let good = write(&dir, "good.hf", BALL);
    let bad = write(&dir, "bad.hf", "m(x[3], a[1])\n{\n  r = q;\n  m = sqrt(1, 2);\n}\n");
    let out = wrmr(&["check", &good]);
    assert!(out.status.success());
    assert!(out.stderr.is_empty());

    let out = wrmr(&["check", &good, &bad]);
    assert_eq!(out.status.code(), Some(1));
    let stderr = String::from_utf8(out.stderr).unwrap();
    let lines: Vec<&str> = stderr.lines().collect();
    assert_eq!(lines[0], format!("{bad}:3:7: error: unknown name `q`"));
    assert_eq!(lines[1], "  r = q;");
    assert_eq!(lines[2], "      ^");
    assert!(lines[3].starts_with(&format!("{bad}:4:7: error: `sqrt` takes 1 argument")));
    assert!(!stderr.contains("good.hf"));
}

#[test]
fn check_and_mesh_of_a_fidget_vm_file_say_what_reads_it() {
    let dir = tempfile::tempdir().unwrap();
    let vm = write(&dir, "circle.vm", &"_0 var-x\n_1 var-y\n_2 square _0\n_3 square _1\n_4 add _2 _3\n".repeat(2000));
    let obj = dir.path().join("circle.obj").display().to_string();
    for args in [vec!["check", &vm], vec!["mesh", &vm, "-o", &obj]] {
        let out = wrmr(&args);
        assert_eq!(out.status.code(), Some(1), "{args:?}");
        let stderr = String::from_utf8(out.stderr).unwrap();
        let first = stderr.lines().next().unwrap_or_default();
        assert!(first.contains("Fidget .vm file") && first.contains("wrmr bench"), "{stderr}");
        assert!(stderr.lines().count() < 5, "{stderr}");
    }
}

#[test]
fn check_reports_unreadable_files() {
    let out = wrmr(&["check", "/nonexistent/model.hf"]);
    assert_eq!(out.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&out.stderr).contains("cannot read /nonexistent/model.hf"));
}

#[test]
fn eval_prints_f_and_s_per_point() {
    let dir = tempfile::tempdir().unwrap();
    let ball = write(&dir, "ball.hf", BALL);
    let out = wrmr(&["eval", &ball, "--at", "0,0,0", "--at", "-1,2,0.5", "-a", "2,0.25"]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let stdout = String::from_utf8(out.stdout).unwrap();
    let lines: Vec<&str> = stdout.lines().collect();
    assert_eq!(lines.len(), 2);
    // 4 - 0 + 0.25 and 4 - (1 + 4 + 0.25) + 0.25
    assert_eq!(lines[0], "x = 0, 0, 0    f = 4.25    s = 1, 0.5, 0");
    assert_eq!(lines[1], "x = -1, 2, 0.5    f = -1    s = 1, 0.5, 0");
}

#[test]
fn eval_json_has_the_documented_shape() {
    let dir = tempfile::tempdir().unwrap();
    let ball = write(&dir, "ball.hf", BALL);
    let out = wrmr(&["eval", &ball, "--at", "1,0,0", "-a", "3", "--json"]);
    assert!(out.status.success());
    let v: Value = serde_json::from_slice(&out.stdout).unwrap();
    let point = &v["points"][0];
    assert_eq!(point["x"], serde_json::json!([1.0, 0.0, 0.0]));
    assert_eq!(point["f"], 8.0, "missing parameters are 0");
    assert_eq!(point["s"], serde_json::json!([1.0, 0.5, 0.0]));
    assert!(point.get("fault").is_none());
}

#[test]
fn eval_reports_faults_per_point_and_counts_them() {
    let dir = tempfile::tempdir().unwrap();
    let model = write(&dir, "inv.hf", "m(x[3], a[1])\n{\n  m = 1 / x[1];\n}\n");
    let out = wrmr(&["eval", &model, "--at", "0,0,0", "--at", "2,0,0", "--json"]);
    assert!(out.status.success());
    let v: Value = serde_json::from_slice(&out.stdout).unwrap();
    let faulted = &v["points"][0];
    assert_eq!(faulted["f"], Value::Null);
    assert_eq!(faulted["fault"]["kind"], "division by zero");
    assert_eq!((faulted["fault"]["line"].as_u64(), faulted["fault"]["col"].as_u64()), (Some(3), Some(7)));
    assert_eq!(v["points"][1]["f"], 0.5);
    let stderr = String::from_utf8(out.stderr).unwrap();
    assert!(stderr.contains(&format!("{model}:3:7: warning: division by zero at 1 of 2 points")), "{stderr}");
}

#[test]
fn eval_selects_objects_and_validates_its_arguments() {
    let dir = tempfile::tempdir().unwrap();
    let two = write(&dir, "two.hf", "one(x[3], a[1]) { one = 1; }\ntwo(x[2], a[1]) { two = x[1] + x[2]; }\n");
    let out = wrmr(&["eval", &two, "--at", "1,2,3"]);
    assert!(String::from_utf8(out.stdout).unwrap().contains("f = 1 "), "the first object by default");
    let out = wrmr(&["eval", &two, "--object", "TWO", "--at", "1,2"]);
    assert!(String::from_utf8(out.stdout).unwrap().contains("f = 3 "));

    let out = wrmr(&["eval", &two, "--object", "two", "--at", "1,2,3"]);
    assert_eq!(out.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&out.stderr).contains("takes x[2], so give 2 coordinates"));
    let out = wrmr(&["eval", &two, "--object", "three", "--at", "1,2,3"]);
    assert!(String::from_utf8_lossy(&out.stderr).contains("no object named `three`; the file defines one, two"));
    let out = wrmr(&["eval", &two, "--at", "1,x,3"]);
    assert!(String::from_utf8_lossy(&out.stderr).contains("`x` is not a number"));
    let out = wrmr(&["eval", &two, "--at", "1,2,3", "-a", "1,2"]);
    assert!(String::from_utf8_lossy(&out.stderr).contains("takes a[1], but -a gives 2 values"));
}

#[test]
fn eval_of_a_broken_model_prints_the_diagnostics_and_fails() {
    let dir = tempfile::tempdir().unwrap();
    let bad = write(&dir, "bad.hf", "m(x[3], a[1]) { m = ; }");
    let out = wrmr(&["eval", &bad, "--at", "0,0,0"]);
    assert_eq!(out.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&out.stderr).contains("bad.hf:1:21: error: expected an expression"));
}

#[test]
fn eval_compiled_and_reference_agree() {
    let dir = tempfile::tempdir().unwrap();
    let model = write(
        &dir,
        "mix.hf",
        "m(x[3], a[1], s[3]) {\n  array c[3];\n  c = [1, 0, 0];\n  if x[1] > 0 then s = [1, 0, 0]; else s[2] = 1; endif;\n  m = hfSphere(x, c, 2) | hfBlock(x, c, 1, 1, 1) + 1 / x[2];\n}\n",
    );
    let run = |extra: &[&str]| {
        let mut args = vec!["eval", model.as_str(), "--at", "0.5,1,0", "--at", "-1,0.25,2", "--at", "0,0,0", "--json"];
        args.extend_from_slice(extra);
        let out = wrmr(&args);
        assert!(out.status.success());
        serde_json::from_slice::<Value>(&out.stdout).unwrap()
    };
    let (compiled, reference) = (run(&[]), run(&["--reference"]));
    assert_eq!(compiled, reference);
    assert_eq!(compiled["points"][2]["fault"]["kind"], "division by zero");
}

#[test]
fn mesh_writes_the_format_of_the_extension_and_reports_counts() {
    let dir = tempfile::tempdir().unwrap();
    let ball = write(&dir, "ball.hf", BALL);
    let obj = dir.path().join("ball.obj").display().to_string();
    let out = wrmr(&["mesh", &ball, "-r", "16", "-a", "5", "-o", &obj, "--json"]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    // stderr is a pipe here, not a terminal: no progress bar.
    assert!(out.stderr.is_empty(), "{}", String::from_utf8_lossy(&out.stderr));
    let summary: Value = serde_json::from_slice(&out.stdout).unwrap();
    let text = std::fs::read_to_string(&obj).unwrap();
    let vertices = text.lines().filter(|l| l.starts_with("v ")).count();
    let faces = text.lines().filter(|l| l.starts_with("f ")).count();
    assert_eq!(summary["vertices"].as_u64(), Some(vertices as u64));
    assert_eq!(summary["triangles"].as_u64(), Some(faces as u64));
    assert_eq!(summary["bytes"].as_u64(), Some(text.len() as u64));
    assert!(faces > 100);
    // Every vertex of the radius-5 ball lies near its surface, with the ball's colour.
    for line in text.lines().filter(|l| l.starts_with("v ")) {
        let v: Vec<f64> = line[2..].split_whitespace().map(|t| t.parse().unwrap()).collect();
        let r = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
        assert!((r - 5.0).abs() < 0.05, "vertex at radius {r}");
        assert_eq!(&v[3..], &[1.0, 0.5, 0.0]);
    }
    let bad = wrmr(&["mesh", &ball, "-o", &dir.path().join("ball.txt").display().to_string()]);
    assert_eq!(bad.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&bad.stderr).contains("the extension must be obj, x3d, stl, ply or glb"));
    let bad = wrmr(&["mesh", &ball, "-r", "0", "-o", &obj]);
    assert!(String::from_utf8_lossy(&bad.stderr).contains("resolution 0"));
    let bad = wrmr(&["mesh", &ball, "--method", "sn", "-o", &obj]);
    assert!(String::from_utf8_lossy(&bad.stderr).contains("possible values: mc, dc"));
}

/// A block by dual contouring: its eight corners are vertices of the mesh, which marching
/// cubes cuts off.
#[test]
fn mesh_by_dual_contouring_keeps_corners() {
    let dir = tempfile::tempdir().unwrap();
    let block =
        write(&dir, "block.hf", "block(x[3], a[1]) { block = (4 - abs(x[1])) & (3 - abs(x[2])) & (2 - abs(x[3])); }");
    let corner_gap = |method: &str| {
        let obj = dir.path().join(format!("block-{method}.obj")).display().to_string();
        let out =
            wrmr(&["mesh", &block, "-r", "32", "-b", "-4.3,-3.3,-2.3,4.6,3.6,2.6", "--method", method, "-o", &obj]);
        assert!(out.status.success() && out.stderr.is_empty(), "{}", String::from_utf8_lossy(&out.stderr));
        let text = std::fs::read_to_string(&obj).unwrap();
        let vertices: Vec<Vec<f64>> = text
            .lines()
            .filter(|l| l.starts_with("v "))
            .map(|l| l[2..].split_whitespace().map(|t| t.parse().unwrap()).collect())
            .collect();
        let corner = |c: [f64; 3]| {
            vertices
                .iter()
                .map(|v| (0..3).map(|k| (v[k] - c[k]).powi(2)).sum::<f64>().sqrt())
                .fold(f64::INFINITY, f64::min)
        };
        (0..8)
            .map(|i| corner(std::array::from_fn(|k| if i >> k & 1 == 1 { 1.0 } else { -1.0 } * [4.0, 3.0, 2.0][k])))
            .fold(0.0, f64::max)
    };
    let cell = 8.9 / 32.0;
    let (mc, dc) = (corner_gap("mc"), corner_gap("dc"));
    assert!(dc < 1e-3 * cell, "dual contouring: a corner is {dc} from the nearest vertex");
    assert!(mc > 0.1 * cell, "marching cubes: {mc}");
}

#[test]
fn bench_mesh_reports_pruned_and_dense_times() {
    let dir = tempfile::tempdir().unwrap();
    let ball = write(&dir, "ball.hf", BALL);
    let out = wrmr(&["bench", "mesh", &ball, "--sizes", "8,12", "--threads", "1", "--runs", "1", "--json"]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let lines: Vec<Value> =
        String::from_utf8(out.stdout).unwrap().lines().map(|l| serde_json::from_str(l).unwrap()).collect();
    assert_eq!(lines.len(), 4);
    for line in &lines {
        assert!(line["triangles"].as_u64().unwrap() > 0);
        assert!(line["ms"].as_f64().unwrap() > 0.0 && line["dense_ms"].as_f64().unwrap() > 0.0);
    }
    let methods: Vec<&str> = lines.iter().map(|l| l["method"].as_str().unwrap()).collect();
    assert_eq!(methods, ["mc", "dc", "mc", "dc"]);
    assert_eq!(lines[3]["size"], 12);

    let out = wrmr(&["bench", "mesh", &ball, "--sizes", "8", "--threads", "1,2", "--runs", "1", "--markdown"]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let table = String::from_utf8(out.stdout).unwrap();
    let rows: Vec<Vec<&str>> = table.lines().map(|l| l.trim_matches('|').split('|').map(str::trim).collect()).collect();
    assert_eq!(rows.len(), 4, "{table}");
    assert_eq!(
        rows[0],
        ["model", "cells", "threads", "mc ms", "mc dense ms", "mc triangles", "dc ms", "dc dense ms", "dc triangles"]
    );
    assert_eq!(rows[3][..3], ["ball.hf", "8", "2"]);
    assert!(
        rows[2..].iter().all(|r| r.len() == 9 && r[3..].iter().all(|v| v.parse::<f64>().unwrap() > 0.0)),
        "{table}"
    );
}

#[test]
fn convert_writes_javascript_and_glsl() {
    let dir = tempfile::tempdir().unwrap();
    let ball = write(&dir, "ball.hf", BALL);
    let js = dir.path().join("ball.mjs").display().to_string();
    let out = wrmr(&["convert", &ball, "--to", "js", "-o", &js]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let module = std::fs::read_to_string(&js).unwrap();
    assert!(module.starts_with("// Generated by wrmr from ball.hf, object `ball`"), "{module}");
    assert!(
        module.contains("export function evaluate(x, a = [])") && module.contains("export function evaluateBatch(")
    );
    let compact = wrmr(&["convert", &ball, "--to", "js", "--compact"]);
    assert!(compact.status.success() && compact.stdout.len() < module.len());

    let out = wrmr(&["convert", &ball, "--to", "glsl", "--bbox", "-3,-3,-3,3,3,3"]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let shader = String::from_utf8(out.stdout).unwrap();
    assert!(
        shader.starts_with("#version 300 es\n")
            && shader.contains("const vec3 BOX_MIN = vec3((-3.0), (-3.0), (-3.0));")
    );

    let out = wrmr(&["convert", &ball, "--to", "glsl", "--bbox", "1,2"]);
    assert_eq!(out.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&out.stderr).contains("--bbox takes six numbers"));
    let out = wrmr(&["convert", &ball, "--to", "js", "--object", "cube"]);
    assert!(String::from_utf8_lossy(&out.stderr).contains("no object named `cube`"));
}
