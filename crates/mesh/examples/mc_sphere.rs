//! Times marching cubes on a sphere of radius 5 in the box -6..6 with a closure field:
//! `cargo run --release -p mesh --example mc_sphere -- [resolution] [prune]`. With `prune`, the
//! field bounds itself exactly over boxes, as an interval evaluator would. Threads come from
//! RAYON_NUM_THREADS.

use std::sync::atomic::AtomicBool;
use std::time::Instant;

use mesh::mc::{marching_cubes, Field, FnField, McOptions, Region};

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
    let prune = args.iter().any(|a| a == "prune");
    let opts = McOptions::new([-6.0; 3], [6.0; 3], res);
    let cancel = AtomicBool::new(false);
    let field: Box<dyn Field> = if prune { Box::new(Bounded) } else { Box::new(FnField::new(sphere)) };
    let mut best = f64::INFINITY;
    let mut triangles = 0;
    for _ in 0..7 {
        let start = Instant::now();
        let m = marching_cubes(field.as_ref(), &opts, &cancel).expect("meshing");
        best = best.min(start.elapsed().as_secs_f64());
        triangles = m.triangle_count();
    }
    println!(
        "resolution {res}, {} threads, prune {prune}: {triangles} triangles, best of 7 {:.1} ms",
        rayon::current_num_threads(),
        best * 1e3
    );
}
