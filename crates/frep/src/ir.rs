//! The SSA IR: a DAG of operations on f64 values, hash-consed (common subexpressions are one
//! node) and constant-folded as it is built. Languages are lowered into it (HyperFun by the
//! `lower` crate, `.vm` files by [`crate::vm`]); tapes are made from it. Library functions it
//! does not expand are [`Call`]s of an opaque [`Callee`]. The meaning of every operation is
//! defined here, once, generically over the [`Float`] it is computed in: f64 is the IR's
//! meaning, f32 the batch evaluator's.

use std::collections::HashMap;

use crate::callee::{ArgLayout, Callee};
use crate::float::{bool_value, hf_round, truth, Float};

#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct NodeId(pub u32);

#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct CallId(pub u32);

#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum UnaryOp {
    Neg,
    Abs,
    Square,
    Sqrt,
    Exp,
    Ln,
    Log10,
    Sin,
    Cos,
    Tan,
    Asin,
    Acos,
    Atan,
    Sinh,
    Cosh,
    Tanh,
    Floor,
    Ceil,
    Trunc,
    /// `HF_round`: half up.
    Round,
    /// 1 where |v| < EPS (false), else 0.
    Not,
    /// 1 where v is NaN, else 0.
    IsNan,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum BinaryOp {
    Add,
    Sub,
    Mul,
    /// IEEE division (a language's check of small divisors is a separate fault condition).
    Div,
    Min,
    Max,
    Atan2,
    /// IEEE `powf`.
    Pow,
    /// C `fmod`.
    Mod,
    /// 1 or 0.
    Lt,
    Le,
    /// 1 where |a - b| < EPS, else 0.
    Eq,
    /// 1 where both are true (|v| >= EPS), else 0.
    And,
    Or,
    /// `a + b + sqrt(a² + b²)`: HyperFun's `|`, the R-union with α = 0.
    /// Non-decreasing in each operand (its slopes 1 + a/r and 1 + b/r lie in [0, 2]).
    RUnion,
    /// `a + b - sqrt(a² + b²)`: HyperFun's `&`, the R-intersection with α = 0; `a \ b` is
    /// `a & -b`. Non-decreasing in each operand (slopes 1 - a/r and 1 - b/r).
    RIntersection,
}

/// One operation. `Select(c, a, b)` is `a` where `c` is not 0, else `b`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Node {
    /// The coordinate `x[i + 1]`.
    Var(u32),
    /// The parameter `a[i + 1]`.
    Param(u32),
    Const(f64),
    Unary(UnaryOp, NodeId),
    Binary(BinaryOp, NodeId, NodeId),
    Select(NodeId, NodeId, NodeId),
    /// Output `i` of a library call: 0 is its value, then the items of the arrays it writes,
    /// in parameter order.
    CallOutput(CallId, u32),
}

/// The hashable form of a node: constants by their bits.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
enum Key {
    Var(u32),
    Param(u32),
    Const(u64),
    Unary(UnaryOp, NodeId),
    Binary(BinaryOp, NodeId, NodeId),
    Select(NodeId, NodeId, NodeId),
    CallOutput(CallId, u32),
}

impl Node {
    fn key(&self) -> Key {
        match *self {
            Node::Var(i) => Key::Var(i),
            Node::Param(i) => Key::Param(i),
            Node::Const(v) => Key::Const(v.to_bits()),
            Node::Unary(op, a) => Key::Unary(op, a),
            Node::Binary(op, a, b) => Key::Binary(op, a, b),
            Node::Select(c, a, b) => Key::Select(c, a, b),
            Node::CallOutput(c, i) => Key::CallOutput(c, i),
        }
    }

    /// The nodes this one reads (a call output reads its call's arguments).
    pub fn operands(&self, ctx: &Context) -> Vec<NodeId> {
        match *self {
            Node::Var(_) | Node::Param(_) | Node::Const(_) => Vec::new(),
            Node::Unary(_, a) => vec![a],
            Node::Binary(_, a, b) => vec![a, b],
            Node::Select(c, a, b) => vec![c, a, b],
            Node::CallOutput(call, _) => ctx.call(call).inputs().collect(),
        }
    }
}

/// An argument of a library call: reals and array items are nodes.
#[derive(Clone, Debug, PartialEq, Eq, Hash)]
pub enum CallArg {
    Real(NodeId),
    Array(Vec<NodeId>),
    Str(String),
}

/// A library function the IR does not expand, evaluated by its reference implementation.
#[derive(Clone, Debug)]
pub struct Call {
    pub callee: &'static dyn Callee,
    pub args: Vec<CallArg>,
}

impl Call {
    /// Every node the call reads, in argument order.
    pub fn inputs(&self) -> impl Iterator<Item = NodeId> + '_ {
        self.args
            .iter()
            .flat_map(|a| match a {
                CallArg::Real(n) => std::slice::from_ref(n),
                CallArg::Array(items) => items.as_slice(),
                CallArg::Str(_) => &[],
            })
            .copied()
    }

    /// How many outputs the call has: its value and the items of the arrays it writes.
    pub fn output_count(&self) -> usize {
        1 + self
            .args
            .iter()
            .enumerate()
            .filter(|&(i, _)| self.callee.writes(i))
            .map(|(_, a)| match a {
                CallArg::Array(items) => items.len(),
                _ => 0,
            })
            .sum::<usize>()
    }

    /// The shape of each argument.
    pub fn layout(&self) -> Vec<ArgLayout> {
        self.args
            .iter()
            .map(|a| match a {
                CallArg::Real(_) => ArgLayout::Real,
                CallArg::Array(items) => ArgLayout::Array(items.len()),
                CallArg::Str(s) => ArgLayout::Str(s.clone()),
            })
            .collect()
    }

    /// Runs the reference implementation on argument values; returns every output, or `None`
    /// where the function faults.
    pub fn eval(&self, value: impl Fn(NodeId) -> f64) -> Option<Vec<f64>> {
        let inputs: Vec<NodeId> = self.inputs().collect();
        self.callee.eval(&self.layout(), &|k| value(inputs[k]))
    }
}

/// The DAG under construction.
#[derive(Clone, Debug, Default)]
pub struct Context {
    nodes: Vec<Node>,
    index: HashMap<Key, NodeId>,
    calls: Vec<Call>,
    /// Calls by callee name and arguments (callees of one name are one function).
    call_index: HashMap<(&'static str, Vec<CallArg>), CallId>,
}

impl UnaryOp {
    /// Every unary operation, for tests that cover them all.
    pub const ALL: [UnaryOp; 22] = [
        UnaryOp::Neg,
        UnaryOp::Abs,
        UnaryOp::Square,
        UnaryOp::Sqrt,
        UnaryOp::Exp,
        UnaryOp::Ln,
        UnaryOp::Log10,
        UnaryOp::Sin,
        UnaryOp::Cos,
        UnaryOp::Tan,
        UnaryOp::Asin,
        UnaryOp::Acos,
        UnaryOp::Atan,
        UnaryOp::Sinh,
        UnaryOp::Cosh,
        UnaryOp::Tanh,
        UnaryOp::Floor,
        UnaryOp::Ceil,
        UnaryOp::Trunc,
        UnaryOp::Round,
        UnaryOp::Not,
        UnaryOp::IsNan,
    ];

    #[inline(always)]
    pub fn apply<F: Float>(self, v: F) -> F {
        match self {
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
            UnaryOp::Round => hf_round(v),
            UnaryOp::Not => bool_value(!truth(v)),
            UnaryOp::IsNan => bool_value(v.is_nan()),
        }
    }
}

impl BinaryOp {
    /// Every binary operation, for tests that cover them all.
    pub const ALL: [BinaryOp; 16] = [
        BinaryOp::Add,
        BinaryOp::Sub,
        BinaryOp::Mul,
        BinaryOp::Div,
        BinaryOp::Min,
        BinaryOp::Max,
        BinaryOp::Atan2,
        BinaryOp::Pow,
        BinaryOp::Mod,
        BinaryOp::Lt,
        BinaryOp::Le,
        BinaryOp::Eq,
        BinaryOp::And,
        BinaryOp::Or,
        BinaryOp::RUnion,
        BinaryOp::RIntersection,
    ];

    #[inline(always)]
    pub fn apply<F: Float>(self, a: F, b: F) -> F {
        match self {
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
            BinaryOp::Eq => bool_value((a - b).abs() < F::EPS),
            BinaryOp::And => bool_value(truth(a) && truth(b)),
            BinaryOp::Or => bool_value(truth(a) || truth(b)),
            // The reference's order of operations, so results agree bit for bit.
            BinaryOp::RUnion => a + b + (a * a + b * b).sqrt(),
            BinaryOp::RIntersection => a + b - (a * a + b * b).sqrt(),
        }
    }

    /// Whether `op(a, b)` is `op(b, a)` bit for bit (IEEE `+` and `*` commute).
    pub(crate) fn commutes(self) -> bool {
        matches!(
            self,
            BinaryOp::Add
                | BinaryOp::Mul
                | BinaryOp::Min
                | BinaryOp::Max
                | BinaryOp::Eq
                | BinaryOp::And
                | BinaryOp::Or
                | BinaryOp::RUnion
                | BinaryOp::RIntersection
        )
    }
}

impl Context {
    pub fn new() -> Context {
        Context::default()
    }

    pub fn len(&self) -> usize {
        self.nodes.len()
    }

    pub fn is_empty(&self) -> bool {
        self.nodes.is_empty()
    }

    pub fn node(&self, id: NodeId) -> Node {
        self.nodes[id.0 as usize]
    }

    pub fn call(&self, id: CallId) -> &Call {
        &self.calls[id.0 as usize]
    }

    pub fn calls(&self) -> &[Call] {
        &self.calls
    }

    pub fn constant_value(&self, id: NodeId) -> Option<f64> {
        match self.node(id) {
            Node::Const(v) => Some(v),
            _ => None,
        }
    }

    fn intern(&mut self, node: Node) -> NodeId {
        let key = node.key();
        if let Some(&id) = self.index.get(&key) {
            return id;
        }
        let id = NodeId(self.nodes.len() as u32);
        self.nodes.push(node);
        self.index.insert(key, id);
        id
    }

    pub fn var(&mut self, i: u32) -> NodeId {
        self.intern(Node::Var(i))
    }

    pub fn param(&mut self, i: u32) -> NodeId {
        self.intern(Node::Param(i))
    }

    pub fn constant(&mut self, v: f64) -> NodeId {
        self.intern(Node::Const(v))
    }

    pub fn unary(&mut self, op: UnaryOp, a: NodeId) -> NodeId {
        if let Some(v) = self.constant_value(a) {
            return self.constant(op.apply(v));
        }
        match (op, self.node(a)) {
            (UnaryOp::Neg, Node::Unary(UnaryOp::Neg, inner)) => inner,
            (UnaryOp::Abs, Node::Unary(UnaryOp::Abs | UnaryOp::Square | UnaryOp::Sqrt, _)) => a,
            _ => self.intern(Node::Unary(op, a)),
        }
    }

    pub fn binary(&mut self, op: BinaryOp, a: NodeId, b: NodeId) -> NodeId {
        let (ca, cb) = (self.constant_value(a), self.constant_value(b));
        if let (Some(x), Some(y)) = (ca, cb) {
            return self.constant(op.apply(x, y));
        }
        // Identities that hold for every value, NaN and infinities included.
        match (op, ca, cb) {
            // x + (-0) is x for every x, but x + (+0) turns -0 into +0; x - (+0) is x.
            (BinaryOp::Add, Some(z), _) if z == 0.0 && z.is_sign_negative() => return b,
            (BinaryOp::Add, _, Some(z)) if z == 0.0 && z.is_sign_negative() => return a,
            (BinaryOp::Sub, _, Some(z)) if z == 0.0 && z.is_sign_positive() => return a,
            (BinaryOp::Mul, Some(1.0), _) => return b,
            (BinaryOp::Mul | BinaryOp::Div, _, Some(1.0)) => return a,
            (BinaryOp::Min | BinaryOp::Max, _, _) if a == b => return a,
            (BinaryOp::And, Some(c), _) | (BinaryOp::And, _, Some(c)) if !truth(c) => return self.constant(0.0),
            (BinaryOp::Or, Some(c), _) | (BinaryOp::Or, _, Some(c)) if truth(c) => return self.constant(1.0),
            _ => {}
        }
        let (a, b) = if op.commutes() && b < a { (b, a) } else { (a, b) };
        self.intern(Node::Binary(op, a, b))
    }

    pub fn select(&mut self, c: NodeId, a: NodeId, b: NodeId) -> NodeId {
        if a == b {
            return a;
        }
        match self.constant_value(c) {
            Some(v) if v != 0.0 => a,
            Some(_) => b,
            None => self.intern(Node::Select(c, a, b)),
        }
    }

    /// Adds a library call (identical calls are shared) and returns its id.
    pub fn add_call(&mut self, call: Call) -> CallId {
        let key = (call.callee.name(), call.args.clone());
        if let Some(&id) = self.call_index.get(&key) {
            return id;
        }
        let id = CallId(self.calls.len() as u32);
        self.calls.push(call);
        self.call_index.insert(key, id);
        id
    }

    pub fn call_output(&mut self, call: CallId, i: u32) -> NodeId {
        self.intern(Node::CallOutput(call, i))
    }

    /// Evaluates `roots` in f64 by walking the DAG: the plain meaning of the IR, for tests and
    /// constant evaluation. A faulting call gives NaN outputs.
    pub fn eval(&self, roots: &[NodeId], vars: &[f64], params: &[f64]) -> Vec<f64> {
        let mut values: Vec<Option<f64>> = vec![None; self.nodes.len()];
        let mut call_values: HashMap<CallId, Vec<f64>> = HashMap::new();
        // Nodes only refer to earlier nodes, so one pass in order computes everything needed.
        let needed = self.reachable(roots);
        for (i, node) in self.nodes.iter().enumerate() {
            if !needed[i] {
                continue;
            }
            let get = |n: NodeId| values[n.0 as usize].expect("operand computed");
            let v = match *node {
                Node::Var(k) => vars.get(k as usize).copied().unwrap_or(0.0),
                Node::Param(k) => params.get(k as usize).copied().unwrap_or(0.0),
                Node::Const(v) => v,
                Node::Unary(op, a) => op.apply(get(a)),
                Node::Binary(op, a, b) => op.apply(get(a), get(b)),
                Node::Select(c, a, b) => {
                    if get(c) != 0.0 {
                        get(a)
                    } else {
                        get(b)
                    }
                }
                Node::CallOutput(call, k) => {
                    let outputs = call_values.entry(call).or_insert_with(|| {
                        let c = self.call(call);
                        c.eval(get).unwrap_or_else(|| vec![f64::NAN; c.output_count()])
                    });
                    outputs[k as usize]
                }
            };
            values[i] = Some(v);
        }
        roots.iter().map(|r| values[r.0 as usize].expect("root computed")).collect()
    }

    /// Which nodes the roots depend on.
    pub fn reachable(&self, roots: &[NodeId]) -> Vec<bool> {
        let mut seen = vec![false; self.nodes.len()];
        let mut stack: Vec<NodeId> = roots.to_vec();
        while let Some(n) = stack.pop() {
            if std::mem::replace(&mut seen[n.0 as usize], true) {
                continue;
            }
            stack.extend(self.node(n).operands(self));
        }
        seen
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::callee::testing::Sphere;

    #[test]
    fn common_subexpressions_are_one_node() {
        let mut ctx = Context::new();
        let (x, y) = (ctx.var(0), ctx.var(1));
        let a = ctx.binary(BinaryOp::Add, x, y);
        let b = ctx.binary(BinaryOp::Add, y, x);
        assert_eq!(a, b, "addition commutes");
        let c = ctx.binary(BinaryOp::Sub, x, y);
        let d = ctx.binary(BinaryOp::Sub, y, x);
        assert_ne!(c, d);
    }

    #[test]
    fn constants_fold() {
        let mut ctx = Context::new();
        let two = ctx.constant(2.0);
        let three = ctx.constant(3.0);
        let six = ctx.binary(BinaryOp::Mul, two, three);
        assert_eq!(ctx.constant_value(six), Some(6.0));
        let x = ctx.var(0);
        let zero = ctx.constant(0.0);
        assert_eq!(ctx.binary(BinaryOp::Sub, x, zero), x);
        let minus_zero = ctx.constant(-0.0);
        assert_eq!(ctx.binary(BinaryOp::Add, x, minus_zero), x);
        assert_ne!(ctx.binary(BinaryOp::Add, x, zero), x, "-0 + 0 is +0");
        let one = ctx.constant(1.0);
        assert_eq!(ctx.select(one, x, two), x);
        assert_eq!(ctx.select(zero, x, two), two);
        let n = ctx.unary(UnaryOp::Neg, x);
        assert_eq!(ctx.unary(UnaryOp::Neg, n), x);
    }

    #[test]
    fn eval_walks_the_dag() {
        let mut ctx = Context::new();
        let (x, y) = (ctx.var(0), ctx.var(1));
        let xx = ctx.unary(UnaryOp::Square, x);
        let s = ctx.binary(BinaryOp::Add, xx, y);
        let lt = ctx.binary(BinaryOp::Lt, x, y);
        let sel = ctx.select(lt, x, y);
        assert_eq!(ctx.eval(&[s, sel], &[3.0, 4.0], &[]), vec![13.0, 3.0]);
        assert_eq!(ctx.eval(&[sel], &[5.0, 4.0], &[]), vec![4.0]);
    }

    #[test]
    fn calls_run_the_reference_implementation() {
        let mut ctx = Context::new();
        let p: Vec<NodeId> = (0..3).map(|i| ctx.var(i)).collect();
        let zero = ctx.constant(0.0);
        let r = ctx.constant(2.0);
        let call = ctx.add_call(Call {
            callee: &Sphere,
            args: vec![CallArg::Array(p.clone()), CallArg::Array(vec![zero; 3]), CallArg::Real(r)],
        });
        let again = ctx.add_call(Call {
            callee: &Sphere,
            args: vec![CallArg::Array(p), CallArg::Array(vec![zero; 3]), CallArg::Real(r)],
        });
        assert_eq!(call, again);
        let f = ctx.call_output(call, 0);
        assert_eq!(ctx.eval(&[f], &[1.0, 1.0, 0.0], &[]), vec![2.0]);
        assert_eq!(ctx.call(call).output_count(), 1);
    }
}
