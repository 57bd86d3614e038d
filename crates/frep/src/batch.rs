//! Batch evaluation in f32 over slices of points, the speed-critical evaluator, and the
//! machinery it shares with [`crate::gradient`]: a tape lowered into [`Program`] form
//! (constants folded into register-immediate steps, fresh registers that never alias an
//! operand) and an interpreter that runs each step as one tight loop over a chunk of points,
//! compiled once per instruction set and picked at run time.
//!
//! The f32 meaning of every operation is the f64 one of [`UnaryOp::apply`] and
//! [`BinaryOp::apply`] computed in f32 (`min`/`max` are `f32::min`/`f32::max`, like
//! `f64::min`/`f64::max` there). Library calls run their f64 reference implementation point
//! by point; a fault gives NaN in all of the call's outputs.

use std::collections::HashMap;
use std::sync::Arc;

use rayon::prelude::*;

use crate::ir::{BinaryOp, UnaryOp};
use crate::tape::{Op, Tape, TapeCall};
use hyperfun::library::EPS;

/// Points per chunk of batch evaluation. A register is one block of this many lanes; 256
/// keeps Prospero's live registers in L2 while amortising each step's dispatch (measured
/// against 64..2048 in docs/BENCHMARKS.md).
pub const CHUNK: usize = 256;

/// Points per task of [`BatchEval::eval_parallel`]: enough chunks that a task's dispatch is
/// negligible, few enough that the work balances across threads.
const PARALLEL_PIECE: usize = 16 * CHUNK;

const EPS_F32: f32 = EPS as f32;

fn truth(v: f32) -> bool {
    v.abs() >= EPS_F32
}

fn bool_value(b: bool) -> f32 {
    if b {
        1.0
    } else {
        0.0
    }
}

/// [`UnaryOp::apply`] in f32.
#[inline(always)]
pub(crate) fn unary_f32(op: UnaryOp, v: f32) -> f32 {
    match op {
        UnaryOp::Neg => -v,
        UnaryOp::Abs => v.abs(),
        UnaryOp::Square => v * v,
        UnaryOp::Sqrt => v.sqrt(),
        UnaryOp::Exp => v.exp(),
        UnaryOp::Ln => v.ln(),
        UnaryOp::Log10 => v.log10(),
        UnaryOp::Sin => v.sin(),
        UnaryOp::Cos => v.cos(),
        UnaryOp::Tan => v.tan(),
        UnaryOp::Asin => v.asin(),
        UnaryOp::Acos => v.acos(),
        UnaryOp::Atan => v.atan(),
        UnaryOp::Sinh => v.sinh(),
        UnaryOp::Cosh => v.cosh(),
        UnaryOp::Tanh => v.tanh(),
        UnaryOp::Floor => v.floor(),
        UnaryOp::Ceil => v.ceil(),
        UnaryOp::Trunc => v.trunc(),
        UnaryOp::Round => {
            // `hf_round`: half up.
            let c = v.ceil();
            if c - v > 0.5 {
                c - 1.0
            } else {
                c
            }
        }
        UnaryOp::Not => bool_value(!truth(v)),
        UnaryOp::IsNan => bool_value(v.is_nan()),
    }
}

/// [`BinaryOp::apply`] in f32.
#[inline(always)]
pub(crate) fn binary_f32(op: BinaryOp, a: f32, b: f32) -> f32 {
    match op {
        BinaryOp::Add => a + b,
        BinaryOp::Sub => a - b,
        BinaryOp::Mul => a * b,
        BinaryOp::Div => a / b,
        BinaryOp::Min => a.min(b),
        BinaryOp::Max => a.max(b),
        BinaryOp::Atan2 => a.atan2(b),
        BinaryOp::Pow => a.powf(b),
        BinaryOp::Mod => a % b,
        BinaryOp::Lt => bool_value(a < b),
        BinaryOp::Le => bool_value(a <= b),
        BinaryOp::Eq => bool_value((a - b).abs() < EPS_F32),
        BinaryOp::And => bool_value(truth(a) && truth(b)),
        BinaryOp::Or => bool_value(truth(a) || truth(b)),
    }
}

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
            And Or)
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

/// An input of a library call: a register, or a constant of the tape kept in f64.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) enum CallInput {
    Reg(u32),
    Const(f64),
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
        let commutes = matches!(
            op,
            BinaryOp::Add | BinaryOp::Mul | BinaryOp::Min | BinaryOp::Max | BinaryOp::Eq | BinaryOp::And | BinaryOp::Or
        );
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
                            Held::Const(c) => CallInput::Const(c),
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
        unary_f32(op, a)
    }
    #[inline(always)]
    fn binary(op: BinaryOp, a: f32, b: f32) -> f32 {
        binary_f32(op, a, b)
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

/// The block of register `r`.
fn block<T>(regs: &[T], r: u32) -> &[T] {
    &regs[r as usize * CHUNK..][..CHUNK]
}

/// The block of register `out`, writable, and the blocks of `inputs`, which must differ from
/// `out` (as every [`Step`] guarantees).
#[inline(always)]
fn blocks<T, const K: usize>(regs: &mut [T], out: u32, inputs: [u32; K]) -> (&mut [T], [&[T]; K]) {
    let start = out as usize * CHUNK;
    let (below, rest) = regs.split_at_mut(start);
    let (out_block, above) = rest.split_at_mut(CHUNK);
    let (below, above): (&[T], &[T]) = (below, above);
    let inputs = inputs.map(|r| {
        let at = r as usize * CHUNK;
        debug_assert_ne!(at, start, "a step reads the register it writes");
        if at < start {
            &below[at..][..CHUNK]
        } else {
            &above[at - start - CHUNK..][..CHUNK]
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

/// Runs every step of `program` over one chunk. Lanes past `len` hold zeros in and whatever
/// follows from them out.
#[inline(always)]
fn run_chunk_body<T: Lane>(program: &Program, regs: &mut [T], input: ChunkInput) {
    for step in &program.steps {
        match *step {
            Step::Load { out, var } => {
                let (o, []) = blocks(regs, out, []);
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
                let (o, []) = blocks(regs, out, []);
                o.fill(T::splat(input.params.get(index as usize).copied().unwrap_or(0.0)));
            }
            Step::Fill { out, value } => {
                let (o, []) = blocks(regs, out, []);
                o.fill(T::splat(value));
            }
            Step::Unary { out, op, a } => {
                let (o, [a]) = blocks(regs, out, [a]);
                with_unary_fn!(op, T::unary, |f| map1(o, a, f))
            }
            Step::Binary { out, op, a, b } => {
                let (o, [a, b]) = blocks(regs, out, [a, b]);
                with_binary_fn!(op, T::binary, |f| map2(o, a, b, f))
            }
            Step::BinaryImm { out, op, a, imm } => {
                let (o, [a]) = blocks(regs, out, [a]);
                let imm = T::splat(imm);
                with_binary_fn!(op, T::binary, |f| map1(o, a, |a| f(a, imm)))
            }
            Step::ImmBinary { out, op, imm, b } => {
                let (o, [b]) = blocks(regs, out, [b]);
                let imm = T::splat(imm);
                with_binary_fn!(op, T::binary, |f| map1(o, b, |b| f(imm, b)))
            }
            Step::Select { out, c, a, b } => {
                let (o, [c, a, b]) = blocks(regs, out, [c, a, b]);
                for (((o, c), &a), &b) in o.iter_mut().zip(c).zip(a).zip(b) {
                    *o = if c.is_nonzero() { a } else { b };
                }
            }
            Step::Call { call, ref inputs, ref outputs } => run_call(&program.calls[call as usize], inputs, outputs, regs, input.len),
        }
    }
}

/// A library call, point by point over the first `len` lanes (the rest are zeroed).
fn run_call<T: Lane>(call: &TapeCall, inputs: &[CallInput], outputs: &[Option<u32>], regs: &mut [T], len: usize) {
    for lane in 0..len {
        let result = T::call(call, |k| match inputs.get(k) {
            Some(CallInput::Reg(r)) => block(regs, *r)[lane],
            Some(CallInput::Const(c)) => T::splat(*c as f32),
            None => T::nan(),
        });
        for (k, r) in outputs.iter().enumerate() {
            if let Some(r) = r {
                regs[*r as usize * CHUNK + lane] = result.as_ref().and_then(|values| values.get(k).copied()).unwrap_or(T::nan());
            }
        }
    }
    for r in outputs.iter().flatten() {
        regs[*r as usize * CHUNK + len..][..CHUNK - len].fill(T::default());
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
fn run_chunk_avx2<T: Lane>(program: &Program, regs: &mut [T], input: ChunkInput) {
    run_chunk_body(program, regs, input)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f,avx2,fma")]
fn run_chunk_avx512<T: Lane>(program: &Program, regs: &mut [T], input: ChunkInput) {
    run_chunk_body(program, regs, input)
}

fn run_chunk<T: Lane>(isa: Isa, program: &Program, regs: &mut [T], input: ChunkInput) {
    match isa {
        Isa::Baseline => run_chunk_body(program, regs, input),
        // SAFETY: `Isa::detect` found these features on this processor.
        #[cfg(target_arch = "x86_64")]
        Isa::Avx2 => unsafe { run_chunk_avx2(program, regs, input) },
        #[cfg(target_arch = "x86_64")]
        Isa::Avx512 => unsafe { run_chunk_avx512(program, regs, input) },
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
}

impl<T: Lane> ChunkedEval<T> {
    pub(crate) fn new(tape: &Tape) -> ChunkedEval<T> {
        let program = Program::lower(tape);
        let regs = vec![T::default(); program.num_regs * CHUNK];
        ChunkedEval { program: Arc::new(program), regs, isa: Isa::detect() }
    }

    pub(crate) fn eval(&mut self, vars: &[&[f32]], params: &[f32], out: &mut [&mut [T]]) {
        let n = point_count(vars, out);
        for start in (0..n).step_by(CHUNK) {
            let len = CHUNK.min(n - start);
            run_chunk(self.isa, &self.program, &mut self.regs, ChunkInput { vars, params, start, len });
            for (o, &r) in out.iter_mut().zip(&self.program.outputs) {
                o[start..start + len].copy_from_slice(&block(&self.regs, r)[..len]);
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
        BatchEval(ChunkedEval::new(tape))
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
