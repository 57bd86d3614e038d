//! The compiler from a checked HyperFun program to the IR, by symbolic execution of the
//! reference semantics: statements run in order on a frame of symbolic values, control flow
//! that the values decide at compile time is resolved, the rest becomes selects, object calls
//! are inlined, and every runtime fault of the reference interpreter becomes a condition that
//! is ORed into one `fault` output under the path that reaches it. Conditions and indices
//! that no input can change (by their [`Ranges`]) are resolved too, so a point-dependent loop
//! unrolls only as far as some input can still be looping.
//!
//! A compile is bounded: it charges every expression it evaluates and every value it merges
//! to a budget of steps ([`MAX_STEPS`] unless told otherwise), since inlining and unrolling
//! can multiply the work far beyond the size of the IR it makes (the IR shares equal nodes),
//! and it polls a [`Cancel`] token so a caller with a deadline gets its worker back.

use hyperfun::ast::{BinaryOp as HfBinary, CompareOp, LogicOp, UnaryOp as HfUnary};
use hyperfun::checked::{Arg, Expr, ExprKind, Object, Program, Stmt, S};
use hyperfun::library::{Param, EPS};

use frep::ir::{BinaryOp, CallArg, Context, NodeId, UnaryOp};
use frep::model::Model;
use frep::Cancel;
use hyperfun::Span;

use crate::expand::library_call;
use crate::ranges::Ranges;

/// Point-dependent `while` loops are unrolled this many times, or until no input can still be
/// looping; a point still looping after that faults (the reference interpreter allows
/// 10,000,000 steps).
pub const MAX_DYNAMIC_ITERATIONS: usize = 64;
/// The most IR nodes one model may compile to (loops resolved at compile time unroll).
pub const MAX_NODES: usize = 4_000_000;
/// The most items of an array a point-dependent index may address (it becomes a chain of
/// selects over the items its range reaches).
pub const MAX_DYNAMIC_INDEX_ITEMS: usize = 4096;
/// A constant integer exponent up to this multiplies out as the reference does, bit for bit.
const MAX_REPEATED_PRODUCT: f64 = 1024.0;
/// Iterations of all loops resolved at compile time, in all.
pub const MAX_STATIC_ITERATIONS: usize = 1_000_000;
/// Nesting of expressions and inlined object calls, as in the reference interpreter.
pub const MAX_NESTING: usize = 1500;
/// The steps of symbolic execution (expressions evaluated, values merged) one compile may
/// take by default: under a second of work (50 to 70 ns a step), 400 times what the largest
/// example or corpus model takes (the spiral, 22,379 steps), and room for a loop resolved at
/// compile time to run most of its [`MAX_STATIC_ITERATIONS`] on a small body.
pub const MAX_STEPS: u64 = 10_000_000;
/// The token is looked at once every this many steps (a step is well under a microsecond).
const CANCEL_POLL_STEPS: u64 = 4096;

/// How the parameters `a[]` enter the model.
#[derive(Clone, Copy, Debug)]
pub enum Params<'a> {
    /// As tape inputs, so a new value needs no recompilation; control flow that depends on
    /// them becomes selects (and loops unroll up to [`MAX_DYNAMIC_ITERATIONS`]).
    Inputs,
    /// As constants: control flow that depends on them is resolved (missing values are 0).
    Fixed(&'a [f64]),
}

/// Why a program does not compile to IR: it would exceed one of the limits above.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum CompileError {
    /// Its loops and calls unroll to more than [`MAX_NODES`] operations.
    TooManyNodes,
    /// Its loops resolved at compile time run more than [`MAX_STATIC_ITERATIONS`] iterations.
    TooManyIterations,
    /// An array indexed by a point-dependent value has more than [`MAX_DYNAMIC_INDEX_ITEMS`]
    /// items.
    IndexedArrayTooLarge { array: String, size: usize },
    /// Expressions inside object calls nest more than [`MAX_NESTING`] deep.
    NestedTooDeeply,
    /// The compile took more than `limit` steps; it was compiling `object` at `span` (an
    /// expression of that object's source) when it stopped.
    OverBudget { limit: u64, object: String, span: Span },
    /// The caller's token was cancelled (its deadline passed) before the compile ended.
    Cancelled,
}

impl std::fmt::Display for CompileError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            CompileError::TooManyNodes => {
                write!(f, "the model is too large to compile: its loops and calls unroll to more than {MAX_NODES} operations")
            }
            CompileError::TooManyIterations => {
                write!(f, "the model is too large to compile: its loops run more than {MAX_STATIC_ITERATIONS} iterations")
            }
            CompileError::IndexedArrayTooLarge { array, size } => write!(
                f,
                "`{array}` has {size} items, too many to index by a value that changes from point to point (the limit is {MAX_DYNAMIC_INDEX_ITEMS})"
            ),
            CompileError::NestedTooDeeply => f.write_str("the model is nested too deeply to compile (expressions inside object calls)"),
            CompileError::OverBudget { limit, object, .. } => write!(
                f,
                "the model is too large to compile: its loops and object calls take more than {limit} steps of work; it ran out in `{object}`"
            ),
            CompileError::Cancelled => f.write_str("the compile was cancelled (its deadline passed or its caller went away)"),
        }
    }
}

impl std::error::Error for CompileError {}

impl From<frep::Cancelled> for CompileError {
    fn from(_: frep::Cancelled) -> CompileError {
        CompileError::Cancelled
    }
}

/// What one compile may spend: its steps, and a token that stops it.
#[derive(Clone, Debug)]
pub struct Budget {
    pub steps: u64,
    pub cancel: Cancel,
}

impl Default for Budget {
    /// [`MAX_STEPS`], never cancelled.
    fn default() -> Budget {
        Budget { steps: MAX_STEPS, cancel: Cancel::never() }
    }
}

/// Compiles object `object` of `program` with its parameters as tape inputs.
pub fn compile_model(program: &Program, object: usize) -> Result<Model, CompileError> {
    compile_with(program, object, Params::Inputs)
}

/// Compiles object `object` of `program` with its parameters as `params` says, within the
/// default [`Budget`].
pub fn compile_with(program: &Program, object: usize, params: Params) -> Result<Model, CompileError> {
    compile_within(program, object, params, Budget::default())
}

/// Compiles as [`compile_with`] does, stopping with [`CompileError::OverBudget`] past
/// `budget.steps` and with [`CompileError::Cancelled`] once `budget.cancel` is.
pub fn compile_within(program: &Program, object: usize, params: Params, budget: Budget) -> Result<Model, CompileError> {
    budget.cancel.check()?;
    let target = &program.objects[object];
    let mut c = Compiler::new(program, budget);
    let x: Vec<Value> = (0..target.x_dim())
        .map(|i| {
            let node = c.ctx.var(i as u32);
            c.defined(node)
        })
        .collect();
    let a: Vec<Value> = (0..target.a_dim())
        .map(|i| {
            let node = match params {
                Params::Inputs => c.ctx.param(i as u32),
                Params::Fixed(values) => c.ctx.constant(values.get(i).copied().unwrap_or(0.0)),
            };
            c.defined(node)
        })
        .collect();
    // `s` starts at 0 at every point, as in the reference interpreter.
    let zero = c.defined(c.zero);
    let s = vec![zero; target.s_dim()];
    let (f, s) = c.object(object, x, a, s)?;
    let nan = c.ctx.unary(UnaryOp::IsNan, f);
    c.fault_if(nan);
    let mut outputs = vec![f];
    outputs.extend(s.iter().map(|v| v.node));
    outputs.push(c.fault);
    Ok(Model { ctx: c.ctx, outputs, x_dim: target.x_dim(), a_dim: target.a_dim(), s_dim: target.s_dim() })
}

/// A symbolic value, and the condition (1 or 0) under which it has been assigned.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Value {
    node: NodeId,
    assigned: NodeId,
}

#[derive(Clone)]
struct Frame<'p> {
    object: &'p Object,
    vars: Vec<Value>,
    arrays: Vec<Vec<Value>>,
}

impl Frame<'_> {
    /// How many values it holds, variables and array items.
    fn values(&self) -> u64 {
        (self.vars.len() + self.arrays.iter().map(Vec::len).sum::<usize>()) as u64
    }
}

struct Compiler<'p> {
    program: &'p Program,
    ctx: Context,
    /// 1 where the statements compiled so far are reached.
    path: NodeId,
    /// 1 where a fault has happened on the way.
    fault: NodeId,
    zero: NodeId,
    one: NodeId,
    ranges: Ranges,
    static_iterations: usize,
    nesting: usize,
    budget: Budget,
    steps: u64,
}

type Compiled<T> = Result<T, CompileError>;

impl<'p> Compiler<'p> {
    fn new(program: &'p Program, budget: Budget) -> Compiler<'p> {
        let mut ctx = Context::new();
        let zero = ctx.constant(0.0);
        let one = ctx.constant(1.0);
        Compiler {
            program,
            ctx,
            path: one,
            fault: zero,
            zero,
            one,
            ranges: Ranges::new(),
            static_iterations: 0,
            nesting: 0,
            budget,
            steps: 0,
        }
    }

    /// Charges `steps` of work done for `frame`'s object at `span` to the budget, and looks
    /// at the token now and then.
    fn charge(&mut self, frame: &Frame<'p>, span: Span, steps: u64) -> Compiled<()> {
        let before = self.steps;
        self.steps = self.steps.saturating_add(steps);
        if self.steps > self.budget.steps {
            let object = frame.object.name.clone();
            return Err(CompileError::OverBudget { limit: self.budget.steps, object, span });
        }
        if before / CANCEL_POLL_STEPS != self.steps / CANCEL_POLL_STEPS {
            self.budget.cancel.check()?;
        }
        Ok(())
    }

    fn defined(&self, node: NodeId) -> Value {
        Value { node, assigned: self.one }
    }

    fn unset(&self) -> Value {
        Value { node: self.zero, assigned: self.zero }
    }

    fn check_size(&self) -> Compiled<()> {
        if self.ctx.len() > MAX_NODES {
            return Err(CompileError::TooManyNodes);
        }
        Ok(())
    }

    /// Records that the point faults where `cond` holds on the current path.
    fn fault_if(&mut self, cond: NodeId) {
        if cond == self.zero {
            return;
        }
        let reached = if self.path == self.one { cond } else { self.ctx.binary(BinaryOp::And, self.path, cond) };
        self.fault = if self.fault == self.zero { reached } else { self.ctx.binary(BinaryOp::Or, self.fault, reached) };
    }

    fn not(&mut self, v: NodeId) -> NodeId {
        self.ctx.unary(UnaryOp::Not, v)
    }

    /// HyperFun truth, |v| >= EPS, as a 0/1 node.
    fn truth(&mut self, v: NodeId) -> NodeId {
        if self.is_boolean(v) {
            v
        } else {
            let n = self.not(v);
            self.not(n)
        }
    }

    fn is_boolean(&self, v: NodeId) -> bool {
        use frep::ir::Node;
        match self.ctx.node(v) {
            Node::Const(c) => c == 0.0 || c == 1.0,
            Node::Unary(UnaryOp::Not | UnaryOp::IsNan, _) => true,
            Node::Binary(BinaryOp::Lt | BinaryOp::Le | BinaryOp::Eq | BinaryOp::And | BinaryOp::Or, _, _) => true,
            _ => false,
        }
    }

    fn read(&mut self, v: Value) -> NodeId {
        if v.assigned != self.one {
            let unset = self.not(v.assigned);
            self.fault_if(unset);
        }
        v.node
    }

    /// Runs an object on copies of its argument arrays; its value and its `s`.
    fn object(&mut self, index: usize, x: Vec<Value>, a: Vec<Value>, s: Vec<Value>) -> Compiled<(NodeId, Vec<Value>)> {
        let object = &self.program.objects[index];
        let mut arrays = vec![x, a, s];
        arrays.extend(object.arrays[3..].iter().map(|info| vec![self.unset(); info.size]));
        let mut frame = Frame { object, vars: vec![self.unset(); object.vars.len()], arrays };
        self.statements(&mut frame, &object.body)?;
        let f = self.expr(&mut frame, &object.result)?;
        Ok((f, std::mem::take(&mut frame.arrays[S])))
    }

    fn statements(&mut self, frame: &mut Frame<'p>, stmts: &[Stmt]) -> Compiled<()> {
        for stmt in stmts {
            self.statement(frame, stmt)?;
            self.check_size()?;
        }
        Ok(())
    }

    fn statement(&mut self, frame: &mut Frame<'p>, stmt: &Stmt) -> Compiled<()> {
        match stmt {
            Stmt::Assign { var, value } => {
                let v = self.expr(frame, value)?;
                frame.vars[*var] = self.defined(v);
            }
            Stmt::AssignItem { array, index, value } => {
                let v = self.expr(frame, value)?;
                let v = self.defined(v);
                self.write_item(frame, *array, index, v)?;
            }
            Stmt::AssignList { array, items } => {
                for (i, item) in items.iter().enumerate() {
                    let v = self.expr(frame, item)?;
                    frame.arrays[*array][i] = self.defined(v);
                }
            }
            Stmt::CopyArray { array, from, .. } => frame.arrays[*array] = frame.arrays[*from].clone(),
            Stmt::If { cond, then, otherwise } => {
                let v = self.expr(frame, cond)?;
                let c = self.truth(v);
                self.branch(frame, c, cond.span, then, otherwise)?;
            }
            Stmt::While { cond, body, .. } => self.while_loop(frame, cond, body)?,
        }
        Ok(())
    }

    /// Whether the 0/1 condition `c` holds for every input, for none, or for some.
    fn decide(&mut self, c: NodeId) -> Option<bool> {
        self.ranges.decided(&self.ctx, c)
    }

    /// Both branches under their path conditions, then a select of every value they change;
    /// a condition that is the same for every input runs one branch.
    fn branch(
        &mut self,
        frame: &mut Frame<'p>,
        c: NodeId,
        at: Span,
        then: &[Stmt],
        otherwise: &[Stmt],
    ) -> Compiled<()> {
        match self.decide(c) {
            Some(true) => return self.statements(frame, then),
            Some(false) => return self.statements(frame, otherwise),
            None => {}
        }
        // The copy of the frame and the merge visit every value in it.
        self.charge(frame, at, 2 * frame.values())?;
        let outer = self.path;
        let not_c = self.not(c);
        let mut then_frame = frame.clone();
        self.path = self.ctx.binary(BinaryOp::And, outer, c);
        self.statements(&mut then_frame, then)?;
        self.path = self.ctx.binary(BinaryOp::And, outer, not_c);
        self.statements(frame, otherwise)?;
        self.path = outer;
        self.merge(frame, c, &then_frame);
        Ok(())
    }

    /// `frame` becomes `chosen` where `c` holds.
    fn merge(&mut self, frame: &mut Frame<'p>, c: NodeId, chosen: &Frame<'p>) {
        let vars = frame.vars.iter_mut().zip(&chosen.vars);
        let items = frame.arrays.iter_mut().zip(&chosen.arrays).flat_map(|(a, b)| a.iter_mut().zip(b));
        for (mine, theirs) in vars.chain(items) {
            if mine != theirs {
                *mine = Value {
                    node: self.ctx.select(c, theirs.node, mine.node),
                    assigned: self.ctx.select(c, theirs.assigned, mine.assigned),
                };
            }
        }
    }

    /// A loop unrolled as nested branches: after each point-dependent test the body runs on
    /// the state of the points still looping (where, say, `i` is still a constant), and on
    /// the way out each test's state becomes that of the points that went on, where it held.
    fn while_loop(&mut self, frame: &mut Frame<'p>, cond: &Expr, body: &[Stmt]) -> Compiled<()> {
        let outer = self.path;
        let mut tests = Vec::new();
        self.unroll(frame, cond, body, &mut tests)?;
        self.path = outer;
        while let Some(test) = tests.pop() {
            let mut left = test.frame;
            self.merge(&mut left, test.cond, frame);
            *frame = left;
        }
        Ok(())
    }

    /// Runs the loop on `frame` until its condition fails for every input, pushing the
    /// point-dependent tests passed on the way.
    fn unroll(
        &mut self,
        frame: &mut Frame<'p>,
        cond: &Expr,
        body: &[Stmt],
        tests: &mut Vec<LoopTest<'p>>,
    ) -> Compiled<()> {
        loop {
            let v = self.expr(frame, cond)?;
            let c = self.truth(v);
            match self.decide(c) {
                Some(false) => return Ok(()),
                Some(true) => {
                    self.static_iterations += 1;
                    if self.static_iterations > MAX_STATIC_ITERATIONS {
                        return Err(CompileError::TooManyIterations);
                    }
                    self.statements(frame, body)?
                }
                None if tests.len() == MAX_DYNAMIC_ITERATIONS => {
                    // Points still looping fault, as the reference does at its step limit.
                    self.fault_if(c);
                    return Ok(());
                }
                None => {
                    // The copy now and the merge on the way out visit every value.
                    self.charge(frame, cond.span, 2 * frame.values())?;
                    tests.push(LoopTest { frame: frame.clone(), cond: c });
                    self.path = self.ctx.binary(BinaryOp::And, self.path, c);
                    self.statements(frame, body)?;
                }
            }
            self.check_size()?;
        }
    }

    /// The 0-based item `index` designates: a constant position, or a point-dependent one
    /// among the items its range reaches.
    fn index(&mut self, frame: &mut Frame<'p>, array: usize, index: &Expr) -> Compiled<Index> {
        let v = self.expr(frame, index)?;
        let size = frame.arrays[array].len();
        let r = self.ctx.unary(UnaryOp::Round, v);
        if let Some(i) = self.ctx.constant_value(r) {
            if (1.0..=size as f64).contains(&i) {
                return Ok(Index::Known(i as usize - 1));
            }
            let always = self.one;
            self.fault_if(always);
            return Ok(Index::Known(0));
        }
        // `r` is an integer; any value outside 1..=size faults, so only the items in both
        // ranges can be designated.
        let range = self.ranges.of(&self.ctx, r);
        let first = range.lo.ceil().max(1.0) as usize;
        let last = range.hi.floor().min(size as f32) as usize;
        if first > last {
            let always = self.one;
            self.fault_if(always);
            return Ok(Index::Known(0));
        }
        if last - first + 1 > MAX_DYNAMIC_INDEX_ITEMS {
            let array = frame.object.arrays[array].name.clone();
            return Err(CompileError::IndexedArrayTooLarge { array, size });
        }
        // A select per item it may designate.
        self.charge(frame, index.span, (last - first + 1) as u64)?;
        if range.maybe_nan || range.lo < 1.0 || range.hi > size as f32 {
            let one = self.one;
            let size_node = self.ctx.constant(size as f64);
            let below = self.ctx.binary(BinaryOp::Lt, r, one);
            let above = self.ctx.binary(BinaryOp::Lt, size_node, r);
            let nan = self.ctx.unary(UnaryOp::IsNan, r);
            let outside = self.ctx.binary(BinaryOp::Or, below, above);
            let outside = self.ctx.binary(BinaryOp::Or, outside, nan);
            self.fault_if(outside);
        }
        Ok(if first == last { Index::Known(first - 1) } else { Index::Dynamic { r, items: first - 1..last } })
    }

    fn is_item(&mut self, r: NodeId, i: usize) -> NodeId {
        let position = self.ctx.constant(i as f64 + 1.0);
        self.ctx.binary(BinaryOp::Eq, r, position)
    }

    fn write_item(&mut self, frame: &mut Frame<'p>, array: usize, index: &Expr, v: Value) -> Compiled<()> {
        match self.index(frame, array, index)? {
            Index::Known(i) => frame.arrays[array][i] = v,
            Index::Dynamic { r, items } => {
                for i in items {
                    let here = self.is_item(r, i);
                    let old = frame.arrays[array][i];
                    frame.arrays[array][i] = Value {
                        node: self.ctx.select(here, v.node, old.node),
                        assigned: self.ctx.select(here, v.assigned, old.assigned),
                    };
                }
            }
        }
        Ok(())
    }

    fn read_item(&mut self, frame: &mut Frame<'p>, array: usize, index: &Expr) -> Compiled<NodeId> {
        let value = match self.index(frame, array, index)? {
            Index::Known(i) => frame.arrays[array][i],
            Index::Dynamic { r, items } => {
                let reached = frame.arrays[array][items.clone()].to_vec();
                let mut chosen = reached[0];
                for (i, item) in items.zip(&reached).skip(1) {
                    let here = self.is_item(r, i);
                    chosen = Value {
                        node: self.ctx.select(here, item.node, chosen.node),
                        assigned: self.ctx.select(here, item.assigned, chosen.assigned),
                    };
                }
                chosen
            }
        };
        Ok(self.read(value))
    }

    fn expr(&mut self, frame: &mut Frame<'p>, e: &Expr) -> Compiled<NodeId> {
        self.charge(frame, e.span, 1)?;
        self.nesting += 1;
        let result =
            if self.nesting > MAX_NESTING { Err(CompileError::NestedTooDeeply) } else { self.expr_inner(frame, e) };
        self.nesting -= 1;
        result
    }

    fn expr_inner(&mut self, frame: &mut Frame<'p>, e: &Expr) -> Compiled<NodeId> {
        Ok(match &e.kind {
            ExprKind::Const(v) => self.ctx.constant(*v),
            ExprKind::Var(var) => {
                let v = frame.vars[*var];
                self.read(v)
            }
            ExprKind::Item { array, index } => self.read_item(frame, *array, index)?,
            ExprKind::Call { function, args } => {
                if let Some(maths) = MathsFunction::of(function.name) {
                    // Built-ins take reals only; the last argument is evaluated first.
                    let mut values = vec![self.zero; args.len()];
                    for (i, arg) in args.iter().enumerate().rev() {
                        if let Arg::Real(expr) = arg {
                            values[i] = self.expr(frame, expr)?;
                        }
                    }
                    return Ok(self.maths(maths, &values));
                }
                self.library(frame, function, args)?
            }
            ExprKind::ObjectCall { object, x, a, s } => {
                let callee = &self.program.objects[*object];
                let mut callee_s = vec![self.defined(self.zero); callee.s_dim()];
                let common = callee_s.len().min(frame.arrays[*s].len());
                callee_s[..common].copy_from_slice(&frame.arrays[*s][..common]);
                let (xs, as_) = (frame.arrays[*x].clone(), frame.arrays[*a].clone());
                let (v, s_out) = self.object(*object, xs, as_, callee_s)?;
                frame.arrays[*s][..common].copy_from_slice(&s_out[..common]);
                v
            }
            ExprKind::Unary { op, operand } => {
                let v = self.expr(frame, operand)?;
                match op {
                    HfUnary::Neg | HfUnary::Complement => self.ctx.unary(UnaryOp::Neg, v),
                    HfUnary::Plus => v,
                }
            }
            ExprKind::Binary { op, lhs, rhs } => {
                let r = self.expr(frame, rhs)?;
                let l = self.expr(frame, lhs)?;
                self.binary(*op, l, r)
            }
            ExprKind::Compare { op, lhs, rhs } => {
                let r = self.expr(frame, rhs)?;
                let l = self.expr(frame, lhs)?;
                match op {
                    CompareOp::Eq => self.ctx.binary(BinaryOp::Eq, l, r),
                    CompareOp::Ne => {
                        let eq = self.ctx.binary(BinaryOp::Eq, l, r);
                        self.not(eq)
                    }
                    CompareOp::Lt => self.ctx.binary(BinaryOp::Lt, l, r),
                    CompareOp::Gt => self.ctx.binary(BinaryOp::Lt, r, l),
                    CompareOp::Le => self.ctx.binary(BinaryOp::Le, l, r),
                    CompareOp::Ge => self.ctx.binary(BinaryOp::Le, r, l),
                }
            }
            ExprKind::Logic { op, lhs, rhs } => {
                let r = self.expr(frame, rhs)?;
                let l = self.expr(frame, lhs)?;
                let op = match op {
                    LogicOp::And => BinaryOp::And,
                    LogicOp::Or => BinaryOp::Or,
                };
                self.ctx.binary(op, l, r)
            }
            ExprKind::Not(operand) => {
                let v = self.expr(frame, operand)?;
                self.not(v)
            }
        })
    }

    fn binary(&mut self, op: HfBinary, l: NodeId, r: NodeId) -> NodeId {
        match op {
            HfBinary::Add => self.ctx.binary(BinaryOp::Add, l, r),
            HfBinary::Sub => self.ctx.binary(BinaryOp::Sub, l, r),
            HfBinary::Mul => self.ctx.binary(BinaryOp::Mul, l, r),
            HfBinary::Div => {
                let small = self.below_eps(r);
                self.fault_if(small);
                self.ctx.binary(BinaryOp::Div, l, r)
            }
            HfBinary::Pow => self.power(l, r),
            HfBinary::Union => self.ctx.binary(BinaryOp::RUnion, l, r),
            HfBinary::Intersection | HfBinary::Product => self.ctx.binary(BinaryOp::RIntersection, l, r),
            // `l - r - sqrt(l² + r²)` is `l + (-r) - sqrt(l² + (-r)²)` bit for bit.
            HfBinary::Difference => {
                let minus_r = self.ctx.unary(UnaryOp::Neg, r);
                self.ctx.binary(BinaryOp::RIntersection, l, minus_r)
            }
        }
    }

    /// 1 where |v| < EPS.
    fn below_eps(&mut self, v: NodeId) -> NodeId {
        let abs = self.ctx.unary(UnaryOp::Abs, v);
        let eps = self.ctx.constant(EPS);
        self.ctx.binary(BinaryOp::Lt, abs, eps)
    }

    /// `b ^ e` as the original computes it: 0 for a base below EPS, repeated multiplication
    /// for an "integer" exponent, `exp(e ln b)` otherwise (library::power).
    fn power(&mut self, b: NodeId, e: NodeId) -> NodeId {
        let small_base = self.below_eps(b);
        let eps = self.ctx.constant(EPS);
        let e_not_positive = self.ctx.binary(BinaryOp::Le, e, eps);
        let zero_fault = self.ctx.binary(BinaryOp::And, small_base, e_not_positive);
        self.fault_if(zero_fault);

        let integral = match self.ctx.constant_value(e) {
            Some(c) => self.ctx.constant(if c - c.floor() < EPS { 1.0 } else { 0.0 }),
            None => {
                let floor = self.ctx.unary(UnaryOp::Floor, e);
                let frac = self.ctx.binary(BinaryOp::Sub, e, floor);
                self.ctx.binary(BinaryOp::Lt, frac, eps)
            }
        };
        let int_value = match self.ctx.constant_value(e) {
            Some(c) if c - c.floor() < EPS && hyperfun::library::hf_round(c.abs()) <= MAX_REPEATED_PRODUCT => {
                let n = hyperfun::library::hf_round(c.abs()) as usize;
                let mut product = self.one;
                for _ in 0..n {
                    product = self.ctx.binary(BinaryOp::Mul, product, b);
                }
                if c < 0.0 {
                    let one = self.one;
                    self.ctx.binary(BinaryOp::Div, one, product)
                } else {
                    product
                }
            }
            _ => {
                let abs = self.ctx.unary(UnaryOp::Abs, e);
                let n = self.ctx.unary(UnaryOp::Round, abs);
                let p = self.ctx.binary(BinaryOp::Pow, b, n);
                let one = self.one;
                let inverse = self.ctx.binary(BinaryOp::Div, one, p);
                let zero = self.zero;
                let negative = self.ctx.binary(BinaryOp::Lt, e, zero);
                self.ctx.select(negative, inverse, p)
            }
        };
        let real_value = {
            let ln = self.ctx.unary(UnaryOp::Ln, b);
            let product = self.ctx.binary(BinaryOp::Mul, e, ln);
            self.ctx.unary(UnaryOp::Exp, product)
        };
        let zero = self.zero;
        let negative_base = self.ctx.binary(BinaryOp::Lt, b, zero);
        let not_integral = self.not(integral);
        let not_small = self.not(small_base);
        let real_fault = self.ctx.binary(BinaryOp::And, not_integral, negative_base);
        let real_fault = self.ctx.binary(BinaryOp::And, real_fault, not_small);
        self.fault_if(real_fault);
        let value = self.ctx.select(integral, int_value, real_value);
        self.ctx.select(small_base, zero, value)
    }

    fn maths(&mut self, f: MathsFunction, v: &[NodeId]) -> NodeId {
        use MathsFunction as M;
        let zero = self.zero;
        let one = self.one;
        let unary = |c: &mut Self, op| c.ctx.unary(op, v[0]);
        match f {
            M::Sqrt => {
                let negative = self.ctx.binary(BinaryOp::Lt, v[0], zero);
                self.fault_if(negative);
                unary(self, UnaryOp::Sqrt)
            }
            M::Log | M::Logd => {
                let not_positive = self.ctx.binary(BinaryOp::Le, v[0], zero);
                self.fault_if(not_positive);
                unary(self, if f == M::Log { UnaryOp::Ln } else { UnaryOp::Log10 })
            }
            M::Tan => {
                let cos = unary(self, UnaryOp::Cos);
                let pole = self.below_eps(cos);
                self.fault_if(pole);
                unary(self, UnaryOp::Tan)
            }
            M::Asin | M::Acos => {
                let abs = unary(self, UnaryOp::Abs);
                let outside = self.ctx.binary(BinaryOp::Lt, one, abs);
                self.fault_if(outside);
                unary(self, if f == M::Asin { UnaryOp::Asin } else { UnaryOp::Acos })
            }
            M::Unary(op) => unary(self, op),
            M::Sign => {
                let positive = self.ctx.binary(BinaryOp::Lt, zero, v[0]);
                let negative = self.ctx.binary(BinaryOp::Lt, v[0], zero);
                let minus_one = self.ctx.constant(-1.0);
                let not_positive = self.ctx.select(negative, minus_one, zero);
                self.ctx.select(positive, one, not_positive)
            }
            M::Frac => {
                let t = unary(self, UnaryOp::Trunc);
                self.ctx.binary(BinaryOp::Sub, v[0], t)
            }
            M::Mod => {
                let a = self.ctx.unary(UnaryOp::Round, v[0]);
                let b = self.ctx.unary(UnaryOp::Round, v[1]);
                let zero_divisor = self.ctx.binary(BinaryOp::Eq, b, zero);
                self.fault_if(zero_divisor);
                self.ctx.binary(BinaryOp::Mod, a, b)
            }
            M::Binary(op) => self.ctx.binary(op, v[0], v[1]),
        }
    }

    /// A library function: arrays are passed by their items, written arrays take the call's
    /// outputs back, unset items read by the function fault.
    fn library(
        &mut self,
        frame: &mut Frame<'p>,
        function: &'static hyperfun::library::Function,
        args: &[Arg],
    ) -> Compiled<NodeId> {
        let mut call_args = vec![CallArg::Real(self.zero); args.len()];
        for (i, arg) in args.iter().enumerate().rev() {
            call_args[i] = match arg {
                Arg::Real(expr) => CallArg::Real(self.expr(frame, expr)?),
                Arg::Str(s) => CallArg::Str(s.clone()),
                Arg::Array(slot) => {
                    let items = frame.arrays[*slot].clone();
                    let nodes = if function.params[i] == Param::ArrayOut {
                        items.iter().map(|v| v.node).collect()
                    } else {
                        items.iter().map(|v| self.read(*v)).collect()
                    };
                    CallArg::Array(nodes)
                }
            };
        }
        let expansion = library_call(&mut self.ctx, function, call_args);
        if let Some(fault) = expansion.fault {
            self.fault_if(fault);
        }
        let mut outputs = expansion.outputs[1..].iter();
        for (arg, param) in args.iter().zip(function.params) {
            if let (Arg::Array(slot), true) = (arg, param.writes()) {
                for item in 0..frame.arrays[*slot].len() {
                    // Every expansion has an output per written item (expand's tests check it).
                    let node = *outputs.next().expect("an expansion's outputs include every written item");
                    frame.arrays[*slot][item] = self.defined(node);
                }
            }
        }
        Ok(expansion.outputs[0])
    }
}

enum Index {
    Known(usize),
    /// The item `r - 1`, one of `items`.
    Dynamic {
        r: NodeId,
        items: std::ops::Range<usize>,
    },
}

/// A point-dependent loop test passed while unrolling: the state before it and the condition.
struct LoopTest<'p> {
    frame: Frame<'p>,
    cond: NodeId,
}

/// Whether calls of the library function `name` compile to IR operations (the built-in maths
/// functions) rather than to a library call.
pub fn is_operation(name: &str) -> bool {
    MathsFunction::of(name).is_some()
}

/// The built-in maths functions, compiled to IR operations with their fault conditions.
#[derive(Clone, Copy, PartialEq, Eq)]
enum MathsFunction {
    Sqrt,
    Log,
    Logd,
    Tan,
    Asin,
    Acos,
    Sign,
    Frac,
    Mod,
    Unary(UnaryOp),
    Binary(BinaryOp),
}

impl MathsFunction {
    fn of(name: &str) -> Option<MathsFunction> {
        use MathsFunction as M;
        Some(match name {
            "sqrt" => M::Sqrt,
            "log" => M::Log,
            "logd" => M::Logd,
            "tan" => M::Tan,
            "asin" => M::Asin,
            "acos" => M::Acos,
            "sign" => M::Sign,
            "frac" => M::Frac,
            "mod" => M::Mod,
            "exp" => M::Unary(UnaryOp::Exp),
            "sin" => M::Unary(UnaryOp::Sin),
            "cos" => M::Unary(UnaryOp::Cos),
            "atan" => M::Unary(UnaryOp::Atan),
            "abs" => M::Unary(UnaryOp::Abs),
            "sinh" => M::Unary(UnaryOp::Sinh),
            "cosh" => M::Unary(UnaryOp::Cosh),
            "tanh" => M::Unary(UnaryOp::Tanh),
            "ceil" => M::Unary(UnaryOp::Ceil),
            "floor" => M::Unary(UnaryOp::Floor),
            "int" => M::Unary(UnaryOp::Trunc),
            "max" => M::Binary(BinaryOp::Max),
            "min" => M::Binary(BinaryOp::Min),
            "atan2" => M::Binary(BinaryOp::Atan2),
            _ => return None,
        })
    }
}
