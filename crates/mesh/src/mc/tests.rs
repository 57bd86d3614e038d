//! The mesher's tests: accuracy on smooth and sharp solids, closedness on hard samples, options,
//! cancellation, progress, and that pruning and threads leave the mesh as the dense one.

use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};

use super::triangulate::triangulate;
use super::*;
use crate::field::FnField;
use crate::grid::cube::{tables, EDGE_CORNERS, FACE_CORNERS};
use crate::grid::vertices::REFINE_STEPS;
use crate::testing::{
    assert_near, assert_solid, block, len, mesh_lattice, mesh_of, sample_value, sphere, Counted, Lattice,
};
use crate::topology::{area, components, euler_characteristic};
use proptest::prelude::*;
use std::f64::consts::PI;

#[test]
fn sphere_is_accurate() {
    let m = mesh_of(&FnField::new(sphere), [-6.0; 3], [6.0; 3], 128);
    let v = assert_solid(&m);
    assert_near(v, 4.0 / 3.0 * PI * 125.0, 0.01, "volume");
    assert_near(area(&m), 4.0 * PI * 25.0, 0.01, "area");
    assert_eq!(euler_characteristic(&m), 2);
    let cell = 12.0 / 128.0;
    for (p, n) in m.positions.iter().zip(&m.normals) {
        assert!(sphere(*p).abs() < 1e-3 * cell, "vertex {p:?} is {} off", sphere(*p));
        let r = len(*p);
        let radial = (p[0] * n[0] + p[1] * n[1] + p[2] * n[2]) / r;
        assert!(radial > 0.999, "normal {n:?} at {p:?}");
    }
}

/// Vertices lie on the surface of fields that are far from linear along cell edges: their
/// distance from it, |f| / |grad f|, is under 1/500 of a cell, even on the blobs' edges where
/// f barely enters the inside and humps before crossing. (The boxes keep grid points off the
/// surface, where vertices would sit a margin away.)
#[test]
fn vertices_lie_on_curved_fields() {
    let quadric = |p: [f32; 3]| 25.0 - p[0] * p[0] - 2.0 * p[1] * p[1] - 0.5 * p[2] * p[2];
    let blobs = |p: [f32; 3]| {
        let g = |c: [f32; 3], s: f32| {
            (-((p[0] - c[0]).powi(2) + (p[1] - c[1]).powi(2) + (p[2] - c[2]).powi(2)) / (s * s)).exp()
        };
        g([-1.0, 0.0, 0.0], 1.0) + g([1.2, 0.3, 0.0], 0.8) + g([0.0, 1.0, 1.0], 0.6) - 0.4
    };
    type Scalar<'a> = &'a (dyn Fn([f32; 3]) -> f32 + Sync);
    let fields: [(Scalar, f64); 2] = [(&quadric, 8.1), (&blobs, 3.1)];
    for (f, r) in fields {
        let field = FnField::new(f);
        let res = 64;
        let m = mesh_of(&field, [-r; 3], [r; 3], res);
        assert_solid(&m);
        let cell = 2.0 * r / res as f64;
        for p in &m.positions {
            let at = |d: [f64; 3]| f(std::array::from_fn(|k| (p[k] as f64 + d[k]) as f32)) as f64;
            let h = 1e-3;
            let grad: f64 = (0..3)
                .map(|k| {
                    let e: [f64; 3] = std::array::from_fn(|j| if j == k { h } else { 0.0 });
                    ((at(e) - at(e.map(|c| -c))) / (2.0 * h)).powi(2)
                })
                .sum::<f64>()
                .sqrt();
            let distance = at([0.0; 3]).abs() / grad;
            assert!(distance < 2e-3 * cell, "vertex {p:?} is {:.2e} cells off", distance / cell);
        }
    }
}

#[test]
fn block_is_accurate() {
    let m = mesh_of(&FnField::new(block), [-4.5, -3.5, -2.5], [4.5, 3.5, 2.5], 128);
    let v = assert_solid(&m);
    assert_near(v, 192.0, 0.01, "volume");
    assert_near(area(&m), 208.0, 0.01, "area");
    assert_eq!(euler_characteristic(&m), 2);
}

#[test]
fn torus_is_accurate() {
    let torus = |p: [f32; 3]| 2.0 - (((p[0] * p[0] + p[1] * p[1]).sqrt() - 5.0).powi(2) + p[2] * p[2]).sqrt();
    let m = mesh_of(&FnField::new(torus), [-7.5, -7.5, -2.5], [7.5, 7.5, 2.5], 128);
    let v = assert_solid(&m);
    assert_near(v, 2.0 * PI * PI * 5.0 * 4.0, 0.01, "volume");
    assert_near(area(&m), 4.0 * PI * PI * 10.0, 0.01, "area");
    assert_eq!(euler_characteristic(&m), 0);
    assert_eq!(components(&m), 1);
}

#[test]
fn touching_spheres() {
    let two = |p: [f32; 3]| sphere([p[0] - 5.0, p[1], p[2]]).max(sphere([p[0] + 5.0, p[1], p[2]]));
    let m = mesh_of(&FnField::new(two), [-10.5, -5.5, -5.5], [10.5, 5.5, 5.5], 128);
    let v = assert_solid(&m);
    assert_near(v, 2.0 * 4.0 / 3.0 * PI * 125.0, 0.01, "volume");
    assert_near(area(&m), 2.0 * 4.0 * PI * 25.0, 0.01, "area");
}

#[test]
fn thin_plates() {
    let (lo, hi) = ([-4.5, -4.5, -0.5], [4.5, 4.5, 0.5]);
    // The square [-4, 4]^2 grown by r = 0.125 (under two cells): Steiner's formulas.
    let r = 0.125f32;
    let rounded = move |p: [f32; 3]| {
        let (dx, dy) = ((p[0].abs() - 4.0).max(0.0), (p[1].abs() - 4.0).max(0.0));
        r - (dx * dx + dy * dy + p[2] * p[2]).sqrt()
    };
    let m = mesh_of(&FnField::new(rounded), lo, hi, 128);
    let r = r as f64;
    assert_near(assert_solid(&m), 128.0 * r + 16.0 * PI * r * r + 4.0 / 3.0 * PI * r.powi(3), 0.01, "volume");
    assert_near(area(&m), 128.0 + 32.0 * PI * r + 4.0 * PI * r * r, 0.01, "area");
    // Sharp-edged, and thinner than a cell: one layer of samples inside, still closed.
    let sharp = |p: [f32; 3]| (4.0 - p[0].abs()).min(4.0 - p[1].abs()).min(0.015 - p[2].abs());
    let m = mesh_of(&FnField::new(sharp), lo, hi, 128);
    assert_solid(&m);
    assert_eq!(components(&m), 1);
    assert_eq!(euler_characteristic(&m), 2);
}

#[test]
fn block_with_a_hole() {
    let holed = |p: [f32; 3]| {
        let b = (4.0 - p[0].abs()).min(4.0 - p[1].abs()).min(2.0 - p[2].abs());
        b.min((p[0] * p[0] + p[1] * p[1]).sqrt() - 2.0)
    };
    let m = mesh_of(&FnField::new(holed), [-4.5, -4.5, -2.5], [4.5, 4.5, 2.5], 128);
    let v = assert_solid(&m);
    assert_near(v, 256.0 - 16.0 * PI, 0.01, "volume");
    assert_near(area(&m), 2.0 * (64.0 - 4.0 * PI) + 128.0 + 16.0 * PI, 0.01, "area");
    assert_eq!(euler_characteristic(&m), 0);
}

/// Period shorter than a few cells: ambiguous faces everywhere.
#[test]
fn checkerboard_fields_stay_manifold() {
    let f = |p: [f32; 3]| p[0].sin() * p[1].sin() * p[2].sin();
    for res in [5, 8, 13, 29, 64] {
        let m = mesh_of(&FnField::new(f), [0.3; 3], [20.3; 3], res);
        assert_solid(&m);
    }
    let g = |p: [f32; 3]| (3.0 * p[0]).sin() + (3.1 * p[1]).sin() * (2.9 * p[2]).cos() - 0.2;
    assert_solid(&mesh_of(&FnField::new(g), [-3.0; 3], [3.0, 2.0, 3.0], 17));
}

#[test]
fn colours_come_from_inside() {
    const RED: [f32; 3] = [1.0, 0.0, 0.0];
    let f = FnField::new(sphere).with_color(|p| if sphere(p) >= 0.0 { RED } else { [0.0, 7.0, -3.0] });
    for (lo, hi) in [([-6.0; 3], [6.0; 3]), ([-4.0; 3], [4.0; 3])] {
        let m = mesh_of(&f, lo, hi, 40);
        assert_solid(&m);
        assert_eq!(m.colors.len(), m.positions.len());
        assert!(m.colors.iter().all(|&c| c == RED));
    }
}

/// A sphere cut by the box is closed by caps on the box faces, just outside them.
#[test]
fn box_cuts_are_capped() {
    let m = mesh_of(&FnField::new(sphere), [-4.0; 3], [4.0; 3], 64);
    let v = assert_solid(&m);
    assert!(v < 512.0 && v > 400.0, "volume {v}");
    let cell = 8.0 / 64.0;
    assert!(m.positions.iter().any(|p| p[0] > 4.0 && p[0] - 4.0 < 1e-3 * cell));
    let full = mesh_of(&FnField::new(|_| 1.0), [0.0; 3], [1.0, 2.0, 3.0], 12);
    assert_near(assert_solid(&full), 6.0, 0.01, "full box");
    assert_eq!(euler_characteristic(&full), 2);
}

#[test]
fn empty_and_nan_fields() {
    for f in [|_: [f32; 3]| -1.0, |_: [f32; 3]| f32::NAN] {
        let m = mesh_of(&FnField::new(f), [-1.0; 3], [1.0; 3], 16);
        assert!(m.positions.is_empty() && m.triangles.is_empty());
    }
    // NaN over half of a sphere: the other half is closed where NaN begins.
    let half = |p: [f32; 3]| if p[0] > 0.3 { f32::NAN } else { sphere(p) };
    assert_solid(&mesh_of(&FnField::new(half), [-6.0; 3], [6.0; 3], 32));
    let inf = |p: [f32; 3]| if p[0] > 0.0 { f32::INFINITY } else { sphere(p) };
    assert_solid(&mesh_of(&FnField::new(inf), [-6.0; 3], [6.0; 3], 32));
}

#[test]
fn bad_options_are_errors() {
    let f = FnField::new(sphere);
    let run = |o: McOptions| marching_cubes(&f, &o, &Cancel::never()).map(|_| ());
    let ok = McOptions::new([-6.0; 3], [6.0; 3], 8);
    assert!(matches!(run(McOptions { resolution: 0, ..ok.clone() }), Err(Error::Resolution(0))));
    assert!(matches!(run(McOptions { resolution: 1025, ..ok.clone() }), Err(Error::Resolution(1025))));
    assert!(matches!(run(McOptions { lo: [6.0; 3], hi: [-6.0; 3], ..ok.clone() }), Err(Error::BadBox)));
    assert!(matches!(run(McOptions { hi: [6.0, -6.0, 6.0], ..ok.clone() }), Err(Error::BadBox)));
    assert!(matches!(run(McOptions { lo: [f64::NAN; 3], ..ok.clone() }), Err(Error::BadBox)));
    assert!(matches!(run(McOptions { hi: [f64::INFINITY; 3], ..ok.clone() }), Err(Error::BadBox)));
    assert!(matches!(run(McOptions { hi: [1e300; 3], ..ok.clone() }), Err(Error::BadBox)));
    assert!(matches!(run(McOptions { iso: f32::NAN, ..ok.clone() }), Err(Error::BadBox)));
    let far = McOptions::new([1e6; 3], [1e6 + 1.0; 3], 1024);
    assert!(matches!(run(far), Err(Error::Precision { .. })));
    let budget = McOptions { resolution: 64, max_triangles: 1000, ..ok.clone() };
    assert!(matches!(run(budget), Err(Error::TooManyTriangles { limit: 1000 })));
    assert!(run(McOptions { resolution: 1, ..ok.clone() }).is_ok());
    let raised = Cancel::new();
    raised.cancel();
    assert!(matches!(marching_cubes(&f, &ok, &raised), Err(Error::Cancelled)));
}

/// The progress counter only grows, and reaches its total, a slab of cells at a time plus
/// one for the assembly, by either method.
#[test]
fn progress_is_monotone_and_reaches_its_total() {
    for method in [Method::Mc, Method::Dc] {
        let progress = Arc::new(Progress::default());
        let opts = McOptions { method, progress: Some(progress.clone()), ..McOptions::new([-6.0; 3], [6.0; 3], 48) };
        let finished = AtomicBool::new(false);
        let readings = std::thread::scope(|s| {
            let watcher = s.spawn(|| {
                let mut seen = Vec::new();
                while !finished.load(Ordering::Acquire) {
                    seen.push((progress.done(), progress.total()));
                    std::thread::yield_now();
                }
                seen
            });
            polygonise(&FnField::new(sphere), &opts, &Cancel::never()).unwrap();
            finished.store(true, Ordering::Release);
            watcher.join().unwrap()
        });
        // 48 cells, the padding's two, and the assembly.
        assert_eq!((progress.done(), progress.total()), (51, 51));
        assert!(readings.windows(2).all(|w| w[0].0 <= w[1].0), "{method:?}: not monotone");
        assert!(readings.iter().all(|&(done, total)| total == 0 || (total == 51 && done <= total)));
    }
}

/// Raises `cancel` once it has evaluated `after` points.
struct CancelAfter<'a> {
    cancel: &'a Cancel,
    after: usize,
    done: AtomicUsize,
}

impl Field for CancelAfter<'_> {
    fn eval_batch(&self, xs: &[f32], ys: &[f32], zs: &[f32], out: &mut [f32]) {
        if self.done.fetch_add(xs.len(), Ordering::Relaxed) + xs.len() >= self.after {
            self.cancel.cancel();
        }
        FnField::new(sphere).eval_batch(xs, ys, zs, out);
    }
}

/// However late the flag goes up, while meshing runs, the answer is Cancelled.
#[test]
fn late_cancellation_is_reported() {
    let opts = McOptions::new([-6.0; 3], [6.0; 3], 24);
    let count = |after| {
        let cancel = Cancel::new();
        let field = CancelAfter { cancel: &cancel, after, done: AtomicUsize::new(0) };
        (marching_cubes(&field, &opts, &cancel), field.done.into_inner())
    };
    let (full, total) = count(usize::MAX);
    assert!(full.is_ok());
    for after in [1, total / 2, total] {
        assert!(matches!(count(after).0, Err(Error::Cancelled)), "cancelled after {after} of {total}");
    }
}

#[test]
fn pruning_gives_the_dense_mesh() {
    for (lo, hi, res) in [([-6.0; 3], [6.0; 3], 100), ([-4.0, -5.5, -3.0], [4.5, 5.5, 6.0], 77)] {
        let run = |prune| {
            let field = Counted { prune, evals: AtomicUsize::new(0) };
            let m = mesh_of(&field, lo, hi, res);
            (m, field.evals.into_inner())
        };
        let ((dense, all), (pruned, some)) = (run(false), run(true));
        assert_solid(&dense);
        assert!(dense == pruned, "meshes differ");
        // Each vertex costs the same evaluations either way: the refinement and the
        // gradient's six; the rest are grid samples.
        let refined = dense.positions.iter().filter(|&&p| sphere(p).abs() < 1e-3).count();
        let per_vertex = (REFINE_STEPS + 6) * refined;
        let (some, all) = (some - per_vertex, all - per_vertex);
        assert!(some < all / 2, "{some} samples of {all}");
    }
}

#[test]
fn threads_do_not_change_the_mesh() {
    let f = FnField::new(|p: [f32; 3]| p[0].sin() * p[1].sin() * p[2].sin() + 0.1);
    let run = |threads| {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
        pool.install(|| mesh_of(&f, [0.3; 3], [12.3, 9.0, 10.0], 40))
    };
    let one = run(1);
    assert_solid(&one);
    assert!(one == run(2) && one == run(3));
}

/// Every loop that cannot be triangulated gets a centre vertex, and stays manifold.
#[test]
fn centre_vertices_close_untriangulable_loops() {
    let t = tables();
    let mut seed = 12345u64;
    let mut rand = || {
        seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        ((seed >> 33) as f32 / (1u64 << 31) as f32) * 0.99 + 0.01
    };
    let mut found = 0;
    for case in 0..=255u8 {
        for joined in (0..64u8).filter(|j| j & !t.ambiguous[case as usize] == 0) {
            let stuck = t.loops(case, joined).iter().any(|l| !triangulate(l, &[[0.0; 3]; 12][..l.len()], |_| ()));
            if !stuck {
                continue;
            }
            // Corner magnitudes that make the decider choose `joined`.
            let values = (0..10000).find_map(|_| {
                let v: Vec<f32> = (0..8).map(|c| if case >> c & 1 == 1 { rand() } else { -rand() }).collect();
                let decided = (0..6).filter(|&f| t.ambiguous[case as usize] >> f & 1 == 1).fold(0u8, |m, f| {
                    let k = FACE_CORNERS[f].map(|c| v[c as usize] as f64);
                    let (a, b, c, d) = if case >> FACE_CORNERS[f][0] & 1 == 1 {
                        (k[0], k[1], k[2], k[3])
                    } else {
                        (k[1], k[2], k[3], k[0])
                    };
                    m | ((a * c >= b * d) as u8) << f
                });
                (decided == joined).then_some(v)
            });
            let Some(v) = values else { continue };
            found += 1;
            let m = mesh_lattice(&Lattice { n: 2, v });
            assert_solid(&m);
            // A vertex per crossing edge of the cell, three per inside corner on the
            // padding around it, and the centre.
            let crossing = EDGE_CORNERS.iter().filter(|[a, b]| (case >> a & 1) != (case >> b & 1)).count();
            let padding = 3 * case.count_ones() as usize;
            assert_eq!(m.positions.len(), crossing + padding + 1, "case {case} joined {joined}");
        }
    }
    assert!(found > 0);
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    /// Arbitrary samples, exact iso-values, NaN and infinities included.
    #[test]
    fn random_lattices_are_manifold(v in proptest::collection::vec(sample_value(), 125)) {
        let m = mesh_lattice(&Lattice { n: 5, v });
        assert_solid(&m);
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(6))]

    #[test]
    fn random_blobs_are_manifold(
        blobs in proptest::collection::vec((-2.0f32..2.0, -2.0f32..2.0, -2.0f32..2.0, 0.3f32..1.2), 1..6),
    ) {
        let f = move |p: [f32; 3]| {
            blobs.iter().map(|&(x, y, z, s)| {
                let d2 = (p[0] - x).powi(2) + (p[1] - y).powi(2) + (p[2] - z).powi(2);
                (-d2 / (s * s)).exp()
            }).sum::<f32>() - 0.5
        };
        let m = mesh_of(&FnField::new(f), [-3.5; 3], [3.5; 3], 48);
        assert_solid(&m);
        prop_assert!(!m.triangles.is_empty());
    }
}
