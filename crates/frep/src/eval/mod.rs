//! The evaluator interface: a trait per kind of evaluator, all built from one [`Tape`], and
//! the back ends that implement them. [`PointEvaluator`] runs a tape at one point in f64 (the
//! IR's meaning); [`BulkEvaluator`] runs it over slices of points in f32, as values
//! ([`BackEnd::Batch`]) or values with their gradients ([`BackEnd::Gradient`]);
//! [`IntervalEvaluator`] bounds it over boxes, [`LANES`](crate::interval::LANES) at a time, records the [`Choice`]
//! each `min`, `max` and `select` made there, and simplifies the tape by those choices (a
//! method: the tape left over a box computes the same values everywhere in it).
//!
//! A [`BackEnd`] names one evaluator of each kind. [`Interpreter`] is the interpreters of
//! this folder: [`point`], [`batch`] (with the machinery [`gradient`] shares), [`interval`].
//! A compiled back end plugs in by implementing the four traits for its own types; everything
//! above the traits ([`crate::shape::Shape`], the mesher, the renderers) is generic over the
//! back end and monomorphic for each, so no call dispatches dynamically per point or per step.

use rayon::prelude::*;

use crate::interval::{Choice, Interval};
use crate::tape::Tape;

pub mod batch;
pub mod gradient;
pub mod interval;
pub mod point;
#[cfg(test)]
pub(crate) mod testing;

pub use batch::BatchEval;
pub use gradient::{Grad, GradientEval};
pub use interval::IntervalEval;
pub use point::PointEval;

/// Evaluates a tape at one point at a time, in f64.
pub trait PointEvaluator: Clone + Send + Sync {
    fn new(tape: &Tape) -> Self;

    /// Every output of the tape at the point `vars`; missing coordinates and parameters read
    /// 0, and a faulting library call gives NaN in all its outputs.
    fn eval(&mut self, vars: &[f64], params: &[f64]) -> &[f64];
}

/// Evaluates a tape at many points at once, in f32: each output's [`BulkEvaluator::Value`]
/// per point (an f32, or an f32 with its gradient).
pub trait BulkEvaluator: Clone + Send + Sync {
    type Value: Copy + Default + Send + Sync;

    fn new(tape: &Tape) -> Self;

    /// An evaluator for batches of up to a few hundred points, cheaper to make than
    /// [`BulkEvaluator::new`]'s and giving the same values, bit for bit.
    fn for_small_batches(tape: &Tape) -> Self;

    /// `vars[k]` holds coordinate `k` of each point and `out[j]` receives output `j`. The
    /// number of points is the length of the shortest slice given; missing coordinates and
    /// parameters read 0, and outputs without a slice are not computed into anything.
    fn eval(&mut self, vars: &[&[f32]], params: &[f32], out: &mut [&mut [Self::Value]]);

    /// [`BulkEvaluator::eval`] across the threads of the current rayon pool, each with its own
    /// copy of the evaluator (run it inside `ThreadPool::install` to choose the threads).
    fn eval_parallel(&self, vars: &[&[f32]], params: &[f32], out: &mut [&mut [Self::Value]]) {
        let n = point_count(vars, out);
        let mut pieces: Vec<Vec<&mut [Self::Value]>> =
            (0..n.div_ceil(PARALLEL_PIECE)).map(|_| Vec::with_capacity(out.len())).collect();
        for o in out.iter_mut() {
            for (piece, part) in pieces.iter_mut().zip(o[..n].chunks_mut(PARALLEL_PIECE)) {
                piece.push(part);
            }
        }
        pieces.into_par_iter().enumerate().for_each_init(
            || self.clone(),
            |eval, (i, mut piece)| {
                let range = i * PARALLEL_PIECE..((i + 1) * PARALLEL_PIECE).min(n);
                let vars: Vec<&[f32]> = vars.iter().map(|v| &v[range.clone()]).collect();
                eval.eval(&vars, params, &mut piece);
            },
        );
    }

    /// How many outputs the tape has.
    fn outputs(&self) -> usize;
}

/// Bounds a tape over boxes, one or [`LANES`](crate::interval::LANES) at a time, remembering the [`Choice`] each step
/// made for each box, and simplifies the tape by those choices.
///
/// The default evaluator runs no tape (no outputs); it is what simplifications are loaded
/// into, reusing its buffers.
pub trait IntervalEvaluator: Clone + Default + Send + Sync {
    fn new(tape: &Tape) -> Self;

    /// Bounds every output over the box `vars` (missing coordinates and parameters are 0, as
    /// in point evaluation), recording each step's choice as lane 0's.
    fn eval(&mut self, vars: &[Interval], params: &[f64]) -> &[Interval];

    /// Bounds every output over each of the boxes (at most [`LANES`](crate::interval::LANES); box `i` is lane `i`,
    /// and lanes past the last box repeat it), recording each step's choices.
    fn eval_lanes(&mut self, boxes: &[&[Interval]], params: &[f64]);

    /// Output `output` of lane `lane` in the last evaluation.
    fn result(&self, lane: usize, output: usize) -> Interval;

    /// The choice of each step for lane `lane` in the last evaluation (`Both` for steps that
    /// choose nothing).
    fn choices(&self, lane: usize) -> impl Iterator<Item = Choice> + '_;

    /// How many steps the last evaluation decided for lane `lane` (so simplifying would
    /// shorten the tape where this is not 0).
    fn decided(&self, lane: usize) -> usize;

    /// How many steps the evaluator runs.
    fn len(&self) -> usize;

    fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Loads into each `simplified` of `targets` (`(lane, simplified)` each, reusing its
    /// buffers) this evaluator's tape simplified by lane `lane`'s choices in the last
    /// evaluation: over that lane's box it computes the same outputs. One pass for all.
    fn simplify_lanes(&self, targets: &mut [(usize, &mut Self)]);

    /// [`IntervalEvaluator::simplify_lanes`] for one lane.
    fn simplify_into(&self, lane: usize, simplified: &mut Self) {
        self.simplify_lanes(&mut [(lane, simplified)]);
    }

    /// The tape lane `lane`'s last evaluation leaves over its box: the same outputs everywhere
    /// in the box, with every decided choice replaced by its operand and what no output needs
    /// removed. It reads the same `vars` and `params` as the original.
    fn simplify(&self, lane: usize) -> Tape {
        let mut simplified = Self::default();
        self.simplify_into(lane, &mut simplified);
        simplified.tape()
    }

    /// Evaluators with the same id run tapes that compute the same outputs everywhere: a
    /// simplification that decided nothing keeps its source's id (so a renderer can reuse what
    /// it built for one tile for the next).
    fn program_id(&self) -> u64;

    /// The tape the evaluator runs.
    fn tape(&self) -> Tape;
}

/// A back end: one evaluator of each kind.
pub trait BackEnd: Send + Sync + 'static {
    type Point: PointEvaluator;
    type Batch: BulkEvaluator<Value = f32>;
    type Gradient: BulkEvaluator<Value = Grad>;
    type Interval: IntervalEvaluator;
}

/// The interpreters of this folder, the back end every caller uses unless it names another.
pub struct Interpreter;

impl BackEnd for Interpreter {
    type Point = PointEval;
    type Batch = BatchEval;
    type Gradient = GradientEval;
    type Interval = IntervalEval;
}

/// Points per task of [`BulkEvaluator::eval_parallel`]: enough chunks that a task's dispatch
/// is negligible, few enough that the work balances across threads.
const PARALLEL_PIECE: usize = 16 * batch::CHUNK;

/// How many points a bulk evaluation evaluates: the length of the shortest slice given.
fn point_count<T>(vars: &[&[f32]], out: &[&mut [T]]) -> usize {
    vars.iter().map(|v| v.len()).chain(out.iter().map(|o| o.len())).min().unwrap_or(0)
}
