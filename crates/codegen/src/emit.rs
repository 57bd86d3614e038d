//! The walk over a lowered program that both back ends share: one declaration per step, in
//! order, with library calls' array arguments set up before the call. An [`Emitter`] says
//! how its language spells each part.

use frep::ir::{BinaryOp, UnaryOp};

use crate::steps::{Arg, Call, Lowered, Step, Value};

/// How a language spells the parts of a step. Call `c`'s value is the variable `c{c}` and
/// its `j`th array argument, where not a shared constant, `c{c}_{j}`.
pub trait Emitter {
    /// The keyword declaring a step's variable.
    const DECLARE: &'static str;
    /// A coordinate, parameter or constant.
    fn leaf(&self, v: Value) -> String;
    fn unary(&mut self, op: UnaryOp, a: &str) -> String;
    fn binary(&mut self, op: BinaryOp, a: &str, b: &str) -> String;
    /// `a` where `c` is not 0, else `b`.
    fn select(&self, c: &str, a: &str, b: &str) -> String;
    /// The name of a shared array of constants, for an argument the function only reads.
    fn constant_array(&mut self, items: &[f64]) -> String;
    /// The declaration of the local array `name` holding `items`.
    fn local_array(&self, name: &str, items: &[String]) -> String;
    fn string(&self, s: &str) -> String;
    /// The statements running `call`, numbered `c`, on the argument texts `args`.
    fn call(&mut self, c: usize, call: &Call, args: &[String]) -> Vec<String>;
    /// Output `source` of call `c`, as [`Call::output_source`] gives it.
    fn output(&self, c: usize, source: Option<(usize, usize)>) -> String;
}

/// The statements computing `lowered`'s steps, and its outputs as operands.
pub fn walk<E: Emitter>(e: &mut E, lowered: &Lowered, compact: bool) -> (Vec<String>, Vec<String>) {
    let v = |e: &E, x: &Value| match *x {
        Value::Step(i) => crate::step_name(lowered, i, compact),
        leaf => e.leaf(leaf),
    };
    let mut body = Vec::new();
    for (i, step) in lowered.steps.iter().enumerate() {
        let expr = match step {
            Step::Unary(op, a) => {
                let a = v(e, a);
                e.unary(*op, &a)
            }
            Step::Binary(op, a, b) => {
                let (a, b) = (v(e, a), v(e, b));
                e.binary(*op, &a, &b)
            }
            Step::Select(c, a, b) => e.select(&v(e, c), &v(e, a), &v(e, b)),
            Step::Call(c) => {
                let call = &lowered.calls[*c];
                let mut args = Vec::new();
                for (j, arg) in call.args.iter().enumerate() {
                    let text = match (arg, arg.constant_items()) {
                        (_, Some(items)) if !call.callee.writes(j) => e.constant_array(&items),
                        (Arg::Array(items), _) => {
                            let items: Vec<String> = items.iter().map(|x| v(e, x)).collect();
                            let array = format!("c{c}_{j}");
                            body.push(e.local_array(&array, &items));
                            array
                        }
                        (Arg::Real(r), _) => v(e, r),
                        (Arg::Str(s), _) => e.string(s),
                    };
                    args.push(text);
                }
                body.extend(e.call(*c, call, &args));
                continue;
            }
            Step::Output { call, k } => e.output(*call, lowered.calls[*call].output_source(*k)),
        };
        let (declare, name) = (E::DECLARE, crate::step_name(lowered, i, compact));
        // Step expressions hold no string, so compact output can drop every space.
        body.push(if compact {
            format!("{declare} {name}={};", expr.replace(' ', ""))
        } else {
            format!("{declare} {name} = {expr};")
        });
    }
    let outputs = lowered.outputs.iter().map(|o| v(e, o)).collect();
    (body, outputs)
}
