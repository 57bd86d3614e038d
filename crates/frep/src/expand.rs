//! Library functions written as IR, so every evaluator (batch, interval, gradient) runs them
//! natively; a function without an expansion becomes a call of its reference implementation.

use crate::ir::{Call, CallArg, Context, NodeId, UnaryOp};
use hyperfun::library::Function;

/// The outputs of one library call (its value, then the items of the arrays it writes, in
/// parameter order, as [`Call::output_count`] counts them) and the condition, if any, under
/// which the call faults (a node that is 1 where the reference implementation returns a fault).
pub struct Expansion {
    pub outputs: Vec<NodeId>,
    pub fault: Option<NodeId>,
}

/// Builds the IR for calling `function` on `args`.
pub fn library_call(ctx: &mut Context, function: &'static Function, args: Vec<CallArg>) -> Expansion {
    opaque_call(ctx, function, args)
}

/// A call of the reference implementation; it faults where its value is NaN.
fn opaque_call(ctx: &mut Context, function: &'static Function, args: Vec<CallArg>) -> Expansion {
    let call = Call { function, args };
    let count = call.output_count() as u32;
    let id = ctx.add_call(call);
    let outputs: Vec<NodeId> = (0..count).map(|i| ctx.call_output(id, i)).collect();
    let fault = ctx.unary(UnaryOp::IsNan, outputs[0]);
    Expansion { outputs, fault: Some(fault) }
}
