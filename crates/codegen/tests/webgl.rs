//! The generated GLSL run by headless Chromium's software WebGL 2 (SwiftShader). Skipped with
//! a message where Chromium (Debian's `chromium`) is not installed.
//!
//! - `model`, against the generated JavaScript (which `javascript.rs` holds to the native
//!   evaluator) at 4096 random points: on every example, in the examples' box with the
//!   documented parameters, and on a model calling each library function GLSL ports. GLSL
//!   computes in f32, so it must give the same inside/outside answer wherever |f| is above
//!   1e-3 of the largest |f| sampled, and f (and the colour where f >= 0) within 1e-3 of
//!   max(1, |f|) at 99% of the points (f32 rounding grows with what an expression cancels).
//! - The ray marcher: every example's 64 x 64 image, whole and cut open by a cross-section
//!   plane, agrees with an inside/outside mask cast natively (f32 batch evaluation at 1500
//!   samples along each pixel's ray) on at least 99% of the pixels, and misses at most 1% of
//!   the pixels where the mask has the solid (holes).

mod common;

use std::path::Path;
use std::process::Command;

use common::*;
use frep::eval::{BatchEval, BulkEvaluator};
use frep::model::Model;
use serde_json::Value;

const CHROMIUM: &str = "chromium";

/// What every page runs first: a WebGL 2 context, `program(fragmentSource)` for a program
/// with a full-screen triangle, and `render()` into a float target of side x side, read back.
const SETUP: &str = r#"
const canvas = document.createElement('canvas');
canvas.width = side; canvas.height = side;
const gl = canvas.getContext('webgl2');
if (!gl || !gl.getExtension('EXT_color_buffer_float')) throw new Error('no WebGL 2 with float targets');
const compile = (type, text) => {
  const s = gl.createShader(type); gl.shaderSource(s, text); gl.compileShader(s);
  if (!gl.getShaderParameter(s, gl.COMPILE_STATUS)) throw new Error(gl.getShaderInfoLog(s));
  return s;
};
const program = (fragment) => {
  const p = gl.createProgram();
  gl.attachShader(p, compile(gl.VERTEX_SHADER, '#version 300 es\nvoid main() { vec2 c = vec2(float(gl_VertexID & 1), float(gl_VertexID >> 1)); gl_Position = vec4(c * 4.0 - 1.0, 0.0, 1.0); }'));
  gl.attachShader(p, compile(gl.FRAGMENT_SHADER, fragment));
  gl.linkProgram(p);
  if (!gl.getProgramParameter(p, gl.LINK_STATUS)) throw new Error(gl.getProgramInfoLog(p));
  gl.useProgram(p);
  return p;
};
const texture = (data) => {
  const t = gl.createTexture(); gl.bindTexture(gl.TEXTURE_2D, t);
  gl.texImage2D(gl.TEXTURE_2D, 0, gl.RGBA32F, side, side, 0, gl.RGBA, gl.FLOAT, data);
  gl.texParameteri(gl.TEXTURE_2D, gl.TEXTURE_MIN_FILTER, gl.NEAREST);
  gl.texParameteri(gl.TEXTURE_2D, gl.TEXTURE_MAG_FILTER, gl.NEAREST);
  return t;
};
// The target first: creating a texture binds it to the active unit.
gl.activeTexture(gl.TEXTURE1);
const target = texture(null);
gl.bindFramebuffer(gl.FRAMEBUFFER, gl.createFramebuffer());
gl.framebufferTexture2D(gl.FRAMEBUFFER, gl.COLOR_ATTACHMENT0, gl.TEXTURE_2D, target, 0);
gl.activeTexture(gl.TEXTURE0);
const render = () => {
  gl.viewport(0, 0, side, side);
  gl.drawArrays(gl.TRIANGLES, 0, 3);
  const result = new Float32Array(side * side * 4);
  gl.readPixels(0, 0, side, side, gl.RGBA, gl.FLOAT, result);
  return result;
};
"#;

/// A page that runs `body` after `SETUP` and shows the JSON it leaves in `result`, or the
/// error, in `<pre id="out">`.
fn page(side: usize, prelude: &str, body: &str) -> String {
    format!(
        r#"<!doctype html><html><body><pre id="out">pending</pre>
<script>window.onerror = (message) => {{ document.getElementById('out').textContent = 'error: ' + message; }};</script>
<script type="module">
{prelude}
const side = {side};
let result;
try {{
{SETUP}
{body}
  document.getElementById('out').textContent = JSON.stringify(result, (k, v) => (typeof v === 'number' && !Number.isFinite(v) ? String(v) : v));
}} catch (e) {{
  document.getElementById('out').textContent = 'error: ' + e.message;
}}
</script></body></html>"#
    )
}

/// Loads `html` in headless Chromium and returns the JSON the page shows.
fn show(html: &Path, name: &str) -> Value {
    let profile = html.with_extension("profile");
    let output = Command::new(CHROMIUM)
        .args(["--headless", "--no-sandbox", "--disable-gpu", "--use-angle=swiftshader", "--enable-unsafe-swiftshader"])
        .args(["--disable-background-networking", "--disable-component-update", "--disable-sync", "--no-first-run"])
        .arg(format!("--user-data-dir={}", profile.display()))
        .args(["--virtual-time-budget=600000", "--dump-dom"])
        .arg(format!("file://{}", html.display()))
        .output()
        .unwrap();
    let dom = String::from_utf8_lossy(&output.stdout);
    let text = dom.split("<pre id=\"out\">").nth(1).and_then(|t| t.split("</pre>").next()).unwrap_or("");
    serde_json::from_str(&text.replace("&quot;", "\""))
        .unwrap_or_else(|_| panic!("{name}: {text} {}", String::from_utf8_lossy(&output.stderr)))
}

fn chromium_available() -> bool {
    let available = Command::new(CHROMIUM).arg("--version").output().is_ok_and(|o| o.status.success());
    if !available {
        eprintln!("skipping: `{CHROMIUM}` is not installed");
    }
    available
}

fn list(values: impl IntoIterator<Item = f64>) -> String {
    values.into_iter().map(|v| format!("{v:?}")).collect::<Vec<_>>().join(",")
}

/// The shader of `model` for the box -scale..scale³.
fn shader(model: &Model, specs: &[hyperfun::params::ParamSpec], scale: f64, estimate_bounds: bool) -> String {
    let scene = codegen::glsl::Scene { bbox: [-scale, -scale, -scale, scale, scale, scale], params: specs.to_vec() };
    let settings = if estimate_bounds { codegen::lipschitz::settings(specs, model.a_dim) } else { Vec::new() };
    let estimate = codegen::lipschitz::estimate(model, scene.bbox, &settings);
    codegen::glsl::shader(model, &Default::default(), &scene, &estimate).unwrap()
}

/// One point's answers: JavaScript's f, s[1..3] and fault, and GLSL's f and colour.
struct Row {
    f: f64,
    s: Vec<f64>,
    fault: bool,
    glsl: [f64; 4],
}

const SIDE: usize = 64;

/// `model` at 4096 random points of -scale..scale³, in JavaScript and in GLSL.
fn evaluate(dir: &Path, name: &str, model: &Model, params: &[f64], scale: f64) -> (Vec<[f32; 3]>, Vec<Row>) {
    // The tracer's `main` becomes one that writes (f, colour) of the point in its texel.
    let shader = shader(model, &[], scale, false);
    let cut = shader.find("// The ray's parameter interval").expect("the tracer's first comment");
    let fragment = format!(
        "{}uniform highp sampler2D u_points;\nvoid main() {{\n  vec3 colour;\n  float f = model(texelFetch(u_points, ivec2(gl_FragCoord.xy), 0).xyz, colour);\n  fragColor = vec4(f, colour);\n}}\n",
        &shader[..cut]
    );
    let module = codegen::js::generate(model, &Default::default()).unwrap();
    let mut rng = Lcg(7);
    let points: Vec<[f32; 3]> = (0..SIDE * SIDE).map(|_| [0; 3].map(|_| rng.uniform(-scale, scale) as f32)).collect();
    let body = format!(
        r#"
const testPoints = [{points}];
const testParams = [{params}];
const p = program({fragment:?});
const input = new Float32Array(side * side * 4);
testPoints.forEach((q, i) => input.set([q[0], q[1], q[2], 1], 4 * i));
texture(input);
gl.uniform1i(gl.getUniformLocation(p, 'u_points'), 0);
const slots = gl.getUniformLocation(p, 'u_a');
if (slots) gl.uniform1fv(slots, Float32Array.from(testParams.length ? testParams : [0]));
const glsl = render();
result = testPoints.map((q, i) => {{
  const r = evaluate(q, testParams);
  return [r.f, r.s.slice(0, 3), r.fault, Array.from(glsl.subarray(4 * i, 4 * i + 4))];
}});
"#,
        points = points.iter().map(|p| format!("[{}]", list(p.map(f64::from)))).collect::<Vec<_>>().join(","),
        params = list(params.iter().copied()),
    );
    let html = dir.join(format!("{name}.html"));
    std::fs::write(&html, page(SIDE, &module, &body)).unwrap();
    let rows = show(&html, name)
        .as_array()
        .unwrap()
        .iter()
        .map(|r| Row {
            f: dec(&r[0]),
            s: r[1].as_array().unwrap().iter().map(dec).collect(),
            fault: r[2].as_bool().unwrap(),
            glsl: [0, 1, 2, 3].map(|k| dec(&r[3][k])),
        })
        .collect();
    (points, rows)
}

#[test]
fn glsl_models_match_the_javascript_in_webgl() {
    if !chromium_available() {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    for case in cases().into_iter().filter(|c| c.is_example) {
        let (points, rows) = evaluate(dir.path(), &case.name, &case.model, &case.params, case.scale);
        let largest = rows.iter().map(|r| r.f.abs()).filter(|f| f.is_finite()).fold(0.0, f64::max);
        let (mut compared, mut close_enough, mut sign_flips) = (0, 0, Vec::new());
        for (row, p) in rows.iter().zip(&points).filter(|(r, _)| !r.fault) {
            compared += 1;
            let mut ok = close(row.glsl[0], row.f, 1e-3);
            if row.f >= 0.0 && case.model.s_dim >= 3 {
                ok &= (0..3).all(|k| close(row.glsl[k + 1], row.s[k], 1e-3));
            }
            close_enough += ok as usize;
            if row.f.abs() > 1e-3 * largest && (row.f >= 0.0) != (row.glsl[0] >= 0.0) {
                sign_flips.push((p, row.f, row.glsl[0]));
            }
        }
        eprintln!(
            "{}: {close_enough} of {compared} points close, {} inside/outside differences",
            case.name,
            sign_flips.len()
        );
        assert!(
            sign_flips.is_empty(),
            "{}: inside/outside differs at {:?}",
            case.name,
            &sign_flips[..sign_flips.len().min(5)]
        );
        assert!(
            close_enough as f64 >= 0.99 * compared as f64,
            "{}: only {close_enough} of {compared} close",
            case.name
        );
    }
}

#[test]
fn glsl_library_functions_match_the_javascript_in_webgl() {
    if !chromium_available() {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let mut poor = Vec::new();
    for name in codegen::js::runtime::functions() {
        let model = model_calling(hyperfun::library::lookup(name).unwrap());
        let (_, rows) = evaluate(dir.path(), name, &model, &[], 2.0);
        let compared: Vec<&Row> = rows.iter().filter(|r| !r.fault && r.f.is_finite()).collect();
        let close_enough = compared.iter().filter(|r| close(r.glsl[0], r.f, 1e-3)).count();
        eprintln!("{name}: {close_enough} of {} points close", compared.len());
        if (close_enough as f64) < 0.99 * compared.len() as f64 {
            poor.push(name);
        }
    }
    assert!(poor.is_empty(), "GLSL differs from JavaScript at more than 1% of the points: {poor:?}");
}

const IMAGE: usize = 64;
const MASK_SAMPLES: usize = 1500;

/// A perspective camera looking at the origin from `eye`: its inverse view-projection
/// matrix, column-major as GLSL reads it.
fn inverse_view_projection(eye: [f64; 3], fov_degrees: f64, near: f64, far: f64) -> [f64; 16] {
    let sub = |a: [f64; 3], b: [f64; 3]| [a[0] - b[0], a[1] - b[1], a[2] - b[2]];
    let cross =
        |a: [f64; 3], b: [f64; 3]| [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]];
    let unit = |a: [f64; 3]| {
        let l = (a[0] * a[0] + a[1] * a[1] + a[2] * a[2]).sqrt();
        [a[0] / l, a[1] / l, a[2] / l]
    };
    let forward = unit(sub([0.0; 3], eye));
    let right = unit(cross(forward, [0.0, 0.0, 1.0]));
    let up = cross(right, forward);
    // Clip (x, y, z, 1) maps to eye + (x·tan·right + y·tan·up + forward)·depth, with the
    // depth from z as a perspective projection gives it: w = 1/depth is linear in z.
    let t = (fov_degrees.to_radians() / 2.0).tan();
    let (a, b) = ((1.0 / near - 1.0 / far) / 2.0, (1.0 / near + 1.0 / far) / 2.0);
    // world·w = eye·w + right·t·x + up·t·y + forward, with w = b - a·z.
    let mut m = [0.0; 16];
    for k in 0..3 {
        m[k] = right[k] * t;
        m[4 + k] = up[k] * t;
        m[8 + k] = -eye[k] * a;
        m[12 + k] = forward[k] + eye[k] * b;
    }
    m[11] = -a;
    m[15] = b;
    m
}

/// The ray of pixel (i, j) under `m`: origin and unit direction, as the shader computes them.
fn ray(m: &[f64; 16], i: usize, j: usize) -> ([f64; 3], [f64; 3]) {
    let ndc = [(i as f64 + 0.5) / IMAGE as f64 * 2.0 - 1.0, (j as f64 + 0.5) / IMAGE as f64 * 2.0 - 1.0];
    let apply = |z: f64| {
        let v = [ndc[0], ndc[1], z, 1.0];
        let r: Vec<f64> = (0..4).map(|row| (0..4).map(|col| m[col * 4 + row] * v[col]).sum()).collect();
        [r[0] / r[3], r[1] / r[3], r[2] / r[3]]
    };
    let (near, far) = (apply(-1.0), apply(1.0));
    let d = [far[0] - near[0], far[1] - near[1], far[2] - near[2]];
    let l = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
    (near, [d[0] / l, d[1] / l, d[2] / l])
}

/// A cross-section: points with dot(normal, p) > offset are cut away.
type Plane = Option<([f64; 3], f64)>;

/// Whether each pixel's ray meets the solid inside the box (and on the kept side of the
/// plane), by sampling f along it.
fn mask(model: &Model, params: &[f64], m: &[f64; 16], scale: f64, plane: Plane) -> Vec<bool> {
    let mut columns = vec![Vec::new(); 3];
    let mut has_interval = Vec::new();
    for j in 0..IMAGE {
        for i in 0..IMAGE {
            let (o, d) = ray(m, i, j);
            let (mut t0, mut t1) = (0.0f64, f64::INFINITY);
            for k in 0..3 {
                let (a, b) = ((-scale - o[k]) / d[k], (scale - o[k]) / d[k]);
                t0 = t0.max(a.min(b));
                t1 = t1.min(a.max(b));
            }
            if let Some((n, offset)) = plane {
                let along = n[0] * d[0] + n[1] * d[1] + n[2] * d[2];
                let room = offset - (n[0] * o[0] + n[1] * o[1] + n[2] * o[2]);
                if along > 0.0 {
                    t1 = t1.min(room / along);
                } else {
                    t0 = t0.max(room / along);
                }
            }
            has_interval.push(t0 < t1);
            for s in 0..MASK_SAMPLES {
                let t = if t0 < t1 { t0 + (t1 - t0) * s as f64 / (MASK_SAMPLES - 1) as f64 } else { 0.0 };
                for k in 0..3 {
                    columns[k].push((o[k] + d[k] * t) as f32);
                }
            }
        }
    }
    let vars: Vec<&[f32]> = columns.iter().map(Vec::as_slice).collect();
    let mut f = vec![0.0f32; columns[0].len()];
    let params: Vec<f32> = params.iter().map(|&v| v as f32).collect();
    BatchEval::new(&model.shape_tape()).eval_parallel(&vars, &params, &mut [f.as_mut_slice()]);
    f.chunks(MASK_SAMPLES)
        .zip(has_interval)
        .map(|(samples, inside)| inside && samples.iter().any(|&v| v >= 0.0))
        .collect()
}

#[test]
fn ray_marched_images_match_a_native_mask() {
    if !chromium_available() {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let m = inverse_view_projection([30.0, -40.0, 25.0], 32.0, 1.0, 200.0);
    // Cutting away the half towards the camera shows the solid's inside.
    let towards_camera = [30.0, -40.0, 25.0];
    let length = towards_camera.iter().map(|v: &f64| v * v).sum::<f64>().sqrt();
    let cut = Some((towards_camera.map(|v| v / length), 0.5));
    for (case, plane) in cases().into_iter().filter(|c| c.is_example).flat_map(|c| [(c.clone(), None), (c, cut)]) {
        let fragment = shader(&case.model, &case.specs, case.scale, true);
        let (normal, offset, enabled) = plane.map_or(([0.0; 3], 0.0, 0), |(n, o)| (n, o, 1));
        let body = format!(
            r#"
const p = program({fragment:?});
gl.uniformMatrix4fv(gl.getUniformLocation(p, 'u_inverseViewProjection'), false, Float32Array.from([{m}]));
gl.uniform2f(gl.getUniformLocation(p, 'u_resolution'), side, side);
gl.uniform1fv(gl.getUniformLocation(p, 'u_a'), Float32Array.from([{params}]));
gl.uniform3f(gl.getUniformLocation(p, 'u_planeNormal'), {normal});
gl.uniform1f(gl.getUniformLocation(p, 'u_planeOffset'), {offset:?});
gl.uniform1i(gl.getUniformLocation(p, 'u_planeEnabled'), {enabled});
gl.uniform3f(gl.getUniformLocation(p, 'u_light'), 0.3, -0.5, 0.8);
gl.uniform3f(gl.getUniformLocation(p, 'u_rimLight'), -0.6, 0.6, 0.3);
gl.uniform1f(gl.getUniformLocation(p, 'u_lipschitz'), 0);
const image = render();
result = Array.from({{ length: side * side }}, (_, i) => (image[4 * i + 3] > 0.5 ? 1 : 0));
"#,
            m = list(m),
            params = list(if case.params.is_empty() { vec![0.0] } else { case.params.clone() }),
            normal = list(normal),
        );
        let label = format!("{}{}", case.name, if plane.is_some() { " cut" } else { "" });
        let html = dir.path().join(format!("{label}.render.html"));
        std::fs::write(&html, page(IMAGE, "", &body)).unwrap();
        let image: Vec<bool> = show(&html, &label).as_array().unwrap().iter().map(|v| v.as_i64() == Some(1)).collect();
        let want = mask(&case.model, &case.params, &m, case.scale, plane);
        let agree = image.iter().zip(&want).filter(|(a, b)| a == b).count();
        let holes = image.iter().zip(&want).filter(|(a, b)| !**a && **b).count();
        let solid = want.iter().filter(|&&b| b).count();
        eprintln!("{label}: {agree} of {} pixels agree, {holes} holes, {solid} solid pixels", want.len());
        assert!(agree as f64 >= 0.99 * want.len() as f64, "{label}: only {agree} of {} pixels agree", want.len());
        assert!(holes as f64 <= 0.01 * solid as f64, "{label}: {holes} holes in {solid} solid pixels");
    }
}
