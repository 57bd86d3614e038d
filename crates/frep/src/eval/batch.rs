//! Batch evaluation in f32 over slices of points, the speed-critical evaluator, and the
//! machinery it shares with [`super::gradient`]: a tape lowered into [`BatchProgram`] form
//! (constants folded into register-immediate steps, fresh registers that never alias an
//! operand) and an interpreter that runs each step as one tight loop over a chunk of points,
//! compiled once per instruction set and picked at run time.
//!
//! The f32 meaning of every operation is [`UnaryOp::apply`] and [`BinaryOp::apply`] computed
//! in f32 (the one generic definition of each operation, `crate::float`). Library calls run their f64 reference implementation point
//! by point; a fault gives NaN in all of the call's outputs.

use std::collections::HashMap;
use std::sync::Arc;

use super::{point_count, BulkEvaluator};
use crate::ir::{BinaryOp, UnaryOp};
use crate::tape::{Op, Tape, TapeCall};

/// Points per chunk of batch evaluation. A register is one block of this many lanes: 512
/// amortises each step's dispatch while Prospero's 127 registers (254 KB) stay in L2; 128
/// and 256 measured slower, 1024 the same, 2048 slower (docs/BENCHMARKS.md).
pub const CHUNK: usize = 512;

/// Points per chunk of the evaluators made for small batches ([`BulkEvaluator::for_small_batches`]):
/// a batch of tens of points costs a 64-lane pass over each step rather than a 512-lane one,
/// and the registers of a short tape take a few kilobytes, cheap to make for every little box.
pub const SMALL_CHUNK: usize = 64;

/// Binds `$f` to a closure computing `$apply(op, a)` for the one `op` matched, then evaluates
/// `$body`: the op is a constant inside each arm, so the loop in `$body` is specialised to
/// it rather than dispatching per point.
macro_rules! with_unary_fn {
    ($op:expr, $apply:path, |$f:ident| $body:expr) => {
        with_unary_fn!(@arms $op, $apply, $f, $body, Neg Abs Square Sqrt Exp Ln Log10 Sin Cos Tan
            Asin Acos Atan Sinh Cosh Tanh Floor Ceil Trunc Round Not IsNan)
    };
    (@arms $op:expr, $apply:path, $f:ident, $body:expr, $($name:ident)*) => {
        match $op {
            $(UnaryOp::$name => {
                let $f = |a| $apply(UnaryOp::$name, a);
                $body
            })*
        }
    };
}

/// [`with_unary_fn`] for binary operations.
macro_rules! with_binary_fn {
    ($op:expr, $apply:path, |$f:ident| $body:expr) => {
        with_binary_fn!(@arms $op, $apply, $f, $body, Add Sub Mul Div Min Max Atan2 Pow Mod Lt Le Eq
            And Or RUnion RIntersection)
    };
    (@arms $op:expr, $apply:path, $f:ident, $body:expr, $($name:ident)*) => {
        match $op {
            $(BinaryOp::$name => {
                let $f = |a, b| $apply(BinaryOp::$name, a, b);
                $body
            })*
        }
    };
}

/// An input of a library call: a register, or a constant (needing no register).
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) enum CallInput {
    Reg(u32),
    Const(f32),
}

/// One step of a [`BatchProgram`]. No step writes a register it reads.
#[derive(Clone, Debug, PartialEq)]
pub(crate) enum BatchStep {
    /// Coordinate `var` of each point.
    Load {
        out: u32,
        var: u32,
    },
    /// Parameter `index`, the same for every point.
    Param {
        out: u32,
        index: u32,
    },
    /// A constant that some step needs in a register.
    Fill {
        out: u32,
        value: f32,
    },
    Unary {
        out: u32,
        op: UnaryOp,
        a: u32,
    },
    Binary {
        out: u32,
        op: BinaryOp,
        a: u32,
        b: u32,
    },
    /// `op(a, imm)`.
    BinaryImm {
        out: u32,
        op: BinaryOp,
        a: u32,
        imm: f32,
    },
    /// `op(imm, b)`, for operations that do not commute.
    ImmBinary {
        out: u32,
        op: BinaryOp,
        imm: f32,
        b: u32,
    },
    Select {
        out: u32,
        c: u32,
        a: u32,
        b: u32,
    },
    /// `calls[call]` of the program; `outputs[k]` receives its output `k` where some step
    /// reads it.
    Call {
        call: u32,
        inputs: Vec<CallInput>,
        outputs: Vec<Option<u32>>,
    },
}

impl BatchStep {
    /// Calls `f` on every register the step reads.
    fn reads(&self, mut f: impl FnMut(u32)) {
        match self {
            BatchStep::Load { .. } | BatchStep::Param { .. } | BatchStep::Fill { .. } => {}
            BatchStep::Unary { a, .. } | BatchStep::BinaryImm { a, .. } => f(*a),
            BatchStep::ImmBinary { b, .. } => f(*b),
            BatchStep::Binary { a, b, .. } => {
                f(*a);
                f(*b);
            }
            BatchStep::Select { c, a, b, .. } => {
                f(*c);
                f(*a);
                f(*b);
            }
            BatchStep::Call { inputs, .. } => inputs.iter().for_each(|i| {
                if let CallInput::Reg(r) = i {
                    f(*r)
                }
            }),
        }
    }

    /// Calls `f` on every register the step writes.
    fn writes(&self, mut f: impl FnMut(u32)) {
        match self {
            BatchStep::Load { out, .. }
            | BatchStep::Param { out, .. }
            | BatchStep::Fill { out, .. }
            | BatchStep::Unary { out, .. }
            | BatchStep::Binary { out, .. }
            | BatchStep::BinaryImm { out, .. }
            | BatchStep::ImmBinary { out, .. }
            | BatchStep::Select { out, .. } => f(*out),
            BatchStep::Call { outputs, .. } => outputs.iter().flatten().for_each(|r| f(*r)),
        }
    }

    /// Renames every register the step reads or writes.
    fn rename(&mut self, name: impl Fn(u32) -> u32) {
        match self {
            BatchStep::Load { out, .. } | BatchStep::Param { out, .. } | BatchStep::Fill { out, .. } => {
                *out = name(*out)
            }
            BatchStep::Unary { out, a, .. } | BatchStep::BinaryImm { out, a, .. } => {
                (*out, *a) = (name(*out), name(*a))
            }
            BatchStep::ImmBinary { out, b, .. } => (*out, *b) = (name(*out), name(*b)),
            BatchStep::Binary { out, a, b, .. } => (*out, *a, *b) = (name(*out), name(*a), name(*b)),
            BatchStep::Select { out, c, a, b } => (*out, *c, *a, *b) = (name(*out), name(*c), name(*a), name(*b)),
            BatchStep::Call { inputs, outputs, .. } => {
                for input in inputs.iter_mut() {
                    if let CallInput::Reg(r) = input {
                        *r = name(*r);
                    }
                }
                for r in outputs.iter_mut().flatten() {
                    *r = name(*r);
                }
            }
        }
    }
}

/// A tape lowered for the batch interpreters.
#[derive(Clone, Debug)]
pub(crate) struct BatchProgram {
    pub steps: Vec<BatchStep>,
    pub num_regs: usize,
    /// The register of each output of the tape, in order.
    pub outputs: Vec<u32>,
    pub calls: Vec<TapeCall>,
}

/// What a tape register holds while lowering: a constant not yet in a register, or a value.
#[derive(Clone, Copy)]
enum Held {
    Const(f64),
    Value(u32),
}

/// The first lowering pass: steps over single-assignment values (numbered in creation order).
#[derive(Default)]
struct SsaBuilder {
    steps: Vec<BatchStep>,
    values: u32,
    /// Constants already put in a value, by their bits.
    filled: HashMap<u32, u32>,
}

impl SsaBuilder {
    fn fresh(&mut self) -> u32 {
        self.values += 1;
        self.values - 1
    }

    fn push(&mut self, make: impl FnOnce(u32) -> BatchStep) -> u32 {
        let out = self.fresh();
        self.steps.push(make(out));
        out
    }

    /// The value of `held`, filling a register with it if it is a constant.
    fn value(&mut self, held: Held) -> u32 {
        match held {
            Held::Value(v) => v,
            Held::Const(c) => {
                let c = c as f32;
                if let Some(&v) = self.filled.get(&c.to_bits()) {
                    return v;
                }
                let v = self.push(|out| BatchStep::Fill { out, value: c });
                self.filled.insert(c.to_bits(), v);
                v
            }
        }
    }

    fn binary(&mut self, op: BinaryOp, a: Held, b: Held) -> u32 {
        let commutes = op.commutes();
        match (a, b) {
            (Held::Value(a), Held::Const(imm)) => self.push(|out| BatchStep::BinaryImm { out, op, a, imm: imm as f32 }),
            (Held::Const(imm), Held::Value(a)) if commutes => {
                self.push(|out| BatchStep::BinaryImm { out, op, a, imm: imm as f32 })
            }
            (Held::Const(imm), Held::Value(b)) => self.push(|out| BatchStep::ImmBinary { out, op, imm: imm as f32, b }),
            (a, b) => {
                let (a, b) = (self.value(a), self.value(b));
                self.push(|out| BatchStep::Binary { out, op, a, b })
            }
        }
    }
}

impl BatchProgram {
    pub(crate) fn lower(tape: &Tape) -> BatchProgram {
        let mut ssa = SsaBuilder::default();
        let mut held: Vec<Option<Held>> = vec![None; tape.num_regs];
        // A tape register is always written before it is read; a malformed read gives NaN.
        let get =
            |held: &[Option<Held>], r: u32| held.get(r as usize).copied().flatten().unwrap_or(Held::Const(f64::NAN));
        for instr in &tape.instrs {
            let result = match instr.op {
                Op::Var(var) => Held::Value(ssa.push(|out| BatchStep::Load { out, var })),
                Op::Param(index) => Held::Value(ssa.push(|out| BatchStep::Param { out, index })),
                Op::Const(c) => Held::Const(c),
                Op::Unary(op, a) => {
                    let a = ssa.value(get(&held, a));
                    Held::Value(ssa.push(|out| BatchStep::Unary { out, op, a }))
                }
                Op::Binary(op, a, b) => Held::Value(ssa.binary(op, get(&held, a), get(&held, b))),
                Op::Select(c, a, b) => {
                    let (c, a, b) = (ssa.value(get(&held, c)), ssa.value(get(&held, a)), ssa.value(get(&held, b)));
                    Held::Value(ssa.push(|out| BatchStep::Select { out, c, a, b }))
                }
                Op::Call(call) => {
                    let Some(tape_call) = tape.calls.get(call as usize) else { continue };
                    let inputs = tape_call
                        .inputs
                        .iter()
                        .map(|&r| match get(&held, r) {
                            Held::Const(c) => CallInput::Const(c as f32),
                            Held::Value(v) => CallInput::Reg(v),
                        })
                        .collect();
                    let outputs: Vec<Option<u32>> = tape_call.outputs.iter().map(|o| o.map(|_| ssa.fresh())).collect();
                    for (tape_reg, value) in tape_call.outputs.iter().zip(&outputs) {
                        if let (Some(r), Some(v)) = (tape_reg, value) {
                            if let Some(slot) = held.get_mut(*r as usize) {
                                *slot = Some(Held::Value(*v));
                            }
                        }
                    }
                    ssa.steps.push(BatchStep::Call { call, inputs, outputs });
                    continue;
                }
            };
            if let Some(slot) = held.get_mut(instr.out as usize) {
                *slot = Some(result);
            }
        }
        let outputs: Vec<u32> = tape.outputs.iter().map(|&r| ssa.value(get(&held, r))).collect();
        let (steps, num_regs, outputs) = allocate(ssa.steps, ssa.values as usize, outputs);
        BatchProgram { steps, num_regs, outputs, calls: tape.calls.clone() }
    }
}

/// Gives the single-assignment values registers: a step's outputs are taken before its dead
/// operands are freed, so no step writes a register it reads.
fn allocate(mut steps: Vec<BatchStep>, values: usize, outputs: Vec<u32>) -> (Vec<BatchStep>, usize, Vec<u32>) {
    const LIVE_TO_END: usize = usize::MAX;
    let mut last_read: Vec<Option<usize>> = vec![None; values];
    for (i, step) in steps.iter().enumerate() {
        step.reads(|v| last_read[v as usize] = Some(i));
    }
    for &v in &outputs {
        last_read[v as usize] = Some(LIVE_TO_END);
    }
    let mut reg_of = vec![0u32; values];
    let (mut free, mut high_water): (Vec<u32>, u32) = (Vec::new(), 0);
    let mut dead: Vec<u32> = Vec::new();
    for (i, step) in steps.iter().enumerate() {
        step.writes(|v| {
            reg_of[v as usize] = free.pop().unwrap_or_else(|| {
                high_water += 1;
                high_water - 1
            });
        });
        dead.clear();
        step.reads(|v| {
            if last_read[v as usize] == Some(i) {
                dead.push(reg_of[v as usize]);
            }
        });
        step.writes(|v| {
            if last_read[v as usize].is_none() {
                dead.push(reg_of[v as usize]);
            }
        });
        dead.sort_unstable();
        dead.dedup();
        free.extend_from_slice(&dead);
    }
    for step in &mut steps {
        step.rename(|v| reg_of[v as usize]);
    }
    let outputs = outputs.iter().map(|&v| reg_of[v as usize]).collect();
    (steps, high_water as usize, outputs)
}

/// A value per point that the batch interpreter computes with: f32 for [`BatchEval`], a
/// value with its gradient for [`super::GradientEval`].
pub(crate) trait Lane: Copy + Default + Send + Sync + 'static {
    /// Coordinate `var` with value `v`.
    fn var(v: f32, var: u32) -> Self;
    /// A value that is the same everywhere (a constant or a parameter).
    fn splat(v: f32) -> Self;
    fn unary(op: UnaryOp, a: Self) -> Self;
    fn binary(op: BinaryOp, a: Self, b: Self) -> Self;
    /// Whether `Select` takes its first branch.
    fn is_nonzero(self) -> bool;
    /// Runs a library call at one point: `input(k)` reads its input `k`; returns its outputs,
    /// or `None` where it faults.
    fn call(call: &TapeCall, input: impl Fn(usize) -> Self) -> Option<Vec<Self>>;
    /// The lane a fault leaves.
    fn nan() -> Self;
}

impl Lane for f32 {
    #[inline(always)]
    fn var(v: f32, _: u32) -> f32 {
        v
    }
    #[inline(always)]
    fn splat(v: f32) -> f32 {
        v
    }
    #[inline(always)]
    fn unary(op: UnaryOp, a: f32) -> f32 {
        op.apply(a)
    }
    #[inline(always)]
    fn binary(op: BinaryOp, a: f32, b: f32) -> f32 {
        op.apply(a, b)
    }
    #[inline(always)]
    fn is_nonzero(self) -> bool {
        self != 0.0
    }
    fn call(call: &TapeCall, input: impl Fn(usize) -> f32) -> Option<Vec<f32>> {
        Some(call.eval(|k| input(k) as f64)?.into_iter().map(|v| v as f32).collect())
    }
    fn nan() -> f32 {
        f32::NAN
    }
}

/// The block of register `r`, `W` lanes wide.
fn block<T, const W: usize>(regs: &[T], r: u32) -> &[T] {
    &regs[r as usize * W..][..W]
}

/// The block of register `out`, writable, and the blocks of `inputs`, which must differ from
/// `out` (as every [`BatchStep`] guarantees).
#[inline(always)]
fn blocks<T, const W: usize, const K: usize>(regs: &mut [T], out: u32, inputs: [u32; K]) -> (&mut [T], [&[T]; K]) {
    let start = out as usize * W;
    let (below, rest) = regs.split_at_mut(start);
    let (out_block, above) = rest.split_at_mut(W);
    let (below, above): (&[T], &[T]) = (below, above);
    let inputs = inputs.map(|r| {
        let at = r as usize * W;
        debug_assert_ne!(at, start, "a step reads the register it writes");
        if at < start {
            &below[at..][..W]
        } else {
            &above[at - start - W..][..W]
        }
    });
    (out_block, inputs)
}

#[inline(always)]
fn map1<T: Copy>(out: &mut [T], a: &[T], f: impl Fn(T) -> T) {
    for (o, &a) in out.iter_mut().zip(a) {
        *o = f(a);
    }
}

#[inline(always)]
fn map2<T: Copy>(out: &mut [T], a: &[T], b: &[T], f: impl Fn(T, T) -> T) {
    for ((o, &a), &b) in out.iter_mut().zip(a).zip(b) {
        *o = f(a, b);
    }
}

/// The points of one chunk: lanes `start..start + len` of each coordinate slice.
#[derive(Clone, Copy)]
struct ChunkInput<'a> {
    vars: &'a [&'a [f32]],
    params: &'a [f32],
    start: usize,
    len: usize,
}

/// Runs every step of `program` over one chunk of `W` lanes. Lanes past `len` hold zeros in
/// and whatever follows from them out.
#[inline(always)]
fn run_chunk_body<T: Lane, const W: usize>(program: &BatchProgram, regs: &mut [T], input: ChunkInput) {
    for step in &program.steps {
        match *step {
            BatchStep::Load { out, var } => {
                let (o, []) = blocks::<T, W, _>(regs, out, []);
                let (head, tail) = o.split_at_mut(input.len);
                match input.vars.get(var as usize) {
                    Some(coords) => {
                        for (o, &v) in head.iter_mut().zip(&coords[input.start..][..input.len]) {
                            *o = T::var(v, var);
                        }
                    }
                    None => head.fill(T::var(0.0, var)),
                }
                tail.fill(T::default());
            }
            BatchStep::Param { out, index } => {
                let (o, []) = blocks::<T, W, _>(regs, out, []);
                o.fill(T::splat(input.params.get(index as usize).copied().unwrap_or(0.0)));
            }
            BatchStep::Fill { out, value } => {
                let (o, []) = blocks::<T, W, _>(regs, out, []);
                o.fill(T::splat(value));
            }
            BatchStep::Unary { out, op, a } => {
                let (o, [a]) = blocks::<T, W, _>(regs, out, [a]);
                with_unary_fn!(op, T::unary, |f| map1(o, a, f))
            }
            BatchStep::Binary { out, op, a, b } => {
                let (o, [a, b]) = blocks::<T, W, _>(regs, out, [a, b]);
                with_binary_fn!(op, T::binary, |f| map2(o, a, b, f))
            }
            BatchStep::BinaryImm { out, op, a, imm } => {
                let (o, [a]) = blocks::<T, W, _>(regs, out, [a]);
                let imm = T::splat(imm);
                with_binary_fn!(op, T::binary, |f| map1(o, a, |a| f(a, imm)))
            }
            BatchStep::ImmBinary { out, op, imm, b } => {
                let (o, [b]) = blocks::<T, W, _>(regs, out, [b]);
                let imm = T::splat(imm);
                with_binary_fn!(op, T::binary, |f| map1(o, b, |b| f(imm, b)))
            }
            BatchStep::Select { out, c, a, b } => {
                let (o, [c, a, b]) = blocks::<T, W, _>(regs, out, [c, a, b]);
                for (((o, c), &a), &b) in o.iter_mut().zip(c).zip(a).zip(b) {
                    *o = if c.is_nonzero() { a } else { b };
                }
            }
            BatchStep::Call { call, ref inputs, ref outputs } => {
                run_call::<T, W>(&program.calls[call as usize], inputs, outputs, regs, input.len)
            }
        }
    }
}

/// A library call, point by point over the first `len` lanes (the rest are zeroed).
fn run_call<T: Lane, const W: usize>(
    call: &TapeCall,
    inputs: &[CallInput],
    outputs: &[Option<u32>],
    regs: &mut [T],
    len: usize,
) {
    for lane in 0..len {
        let result = T::call(call, |k| match inputs.get(k) {
            Some(CallInput::Reg(r)) => block::<T, W>(regs, *r)[lane],
            Some(CallInput::Const(c)) => T::splat(*c),
            None => T::nan(),
        });
        for (k, r) in outputs.iter().enumerate() {
            if let Some(r) = r {
                regs[*r as usize * W + lane] =
                    result.as_ref().and_then(|values| values.get(k).copied()).unwrap_or(T::nan());
            }
        }
    }
    for r in outputs.iter().flatten() {
        regs[*r as usize * W + len..][..W - len].fill(T::default());
    }
}

/// The widest vector instructions this processor has, detected once per evaluator.
#[derive(Clone, Copy, Debug)]
enum Isa {
    Baseline,
    #[cfg(target_arch = "x86_64")]
    Avx2,
    #[cfg(target_arch = "x86_64")]
    Avx512,
}

impl Isa {
    fn detect() -> Isa {
        #[cfg(target_arch = "x86_64")]
        {
            if is_x86_feature_detected!("avx512f")
                && is_x86_feature_detected!("avx2")
                && is_x86_feature_detected!("fma")
            {
                return Isa::Avx512;
            }
            if is_x86_feature_detected!("avx2") && is_x86_feature_detected!("fma") {
                return Isa::Avx2;
            }
        }
        Isa::Baseline
    }
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
fn run_chunk_avx2<T: Lane, const W: usize>(program: &BatchProgram, regs: &mut [T], input: ChunkInput) {
    run_chunk_body::<T, W>(program, regs, input)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f,avx2,fma")]
fn run_chunk_avx512<T: Lane, const W: usize>(program: &BatchProgram, regs: &mut [T], input: ChunkInput) {
    run_chunk_body::<T, W>(program, regs, input)
}

fn run_chunk<T: Lane, const W: usize>(isa: Isa, program: &BatchProgram, regs: &mut [T], input: ChunkInput) {
    match isa {
        Isa::Baseline => run_chunk_body::<T, W>(program, regs, input),
        // SAFETY: `Isa::detect` found these features on this processor.
        #[cfg(target_arch = "x86_64")]
        Isa::Avx2 => unsafe { run_chunk_avx2::<T, W>(program, regs, input) },
        #[cfg(target_arch = "x86_64")]
        Isa::Avx512 => unsafe { run_chunk_avx512::<T, W>(program, regs, input) },
    }
}

/// The evaluator behind [`BatchEval`] and [`crate::eval::GradientEval`], generic over what a
/// lane holds.
#[derive(Clone)]
pub(crate) struct ChunkedEval<T> {
    program: Arc<BatchProgram>,
    regs: Vec<T>,
    isa: Isa,
    /// Lanes per register: [`CHUNK`] or [`SMALL_CHUNK`].
    width: usize,
}

impl<T: Lane> ChunkedEval<T> {
    /// An evaluator whose registers are `width` lanes: [`CHUNK`] or [`SMALL_CHUNK`].
    pub(crate) fn new(tape: &Tape, width: usize) -> ChunkedEval<T> {
        debug_assert!(width == CHUNK || width == SMALL_CHUNK);
        let program = BatchProgram::lower(tape);
        let regs = vec![T::default(); program.num_regs * width];
        ChunkedEval { program: Arc::new(program), regs, isa: Isa::detect(), width }
    }

    pub(crate) fn eval(&mut self, vars: &[&[f32]], params: &[f32], out: &mut [&mut [T]]) {
        let n = point_count(vars, out);
        let width = self.width;
        for start in (0..n).step_by(width) {
            let input = ChunkInput { vars, params, start, len: width.min(n - start) };
            if width == CHUNK {
                run_chunk::<T, CHUNK>(self.isa, &self.program, &mut self.regs, input);
            } else {
                run_chunk::<T, SMALL_CHUNK>(self.isa, &self.program, &mut self.regs, input);
            }
            for (o, &r) in out.iter_mut().zip(&self.program.outputs) {
                o[start..start + input.len].copy_from_slice(&self.regs[r as usize * width..][..input.len]);
            }
        }
    }

    pub(crate) fn outputs(&self) -> usize {
        self.program.outputs.len()
    }
}

/// Evaluates a tape in f32 at many points at once, with the conventions of
/// [`BulkEvaluator::eval`].
#[derive(Clone)]
pub struct BatchEval(ChunkedEval<f32>);

impl BulkEvaluator for BatchEval {
    type Value = f32;

    fn new(tape: &Tape) -> BatchEval {
        BatchEval(ChunkedEval::new(tape, CHUNK))
    }

    /// Registers of [`SMALL_CHUNK`] lanes.
    fn for_small_batches(tape: &Tape) -> BatchEval {
        BatchEval(ChunkedEval::new(tape, SMALL_CHUNK))
    }

    fn eval(&mut self, vars: &[&[f32]], params: &[f32], out: &mut [&mut [f32]]) {
        self.0.eval(vars, params, out)
    }

    fn outputs(&self) -> usize {
        self.0.outputs()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::eval::testing::*;
    use crate::ir::Context;

    /// One ulp of f32 and a little: each operation alone on f32 inputs rounds once.
    const OP_TOLERANCE: f32 = 1e-6;
    /// Whole models accumulate rounding through thousands of steps (the worst seen on the
    /// shared models at 20,000 points is 1.6e-6, tanglecube's).
    const MODEL_TOLERANCE: f32 = 1e-5;

    /// Evaluates every output of `tape` at `points` in one batch call.
    fn batch(tape: &Tape, points: &[Vec<f32>], params: &[f32]) -> Vec<Vec<f32>> {
        let n = points.first().map_or(0, Vec::len);
        let mut out = vec![vec![f32::NAN; n]; tape.outputs.len()];
        let vars: Vec<&[f32]> = points.iter().map(Vec::as_slice).collect();
        let mut slices: Vec<&mut [f32]> = out.iter_mut().map(Vec::as_mut_slice).collect();
        BatchEval::new(tape).eval(&vars, params, &mut slices);
        out
    }

    /// Checks every output at every point against `Context::eval`.
    fn check(case: &Case, points: &[Vec<f32>], params: &[f32], tolerance: f32) {
        check_where(case, points, params, tolerance, |_| true);
    }

    /// [`check`] at the points `compare` accepts.
    fn check_where(case: &Case, points: &[Vec<f32>], params: &[f32], tolerance: f32, compare: impl Fn(&[f32]) -> bool) {
        let got = batch(&case.tape(), points, params);
        let n = points.first().map_or(0, Vec::len);
        for i in 0..n {
            let point: Vec<f32> = points.iter().map(|c| c[i]).collect();
            if !compare(&point) {
                continue;
            }
            let expected = case.expected(&point, params);
            for (j, want) in expected.iter().enumerate() {
                assert!(
                    close(got[j][i], *want, tolerance),
                    "{}: output {j} at {point:?}: batch {} but Context::eval {want}",
                    case.name,
                    got[j][i]
                );
            }
        }
    }

    #[test]
    fn every_operation_matches_the_reference() {
        let mut rng = Rng::new(1);
        for case in op_cases() {
            let points = rng.points(2, 3000, Rng::edgy);
            check(&case, &points, &[], OP_TOLERANCE);
        }
    }

    #[test]
    fn constants_become_immediates() {
        let case = &op_cases().into_iter().find(|c| c.name == "Sub(c, x)").unwrap();
        let program = BatchProgram::lower(&case.tape());
        assert!(
            matches!(program.steps.as_slice(), [BatchStep::Load { .. }, BatchStep::ImmBinary { op: BinaryOp::Sub, imm, .. }] if *imm == 1.75)
        );
        let case = &op_cases().into_iter().find(|c| c.name == "Add(c, x)").unwrap();
        let program = BatchProgram::lower(&case.tape());
        assert!(matches!(
            program.steps.as_slice(),
            [BatchStep::Load { .. }, BatchStep::BinaryImm { op: BinaryOp::Add, .. }]
        ));
    }

    #[test]
    fn no_step_writes_a_register_it_reads() {
        let mut cases = vec![select_case(), call_case()];
        cases.extend(op_cases());
        for case in &cases {
            let program = BatchProgram::lower(&case.tape());
            for step in &program.steps {
                let mut reads = Vec::new();
                step.reads(|r| reads.push(r));
                step.writes(|w| assert!(!reads.contains(&w), "{}: {step:?}", case.name));
            }
        }
    }

    #[test]
    fn selects_calls_and_several_outputs() {
        let mut rng = Rng::new(2);
        let points = rng.points(3, 3000, |r| r.uniform(-3.0, 3.0));
        check(&select_case(), &points, &[], OP_TOLERANCE);
        check(&call_case(), &points, &[1.5], OP_TOLERANCE);
        let got = batch(&call_case().tape(), &points, &[1.5]);
        let faults = got[3].iter().filter(|v| v.is_nan()).count();
        assert!(faults > 100 && faults < 2000, "hfConeZ faults where floor(y) = 0: {faults} of 3000");
    }

    #[test]
    fn the_shared_models_match_the_reference() {
        for (name, model) in vm_models() {
            let case = Case { name, ctx: model.ctx, roots: vec![model.root] };
            let mut rng = Rng::new(3);
            let points = rng.points(3, 2000, |r| r.uniform(-1.0, 1.0));
            let comparable =
                (0..2000).filter(|&i| case.f32_comparable(&[points[0][i], points[1][i], points[2][i]])).count();
            // bear.vm's soft minima take exp(-k d) for large k: about half its points go
            // subnormal somewhere; the other models stay in range everywhere.
            assert!(comparable >= 500, "{}: only {comparable} of 2000 points stay in f32's range", case.name);
            check_where(&case, &points, &[], MODEL_TOLERANCE, |p| case.f32_comparable(p));
        }
    }

    #[test]
    fn chunk_edges() {
        let mut rng = Rng::new(4);
        for n in [0, 1, CHUNK - 1, CHUNK, CHUNK + 1, 3 * CHUNK + 5] {
            let points = rng.points(3, n, |r| r.uniform(-3.0, 3.0));
            check(&select_case(), &points, &[], OP_TOLERANCE);
            check(&call_case(), &points, &[0.75], OP_TOLERANCE);
        }
    }

    /// Small-batch evaluators give the 512-lane ones' values bit for bit, across their chunk
    /// edges, for selects, calls, several outputs and the shared models.
    #[test]
    fn small_batches_equal_large() {
        let mut rng = Rng::new(6);
        let mut tapes = vec![(select_case().tape(), 3.0), (call_case().tape(), 3.0)];
        tapes.extend(vm_models().into_iter().map(|(_, m)| (Tape::new(&m.ctx, &[m.root]), 1.0)));
        for (tape, half) in &tapes {
            for n in [1, SMALL_CHUNK - 1, SMALL_CHUNK, SMALL_CHUNK + 1, 3 * SMALL_CHUNK + 5, CHUNK + 3] {
                let points = rng.points(3, n, |r| r.uniform(-half, *half));
                let vars: Vec<&[f32]> = points.iter().map(Vec::as_slice).collect();
                let mut small = vec![vec![0.0f32; n]; tape.outputs.len()];
                let mut slices: Vec<&mut [f32]> = small.iter_mut().map(Vec::as_mut_slice).collect();
                BatchEval::for_small_batches(tape).eval(&vars, &[0.75], &mut slices);
                for (s, l) in small.iter().zip(&batch(tape, &points, &[0.75])) {
                    assert!(s.iter().zip(l).all(|(a, b)| a.to_bits() == b.to_bits()), "{n} points");
                }
            }
        }
    }

    #[test]
    fn parallel_equals_serial() {
        let case = call_case();
        let tape = case.tape();
        let n = 3 * super::super::PARALLEL_PIECE + 7;
        let mut rng = Rng::new(5);
        let points = rng.points(3, n, |r| r.uniform(-3.0, 3.0));
        let vars: Vec<&[f32]> = points.iter().map(Vec::as_slice).collect();
        let mut out = vec![vec![0.0f32; n]; tape.outputs.len()];
        let mut slices: Vec<&mut [f32]> = out.iter_mut().map(Vec::as_mut_slice).collect();
        let pool = rayon::ThreadPoolBuilder::new().num_threads(2).build().unwrap();
        pool.install(|| BatchEval::new(&tape).eval_parallel(&vars, &[1.0], &mut slices));
        let serial = batch(&tape, &points, &[1.0]);
        for (p, s) in out.iter().zip(&serial) {
            assert!(p.iter().zip(s).all(|(a, b)| a.to_bits() == b.to_bits()));
        }
    }

    #[test]
    fn odd_inputs_do_not_panic() {
        // No outputs at all.
        let ctx = Context::new();
        let mut eval = BatchEval::new(&Tape::new(&ctx, &[]));
        eval.eval(&[], &[], &mut []);
        // A constant output, a missing coordinate, a missing parameter, mismatched lengths.
        let mut ctx = Context::new();
        let c = ctx.constant(2.5);
        let z = ctx.var(2);
        let p = ctx.param(3);
        let zp = ctx.binary(BinaryOp::Add, z, p);
        let mut eval = BatchEval::new(&Tape::new(&ctx, &[c, zp]));
        let (x, y) = (vec![1.0f32; 10], vec![2.0f32; 7]);
        let (mut a, mut b) = (vec![0.0f32; 9], vec![0.0f32; 9]);
        eval.eval(&[&x, &y], &[], &mut [&mut a, &mut b]);
        assert_eq!(&a[..7], &[2.5; 7]);
        assert_eq!(&b[..7], &[0.0; 7]);
        assert_eq!(&a[7..], &[0.0; 2], "past the shortest slice nothing is written");
        // Fewer output slices than outputs.
        eval.eval(&[&x], &[1.0, 2.0, 3.0, 4.0], &mut [&mut a]);
        assert_eq!(&a[..], &[2.5; 9]);
    }
}
