//! A model's shape as the mesher and the renderers see it: a [`Shape`] bundles the tape of `f`
//! (and of the fault flag, where the model has one), the tape of its attributes, the
//! parameter values, pooled evaluators of every kind from one [`BackEnd`] and a [`Cancel`]
//! token. It gives values (`f`, NaN where the model faults), gradients, attributes, and
//! [`Bounds`] over boxes; over a box it specialises itself into a cheaper shape with the same
//! values there ([`Shape::specialise`]).
//!
//! Renderers that bound tiles [`LANES`] at a time run the interval evaluator themselves
//! ([`Shape::interval`], simplifying it tile by tile with its own methods, no register
//! allocation) and evaluate what is left with [`Shape::simplified_values`], which keeps the
//! batch evaluator of the last simplified tape in a [`SimplifiedBatch`].
//!
//! Simplification is exact: a decided `min`, `max` or `select` is its operand's f32 value at
//! every point of the box (an operand that may be NaN is never chosen) and passes its
//! operand's gradient on unchanged, and the R-functions are never simplified, so a specialised
//! shape's values and gradients are its source's bit for bit.

use std::sync::{Arc, Mutex, OnceLock};

use crate::cancel::Cancel;
use crate::eval::batch::CHUNK;
use crate::eval::{BackEnd, BulkEvaluator, Grad, Interpreter, IntervalEvaluator};
use crate::interval::{Interval, LANES};
use crate::ir::BinaryOp;
use crate::ssa;
use crate::tape::{Op, Tape};

/// The most steps, as a fraction of its source's, a specialised shape may keep to be made:
/// less does not repay the work of making it and evaluating it in small batches (most
/// HyperFun models, whose R-functions never simplify).
const SHORTER: f64 = 0.75;

/// A model's shape with its evaluators; see the module documentation. Cloning it shares the
/// tapes and pools.
pub struct Shape<B: BackEnd = Interpreter> {
    tape: Arc<Tape>,
    /// The tape gradients are taken of: `f` alone where the fault flag costs (it is
    /// `tape` for specialised shapes, made too often to pay for a tape of their own).
    gradient_tape: Arc<Tape>,
    has_fault: bool,
    /// Whether the tape has a `min`, `max` or `select`, which a box can decide.
    has_choices: bool,
    /// Whether the evaluators are made for small batches (those of specialised shapes).
    small: bool,
    batch: Arc<Pool<B::Batch>>,
    gradient: Arc<Pool<B::Gradient>>,
    interval: Arc<Pool<B::Interval>>,
    /// The evaluators simplifications are loaded into, shared with every shape specialised
    /// from this one (their buffers fit the longest tape).
    simplified: Arc<Pool<B::Interval>>,
    /// Shared with every shape specialised from this one.
    attributes: Option<Arc<Attributes<B>>>,
    params: Arc<Params>,
    cancel: Cancel,
}

impl<B: BackEnd> Clone for Shape<B> {
    fn clone(&self) -> Self {
        Shape {
            tape: self.tape.clone(),
            gradient_tape: self.gradient_tape.clone(),
            has_fault: self.has_fault,
            has_choices: self.has_choices,
            small: self.small,
            batch: self.batch.clone(),
            gradient: self.gradient.clone(),
            interval: self.interval.clone(),
            simplified: self.simplified.clone(),
            attributes: self.attributes.clone(),
            params: self.params.clone(),
            cancel: self.cancel.clone(),
        }
    }
}

/// The tape of a shape's attributes and its evaluators.
struct Attributes<B: BackEnd> {
    tape: Tape,
    batch: Pool<B::Batch>,
}

/// Parameter values as the bulk (f32) and the interval (f64) evaluators read them.
#[derive(Default)]
struct Params {
    f32: Vec<f32>,
    f64: Vec<f64>,
}

/// What interval evaluation tells of a shape over a box: bounds on `f` and on the fault flag
/// (exactly 0 for a shape without one).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Bounds {
    pub f: Interval,
    pub fault: Interval,
}

impl Bounds {
    /// Whether the model faults nowhere in the box.
    pub fn never_faults(&self) -> bool {
        !self.fault.maybe_nan && self.fault.lo == 0.0 && self.fault.hi == 0.0
    }

    /// Whether the model faults everywhere in the box (so every point is outside).
    pub fn always_faults(&self) -> bool {
        !self.fault.maybe_nan && (self.fault.lo > 0.0 || self.fault.hi < 0.0)
    }
}

/// Points per evaluator call of [`Shape::values`] and [`Shape::gradients`], which keep their
/// scratch on the stack (the mesher calls them for every few dozen points).
const PIECE: usize = CHUNK;

impl Shape {
    /// The shape of `tape`'s output 0, `f`, evaluated by the [`Interpreter`]; its output 1, if
    /// any, is the fault flag: not 0 where the model faults, where the value is NaN (outside).
    /// Gradients are `f`'s.
    pub fn new(tape: Tape) -> Shape {
        Shape::with_back_end(tape)
    }
}

impl<B: BackEnd> Shape<B> {
    /// [`Shape::new`] evaluated by the back end `B`.
    pub fn with_back_end(tape: Tape) -> Shape<B> {
        let gradient_tape =
            Arc::new(if tape.outputs.len() > 1 { ssa::leading_outputs(&tape, 1) } else { tape.clone() });
        Shape { gradient_tape, ..Shape::of_tape(tape) }
    }

    /// A shape of `tape` with no attributes, parameters or token, whose gradients are taken
    /// of `tape` itself.
    fn of_tape(tape: Tape) -> Shape<B> {
        let tape = Arc::new(tape);
        let has_choices =
            tape.instrs.iter().any(|i| matches!(i.op, Op::Select(..) | Op::Binary(BinaryOp::Min | BinaryOp::Max, ..)));
        Shape {
            has_fault: tape.outputs.len() > 1,
            has_choices,
            small: false,
            gradient_tape: tape.clone(),
            tape,
            batch: Arc::default(),
            gradient: Arc::default(),
            interval: Arc::default(),
            simplified: Arc::default(),
            attributes: None,
            params: Arc::default(),
            cancel: Cancel::never(),
        }
    }

    /// The shape with attributes: the outputs of `tape` (which reads the same inputs).
    pub fn with_attributes(mut self, tape: Tape) -> Shape<B> {
        self.attributes = Some(Arc::new(Attributes { tape, batch: Pool::default() }));
        self
    }

    /// The shape evaluated with these values of its parameters (missing ones read 0).
    pub fn with_params(mut self, params: &[f64]) -> Shape<B> {
        self.params = Arc::new(Params { f32: params.iter().map(|&p| p as f32).collect(), f64: params.to_vec() });
        self
    }

    /// The shape whose work stops when `cancel` does.
    pub fn with_cancel(mut self, cancel: Cancel) -> Shape<B> {
        self.cancel = cancel;
        self
    }

    /// The tape of `f` and the fault flag.
    pub fn tape(&self) -> &Tape {
        &self.tape
    }

    /// The token work on this shape polls.
    pub fn cancel(&self) -> &Cancel {
        &self.cancel
    }

    /// `f` at each point (`vars[k]` holds coordinate `k` of each), NaN where the model faults;
    /// as many points as `out` has.
    pub fn values(&self, vars: &[&[f32]], out: &mut [f32]) {
        let make = || self.bulk(&self.tape);
        self.batch.with(make, |e| masked_values(e, self.has_fault, &self.params.f32, vars, out));
    }

    /// [`Shape::values`] across the threads of the current rayon pool.
    pub fn values_parallel(&self, vars: &[&[f32]], out: &mut [f32]) {
        let make = || self.bulk(&self.tape);
        let mut fault = if self.has_fault { vec![0f32; out.len()] } else { Vec::new() };
        self.batch.with(make, |e| {
            if self.has_fault {
                e.eval_parallel(vars, &self.params.f32, &mut [&mut *out, &mut fault]);
            } else {
                e.eval_parallel(vars, &self.params.f32, &mut [&mut *out]);
            }
        });
        mask_faults(out, &fault);
    }

    /// The gradient of `f` at each point, along coordinates 0, 1 and 2; as many points as
    /// `out` has.
    pub fn gradients(&self, vars: &[&[f32]], out: &mut [[f32; 3]]) {
        let make = || self.bulk(&self.gradient_tape);
        self.gradient.with(make, |e| {
            let mut g = [Grad::default(); PIECE];
            for start in (0..out.len()).step_by(PIECE) {
                let r = start..out.len().min(start + PIECE);
                let g = &mut g[..r.len()];
                with_piece(vars, r.clone(), |piece| e.eval(piece, &self.params.f32, &mut [&mut *g]));
                for (o, g) in out[r].iter_mut().zip(&*g) {
                    *o = g.d;
                }
            }
        });
    }

    /// Whether the shape has attributes.
    pub fn has_attributes(&self) -> bool {
        self.attributes.is_some()
    }

    /// Writes attribute `j` at each point into `out[j]`, as [`BulkEvaluator::eval`] does (the
    /// attributes without a slice are not written); nothing for a shape without attributes.
    pub fn attributes(&self, vars: &[&[f32]], out: &mut [&mut [f32]]) {
        let Some(attributes) = &self.attributes else { return };
        attributes.batch.with(|| B::Batch::new(&attributes.tape), |e| e.eval(vars, &self.params.f32, out));
    }

    /// Bounds the shape over the box `area` (missing coordinates are 0).
    pub fn bounds(&self, area: &[Interval]) -> Bounds {
        self.interval.with(
            || B::Interval::new(&self.tape),
            |e| {
                e.eval(area, &self.params.f64);
                self.lane_bounds(e, 0)
            },
        )
    }

    /// A shape with this one's values and gradients, bit for bit, at every point of the box
    /// `area`, and cheaper to evaluate there (its tape without the `min` and `max` operands the
    /// box never takes, at most three quarters of this one's); `None` where the box decides too
    /// little. Its evaluators are made for small batches, and its attributes are this one's.
    pub fn specialise(&self, area: &[Interval]) -> Option<Shape<B>> {
        if !self.has_choices {
            return None;
        }
        self.bound_and_specialise(area, |_| true).1
    }

    /// [`Shape::bounds`] over `area`, and [`Shape::specialise`] too where `wanted` says so of
    /// the bounds, with one interval evaluation.
    pub fn bound_and_specialise(
        &self,
        area: &[Interval],
        wanted: impl FnOnce(&Bounds) -> bool,
    ) -> (Bounds, Option<Shape<B>>) {
        self.interval.with(
            || B::Interval::new(&self.tape),
            |e| {
                e.eval(area, &self.params.f64);
                let bounds = self.lane_bounds(e, 0);
                let specialised = (self.has_choices && wanted(&bounds)).then(|| self.simplify(e)).flatten();
                (bounds, specialised)
            },
        )
    }

    /// The shape of the tape `eval` (an evaluator of this shape's tape) leaves by lane 0's
    /// choices, if it is short enough.
    fn simplify(&self, eval: &B::Interval) -> Option<Shape<B>> {
        if eval.decided(0) == 0 {
            return None;
        }
        let tape = self.simplified.with(B::Interval::default, |simplified| {
            eval.simplify_into(0, simplified);
            (simplified.len() as f64 <= SHORTER * eval.len() as f64).then(|| simplified.tape())
        })?;
        Some(Shape {
            small: true,
            simplified: self.simplified.clone(),
            attributes: self.attributes.clone(),
            params: self.params.clone(),
            cancel: self.cancel.clone(),
            ..Shape::of_tape(tape)
        })
    }

    /// An interval evaluator of the shape's tape of its own, for a renderer that bounds and
    /// simplifies tiles [`LANES`] at a time with it.
    pub fn interval(&self) -> B::Interval {
        self.interval.template(|| B::Interval::new(&self.tape)).clone()
    }

    /// The bounds of lane `lane` of the last evaluation of `eval`, an evaluator of this shape's
    /// tape or of a simplification of it, with this shape's parameters
    /// ([`Shape::bound_lanes`]).
    pub fn lane_bounds(&self, eval: &B::Interval, lane: usize) -> Bounds {
        let fault = if self.has_fault { eval.result(lane, 1) } else { Interval::point(0.0) };
        Bounds { f: eval.result(lane, 0), fault }
    }

    /// Evaluates `eval` (an evaluator of this shape's tape or of a simplification of it) over
    /// the boxes, one a lane, with this shape's parameters.
    pub fn bound_lanes(&self, eval: &mut B::Interval, boxes: &[&[Interval]]) {
        debug_assert!(boxes.len() <= LANES);
        eval.eval_lanes(boxes, &self.params.f64);
    }

    /// [`Shape::values`] of the tape `eval` runs (a simplification of this shape's tape), with
    /// the batch evaluator `cache` keeps for it.
    pub fn simplified_values(
        &self,
        eval: &B::Interval,
        cache: &mut SimplifiedBatch<B>,
        vars: &[&[f32]],
        out: &mut [f32],
    ) {
        let batch = match &mut cache.last {
            Some((id, batch)) if *id == eval.program_id() => batch,
            last => &mut last.insert((eval.program_id(), B::Batch::new(&eval.tape()))).1,
        };
        masked_values(batch, self.has_fault, &self.params.f32, vars, out);
    }

    /// A bulk evaluator of `tape`, for the batches this shape is made for.
    fn bulk<E: BulkEvaluator>(&self, tape: &Tape) -> E {
        if self.small {
            E::for_small_batches(tape)
        } else {
            E::new(tape)
        }
    }
}

/// The batch evaluator of the last simplified tape a renderer evaluated, by program id: where
/// intervals decide nothing, tile after tile runs the same one.
pub struct SimplifiedBatch<B: BackEnd = Interpreter> {
    last: Option<(u64, B::Batch)>,
}

impl<B: BackEnd> Default for SimplifiedBatch<B> {
    fn default() -> Self {
        SimplifiedBatch { last: None }
    }
}

/// Evaluates output 0 of `eval`'s tape into `out`, NaN where output 1 (if `has_fault`) is not
/// 0, [`PIECE`] points at a time.
fn masked_values<E: BulkEvaluator<Value = f32>>(
    eval: &mut E,
    has_fault: bool,
    params: &[f32],
    vars: &[&[f32]],
    out: &mut [f32],
) {
    let mut fault = [0f32; PIECE];
    for start in (0..out.len()).step_by(PIECE) {
        let r = start..out.len().min(start + PIECE);
        let (out, fault) = (&mut out[r.clone()], &mut fault[..r.len()]);
        if has_fault {
            with_piece(vars, r, |piece| eval.eval(piece, params, &mut [&mut *out, &mut *fault]));
            mask_faults(out, fault);
        } else {
            with_piece(vars, r, |piece| eval.eval(piece, params, &mut [&mut *out]));
        }
    }
}

/// Calls `f` with points `r` of `vars` (on the stack for two or three coordinates).
fn with_piece<R>(vars: &[&[f32]], r: std::ops::Range<usize>, f: impl FnOnce(&[&[f32]]) -> R) -> R {
    match vars {
        [x, y, z] => f(&[&x[r.clone()], &y[r.clone()], &z[r]]),
        [x, y] => f(&[&x[r.clone()], &y[r]]),
        _ => f(&vars.iter().map(|v| &v[r.clone()]).collect::<Vec<_>>()),
    }
}

/// NaN in `values` where `fault` is not 0.
fn mask_faults(values: &mut [f32], fault: &[f32]) {
    for (v, &fault) in values.iter_mut().zip(fault) {
        if fault != 0.0 {
            *v = f32::NAN;
        }
    }
}

/// Evaluators that need `&mut` for their registers, lent out one per caller at a time; the
/// first is made when first asked for, and the others are copies of it.
struct Pool<T> {
    template: OnceLock<T>,
    free: Mutex<Vec<T>>,
}

impl<T> Default for Pool<T> {
    fn default() -> Self {
        Pool { template: OnceLock::new(), free: Mutex::new(Vec::new()) }
    }
}

impl<T: Clone> Pool<T> {
    fn template(&self, make: impl FnOnce() -> T) -> &T {
        self.template.get_or_init(make)
    }

    fn with<R>(&self, make: impl FnOnce() -> T, f: impl FnOnce(&mut T) -> R) -> R {
        // A poisoned lock still guards a valid list of evaluators.
        let taken = self.free.lock().unwrap_or_else(|e| e.into_inner()).pop();
        let mut e = taken.unwrap_or_else(|| self.template(make).clone());
        let r = f(&mut e);
        self.free.lock().unwrap_or_else(|e| e.into_inner()).push(e);
        r
    }
}
