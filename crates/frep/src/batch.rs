//! Batch evaluation in f32 over slices of points, the speed-critical evaluator, and the
//! machinery it shares with [`crate::gradient`]: a tape lowered into [`Program`] form
//! (constants folded into register-immediate steps, fresh registers that never alias an
//! operand) and an interpreter that runs each step as one tight loop over a chunk of points,
//! compiled once per instruction set and picked at run time.
//!
//! The f32 meaning of every operation is [`UnaryOp::apply`] and [`BinaryOp::apply`] computed
//! in f32 (the one generic definition of each operation, `crate::float`). Library calls run their f64 reference implementation point
//! by point; a fault gives NaN in all of the call's outputs.

use std::collections::HashMap;
use std::sync::Arc;

use rayon::prelude::*;

use crate::ir::{BinaryOp, UnaryOp};
use crate::tape::{Op, Tape, TapeCall};

/// Points per chunk of batch evaluation. A register is one block of this many lanes: 512
/// amortises each step's dispatch while Prospero's 127 registers (254 KB) stay in L2; 128
/// and 256 measured slower, 1024 the same, 2048 slower (docs/BENCHMARKS.md).
pub const CHUNK: usize = 512;

/// Points per chunk of the evaluators made for small batches ([`BatchEval::for_small_batches`]):
/// a batch of tens of points costs a 64-lane pass over each step rather than a 512-lane one,
/// and the registers of a short tape take a few kilobytes, cheap to make for every little box.
pub const SMALL_CHUNK: usize = 64;

/// Points per task of [`BatchEval::eval_parallel`]: enough chunks that a task's dispatch is
/// negligible, few enough that the work balances across threads.
const PARALLEL_PIECE: usize = 16 * CHUNK;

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

/// One step of a [`Program`]. No step writes a register it reads.
#[derive(Clone, Debug, PartialEq)]
pub(crate) enum Step {
    /// Coordinate `var` of each point.
    Load { out: u32, var: u32 },
    /// Parameter `index`, the same for every point.
    Param { out: u32, index: u32 },
    /// A constant that some step needs in a register.
    Fill { out: u32, value: f32 },
    Unary { out: u32, op: UnaryOp, a: u32 },
    Binary { out: u32, op: BinaryOp, a: u32, b: u32 },
    /// `op(a, imm)`.
    BinaryImm { out: u32, op: BinaryOp, a: u32, imm: f32 },
    /// `op(imm, b)`, for operations that do not commute.
    ImmBinary { out: u32, op: BinaryOp, imm: f32, b: u32 },
    Select { out: u32, c: u32, a: u32, b: u32 },
    /// `calls[call]` of the program; `outputs[k]` receives its output `k` where some step
    /// reads it.
    Call { call: u32, inputs: Vec<CallInput>, outputs: Vec<Option<u32>> },
}

impl Step {
    /// Calls `f` on every register the step reads.
    fn reads(&self, mut f: impl FnMut(u32)) {
        match self {
            Step::Load { .. } | Step::Param { .. } | Step::Fill { .. } => {}
            Step::Unary { a, .. } | Step::BinaryImm { a, .. } => f(*a),
            Step::ImmBinary { b, .. } => f(*b),
            Step::Binary { a, b, .. } => {
                f(*a);
                f(*b);
            }
            Step::Select { c, a, b, .. } => {
                f(*c);
                f(*a);
                f(*b);
            }
            Step::Call { inputs, .. } => inputs.iter().for_each(|i| {
                if let CallInput::Reg(r) = i {
                    f(*r)
                }
            }),
        }
    }

    /// Calls `f` on every register the step writes.
    fn writes(&self, mut f: impl FnMut(u32)) {
        match self {
            Step::Load { out, .. }
            | Step::Param { out, .. }
            | Step::Fill { out, .. }
            | Step::Unary { out, .. }
            | Step::Binary { out, .. }
            | Step::BinaryImm { out, .. }
            | Step::ImmBinary { out, .. }
            | Step::Select { out, .. } => f(*out),
            Step::Call { outputs, .. } => outputs.iter().flatten().for_each(|r| f(*r)),
        }
    }

    /// Renames every register the step reads or writes.
    fn rename(&mut self, name: impl Fn(u32) -> u32) {
        match self {
            Step::Load { out, .. } | Step::Param { out, .. } | Step::Fill { out, .. } => *out = name(*out),
            Step::Unary { out, a, .. } | Step::BinaryImm { out, a, .. } => (*out, *a) = (name(*out), name(*a)),
            Step::ImmBinary { out, b, .. } => (*out, *b) = (name(*out), name(*b)),
            Step::Binary { out, a, b, .. } => (*out, *a, *b) = (name(*out), name(*a), name(*b)),
            Step::Select { out, c, a, b } => (*out, *c, *a, *b) = (name(*out), name(*c), name(*a), name(*b)),
            Step::Call { inputs, outputs, .. } => {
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
pub(crate) struct Program {
    pub steps: Vec<Step>,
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
    steps: Vec<Step>,
    values: u32,
    /// Constants already put in a value, by their bits.
    filled: HashMap<u32, u32>,
}

impl SsaBuilder {
    fn fresh(&mut self) -> u32 {
        self.values += 1;
        self.values - 1
    }

    fn push(&mut self, make: impl FnOnce(u32) -> Step) -> u32 {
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
                let v = self.push(|out| Step::Fill { out, value: c });
                self.filled.insert(c.to_bits(), v);
                v
            }
        }
    }

    fn binary(&mut self, op: BinaryOp, a: Held, b: Held) -> u32 {
        let commutes = op.commutes();
        match (a, b) {
            (Held::Value(a), Held::Const(imm)) => self.push(|out| Step::BinaryImm { out, op, a, imm: imm as f32 }),
            (Held::Const(imm), Held::Value(a)) if commutes => {
                self.push(|out| Step::BinaryImm { out, op, a, imm: imm as f32 })
            }
            (Held::Const(imm), Held::Value(b)) => self.push(|out| Step::ImmBinary { out, op, imm: imm as f32, b }),
            (a, b) => {
                let (a, b) = (self.value(a), self.value(b));
                self.push(|out| Step::Binary { out, op, a, b })
            }
        }
    }
}

impl Program {
    pub(crate) fn lower(tape: &Tape) -> Program {
        let mut ssa = SsaBuilder::default();
        let mut held: Vec<Option<Held>> = vec![None; tape.num_regs];
        // A tape register is always written before it is read; a malformed read gives NaN.
        let get = |held: &[Option<Held>], r: u32| held.get(r as usize).copied().flatten().unwrap_or(Held::Const(f64::NAN));
        for instr in &tape.instrs {
            let result = match instr.op {
                Op::Var(var) => Held::Value(ssa.push(|out| Step::Load { out, var })),
                Op::Param(index) => Held::Value(ssa.push(|out| Step::Param { out, index })),
                Op::Const(c) => Held::Const(c),
                Op::Unary(op, a) => {
                    let a = ssa.value(get(&held, a));
                    Held::Value(ssa.push(|out| Step::Unary { out, op, a }))
                }
                Op::Binary(op, a, b) => Held::Value(ssa.binary(op, get(&held, a), get(&held, b))),
                Op::Select(c, a, b) => {
                    let (c, a, b) = (ssa.value(get(&held, c)), ssa.value(get(&held, a)), ssa.value(get(&held, b)));
                    Held::Value(ssa.push(|out| Step::Select { out, c, a, b }))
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
                    ssa.steps.push(Step::Call { call, inputs, outputs });
                    continue;
                }
            };
            if let Some(slot) = held.get_mut(instr.out as usize) {
                *slot = Some(result);
            }
        }
        let outputs: Vec<u32> = tape.outputs.iter().map(|&r| ssa.value(get(&held, r))).collect();
        let (steps, num_regs, outputs) = allocate(ssa.steps, ssa.values as usize, outputs);
        Program { steps, num_regs, outputs, calls: tape.calls.clone() }
    }
}

/// Gives the single-assignment values registers: a step's outputs are taken before its dead
/// operands are freed, so no step writes a register it reads.
fn allocate(mut steps: Vec<Step>, values: usize, outputs: Vec<u32>) -> (Vec<Step>, usize, Vec<u32>) {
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
/// value with its gradient for [`crate::gradient::GradientEval`].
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
/// `out` (as every [`Step`] guarantees).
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
fn run_chunk_body<T: Lane, const W: usize>(program: &Program, regs: &mut [T], input: ChunkInput) {
    for step in &program.steps {
        match *step {
            Step::Load { out, var } => {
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
            Step::Param { out, index } => {
                let (o, []) = blocks::<T, W, _>(regs, out, []);
                o.fill(T::splat(input.params.get(index as usize).copied().unwrap_or(0.0)));
            }
            Step::Fill { out, value } => {
                let (o, []) = blocks::<T, W, _>(regs, out, []);
                o.fill(T::splat(value));
            }
            Step::Unary { out, op, a } => {
                let (o, [a]) = blocks::<T, W, _>(regs, out, [a]);
                with_unary_fn!(op, T::unary, |f| map1(o, a, f))
            }
            Step::Binary { out, op, a, b } => {
                let (o, [a, b]) = blocks::<T, W, _>(regs, out, [a, b]);
                with_binary_fn!(op, T::binary, |f| map2(o, a, b, f))
            }
            Step::BinaryImm { out, op, a, imm } => {
                let (o, [a]) = blocks::<T, W, _>(regs, out, [a]);
                let imm = T::splat(imm);
                with_binary_fn!(op, T::binary, |f| map1(o, a, |a| f(a, imm)))
            }
            Step::ImmBinary { out, op, imm, b } => {
                let (o, [b]) = blocks::<T, W, _>(regs, out, [b]);
                let imm = T::splat(imm);
                with_binary_fn!(op, T::binary, |f| map1(o, b, |b| f(imm, b)))
            }
            Step::Select { out, c, a, b } => {
                let (o, [c, a, b]) = blocks::<T, W, _>(regs, out, [c, a, b]);
                for (((o, c), &a), &b) in o.iter_mut().zip(c).zip(a).zip(b) {
                    *o = if c.is_nonzero() { a } else { b };
                }
            }
            Step::Call { call, ref inputs, ref outputs } => run_call::<T, W>(&program.calls[call as usize], inputs, outputs, regs, input.len),
        }
    }
}

/// A library call, point by point over the first `len` lanes (the rest are zeroed).
fn run_call<T: Lane, const W: usize>(call: &TapeCall, inputs: &[CallInput], outputs: &[Option<u32>], regs: &mut [T], len: usize) {
    for lane in 0..len {
        let result = T::call(call, |k| match inputs.get(k) {
            Some(CallInput::Reg(r)) => block::<T, W>(regs, *r)[lane],
            Some(CallInput::Const(c)) => T::splat(*c),
            None => T::nan(),
        });
        for (k, r) in outputs.iter().enumerate() {
            if let Some(r) = r {
                regs[*r as usize * W + lane] = result.as_ref().and_then(|values| values.get(k).copied()).unwrap_or(T::nan());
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
            if is_x86_feature_detected!("avx512f") && is_x86_feature_detected!("avx2") && is_x86_feature_detected!("fma") {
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
fn run_chunk_avx2<T: Lane, const W: usize>(program: &Program, regs: &mut [T], input: ChunkInput) {
    run_chunk_body::<T, W>(program, regs, input)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f,avx2,fma")]
fn run_chunk_avx512<T: Lane, const W: usize>(program: &Program, regs: &mut [T], input: ChunkInput) {
    run_chunk_body::<T, W>(program, regs, input)
}

fn run_chunk<T: Lane, const W: usize>(isa: Isa, program: &Program, regs: &mut [T], input: ChunkInput) {
    match isa {
        Isa::Baseline => run_chunk_body::<T, W>(program, regs, input),
        // SAFETY: `Isa::detect` found these features on this processor.
        #[cfg(target_arch = "x86_64")]
        Isa::Avx2 => unsafe { run_chunk_avx2::<T, W>(program, regs, input) },
        #[cfg(target_arch = "x86_64")]
        Isa::Avx512 => unsafe { run_chunk_avx512::<T, W>(program, regs, input) },
    }
}

/// How many points a call evaluates: the length of the shortest slice given.
fn point_count<T>(vars: &[&[f32]], out: &[&mut [T]]) -> usize {
    vars.iter().map(|v| v.len()).chain(out.iter().map(|o| o.len())).min().unwrap_or(0)
}

/// The evaluator behind [`BatchEval`] and [`crate::gradient::GradientEval`], generic over
/// what a lane holds.
#[derive(Clone)]
pub(crate) struct ChunkedEval<T> {
    program: Arc<Program>,
    regs: Vec<T>,
    isa: Isa,
    /// Lanes per register: [`CHUNK`] or [`SMALL_CHUNK`].
    width: usize,
}

impl<T: Lane> ChunkedEval<T> {
    /// An evaluator whose registers are `width` lanes: [`CHUNK`] or [`SMALL_CHUNK`].
    pub(crate) fn new(tape: &Tape, width: usize) -> ChunkedEval<T> {
        debug_assert!(width == CHUNK || width == SMALL_CHUNK);
        let program = Program::lower(tape);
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

    pub(crate) fn eval_parallel(&self, vars: &[&[f32]], params: &[f32], out: &mut [&mut [T]]) {
        let n = point_count(vars, out);
        let mut pieces: Vec<Vec<&mut [T]>> = (0..n.div_ceil(PARALLEL_PIECE)).map(|_| Vec::with_capacity(out.len())).collect();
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

    pub(crate) fn outputs(&self) -> usize {
        self.program.outputs.len()
    }
}

/// Evaluates a tape in f32 at many points at once.
///
/// `vars[k]` holds coordinate `k` of each point and `out[j]` receives output `j`. The number
/// of points is the length of the shortest slice given; missing coordinates and parameters
/// read 0, and outputs without a slice are not computed into anything.
#[derive(Clone)]
pub struct BatchEval(ChunkedEval<f32>);

impl BatchEval {
    pub fn new(tape: &Tape) -> BatchEval {
        BatchEval(ChunkedEval::new(tape, CHUNK))
    }

    /// An evaluator for batches of up to a few hundred points, with registers of
    /// [`SMALL_CHUNK`] lanes; the same values as [`BatchEval::new`]'s, bit for bit.
    pub fn for_small_batches(tape: &Tape) -> BatchEval {
        BatchEval(ChunkedEval::new(tape, SMALL_CHUNK))
    }

    pub fn eval(&mut self, vars: &[&[f32]], params: &[f32], out: &mut [&mut [f32]]) {
        self.0.eval(vars, params, out)
    }

    /// [`BatchEval::eval`] across the threads of the current rayon pool, each with its own
    /// copy of the evaluator (run it inside `ThreadPool::install` to choose the threads).
    pub fn eval_parallel(&self, vars: &[&[f32]], params: &[f32], out: &mut [&mut [f32]]) {
        self.0.eval_parallel(vars, params, out)
    }

    /// How many outputs the tape has.
    pub fn outputs(&self) -> usize {
        self.0.outputs()
    }
}

/// Test support shared by the evaluator tests: random points, a case per operation, the
/// shared `.vm` models, and tapes with selects, calls and several outputs.
#[cfg(test)]
pub(crate) mod testing {
    use crate::callee::testing::{Cone, Shift, Sphere, Torus};
    use crate::ir::{BinaryOp, Call, CallArg, Context, NodeId, UnaryOp};
    use crate::tape::Tape;

    pub const UNARY: [UnaryOp; 22] = UnaryOp::ALL;

    pub const BINARY: [BinaryOp; 16] = BinaryOp::ALL;

    /// A small deterministic generator (xorshift64*).
    pub struct Rng(u64);

    impl Rng {
        pub fn new(seed: u64) -> Rng {
            Rng(seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) | 1)
        }

        pub fn next(&mut self) -> u64 {
            self.0 ^= self.0 >> 12;
            self.0 ^= self.0 << 25;
            self.0 ^= self.0 >> 27;
            self.0.wrapping_mul(0x2545_F491_4F6C_DD1D)
        }

        /// Uniform in `lo..hi`, as an f32.
        pub fn uniform(&mut self, lo: f32, hi: f32) -> f32 {
            lo + (hi - lo) * ((self.next() >> 40) as f32 / (1u64 << 24) as f32)
        }

        /// Mostly uniform in -10..10, a quarter of the time a value where operations have
        /// edges: zeros, integers, halves, NaN, infinities.
        pub fn edgy(&mut self) -> f32 {
            const EDGES: [f32; 12] = [0.0, -0.0, 1.0, -1.0, 0.5, -0.5, 2.0, 1e-7, f32::NAN, f32::INFINITY, f32::NEG_INFINITY, -3.0];
            if self.next().is_multiple_of(4) {
                EDGES[(self.next() % EDGES.len() as u64) as usize]
            } else {
                self.uniform(-10.0, 10.0)
            }
        }

        /// `n` points of `dims` coordinates, one vector per coordinate.
        pub fn points(&mut self, dims: usize, n: usize, mut coordinate: impl FnMut(&mut Rng) -> f32) -> Vec<Vec<f32>> {
            (0..dims).map(|_| (0..n).map(|_| coordinate(self)).collect()).collect()
        }
    }

    /// A model of the IR with the outputs to check.
    pub struct Case {
        pub name: String,
        pub ctx: Context,
        pub roots: Vec<NodeId>,
    }

    impl Case {
        pub fn tape(&self) -> Tape {
            Tape::new(&self.ctx, &self.roots)
        }

        /// The reference outputs at one point.
        pub fn expected(&self, point: &[f32], params: &[f32]) -> Vec<f64> {
            let vars: Vec<f64> = point.iter().map(|&v| v as f64).collect();
            let params: Vec<f64> = params.iter().map(|&v| v as f64).collect();
            self.ctx.eval(&self.roots, &vars, &params)
        }

        /// Whether every intermediate value at the point stays in f32's normal range (or is 0,
        /// infinite or NaN), so f32 and f64 can be compared: elsewhere f32 underflows or
        /// overflows where f64 does not, e.g. a soft minimum's `ln(exp(-108))`.
        pub fn f32_comparable(&self, point: &[f32]) -> bool {
            let vars: Vec<f64> = point.iter().map(|&v| v as f64).collect();
            let every: Vec<NodeId> = (0..self.ctx.len() as u32).map(NodeId).collect();
            self.ctx.eval(&every, &vars, &[]).iter().all(|v| {
                let m = v.abs();
                m == 0.0 || !m.is_finite() || (f32::MIN_POSITIVE as f64..=f32::MAX as f64).contains(&m)
            })
        }
    }

    /// Each operation alone on coordinates, and with a constant on either side (the
    /// register-immediate steps).
    pub fn op_cases() -> Vec<Case> {
        let mut cases = Vec::new();
        for op in UNARY {
            let mut ctx = Context::new();
            let x = ctx.var(0);
            let root = ctx.unary(op, x);
            cases.push(Case { name: format!("{op:?}(x)"), ctx, roots: vec![root] });
        }
        for op in BINARY {
            for form in ["x, y", "x, c", "c, x", "x, x"] {
                let mut ctx = Context::new();
                let (x, y, c) = (ctx.var(0), ctx.var(1), ctx.constant(1.75));
                let (a, b) = match form {
                    "x, y" => (x, y),
                    "x, c" => (x, c),
                    "c, x" => (c, x),
                    _ => (x, x),
                };
                let root = ctx.binary(op, a, b);
                cases.push(Case { name: format!("{op:?}({form})"), ctx, roots: vec![root] });
            }
        }
        cases
    }

    /// Selects on computed conditions, with a constant branch.
    pub fn select_case() -> Case {
        let mut ctx = Context::new();
        let (x, y, z) = (ctx.var(0), ctx.var(1), ctx.var(2));
        let lt = ctx.binary(BinaryOp::Lt, x, y);
        let two = ctx.constant(2.0);
        let xx = ctx.binary(BinaryOp::Mul, x, two);
        let yz = ctx.binary(BinaryOp::Add, y, z);
        let inner = ctx.select(lt, xx, yz);
        let half = ctx.constant(0.5);
        let far = ctx.binary(BinaryOp::Lt, half, z);
        let root = ctx.select(far, half, inner);
        Case { name: "select".into(), ctx, roots: vec![root, inner] }
    }

    /// Library calls: `hfSphere` with a constant centre and a parameter radius, `hfShift3D`
    /// writing several outputs, `hfConeZ` with a radius `floor(y)`, which faults where it is
    /// 0, and `hfTorusZ` (not a polynomial); outputs are the call values, arithmetic on them,
    /// and a coordinate.
    pub fn call_case() -> Case {
        let mut ctx = Context::new();
        let p: Vec<NodeId> = (0..3).map(|i| ctx.var(i)).collect();
        let zero = ctx.constant(0.0);
        let r = ctx.param(0);
        let sphere = ctx.add_call(Call {
            callee: &Sphere,
            args: vec![CallArg::Array(p.clone()), CallArg::Array(vec![zero; 3]), CallArg::Real(r)],
        });
        let sphere = ctx.call_output(sphere, 0);
        let d = ctx.constant(0.25);
        let shift = ctx.add_call(Call {
            callee: &Shift,
            args: vec![CallArg::Array(p.clone()), CallArg::Real(d), CallArg::Real(r), CallArg::Real(zero)],
        });
        let moved: Vec<NodeId> = (1..4).map(|k| ctx.call_output(shift, k)).collect();
        let shifted = ctx.binary(BinaryOp::Mul, moved[0], moved[1]);
        let radius = ctx.unary(UnaryOp::Floor, p[1]);
        let cone = ctx.add_call(Call {
            callee: &Cone,
            args: vec![CallArg::Array(moved), CallArg::Array(vec![zero; 3]), CallArg::Real(radius)],
        });
        let cone = ctx.call_output(cone, 0);
        let blend = ctx.binary(BinaryOp::Max, sphere, cone);
        let two = ctx.constant(2.0);
        let torus = ctx.add_call(Call {
            callee: &Torus,
            args: vec![CallArg::Array(p.clone()), CallArg::Array(vec![zero; 3]), CallArg::Real(two), CallArg::Real(r)],
        });
        let torus = ctx.call_output(torus, 0);
        Case { name: "calls".into(), ctx, roots: vec![blend, sphere, shifted, cone, torus, p[2]] }
    }

    /// The shared `.vm` benchmark models, or none (with a message) where they are absent.
    pub fn vm_models() -> Vec<(String, crate::vm::VmModel)> {
        let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../../shared/models/prospero");
        let Ok(entries) = std::fs::read_dir(&dir) else {
            eprintln!("skipping the .vm models: {} is absent", dir.display());
            return Vec::new();
        };
        let mut models: Vec<_> = entries
            .filter_map(|e| e.ok().map(|e| e.path()))
            .filter(|p| p.extension().is_some_and(|e| e == "vm"))
            .map(|p| {
                let text = std::fs::read_to_string(&p).unwrap();
                (p.file_name().unwrap().to_string_lossy().into_owned(), crate::vm::parse(&text).unwrap())
            })
            .collect();
        models.sort_by(|a, b| a.0.cmp(&b.0));
        models
    }

    /// Whether an f32 result matches the f64 reference: both NaN, or within `tolerance`
    /// relative to the reference's magnitude (absolute below 1), after rounding the reference
    /// to f32 (so values past f32's range compare as infinities).
    pub fn close(got: f32, expected: f64, tolerance: f32) -> bool {
        let want = expected as f32;
        if want.is_nan() || got.is_nan() {
            return want.is_nan() && got.is_nan();
        }
        got == want || (got - want).abs() <= tolerance * want.abs().max(1.0)
    }
}

#[cfg(test)]
mod tests {
    use super::testing::*;
    use super::*;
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
        let program = Program::lower(&case.tape());
        assert!(matches!(program.steps.as_slice(), [Step::Load { .. }, Step::ImmBinary { op: BinaryOp::Sub, imm, .. }] if *imm == 1.75));
        let case = &op_cases().into_iter().find(|c| c.name == "Add(c, x)").unwrap();
        let program = Program::lower(&case.tape());
        assert!(matches!(program.steps.as_slice(), [Step::Load { .. }, Step::BinaryImm { op: BinaryOp::Add, .. }]));
    }

    #[test]
    fn no_step_writes_a_register_it_reads() {
        let mut cases = vec![select_case(), call_case()];
        cases.extend(op_cases());
        for case in &cases {
            let program = Program::lower(&case.tape());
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
            let comparable = (0..2000).filter(|&i| case.f32_comparable(&[points[0][i], points[1][i], points[2][i]])).count();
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
        let n = 3 * PARALLEL_PIECE + 7;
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
