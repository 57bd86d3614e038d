//! The ray caster against independent references: a sphere's analytic silhouette and depth,
//! the dense ray march of the same models, colours on the sides they belong to, the cut face,
//! the encoded files decoded back, and models that fault.

use std::time::Instant;

use frep::model::Model;
use frep::Cancel;
use lower::compile::compile_model;
use render::camera::{default_distance, Camera};
use render::encode::{encode, Format};
use render::{render, render_dense, Cut, Error, Frame, Settings};

fn model(text: &str) -> Model {
    let compiled = hyperfun::compile(&hyperfun::SourceFile::new("test.hf", text));
    let program = compiled.program.unwrap_or_else(|| panic!("does not compile: {:?}", compiled.diagnostics));
    let object = program.select(None).unwrap();
    compile_model(&program, object).unwrap()
}

fn go() -> Cancel {
    Cancel::never()
}

fn draw(m: &Model, settings: &Settings) -> Frame {
    render(m, settings, &go()).unwrap()
}

const BALL: &str = "ball(x[3], a[1]) { ball = a[1] * a[1] - x[1]*x[1] - x[2]*x[2] - x[3]*x[3]; }";

/// The depth along the view axis where the ray of pixel (col, row) meets the sphere of
/// `radius` at the origin, by the quadratic formula.
fn sphere_depth(camera: &Camera, w: usize, h: usize, col: usize, row: usize, radius: f64) -> Option<f64> {
    let view = camera.view(w, h).unwrap();
    let (d, e) = (view.ray(col, row), camera.eye);
    let dot = |a: [f64; 3], b: [f64; 3]| a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
    let (a, b, c) = (dot(d, d), 2.0 * dot(d, e), dot(e, e) - radius * radius);
    let disc = b * b - 4.0 * a * c;
    (disc >= 0.0).then(|| (-b - disc.sqrt()) / (2.0 * a))
}

#[test]
fn a_sphere_has_its_analytic_silhouette_and_depth() {
    let m = model(BALL);
    let (w, h) = (120, 90);
    for camera in [Camera::default(), Camera::orbit(200.0, -35.0, 30.0)] {
        let mut settings = Settings::new(w, h, camera);
        settings.params = vec![6.0];
        let frame = draw(&m, &settings);
        let (mut differ, mut hits) = (0, 0);
        for row in 0..h {
            for col in 0..w {
                let expected = sphere_depth(&camera, w, h, col, row, 6.0);
                let got = frame.depth[row * w + col];
                match expected {
                    Some(z) if got.is_finite() => {
                        hits += 1;
                        // The step is 34.6 / 512; bisection narrows a hit far below it,
                        // except where the ray grazes the sphere.
                        assert!((got as f64 - z).abs() < 0.05, "({col}, {row}): depth {got}, expected {z}");
                    }
                    None if !got.is_finite() => {}
                    _ => differ += 1,
                }
            }
        }
        // The disc covers about pi r^2 / (pixel size)^2 pixels; only grazing rays may differ.
        assert!(hits > 1000, "{hits} hits");
        assert!(differ <= 6, "{differ} pixels differ from the analytic silhouette");
        // The centre of the default view faces the camera: lit, green.
        let [r, g, b] = frame.pixel(w / 2, h / 2);
        assert!(g > 100 && g > r && g > b, "{:?}", [r, g, b]);
        // Background in the corner.
        assert_eq!(frame.pixel(0, 0), render::DEFAULT_BACKGROUND);
    }
}

#[test]
fn pruning_draws_what_the_dense_march_draws() {
    let sources = [
        BALL.replace("a[1] * a[1]", "30"),
        // R-function union, a torus and a half-space that faults for x[3] < -1.5.
        "m(x[3], a[1]) { array c[3], d[3]; c = [1, 0, 0]; d = [-4, 2, 0]; \
         t = hfTorusZ(x, c, 5, 1.5) | hfSphere(x, d, 3); m = t & (sqrt(x[3] + 1.5) - 0.5); }"
            .to_string(),
        // Thin features: a gyroid shell in a ball.
        "g(x[3], a[1]) { g = (0.6 - abs(sin(x[1]) * cos(x[2]) + sin(x[2]) * cos(x[3]) + sin(x[3]) * cos(x[1]))) & (64 - x[1]^2 - x[2]^2 - x[3]^2); }"
            .to_string(),
    ];
    let examples = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples");
    let files = ["gear.hf", "csg_colours.hf", "sake_pot.hf", "snowflake.hf"]
        .map(|f| std::fs::read_to_string(examples.join(f)).unwrap());
    for text in sources.iter().chain(&files) {
        let m = model(text);
        let params = hyperfun::params::defaults(&hyperfun::params::parse(text).0, m.a_dim);
        for camera in [Camera::default(), Camera::orbit(75.0, 60.0, 40.0)] {
            let mut settings = Settings::new(96, 80, camera);
            settings.params = params.clone();
            settings.always_prune = true;
            let stop = go();
            let pruned = render(&m, &settings, &stop).unwrap();
            let dense = render_dense(&m, &settings, &stop).unwrap();
            let differ = pruned.mask().iter().zip(dense.mask()).filter(|(a, b)| **a != *b).count();
            let shown = dense.mask().iter().filter(|&&v| v).count();
            assert!(shown > 200, "{shown} pixels show the model");
            assert!(differ <= 4, "{differ} pixels differ from the dense march");
            let rgb_differ = pruned.rgb.chunks(3).zip(dense.rgb.chunks(3)).filter(|(a, b)| a != b).count();
            assert!(rgb_differ <= 8, "{rgb_differ} pixels have other colours");
        }
    }
}

/// Red where x > 0, blue where x < 0.
const TWO_COLOURS: &str = "m(x[3], a[1], s[3]) { \
    if (x[1] > 0) then s[1] = 1; s[2] = 0; s[3] = 0; else s[1] = 0; s[2] = 0; s[3] = 1; endif; \
    m = 25 - x[1]*x[1] - x[2]*x[2] - x[3]*x[3]; }";

#[test]
fn colours_are_on_their_sides() {
    let m = model(TWO_COLOURS);
    for (azimuth, red) in [(0.0, true), (180.0, false), (90.0, true)] {
        let camera = Camera::orbit(azimuth, 10.0, default_distance());
        let frame = draw(&m, &Settings::new(64, 64, camera));
        if azimuth == 90.0 {
            // Seen from +y, x > 0 is on the left of the image.
            let ([r1, _, b1], [r2, _, b2]) = (frame.pixel(24, 32), frame.pixel(40, 32));
            assert!(r1 > b1 && b2 > r2, "left {:?}, right {:?}", frame.pixel(24, 32), frame.pixel(40, 32));
            continue;
        }
        let [r, g, b] = frame.pixel(32, 32);
        assert_eq!(g, 0);
        assert!(if red { r > 100 && b == 0 } else { b > 100 && r == 0 }, "azimuth {azimuth}: {:?}", [r, g, b]);
    }
}

#[test]
fn the_cut_face_shows_the_inside() {
    // A ball of radius 6, red within radius 3, green outside it.
    let m = model(
        "m(x[3], a[1], s[3]) { r = x[1]*x[1] + x[2]*x[2] + x[3]*x[3]; \
         if (r < 9) then s[1] = 1; s[2] = 0; else s[1] = 0; s[2] = 1; endif; s[3] = 0; m = 36 - r; }",
    );
    let camera = Camera::default();
    let (w, h) = (80, 80);
    let mut settings = Settings::new(w, h, camera);
    let uncut = draw(&m, &settings);
    let [r, g, _] = uncut.pixel(40, 40);
    assert!(g > 100 && r == 0, "outside {:?}", [r, g]);
    // Cut away the half towards the camera: the face is the plane through the origin.
    let towards: [f64; 3] = camera.eye.map(|c| c / default_distance());
    settings.cut = Some(Cut { point: [0.0; 3], normal: towards });
    let cut = draw(&m, &settings);
    let [r, g, _] = cut.pixel(40, 40);
    assert!(r > 100 && g == 0, "the middle of the cut face is red: {:?}", [r, g]);
    let depth = cut.depth[40 * w + 40] as f64;
    assert!((depth - default_distance()).abs() < 0.5, "the cut face is at {depth}");
    // Cutting away the far half leaves the near side as it was.
    settings.cut = Some(Cut { point: [0.0; 3], normal: towards.map(|c| -c) });
    let far = draw(&m, &settings);
    assert_eq!(far.pixel(40, 40), uncut.pixel(40, 40));
    // A solid larger than its box is capped by the box's faces (the middle of the view
    // enters the box at y = -2, 2.8 from the origin).
    let mut capped = Settings::new(w, h, camera);
    capped.bounds = [[-2.0; 3], [2.0; 3]];
    let frame = draw(&m, &capped);
    let [r, g, _] = frame.pixel(40, 40);
    assert!(r > 100 && g == 0, "the box's cap shows the inside: {:?}", [r, g]);
}

#[test]
fn parameters_change_the_model() {
    let m = model(BALL);
    let count = |radius: f64| {
        let mut settings = Settings::new(64, 64, Camera::default());
        settings.params = vec![radius];
        draw(&m, &settings).mask().iter().filter(|&&v| v).count()
    };
    let (small, large) = (count(3.0), count(6.0));
    // The area grows as the radius squared, about 4 times.
    assert!(small > 50 && (large as f64 / small as f64 - 4.0).abs() < 0.6, "{small} and {large} pixels");
}

#[test]
fn files_decode_back() {
    let frame = draw(&model(TWO_COLOURS), &Settings::new(70, 50, Camera::default()));
    let png = encode(&frame, Format::Png).unwrap();
    let mut reader = png::Decoder::new(std::io::Cursor::new(&png)).read_info().unwrap();
    let mut pixels = vec![0; reader.output_buffer_size()];
    let info = reader.next_frame(&mut pixels).unwrap();
    assert_eq!((info.width, info.height, info.color_type), (70, 50, png::ColorType::Rgb));
    assert_eq!(&pixels[..info.buffer_size()], frame.rgb.as_slice());
    let jpeg = encode(&frame, Format::Jpeg).unwrap();
    let mut decoder = jpeg_decoder::Decoder::new(std::io::Cursor::new(&jpeg));
    let decoded = decoder.decode().unwrap();
    let info = decoder.info().unwrap();
    assert_eq!((info.width, info.height), (70, 50));
    let error: f64 =
        decoded.iter().zip(&frame.rgb).map(|(&a, &b)| (a as f64 - b as f64).abs()).sum::<f64>() / decoded.len() as f64;
    assert!(error < 6.0, "mean JPEG error {error}");
    assert_eq!(Format::from_extension("JPG"), Some(Format::Jpeg));
}

#[test]
fn faulting_models_draw_without_panicking() {
    // sqrt of a negative faults: only the x > 0 half of the ball is solid.
    let half = model("m(x[3], a[1]) { m = sqrt(x[1]) * 0 + 25 - x[1]*x[1] - x[2]*x[2] - x[3]*x[3]; }");
    let frame = draw(&half, &Settings::new(64, 64, Camera::orbit(90.0, 0.0, 40.0)));
    // Seen from +y, x > 0 is the left half.
    assert!(frame.depth[32 * 64 + 24].is_finite() && !frame.depth[32 * 64 + 40].is_finite());
    for text in [
        "m(x[3], a[1]) { m = 1 / 0 + x[1]; }",
        "m(x[3], a[1]) { m = sqrt(-1 - x[1]*x[1]); }",
        "m(x[3], a[1]) { m = log(x[1]) * exp(x[2] * 100); }",
        "m(x[3], a[1]) { m = x[1] / x[2]; }",
    ] {
        let frame = draw(&model(text), &Settings::new(40, 30, Camera::default()));
        assert_eq!(frame.rgb.len(), 40 * 30 * 3, "{text}");
    }
}

#[test]
fn a_render_stops_when_asked() {
    let m = model(BALL);
    let settings = Settings::new(256, 256, Camera::default());
    let raised = Cancel::new();
    raised.cancel();
    assert_eq!(render(&m, &settings, &raised).unwrap_err(), Error::Stopped);
    let past = Cancel::with_deadline(Instant::now());
    assert_eq!(render(&m, &settings, &past).unwrap_err(), Error::Stopped);
    let stop = go();
    for bad in [
        Settings { width: 0, ..settings.clone() },
        Settings { steps: 0, ..settings.clone() },
        Settings { bounds: [[1.0; 3], [-1.0; 3]], ..settings.clone() },
        Settings { cut: Some(Cut { point: [0.0; 3], normal: [0.0; 3] }), ..settings.clone() },
        Settings { camera: Camera { fov: f64::NAN, ..Camera::default() }, ..settings.clone() },
    ] {
        assert!(matches!(render(&m, &bad, &stop), Err(Error::Invalid(_))));
    }
}
