//! Fields and checks the meshers' unit tests share.

use std::sync::atomic::{AtomicUsize, Ordering};

use frep::Cancel;
use proptest::prelude::*;

use crate::field::{Field, FnField, Region};
use crate::mc::{polygonise, McOptions, Method};
use crate::topology::{check_finite, is_closed_manifold, volume};
use crate::Mesh;

pub(crate) fn mesh_of<F: Field + ?Sized>(field: &F, lo: [f64; 3], hi: [f64; 3], res: usize) -> Mesh {
    mesh_with(field, lo, hi, res, Method::Mc)
}

pub(crate) fn mesh_with<F: Field + ?Sized>(field: &F, lo: [f64; 3], hi: [f64; 3], res: usize, method: Method) -> Mesh {
    polygonise(field, &McOptions { method, ..McOptions::new(lo, hi, res) }, &Cancel::never()).unwrap()
}

/// A closed, outward, finite mesh; returns its volume.
pub(crate) fn assert_solid(m: &Mesh) -> f64 {
    is_closed_manifold(m).unwrap();
    check_finite(m).unwrap();
    assert_eq!(m.normals.len(), m.positions.len());
    let v = volume(m);
    assert!(m.triangles.is_empty() || v > 0.0, "volume {v}");
    v
}

pub(crate) fn assert_near(got: f64, want: f64, rel: f64, what: &str) {
    assert!((got - want).abs() <= rel * want.abs(), "{what}: got {got}, want {want}");
}

pub(crate) fn len(p: [f32; 3]) -> f32 {
    (p[0] * p[0] + p[1] * p[1] + p[2] * p[2]).sqrt()
}

pub(crate) fn sphere(p: [f32; 3]) -> f32 {
    5.0 - len(p)
}

pub(crate) fn block(p: [f32; 3]) -> f32 {
    (4.0 - p[0].abs()).min(3.0 - p[1].abs()).min(2.0 - p[2].abs())
}

/// The sphere, with exact bounds over boxes if `prune`, counting evaluations.
pub(crate) struct Counted {
    pub(crate) prune: bool,
    pub(crate) evals: AtomicUsize,
}

impl Field for Counted {
    fn eval_batch(&self, xs: &[f32], ys: &[f32], zs: &[f32], out: &mut [f32]) {
        self.evals.fetch_add(xs.len(), Ordering::Relaxed);
        FnField::new(sphere).eval_batch(xs, ys, zs, out);
    }

    fn classify(&self, lo: [f32; 3], hi: [f32; 3], iso: f32) -> Region {
        let near: [f32; 3] = std::array::from_fn(|k| 0f32.clamp(lo[k], hi[k]));
        let far: [f32; 3] = std::array::from_fn(|k| lo[k].abs().max(hi[k].abs()));
        if !self.prune {
            Region::Mixed
        } else if 5.0 - len(far) >= iso {
            Region::Inside
        } else if 5.0 - len(near) < iso {
            Region::Outside
        } else {
            Region::Mixed
        }
    }
}

/// A field on the integer lattice: the samples at lattice points, trilinear between.
pub(crate) struct Lattice {
    pub(crate) n: usize,
    pub(crate) v: Vec<f32>,
}

impl Lattice {
    fn at(&self, i: [usize; 3]) -> f32 {
        self.v[(i[2] * self.n + i[1]) * self.n + i[0]]
    }

    fn value(&self, p: [f32; 3]) -> f32 {
        let m = (self.n - 1) as f32;
        let p = p.map(|c| c.clamp(0.0, m));
        if p.iter().all(|c| c.fract() == 0.0) {
            return self.at(p.map(|c| c as usize));
        }
        let i0 = p.map(|c| (c.floor() as usize).min(self.n - 2));
        let w: [f32; 3] = std::array::from_fn(|k| p[k] - i0[k] as f32);
        (0..8)
            .map(|c| {
                let i = std::array::from_fn(|k| i0[k] + (c >> k & 1));
                let wt: f32 = (0..3).map(|k| if c >> k & 1 == 1 { w[k] } else { 1.0 - w[k] }).product();
                wt * self.at(i)
            })
            .sum()
    }
}

impl Field for Lattice {
    fn eval_batch(&self, xs: &[f32], ys: &[f32], zs: &[f32], out: &mut [f32]) {
        for (i, o) in out.iter_mut().enumerate() {
            *o = self.value([xs[i], ys[i], zs[i]]);
        }
    }
}

pub(crate) fn mesh_lattice(l: &Lattice) -> Mesh {
    let m = (l.n - 1) as f64;
    mesh_of(l, [0.0; 3], [m; 3], l.n - 1)
}

pub(crate) fn sample_value() -> impl Strategy<Value = f32> {
    prop_oneof![
        4 => -1.0f32..1.0,
        1 => Just(0.0f32),
        1 => Just(f32::NAN),
        1 => Just(f32::INFINITY),
        1 => Just(f32::NEG_INFINITY),
        1 => Just(1e30f32),
    ]
}
