//! `wrmr render`, `wrmr slides` and `wrmr bench render` as a user runs them: the files they
//! write decode to images of the model, the slide matrix and its manifest, and bad arguments.

use std::path::Path;
use std::process::{Command, Output};

use serde_json::Value;

fn wrmr(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_wrmr")).args(args).output().expect("wrmr runs")
}

fn stdout_json(out: &Output) -> Value {
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    serde_json::from_slice(&out.stdout).unwrap_or_else(|e| panic!("{e}: {}", String::from_utf8_lossy(&out.stdout)))
}

/// Red for x > 0, blue for x < 0; `a[1]` is the radius.
const BALL: &str = "-- @param a[1] radius 1..9 = 6\nm(x[3], a[1], s[3]) { \
    if (x[1] > 0) then s = [1, 0, 0]; else s = [0, 0, 1]; endif; \
    m = a[1] * a[1] - x[1]*x[1] - x[2]*x[2] - x[3]*x[3]; }\n";

fn model(dir: &Path) -> String {
    let path = dir.join("ball.hf");
    std::fs::write(&path, BALL).unwrap();
    path.display().to_string()
}

fn png_pixels(path: &Path) -> (u32, u32, Vec<u8>) {
    let mut reader =
        png::Decoder::new(std::io::BufReader::new(std::fs::File::open(path).unwrap())).read_info().unwrap();
    let mut pixels = vec![0; reader.output_buffer_size()];
    let info = reader.next_frame(&mut pixels).unwrap();
    (info.width, info.height, pixels)
}

#[test]
fn render_writes_the_image_of_its_extension() {
    let dir = tempfile::tempdir().unwrap();
    let ball = model(dir.path());
    let out = dir.path().join("ball.png");
    let summary = stdout_json(&wrmr(&[
        "render",
        &ball,
        "-o",
        out.to_str().unwrap(),
        "--size",
        "40x30",
        "--view",
        "0,0",
        "--json",
    ]));
    assert_eq!((summary["width"].as_u64(), summary["height"].as_u64()), (Some(40), Some(30)));
    assert_eq!(summary["bytes"].as_u64(), Some(std::fs::metadata(&out).unwrap().len()));
    let (w, h, pixels) = png_pixels(&out);
    assert_eq!((w, h), (40, 30));
    // From azimuth 0 the red side faces the camera.
    let centre = 3 * (15 * 40 + 20) as usize;
    assert!(pixels[centre] > 100 && pixels[centre + 2] == 0, "{:?}", &pixels[centre..centre + 3]);
    // The blue side from behind, as JPEG; a smaller radius hits fewer pixels.
    let jpg = dir.path().join("back.jpg");
    let back = stdout_json(&wrmr(&[
        "render",
        &ball,
        "-o",
        jpg.to_str().unwrap(),
        "--size",
        "40x30",
        "--view",
        "180,0",
        "-a",
        "3",
        "--json",
    ]));
    assert!(back["pixels_hit"].as_u64().unwrap() * 3 < summary["pixels_hit"].as_u64().unwrap());
    let mut decoder = jpeg_decoder::Decoder::new(std::fs::File::open(&jpg).unwrap());
    let decoded = decoder.decode().unwrap();
    assert!(decoded[centre + 2] > 100 && decoded[centre] < 40);
    // A cut through the middle, and bad arguments.
    let cut = dir.path().join("cut.png");
    assert!(wrmr(&["render", &ball, "-o", cut.to_str().unwrap(), "--size", "20x20", "--cut", "0,0,0,1,0,0"])
        .status
        .success());
    for bad in [
        vec!["--size", "0x10"],
        vec!["--size", "ten"],
        vec!["--view", "1"],
        vec!["--cut", "0,0,0"],
        vec!["--cut", "0,0,0,0,0,0"],
        vec!["--steps", "0"],
    ] {
        let mut args = vec!["render", ball.as_str(), "-o", out.to_str().unwrap()];
        args.extend(bad.iter());
        let run = wrmr(&args);
        assert!(!run.status.success(), "{bad:?}");
        assert!(String::from_utf8_lossy(&run.stderr).starts_with("wrmr: "), "{bad:?}");
    }
    assert!(!wrmr(&["render", &ball, "-o", dir.path().join("x.gif").to_str().unwrap()]).status.success());
}

#[test]
fn slides_write_the_matrix_and_its_manifest() {
    let dir = tempfile::tempdir().unwrap();
    let ball = model(dir.path());
    let out = dir.path().join("slides");
    let summary = stdout_json(&wrmr(&[
        "slides",
        &ball,
        "--grid",
        "22x22",
        "--size",
        "16x16",
        "-o",
        out.to_str().unwrap(),
        "--steps",
        "128",
        "--json",
    ]));
    assert_eq!(summary["images"].as_u64(), Some(484));
    let manifest: Value = serde_json::from_str(&std::fs::read_to_string(out.join("index.json")).unwrap()).unwrap();
    assert_eq!(
        (manifest["grid"].clone(), manifest["size"].clone()),
        (serde_json::json!([22, 22]), serde_json::json!([16, 16]))
    );
    assert_eq!((manifest["latitudes"][0].as_f64(), manifest["latitudes"][21].as_f64()), (Some(-90.0), Some(90.0)));
    let mut total = 0;
    for i in 0..22 {
        for j in 0..22 {
            let bytes = std::fs::read(out.join(format!("{i}_{j}.jpg"))).unwrap();
            total += bytes.len() as u64;
            if j == 11 && (i == 0 || i == 11) {
                let image = jpeg_decoder::Decoder::new(bytes.as_slice()).decode().unwrap();
                let centre = 3 * (8 * 16 + 8);
                let (red, blue) = (image[centre], image[centre + 2]);
                assert!(if i == 0 { red > blue } else { blue > red }, "view ({i}, {j}): {red} red, {blue} blue");
            }
        }
    }
    assert_eq!(summary["bytes"].as_u64(), Some(total));
    assert!(!wrmr(&["slides", &ball, "--grid", "91x2", "-o", out.to_str().unwrap()]).status.success());
}

#[test]
fn bench_render_reports_pruned_and_dense_times() {
    let dir = tempfile::tempdir().unwrap();
    let ball = model(dir.path());
    let out = wrmr(&["bench", "render", &ball, "--sizes", "32", "--threads", "1", "--runs", "1", "--json"]);
    let line = stdout_json(&out);
    assert_eq!((line["size"].as_u64(), line["threads"].as_u64()), (Some(32), Some(1)));
    assert!(line["ms"].as_f64().unwrap() > 0.0 && line["dense_ms"].as_f64().unwrap() > 0.0);
    assert!(line["mask_differs"].as_u64().unwrap() <= 2);
    let slides = stdout_json(&wrmr(&["bench", "render", &ball, "--slides", "3x2", "--slide-size", "16x16", "--json"]));
    assert_eq!(slides["images"].as_u64(), Some(6));
    assert!(slides["bytes"].as_u64().unwrap() > 6 * 100);
}
