//! The straight-line program both back ends print: the IR nodes some outputs need, in
//! evaluation order, as numbered steps whose operands are other steps, coordinates,
//! parameters or constants (leaves are printed inline, not as steps).

use frep::callee::Callee;
use frep::ir::{BinaryOp, CallArg, Context, Node, NodeId, UnaryOp};

/// An operand as a back end prints it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Value {
    /// Coordinate `x[i + 1]`.
    Var(u32),
    /// Parameter `a[i + 1]`.
    Param(u32),
    Const(f64),
    /// The result of an earlier step.
    Step(usize),
}

/// One argument of a library call, by values.
#[derive(Clone, Debug, PartialEq)]
pub enum Arg {
    Real(Value),
    Array(Vec<Value>),
    Str(String),
}

impl Arg {
    /// The constants of an array whose items are all constants.
    pub fn constant_items(&self) -> Option<Vec<f64>> {
        match self {
            Arg::Array(items) => items
                .iter()
                .map(|v| match v {
                    Value::Const(c) => Some(*c),
                    _ => None,
                })
                .collect(),
            _ => None,
        }
    }
}

#[derive(Clone, Debug)]
pub struct Call {
    pub callee: &'static dyn Callee,
    pub args: Vec<Arg>,
}

impl Call {
    /// Where output `k` (0 the value, then the written arrays' items) comes from: `None` for
    /// the value, else the argument and the item.
    pub fn output_source(&self, k: u32) -> Option<(usize, usize)> {
        let mut rest = (k as usize).checked_sub(1)?;
        for (i, arg) in self.args.iter().enumerate() {
            if let (Arg::Array(items), true) = (arg, self.callee.writes(i)) {
                if rest < items.len() {
                    return Some((i, rest));
                }
                rest -= items.len();
            }
        }
        None
    }
}

#[derive(Clone, Debug)]
pub enum Step {
    Unary(UnaryOp, Value),
    Binary(BinaryOp, Value, Value),
    /// `a` where `c` is not 0, else `b`.
    Select(Value, Value, Value),
    /// Runs `calls[i]`; its outputs are read by `Output` steps.
    Call(usize),
    /// Output `k` of `calls[call]`, as [`Call::output_source`] numbers them.
    Output {
        call: usize,
        k: u32,
    },
}

impl Step {
    /// A short name of what the step computes, for readable variable names.
    pub fn describe(&self, calls: &[Call]) -> String {
        match self {
            Step::Unary(op, _) => format!("{op:?}").to_lowercase(),
            Step::Binary(op, _, _) => format!("{op:?}").to_lowercase(),
            Step::Select(..) => "select".into(),
            Step::Call(i) => calls[*i].callee.name().to_string(),
            Step::Output { call, k } => format!("{}_{k}", calls[*call].callee.name()),
        }
    }
}

/// The steps computing `outputs`.
#[derive(Clone, Debug)]
pub struct Lowered {
    pub steps: Vec<Step>,
    pub calls: Vec<Call>,
    pub outputs: Vec<Value>,
    /// How many coordinates `x` and parameters `a` are read (one more than the largest index).
    pub x_dim: usize,
    pub a_dim: usize,
}

impl Lowered {
    pub fn new(ctx: &Context, roots: &[NodeId]) -> Lowered {
        let needed = ctx.reachable(roots);
        let mut value_of: Vec<Option<Value>> = vec![None; ctx.len()];
        let mut call_of: std::collections::HashMap<u32, usize> = Default::default();
        let mut lowered = Lowered { steps: Vec::new(), calls: Vec::new(), outputs: Vec::new(), x_dim: 0, a_dim: 0 };
        for id in (0..ctx.len() as u32).map(NodeId).filter(|n| needed[n.0 as usize]) {
            // Nodes only refer to earlier nodes, so every operand has its value already.
            let get = |n: NodeId| value_of[n.0 as usize].expect("operands come first");
            let step = match ctx.node(id) {
                Node::Var(k) => {
                    lowered.x_dim = lowered.x_dim.max(k as usize + 1);
                    value_of[id.0 as usize] = Some(Value::Var(k));
                    continue;
                }
                Node::Param(k) => {
                    lowered.a_dim = lowered.a_dim.max(k as usize + 1);
                    value_of[id.0 as usize] = Some(Value::Param(k));
                    continue;
                }
                Node::Const(c) => {
                    value_of[id.0 as usize] = Some(Value::Const(c));
                    continue;
                }
                Node::Unary(op, a) => Step::Unary(op, get(a)),
                Node::Binary(op, a, b) => Step::Binary(op, get(a), get(b)),
                Node::Select(c, a, b) => Step::Select(get(c), get(a), get(b)),
                Node::CallOutput(call, k) => {
                    let index = *call_of.entry(call.0).or_insert_with(|| {
                        let c = ctx.call(call);
                        let args = c
                            .args
                            .iter()
                            .map(|a| match a {
                                CallArg::Real(n) => Arg::Real(get(*n)),
                                CallArg::Array(items) => Arg::Array(items.iter().map(|n| get(*n)).collect()),
                                CallArg::Str(s) => Arg::Str(s.clone()),
                            })
                            .collect();
                        lowered.calls.push(Call { callee: c.callee, args });
                        lowered.steps.push(Step::Call(lowered.calls.len() - 1));
                        lowered.calls.len() - 1
                    });
                    Step::Output { call: index, k }
                }
            };
            lowered.steps.push(step);
            value_of[id.0 as usize] = Some(Value::Step(lowered.steps.len() - 1));
        }
        lowered.outputs = roots.iter().map(|r| value_of[r.0 as usize].expect("roots are reachable")).collect();
        lowered
    }

    /// The names of the library functions called, each once, in order of first use.
    pub fn functions(&self) -> Vec<&'static str> {
        let mut names: Vec<&'static str> = Vec::new();
        for call in &self.calls {
            if !names.contains(&call.callee.name()) {
                names.push(call.callee.name());
            }
        }
        names
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use frep::ir::Call as IrCall;

    #[test]
    fn leaves_are_inline_and_calls_come_before_their_outputs() {
        let mut ctx = Context::new();
        let p: Vec<NodeId> = (0..3).map(|i| ctx.var(i)).collect();
        let k = ctx.param(1);
        let two = ctx.constant(2.0);
        let shift = lower::callee::library_callee(hyperfun::library::lookup("hfShift3D").unwrap());
        let call = ctx.add_call(IrCall {
            callee: shift,
            args: vec![CallArg::Array(p.clone()), CallArg::Real(k), CallArg::Real(two), CallArg::Real(two)],
        });
        let y = ctx.call_output(call, 2);
        let sum = ctx.binary(BinaryOp::Add, y, p[0]);
        let lowered = Lowered::new(&ctx, &[sum, two]);
        assert_eq!(lowered.calls.len(), 1);
        assert!(matches!(lowered.steps[0], Step::Call(0)));
        assert!(matches!(lowered.steps[1], Step::Output { call: 0, k: 2 }));
        assert!(matches!(lowered.steps[2], Step::Binary(BinaryOp::Add, Value::Var(0), Value::Step(1))));
        assert_eq!(lowered.outputs, vec![Value::Step(2), Value::Const(2.0)]);
        assert_eq!((lowered.x_dim, lowered.a_dim), (3, 2));
        assert_eq!(lowered.calls[0].output_source(0), None);
        assert_eq!(lowered.calls[0].output_source(2), Some((0, 1)));
        assert_eq!(lowered.functions(), vec!["hfShift3D"]);
    }
}
