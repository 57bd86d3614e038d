//! The fields meshers sample: the [`Field`] trait (batch values, gradients, bounds over boxes,
//! colours), [`FnField`] over closures, and [`ModelField`] over a compiled FRep model's batch,
//! gradient and interval evaluators.

use std::sync::Mutex;

use frep::batch::BatchEval;
use frep::compile::Model;
use frep::gradient::{Grad, GradientEval};
use frep::interval::{Interval, IntervalEval};
use frep::ir::BinaryOp;
use frep::tape::{Op, Tape};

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

    /// A field that evaluates exactly this one's values, bit for bit, at every point of the
    /// closed box `lo..=hi`, and is cheaper to evaluate there (a model's tape without the
    /// `min` and `max` operands the box never takes); `None` where the field cannot make one.
    /// The mesher asks once per block it samples and evaluates the block's samples with it;
    /// its other methods are called only for points of the box.
    fn specialise(&self, lo: [f32; 3], hi: [f32; 3]) -> Option<Box<dyn Field + '_>> {
        let _ = (lo, hi);
        None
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

            fn specialise(&self, lo: [f32; 3], hi: [f32; 3]) -> Option<Box<dyn Field + '_>> {
                (**self).specialise(lo, hi)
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

/// A compiled model as a field: `f` where the model does not fault, NaN (outside) where it
/// does; colours from `s[1..3]` where the model has them; bounds over boxes from interval
/// evaluation of `f` and `fault`, and specialised fields over boxes from the tape that
/// evaluation simplifies (see [`frep::simplify`]: a decided `min`, `max` or `select` is its
/// operand's f32 value at every point of the box, and the R-functions are never simplified,
/// so the values are the full tape's bit for bit). Evaluators are pooled, one per thread
/// that asks at once.
pub struct ModelField {
    shape: Pool<BatchEval>,
    gradient: Pool<GradientEval>,
    bounds: Pool<IntervalEval>,
    color: Option<Pool<BatchEval>>,
    /// Whether the shape tape has a `min`, `max` or `select`, which a box can decide.
    has_choices: bool,
    params: Vec<f32>,
    params_f64: Vec<f64>,
}

impl ModelField {
    /// `params` are the model's `a[]`, as its tape reads them (missing ones read 0).
    pub fn new(model: &Model, params: &[f32]) -> ModelField {
        let tape = |roots: &[frep::ir::NodeId]| Tape::new(&model.ctx, roots);
        let color = (model.s_dim >= 3).then(|| Pool::new(BatchEval::new(&tape(&model.s()[..3]))));
        let shape = tape(&[model.f(), model.fault()]);
        let has_choices = shape.instrs.iter().any(|i| {
            matches!(i.op, Op::Select(..) | Op::Binary(BinaryOp::Min | BinaryOp::Max, ..))
        });
        ModelField {
            has_choices,
            shape: Pool::new(BatchEval::new(&shape)),
            gradient: Pool::new(GradientEval::new(&tape(&[model.f()]))),
            bounds: Pool::new(IntervalEval::new(&shape)),
            color,
            params: params.to_vec(),
            params_f64: params.iter().map(|&p| p as f64).collect(),
        }
    }
}

/// Evaluates a tape of `[f, fault]` into `out`: `f`, or NaN where the model faults.
fn eval_shape(shape: &mut BatchEval, params: &[f32], xs: &[f32], ys: &[f32], zs: &[f32], out: &mut [f32]) {
    let mut fault = vec![0f32; out.len()];
    shape.eval(&[xs, ys, zs], params, &mut [&mut *out, &mut fault]);
    for (o, &fault) in out.iter_mut().zip(&fault) {
        if fault != 0.0 {
            *o = f32::NAN;
        }
    }
}

impl Field for ModelField {
    fn eval_batch(&self, xs: &[f32], ys: &[f32], zs: &[f32], out: &mut [f32]) {
        self.shape.with(|e| eval_shape(e, &self.params, xs, ys, zs, out));
    }

    fn gradient_batch(&self, xs: &[f32], ys: &[f32], zs: &[f32], _step: f32, out: &mut [[f32; 3]]) {
        let mut g = vec![Grad::default(); out.len()];
        self.gradient.with(|e| e.eval(&[xs, ys, zs], &self.params, &mut [&mut g]));
        for (o, g) in out.iter_mut().zip(&g) {
            *o = g.d;
        }
    }

    /// Sound for the batch evaluator's f32 values, so pruning changes no sample's sign.
    fn classify(&self, lo: [f32; 3], hi: [f32; 3], iso: f32) -> Region {
        let vars: [Interval; 3] = std::array::from_fn(|k| Interval::new(lo[k], hi[k]));
        let (f, fault) = self.bounds.with(|e| {
            let out = e.eval(&vars, &self.params_f64);
            (out[0], out[1])
        });
        let never_faults = !fault.maybe_nan && fault.lo == 0.0 && fault.hi == 0.0;
        let always_faults = !fault.maybe_nan && (fault.lo > 0.0 || fault.hi < 0.0);
        // NaN is outside, so values below iso or NaN everywhere are outside.
        if always_faults || f.hi < iso {
            Region::Outside
        } else if never_faults && !f.maybe_nan && f.lo >= iso {
            Region::Inside
        } else {
            Region::Mixed
        }
    }

    /// The shape tape simplified by an interval evaluation over the box, where that decides
    /// a choice; gradients and colours stay the full tapes'.
    fn specialise(&self, lo: [f32; 3], hi: [f32; 3]) -> Option<Box<dyn Field + '_>> {
        if !self.has_choices {
            return None;
        }
        let vars: [Interval; 3] = std::array::from_fn(|k| Interval::new(lo[k], hi[k]));
        let tape = self.bounds.with(|e| {
            e.eval(&vars, &self.params_f64);
            (e.decided(0) > 0).then(|| frep::simplify::simplify(e))
        })?;
        Some(Box::new(Specialised { model: self, shape: Mutex::new(BatchEval::new(&tape)) }))
    }

    fn has_color(&self) -> bool {
        self.color.is_some()
    }

    fn color_batch(&self, xs: &[f32], ys: &[f32], zs: &[f32], out: &mut [[f32; 3]]) {
        let Some(color) = &self.color else { return };
        let mut rgb: [Vec<f32>; 3] = std::array::from_fn(|_| vec![0f32; out.len()]);
        let [r, g, b] = &mut rgb;
        color.with(|e| e.eval(&[xs, ys, zs], &self.params, &mut [r, g, b]));
        for (i, o) in out.iter_mut().enumerate() {
            *o = [rgb[0][i], rgb[1][i], rgb[2][i]];
        }
    }
}

/// A [`ModelField`] over a box, with the shape tape simplified for it.
struct Specialised<'a> {
    model: &'a ModelField,
    shape: Mutex<BatchEval>,
}

impl Field for Specialised<'_> {
    fn eval_batch(&self, xs: &[f32], ys: &[f32], zs: &[f32], out: &mut [f32]) {
        // A poisoned lock still guards a valid evaluator.
        let mut shape = self.shape.lock().unwrap_or_else(|e| e.into_inner());
        eval_shape(&mut shape, &self.model.params, xs, ys, zs, out);
    }

    fn gradient_batch(&self, xs: &[f32], ys: &[f32], zs: &[f32], step: f32, out: &mut [[f32; 3]]) {
        self.model.gradient_batch(xs, ys, zs, step, out)
    }

    fn classify(&self, lo: [f32; 3], hi: [f32; 3], iso: f32) -> Region {
        self.model.classify(lo, hi, iso)
    }

    fn has_color(&self) -> bool {
        self.model.has_color()
    }

    fn color_batch(&self, xs: &[f32], ys: &[f32], zs: &[f32], out: &mut [[f32; 3]]) {
        self.model.color_batch(xs, ys, zs, out)
    }
}

/// Evaluators that need `&mut` for their registers, lent out one per caller at a time.
struct Pool<T> {
    template: T,
    free: Mutex<Vec<T>>,
}

impl<T: Clone> Pool<T> {
    fn new(template: T) -> Pool<T> {
        Pool { template, free: Mutex::new(Vec::new()) }
    }

    fn with<R>(&self, f: impl FnOnce(&mut T) -> R) -> R {
        // A poisoned lock still guards a valid list of evaluators.
        let taken = self.free.lock().unwrap_or_else(|e| e.into_inner()).pop();
        let mut e = taken.unwrap_or_else(|| self.template.clone());
        let r = f(&mut e);
        self.free.lock().unwrap_or_else(|e| e.into_inner()).push(e);
        r
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mc::{marching_cubes, McOptions};
    use crate::topology::{is_closed_manifold, volume};
    use std::sync::atomic::AtomicBool;

    fn model(text: &str) -> Model {
        let compiled = hyperfun::compile(&hyperfun::SourceFile::new("test.hf", text));
        let program = compiled.program.expect("the model compiles");
        let object = program.select(None).expect("one object");
        frep::compile::compile_model(&program, object).expect("it compiles to IR")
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
        let mesh = marching_cubes(&field, &opts, &AtomicBool::new(false)).unwrap();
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
        let opts = McOptions::new([-4.0, -3.0, -2.0], [4.0, 3.0, 2.0], 96);
        let cancel = AtomicBool::new(false);
        for (text, saves, specialises) in [(ball, true, false), (mixed, false, false), (MIN_MAX, false, true)] {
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

    /// Pillars and slabs of min and max, with spheres of R-functions inside one choice.
    const MIN_MAX: &str = "mm(x[3], a[1]) { array c[3]; c = [1.5, 1, 0]; \
         p = max(0.6 - abs(x[1] - 1.5), 0.6 - abs(x[2] + 1)); \
         q = min(1.2 - abs(x[3]), max(2.5 - abs(x[1]), 1.5 - abs(x[2]))); \
         mm = min(max(p, hfSphere(x, c, 0.8) | (0.3 - abs(x[3] - 0.5))), q); }";

    /// A specialised field evaluates the full one's values bit for bit in its box, and its
    /// tape is shorter where the box decides a choice.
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
        let mut made = 0;
        for _ in 0..300 {
            let lo: [f32; 3] = std::array::from_fn(|_| next() * 7.0 - 3.5);
            let side = 0.05 + next() * 0.6;
            let hi = lo.map(|v| v + side);
            let Some(special) = field.specialise(lo, hi) else { continue };
            made += 1;
            // The corners, and points inside.
            let points: Vec<[f32; 3]> = (0..64)
                .map(|i| std::array::from_fn(|a| if i < 8 { [lo[a], hi[a]][i >> a & 1] } else { lo[a] + next() * side }))
                .map(|p: [f32; 3]| std::array::from_fn(|a| p[a].min(hi[a])))
                .collect();
            let [xs, ys, zs]: [Vec<f32>; 3] = std::array::from_fn(|a| points.iter().map(|p| p[a]).collect());
            let (mut full, mut fast) = (vec![0f32; 64], vec![0f32; 64]);
            field.eval_batch(&xs, &ys, &zs, &mut full);
            special.eval_batch(&xs, &ys, &zs, &mut fast);
            for (i, (a, b)) in full.iter().zip(&fast).enumerate() {
                assert_eq!(a.to_bits(), b.to_bits(), "at {:?} in {lo:?}..{hi:?}", points[i]);
            }
        }
        assert!(made > 100, "{made} boxes specialised");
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

        fn specialise(&self, lo: [f32; 3], hi: [f32; 3]) -> Option<Box<dyn Field + '_>> {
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
        let mesh = marching_cubes(&field, &McOptions::new([-3.0; 3], [3.0; 3], 32), &AtomicBool::new(false)).unwrap();
        is_closed_manifold(&mesh).unwrap();
        assert!(mesh.positions.iter().all(|p| p[0] > -0.2));
        assert!(mesh.colors.iter().all(|&c| c == [1.0, 0.5, 0.0]));
    }
}
