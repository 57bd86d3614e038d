//! The fields meshers sample: the [`Field`] trait (batch values, gradients, bounds over boxes,
//! colours), [`FnField`] over closures, and [`ModelField`] over a compiled FRep model's
//! [`Shape`].

use frep::eval::{BackEnd, Interpreter};
use frep::interval::Interval;
use frep::model::Model;
use frep::shape::{Bounds, Shape};
use frep::tape::Tape;

/// A scalar field to mesh: the solid is where `f >= iso`; NaN is outside.
///
/// The value at a point must not depend on the batch it is evaluated in: neighbouring slabs
/// and blocks evaluate their shared points separately.
pub trait Field: Sync {
    /// Writes `f` at each point `(xs[i], ys[i], zs[i])` to `out[i]`; all slices have the same
    /// length, any length.
    fn eval_batch(&self, xs: &[f32], ys: &[f32], zs: &[f32], out: &mut [f32]);

    /// Writes the gradient of `f` at each point to `out[i]`. The default takes central
    /// differences `step` apart (the mesher passes an eighth of a cell).
    fn gradient_batch(&self, xs: &[f32], ys: &[f32], zs: &[f32], step: f32, out: &mut [[f32; 3]]) {
        let n = xs.len();
        let q = [xs, ys, zs];
        // Six copies of the points, each moved by +-step along one axis.
        let p: [Vec<f32>; 3] = std::array::from_fn(|k| {
            let mut c = Vec::with_capacity(6 * n);
            for axis in 0..3 {
                for sign in [1f32, -1f32] {
                    if k == axis {
                        c.extend(q[k].iter().map(|&v| v + sign * step));
                    } else {
                        c.extend_from_slice(q[k]);
                    }
                }
            }
            c
        });
        let mut v = vec![0f32; 6 * n];
        self.eval_batch(&p[0], &p[1], &p[2], &mut v);
        for (i, g) in out.iter_mut().enumerate().take(n) {
            // Divided by the spacing the f32 coordinates really have.
            *g = std::array::from_fn(|a| {
                (v[2 * a * n + i] - v[(2 * a + 1) * n + i]) / (p[a][2 * a * n + i] - p[a][(2 * a + 1) * n + i])
            });
        }
    }

    /// Bounds the field over the closed box `lo..=hi`: [`Region::Inside`] only if `f >= iso`
    /// at every point of it, [`Region::Outside`] only if every point is outside (`f < iso` or
    /// NaN). The default cannot tell, so every sample is evaluated.
    fn classify(&self, lo: [f32; 3], hi: [f32; 3], iso: f32) -> Region {
        let _ = (lo, hi, iso);
        Region::Mixed
    }

    /// A field that gives exactly this one's values and gradients, bit for bit, at every
    /// point of the closed box `lo..=hi`, and is cheaper to evaluate there (a model's tape
    /// without the `min` and `max` operands the box never takes); `None` where the field
    /// cannot make a cheaper one. Its methods are called only for points and boxes inside
    /// `lo..=hi`, so specialising a field specialised to a box to the box's parts shortens
    /// it level by level, as the mesher does from tiles of blocks to blocks.
    fn specialise(&self, lo: [f32; 3], hi: [f32; 3]) -> Option<Box<dyn Field + Send + '_>> {
        let _ = (lo, hi);
        None
    }

    /// [`Field::classify`], and for a mixed box [`Field::specialise`] too (a field may do
    /// both with one evaluation).
    fn classify_and_specialise(
        &self,
        lo: [f32; 3],
        hi: [f32; 3],
        iso: f32,
    ) -> (Region, Option<Box<dyn Field + Send + '_>>) {
        match self.classify(lo, hi, iso) {
            Region::Mixed => (Region::Mixed, self.specialise(lo, hi)),
            region => (region, None),
        }
    }

    /// Whether the field has colours; [`Field::color_batch`] is called only if it does.
    fn has_color(&self) -> bool {
        false
    }

    /// Writes the RGB colour at each point to `out[i]` (the mesher clamps it to 0..1, NaN to 0).
    fn color_batch(&self, xs: &[f32], ys: &[f32], zs: &[f32], out: &mut [[f32; 3]]) {
        let _ = (xs, ys, zs, out);
    }
}

/// A boxed or borrowed field is the field it holds (so wrappers can hold specialised fields).
macro_rules! forward_field {
    ($($ty:ty),*) => {$(
        impl<T: Field + ?Sized> Field for $ty {
            fn eval_batch(&self, xs: &[f32], ys: &[f32], zs: &[f32], out: &mut [f32]) {
                (**self).eval_batch(xs, ys, zs, out)
            }

            fn gradient_batch(&self, xs: &[f32], ys: &[f32], zs: &[f32], step: f32, out: &mut [[f32; 3]]) {
                (**self).gradient_batch(xs, ys, zs, step, out)
            }

            fn classify(&self, lo: [f32; 3], hi: [f32; 3], iso: f32) -> Region {
                (**self).classify(lo, hi, iso)
            }

            fn specialise(&self, lo: [f32; 3], hi: [f32; 3]) -> Option<Box<dyn Field + Send + '_>> {
                (**self).specialise(lo, hi)
            }

            fn classify_and_specialise(&self, lo: [f32; 3], hi: [f32; 3], iso: f32) -> (Region, Option<Box<dyn Field + Send + '_>>) {
                (**self).classify_and_specialise(lo, hi, iso)
            }

            fn has_color(&self) -> bool {
                (**self).has_color()
            }

            fn color_batch(&self, xs: &[f32], ys: &[f32], zs: &[f32], out: &mut [[f32; 3]]) {
                (**self).color_batch(xs, ys, zs, out)
            }
        }
    )*};
}

forward_field!(Box<T>, &T);

/// What a box holds, as far as [`Field::classify`] can tell.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Region {
    Inside,
    Outside,
    /// May hold the surface, or the field cannot tell.
    Mixed,
}

/// A field from closures, point by point: `f` and, optionally, a colour.
pub struct FnField<F, C = fn([f32; 3]) -> [f32; 3]> {
    f: F,
    color: Option<C>,
}

impl<F: Fn([f32; 3]) -> f32 + Sync> FnField<F> {
    pub fn new(f: F) -> Self {
        FnField { f, color: None }
    }
}

impl<F, C> FnField<F, C> {
    pub fn with_color<C2: Fn([f32; 3]) -> [f32; 3] + Sync>(self, color: C2) -> FnField<F, C2> {
        FnField { f: self.f, color: Some(color) }
    }
}

impl<F: Fn([f32; 3]) -> f32 + Sync, C: Fn([f32; 3]) -> [f32; 3] + Sync> Field for FnField<F, C> {
    fn eval_batch(&self, xs: &[f32], ys: &[f32], zs: &[f32], out: &mut [f32]) {
        for (i, o) in out.iter_mut().enumerate() {
            *o = (self.f)([xs[i], ys[i], zs[i]]);
        }
    }

    fn has_color(&self) -> bool {
        self.color.is_some()
    }

    fn color_batch(&self, xs: &[f32], ys: &[f32], zs: &[f32], out: &mut [[f32; 3]]) {
        if let Some(color) = &self.color {
            for (i, o) in out.iter_mut().enumerate() {
                *o = color([xs[i], ys[i], zs[i]]);
            }
        }
    }
}

/// A compiled model as a field, an adapter over its [`Shape`]: `f` where the model does not
/// fault, NaN (outside) where it does; colours from `s[1..3]` where the model has them;
/// bounds over boxes from interval evaluation of `f` and `fault`, and specialised fields over
/// boxes from the shape specialised to them ([`Shape::specialise`]: the values and gradients
/// of the full tape, bit for bit; colours stay the full tape's). The shape pools its
/// evaluators, one per thread that asks at once.
pub struct ModelField<B: BackEnd = Interpreter> {
    shape: Shape<B>,
}

impl ModelField {
    /// `params` are the model's `a[]`, as its tape reads them (missing ones read 0).
    pub fn new(model: &Model, params: &[f32]) -> ModelField {
        let tape = |roots: &[frep::ir::NodeId]| Tape::new(&model.ctx, roots);
        let params: Vec<f64> = params.iter().map(|&p| p as f64).collect();
        let mut shape = Shape::new(tape(&[model.f(), model.fault()])).with_params(&params);
        if model.s_dim >= 3 {
            shape = shape.with_attributes(tape(&model.s()[..3]));
        }
        ModelField::of_shape(shape)
    }
}

impl<B: BackEnd> ModelField<B> {
    /// The field of `shape`: `f` its values, colours its first three attributes.
    pub fn of_shape(shape: Shape<B>) -> ModelField<B> {
        ModelField { shape }
    }
}

/// The box `lo..=hi`.
fn area(lo: [f32; 3], hi: [f32; 3]) -> [Interval; 3] {
    std::array::from_fn(|k| Interval::new(lo[k], hi[k]))
}

impl<B: BackEnd> Field for ModelField<B> {
    fn eval_batch(&self, xs: &[f32], ys: &[f32], zs: &[f32], out: &mut [f32]) {
        self.shape.values(&[xs, ys, zs], out);
    }

    fn gradient_batch(&self, xs: &[f32], ys: &[f32], zs: &[f32], _step: f32, out: &mut [[f32; 3]]) {
        self.shape.gradients(&[xs, ys, zs], out);
    }

    /// Sound for the batch evaluator's f32 values, so pruning changes no sample's sign.
    fn classify(&self, lo: [f32; 3], hi: [f32; 3], iso: f32) -> Region {
        region(self.shape.bounds(&area(lo, hi)), iso)
    }

    /// The shape specialised to the box, where that decides a choice.
    fn specialise(&self, lo: [f32; 3], hi: [f32; 3]) -> Option<Box<dyn Field + Send + '_>> {
        let shape = self.shape.specialise(&area(lo, hi))?;
        Some(Box::new(ModelField::of_shape(shape)))
    }

    fn classify_and_specialise(
        &self,
        lo: [f32; 3],
        hi: [f32; 3],
        iso: f32,
    ) -> (Region, Option<Box<dyn Field + Send + '_>>) {
        let (bounds, shape) = self.shape.bound_and_specialise(&area(lo, hi), |b| region(*b, iso) == Region::Mixed);
        let field = shape.map(|shape| Box::new(ModelField::of_shape(shape)) as Box<dyn Field + Send>);
        (region(bounds, iso), field)
    }

    fn has_color(&self) -> bool {
        self.shape.has_attributes()
    }

    fn color_batch(&self, xs: &[f32], ys: &[f32], zs: &[f32], out: &mut [[f32; 3]]) {
        let mut rgb: [Vec<f32>; 3] = std::array::from_fn(|_| vec![0f32; out.len()]);
        let [r, g, b] = &mut rgb;
        self.shape.attributes(&[xs, ys, zs], &mut [r, g, b]);
        for (i, o) in out.iter_mut().enumerate() {
            *o = [rgb[0][i], rgb[1][i], rgb[2][i]];
        }
    }
}

/// What bounds on `f` and `fault` over a box tell of it.
fn region(bounds: Bounds, iso: f32) -> Region {
    let f = bounds.f;
    // NaN is outside, so values below iso or NaN everywhere are outside.
    if bounds.always_faults() || f.hi < iso {
        Region::Outside
    } else if bounds.never_faults() && !f.maybe_nan && f.lo >= iso {
        Region::Inside
    } else {
        Region::Mixed
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mc::{marching_cubes, McOptions};
    use crate::topology::{is_closed_manifold, volume};
    use frep::Cancel;

    fn model(text: &str) -> Model {
        let compiled = hyperfun::compile(&hyperfun::SourceFile::new("test.hf", text));
        let program = compiled.program.expect("the model compiles");
        let object = program.select(None).expect("one object");
        lower::compile::compile_model(&program, object).expect("it compiles to IR")
    }

    #[test]
    fn a_model_meshes_like_its_closure() {
        let m = model("ball(x[3], a[1]) { ball = a[1] * a[1] - x[1]*x[1] - x[2]*x[2] - x[3]*x[3]; }");
        let field = ModelField::new(&m, &[2.0]);
        let mut out = [0f32; 2];
        field.eval_batch(&[0.0, 3.0], &[0.0, 0.0], &[0.0, 0.0], &mut out);
        assert_eq!(out, [4.0, -5.0]);
        let mut g = [[0f32; 3]; 1];
        field.gradient_batch(&[1.0], &[0.5], &[0.0], 0.1, &mut g);
        assert_eq!(g, [[-2.0, -1.0, 0.0]]);
        let opts = McOptions::new([-3.0; 3], [3.0; 3], 48);
        let mesh = marching_cubes(&field, &opts, &Cancel::never()).unwrap();
        is_closed_manifold(&mesh).unwrap();
        let v = volume(&mesh);
        assert!((v - 32.0 / 3.0 * std::f64::consts::PI).abs() < 0.01 * v, "volume {v}");
        assert!(!mesh.has_colors());
    }

    /// Interval pruning and specialised tapes change no mesh: of a ball, where pruning saves
    /// most samples, of a model with R-function unions and intersections, a torus and a
    /// faulting half-space, where the bounds are too wide to prune much, and of a min/max
    /// model, whose blocks get simplified tapes.
    #[test]
    fn pruned_models_mesh_as_dense() {
        let ball = "ball(x[3], a[1]) { array c[3]; c = [0.3, 0, 0]; ball = hfSphere(x, c, 2.5); }";
        let mixed = "m(x[3], a[1]) { array c[3], d[3]; c = [1, 0, 0]; d = [-1.5, 0.5, 0]; \
             t = hfTorusZ(x, c, 2, 0.6) | hfSphere(x, d, 1.2); \
             m = t & (sqrt(x[3] + 1.5) - 0.5); }";
        // Convolution surfaces, bounded over boxes by their kernel's extremes.
        let conv = "c(x[3], a[1]) { array b[6], e[6], k[2], p[3], w[1]; \
             b = [-2, 0, 0, 0, -1.5, 0]; e = [2, 0, 0, 0, 1.5, 0.5]; k = [1.2, 1.5]; p = [1, 1, 1]; w = [1.4]; \
             c = hfConvLine(x, b, e, k, 0.4) + hfConvPoint(x, p, w, 0.1); }";
        let opts = McOptions::new([-4.0, -3.0, -2.0], [4.0, 3.0, 2.0], 96);
        let cancel = Cancel::never();
        for (text, saves, specialises) in
            [(ball, true, false), (mixed, false, false), (MIN_MAX, false, true), (conv, true, false)]
        {
            let field = ModelField::new(&model(text), &[]);
            let [all, some, specialised] = [0, 0, 0].map(std::sync::atomic::AtomicUsize::new);
            let pruned_field = Counting { field: &field, count: &some, specialised: &specialised, prune: true };
            let pruned = marching_cubes(&pruned_field, &opts, &cancel).unwrap();
            let dense_field = Counting { field: &field, count: &all, specialised: &all, prune: false };
            let dense = marching_cubes(&dense_field, &opts, &cancel).unwrap();
            is_closed_manifold(&pruned).unwrap();
            assert!(pruned.triangle_count() > 1000);
            assert!(pruned == dense, "pruning changed the mesh");
            let (some, all, specialised) = (some.into_inner(), all.into_inner(), specialised.into_inner());
            assert!(!saves || some + specialised < all / 2, "{some} + {specialised} evaluations of {all}");
            assert_eq!(specialised > 0, specialises, "{specialised} evaluations by specialised fields");
        }
    }

    /// Fidget's colonnade (hundreds of nested `min` and `max`, simplified tile by tile and
    /// block by block) meshes as dense, and the same on one thread and on three.
    #[test]
    fn a_min_max_tree_meshes_as_dense() {
        let path =
            std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../../shared/models/prospero/colonnade.vm");
        let Ok(text) = std::fs::read_to_string(&path) else {
            eprintln!("skipping: {} is absent", path.display());
            return;
        };
        let mut vm = frep::vm::parse(&text).unwrap();
        let f = vm.ctx.unary(frep::ir::UnaryOp::Neg, vm.root);
        let no_fault = vm.ctx.constant(0.0);
        let m = Model { ctx: vm.ctx, outputs: vec![f, no_fault], x_dim: 3, a_dim: 0, s_dim: 0 };
        let field = ModelField::new(&m, &[]);
        let opts = McOptions::new([-1.0; 3], [1.0; 3], 80);
        let cancel = Cancel::never();
        let [all, some, specialised] = [0, 0, 0].map(std::sync::atomic::AtomicUsize::new);
        let dense_field = Counting { field: &field, count: &all, specialised: &all, prune: false };
        let dense = marching_cubes(&dense_field, &opts, &cancel).unwrap();
        let pruned_field = Counting { field: &field, count: &some, specialised: &specialised, prune: true };
        for threads in [1, 3] {
            let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
            let pruned = pool.install(|| marching_cubes(&pruned_field, &opts, &cancel)).unwrap();
            assert!(pruned == dense, "pruning changed the mesh on {threads} threads");
        }
        is_closed_manifold(&dense).unwrap();
        assert!(dense.triangle_count() > 20000);
        let (some, specialised) = (some.into_inner(), specialised.into_inner());
        assert!(specialised > 10 * some, "{specialised} evaluations by specialised fields, {some} by the model");
    }

    /// Pillars and slabs of min and max, with spheres of R-functions inside one choice.
    const MIN_MAX: &str = "mm(x[3], a[1]) { array c[3]; c = [1.5, 1, 0]; \
         p = max(0.6 - abs(x[1] - 1.5), 0.6 - abs(x[2] + 1)); \
         q = min(1.2 - abs(x[3]), max(2.5 - abs(x[1]), 1.5 - abs(x[2]))); \
         mm = min(max(p, hfSphere(x, c, 0.8) | (0.3 - abs(x[3] - 0.5))), q); }";

    /// A specialised field evaluates the full one's values and gradients bit for bit in its
    /// box, its tape is shorter where the box decides a choice, and a field specialised from
    /// it to a part of its box is exact there too.
    #[test]
    fn specialised_fields_are_exact_in_their_boxes() {
        let field = ModelField::new(&model(MIN_MAX), &[]);
        let mut rng = 0x9e3779b97f4a7c15u64;
        let mut next = move || {
            rng ^= rng << 13;
            rng ^= rng >> 7;
            rng ^= rng << 17;
            (rng >> 40) as f32 / (1u64 << 24) as f32
        };
        let (mut made, mut nested) = (0, 0);
        for _ in 0..300 {
            let lo: [f32; 3] = std::array::from_fn(|_| next() * 7.0 - 3.5);
            let side = 0.05 + next() * 0.6;
            let hi = lo.map(|v| v + side);
            let Some(special) = field.specialise(lo, hi) else { continue };
            made += 1;
            // The corners, and points inside.
            let mut points = |lo: [f32; 3], side: f32| -> Vec<[f32; 3]> {
                (0..64)
                    .map(|i| {
                        std::array::from_fn(|a| {
                            if i < 8 {
                                [lo[a], lo[a] + side][i >> a & 1]
                            } else {
                                lo[a] + next() * side
                            }
                        })
                    })
                    .map(|p: [f32; 3]| std::array::from_fn(|a| p[a].min(lo[a] + side)))
                    .collect()
            };
            assert_exact(&field, &*special, &points(lo, side), lo, hi);
            // A part of the box, specialised from the specialised field.
            let part: [f32; 3] = points(lo, side / 2.0)[8];
            let part_hi = std::array::from_fn(|a| (part[a] + side / 2.0).min(hi[a]));
            if let Some(inner) = special.specialise(part, part_hi) {
                nested += 1;
                let pts: Vec<[f32; 3]> = points(part, side / 2.0)
                    .into_iter()
                    .map(|p| std::array::from_fn(|a| p[a].min(part_hi[a])))
                    .collect();
                assert_exact(&field, &*inner, &pts, part, part_hi);
            };
        }
        assert!(made > 100 && nested > 20, "{made} boxes specialised, {nested} parts of them");
    }

    /// `special` gives `field`'s values and gradients at `points`, bit for bit.
    fn assert_exact(field: &dyn Field, special: &dyn Field, points: &[[f32; 3]], lo: [f32; 3], hi: [f32; 3]) {
        let n = points.len();
        let [xs, ys, zs]: [Vec<f32>; 3] = std::array::from_fn(|a| points.iter().map(|p| p[a]).collect());
        let (mut full, mut fast) = (vec![0f32; n], vec![0f32; n]);
        field.eval_batch(&xs, &ys, &zs, &mut full);
        special.eval_batch(&xs, &ys, &zs, &mut fast);
        let (mut full_g, mut fast_g) = (vec![[0f32; 3]; n], vec![[0f32; 3]; n]);
        field.gradient_batch(&xs, &ys, &zs, 0.01, &mut full_g);
        special.gradient_batch(&xs, &ys, &zs, 0.01, &mut fast_g);
        for i in 0..n {
            assert_eq!(full[i].to_bits(), fast[i].to_bits(), "at {:?} in {lo:?}..{hi:?}", points[i]);
            assert_eq!(full_g[i].map(f32::to_bits), fast_g[i].map(f32::to_bits), "gradient at {:?}", points[i]);
        }
    }

    /// A field, with its bounds and specialisations if `prune`, counting evaluations (those
    /// of specialised fields in `specialised`).
    struct Counting<'a, F> {
        field: F,
        count: &'a std::sync::atomic::AtomicUsize,
        specialised: &'a std::sync::atomic::AtomicUsize,
        prune: bool,
    }

    impl<F: Field> Field for Counting<'_, F> {
        fn eval_batch(&self, xs: &[f32], ys: &[f32], zs: &[f32], out: &mut [f32]) {
            self.count.fetch_add(xs.len(), std::sync::atomic::Ordering::Relaxed);
            self.field.eval_batch(xs, ys, zs, out)
        }

        fn gradient_batch(&self, xs: &[f32], ys: &[f32], zs: &[f32], step: f32, out: &mut [[f32; 3]]) {
            self.field.gradient_batch(xs, ys, zs, step, out)
        }

        fn classify(&self, lo: [f32; 3], hi: [f32; 3], iso: f32) -> Region {
            if self.prune {
                self.field.classify(lo, hi, iso)
            } else {
                Region::Mixed
            }
        }

        fn specialise(&self, lo: [f32; 3], hi: [f32; 3]) -> Option<Box<dyn Field + Send + '_>> {
            let field = self.field.specialise(lo, hi).filter(|_| self.prune)?;
            Some(Box::new(Counting { field, count: self.specialised, specialised: self.specialised, prune: true }))
        }
    }

    #[test]
    fn faults_are_outside_and_colours_come_from_s() {
        // sqrt faults for x[1] < 0, so only the x > 0 half of the ball is solid.
        let m = model(
            "half(x[3], a[1], s[3]) { s[1] = 1; s[2] = 0.5; s[3] = 0; \
             half = sqrt(x[1]) * 0 + 4 - x[1]*x[1] - x[2]*x[2] - x[3]*x[3]; }",
        );
        let field = ModelField::new(&m, &[]);
        let mut out = [0f32; 2];
        field.eval_batch(&[1.0, -1.0], &[0.0; 2], &[0.0; 2], &mut out);
        assert_eq!(out[0], 3.0);
        assert!(out[1].is_nan());
        let mesh = marching_cubes(&field, &McOptions::new([-3.0; 3], [3.0; 3], 32), &Cancel::never()).unwrap();
        is_closed_manifold(&mesh).unwrap();
        assert!(mesh.positions.iter().all(|p| p[0] > -0.2));
        assert!(mesh.colors.iter().all(|&c| c == [1.0, 0.5, 0.0]));
    }
}
