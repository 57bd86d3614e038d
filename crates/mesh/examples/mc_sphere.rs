//! Times marching cubes on a sphere of radius 5 in the box -6..6:
//! `cargo run --release -p mesh --example mc_sphere -- [resolution] [closure|bounded|model]`.
//! `closure` is a closure field; `bounded` adds exact bounds over boxes, as an interval
//! evaluator would give; `model` is `hfSphere` compiled from HyperFun and run by frep's batch
//! and gradient evaluators. Threads come from RAYON_NUM_THREADS.

use std::sync::atomic::AtomicBool;
use std::time::Instant;

use mesh::field::{Field, FnField, ModelField, Region};
use mesh::mc::{marching_cubes, McOptions};

fn sphere(p: [f32; 3]) -> f32 {
    5.0 - (p[0] * p[0] + p[1] * p[1] + p[2] * p[2]).sqrt()
}

struct Bounded;

impl Field for Bounded {
    fn eval_batch(&self, xs: &[f32], ys: &[f32], zs: &[f32], out: &mut [f32]) {
        FnField::new(sphere).eval_batch(xs, ys, zs, out);
    }

    fn classify(&self, lo: [f32; 3], hi: [f32; 3], iso: f32) -> Region {
        let near: [f32; 3] = std::array::from_fn(|k| 0f32.clamp(lo[k], hi[k]));
        let far: [f32; 3] = std::array::from_fn(|k| lo[k].abs().max(hi[k].abs()));
        if sphere(far) >= iso {
            Region::Inside
        } else if sphere(near) < iso {
            Region::Outside
        } else {
            Region::Mixed
        }
    }
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let res = args.get(1).and_then(|a| a.parse().ok()).unwrap_or(256);
    let kind = args.get(2).map_or("closure", |s| s.as_str());
    let field: Box<dyn Field> = match kind {
        "bounded" => Box::new(Bounded),
        "model" => {
            let text = "ball(x[3], a[1]) { array c[3]; c = [0, 0, 0]; ball = hfSphere(x, c, 5); }";
            let program = hyperfun::compile(&hyperfun::SourceFile::new("ball.hf", text)).program.expect("compiles");
            let model = lower::compile::compile_model(&program, 0).expect("compiles to IR");
            Box::new(ModelField::new(&model, &[]))
        }
        _ => Box::new(FnField::new(sphere)),
    };
    let opts = McOptions::new([-6.0; 3], [6.0; 3], res);
    let cancel = AtomicBool::new(false);
    let mut best = f64::INFINITY;
    let mut triangles = 0;
    let runs = if res > 512 { 1 } else { 7 };
    for _ in 0..runs {
        let start = Instant::now();
        let m = marching_cubes(field.as_ref(), &opts, &cancel).expect("meshing");
        best = best.min(start.elapsed().as_secs_f64());
        triangles = m.triangle_count();
    }
    println!(
        "resolution {res}, {kind}, {} threads: {triangles} triangles, best of {runs} {:.1} ms",
        rayon::current_num_threads(),
        best * 1e3
    );
}
