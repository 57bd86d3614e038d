//! Library functions written as IR, so every evaluator (batch, interval, gradient) runs them
//! natively; a function without an expansion becomes a call of its reference implementation.
//!
//! Each expansion computes exactly what its reference implementation in
//! `hyperfun::library` computes, operation for operation in the same order (so f64 results
//! agree to the bit), with the reference's branches as selects and its faults as a condition
//! node. Constant arguments fold as the IR is built, so a model with constant parameters gets
//! the branch it takes and no selects or fault flags for conditions it cannot meet.

mod attributes;
mod primitives;
mod transforms;

#[cfg(test)]
mod tests;

use frep::ir::{BinaryOp, Call, CallArg, Context, NodeId, UnaryOp};
use hyperfun::library::{Function, EPS, SENTINEL};

use crate::callee::library_callee;

/// The outputs of one library call (its value, then the items of the arrays it writes, in
/// parameter order, as [`Call::output_count`] counts them) and the condition, if any, under
/// which the call faults (a node that is 1 where the reference implementation returns a fault).
pub struct Expansion {
    pub outputs: Vec<NodeId>,
    pub fault: Option<NodeId>,
}

/// Builds the IR for calling `function` on `args`.
pub fn library_call(ctx: &mut Context, function: &'static Function, args: Vec<CallArg>) -> Expansion {
    EXPANSIONS
        .iter()
        .find(|(name, _)| *name == function.name)
        .and_then(|(_, expand)| expand(ctx, &Args(&args)))
        .unwrap_or_else(|| opaque_call(ctx, function, args))
}

/// A call of the reference implementation; it faults where its value is NaN.
fn opaque_call(ctx: &mut Context, function: &'static Function, args: Vec<CallArg>) -> Expansion {
    let call = Call { callee: library_callee(function), args };
    let count = call.output_count() as u32;
    let id = ctx.add_call(call);
    let outputs: Vec<NodeId> = (0..count).map(|i| ctx.call_output(id, i)).collect();
    let fault = ctx.unary(UnaryOp::IsNan, outputs[0]);
    Expansion { outputs, fault: Some(fault) }
}

/// Builds the expansion of one function, or `None` where the arguments do not have the shape
/// its table entry promises (then the call stays opaque rather than the compiler panicking).
type Expander = fn(&mut Context, &Args) -> Option<Expansion>;

/// Every expanded function by its canonical name; the axis variants pass their axis index.
const EXPANSIONS: &[(&str, Expander)] = &[
    ("hfSphere", primitives::sphere),
    ("hfEllipsoid", primitives::ellipsoid),
    ("hfCylinderX", |c, a| primitives::cylinder(c, a, 0)),
    ("hfCylinderY", |c, a| primitives::cylinder(c, a, 1)),
    ("hfCylinderZ", |c, a| primitives::cylinder(c, a, 2)),
    ("hfEllCylX", |c, a| primitives::elliptic_cylinder(c, a, 0)),
    ("hfEllCylY", |c, a| primitives::elliptic_cylinder(c, a, 1)),
    ("hfEllCylZ", |c, a| primitives::elliptic_cylinder(c, a, 2)),
    ("hfTorusX", |c, a| primitives::torus(c, a, 0)),
    ("hfTorusY", |c, a| primitives::torus(c, a, 1)),
    ("hfTorusZ", |c, a| primitives::torus(c, a, 2)),
    ("hfBlock", primitives::block),
    ("hfConeX", |c, a| primitives::cone(c, a, 0)),
    ("hfConeY", |c, a| primitives::cone(c, a, 1)),
    ("hfConeZ", |c, a| primitives::cone(c, a, 2)),
    ("hfEllConeX", |c, a| primitives::elliptic_cone(c, a, 0)),
    ("hfEllConeY", |c, a| primitives::elliptic_cone(c, a, 1)),
    ("hfEllConeZ", |c, a| primitives::elliptic_cone(c, a, 2)),
    ("hfSuperell", primitives::superellipsoid),
    ("hfBlobby", primitives::blobby),
    ("hfMetaBall", primitives::metaball),
    ("hfSoft", primitives::soft),
    ("hfNoiseG", primitives::noise_g),
    ("hfBlendUni", |c, a| primitives::blend(c, a, BinaryOp::RUnion)),
    ("hfBlendInt", |c, a| primitives::blend(c, a, BinaryOp::RIntersection)),
    ("hfShift3D", transforms::shift),
    ("hfScale3D", transforms::scale),
    ("hfRotate3DX", |c, a| transforms::rotate(c, a, 0)),
    ("hfRotate3DY", |c, a| transforms::rotate(c, a, 1)),
    ("hfRotate3DZ", |c, a| transforms::rotate(c, a, 2)),
    ("hfTwistX", |c, a| transforms::twist(c, a, 0)),
    ("hfTwistY", |c, a| transforms::twist(c, a, 1)),
    ("hfTwistZ", |c, a| transforms::twist(c, a, 2)),
    ("hfStretch3D", transforms::stretch),
    ("hfTaperX", |c, a| transforms::taper(c, a, 0)),
    ("hfTaperY", |c, a| transforms::taper(c, a, 1)),
    ("hfTaperZ", |c, a| transforms::taper(c, a, 2)),
    ("hfSpaceMapCubic", |c, a| transforms::space_map(c, a, transforms::cubic_weight)),
    ("hfSpaceMapExp", |c, a| transforms::space_map(c, a, transforms::exp_weight)),
    ("hfA_SetColor", attributes::set_color),
    ("hfA_SetAttributes", attributes::set_attributes),
    ("hfA_Union", attributes::union),
    ("hfA_Lerp", attributes::lerp),
    ("hfA_Cerp", attributes::lerp),
    ("hfA_Clamp", attributes::clamp),
    ("hfA_Step", attributes::step),
    ("hfA_Pulse", attributes::pulse),
    ("hfA_SmoothStep", attributes::smooth_step),
    ("hfA_Floor", attributes::floor),
    ("hfA_Modulo", attributes::modulo),
    ("hfA_Wave", attributes::wave),
];

/// The arguments of a call, read by kind; `None` for a missing argument or one of another kind.
struct Args<'a>(&'a [CallArg]);

impl<'a> Args<'a> {
    fn real(&self, i: usize) -> Option<NodeId> {
        match self.0.get(i)? {
            CallArg::Real(n) => Some(*n),
            _ => None,
        }
    }

    /// `N` reals from argument `first` on.
    fn reals<const N: usize>(&self, first: usize) -> Option<[NodeId; N]> {
        let mut out = [NodeId(0); N];
        for (k, o) in out.iter_mut().enumerate() {
            *o = self.real(first + k)?;
        }
        Some(out)
    }

    fn array(&self, i: usize) -> Option<&'a [NodeId]> {
        match self.0.get(i)? {
            CallArg::Array(items) => Some(items),
            _ => None,
        }
    }

    /// The first `n` items of array argument `i`, which must have at least that many.
    fn items(&self, i: usize, n: usize) -> Option<&'a [NodeId]> {
        self.array(i).and_then(|items| items.get(..n))
    }

    /// The first three items of array argument `i`: a point.
    fn point(&self, i: usize) -> Option<[NodeId; 3]> {
        let p = self.items(i, 3)?;
        Some([p[0], p[1], p[2]])
    }
}

/// Shorthands for building nodes. Conditions are 0 or 1 (comparisons and their combinations),
/// which lets `and` and `or` drop a constant operand.
trait Build {
    fn num(&mut self, v: f64) -> NodeId;
    fn un(&mut self, op: UnaryOp, a: NodeId) -> NodeId;
    fn bin(&mut self, op: BinaryOp, a: NodeId, b: NodeId) -> NodeId;
    fn when(&mut self, c: NodeId, a: NodeId, b: NodeId) -> NodeId;
    fn truth_of(&self, c: NodeId) -> Option<bool>;

    fn add(&mut self, a: NodeId, b: NodeId) -> NodeId {
        self.bin(BinaryOp::Add, a, b)
    }
    fn sub(&mut self, a: NodeId, b: NodeId) -> NodeId {
        self.bin(BinaryOp::Sub, a, b)
    }
    fn mul(&mut self, a: NodeId, b: NodeId) -> NodeId {
        self.bin(BinaryOp::Mul, a, b)
    }
    fn div(&mut self, a: NodeId, b: NodeId) -> NodeId {
        self.bin(BinaryOp::Div, a, b)
    }
    /// `v * v`, the same value as `Mul(v, v)`.
    fn square(&mut self, v: NodeId) -> NodeId {
        self.un(UnaryOp::Square, v)
    }
    fn sqrt(&mut self, v: NodeId) -> NodeId {
        self.un(UnaryOp::Sqrt, v)
    }
    fn lt(&mut self, a: NodeId, b: NodeId) -> NodeId {
        self.bin(BinaryOp::Lt, a, b)
    }
    fn le(&mut self, a: NodeId, b: NodeId) -> NodeId {
        self.bin(BinaryOp::Le, a, b)
    }
    fn not(&mut self, c: NodeId) -> NodeId {
        self.un(UnaryOp::Not, c)
    }
    /// `c1 && c2`.
    fn and(&mut self, c1: NodeId, c2: NodeId) -> NodeId {
        match (self.truth_of(c1), self.truth_of(c2)) {
            (Some(false), _) | (_, Some(false)) => self.num(0.0),
            (Some(true), _) => c2,
            (_, Some(true)) => c1,
            _ => self.bin(BinaryOp::And, c1, c2),
        }
    }
    /// `c1 || c2`.
    fn or(&mut self, c1: NodeId, c2: NodeId) -> NodeId {
        match (self.truth_of(c1), self.truth_of(c2)) {
            (Some(true), _) | (_, Some(true)) => self.num(1.0),
            (Some(false), _) => c2,
            (_, Some(false)) => c1,
            _ => self.bin(BinaryOp::Or, c1, c2),
        }
    }
    fn all(&mut self, conditions: &[NodeId]) -> NodeId {
        let one = self.num(1.0);
        conditions.iter().fold(one, |all, &c| self.and(all, c))
    }
    fn any(&mut self, conditions: &[NodeId]) -> NodeId {
        let zero = self.num(0.0);
        conditions.iter().fold(zero, |any, &c| self.or(any, c))
    }
    /// `v == 0` exactly (either zero; NaN is not): the reference's test of a divisor it
    /// faults on.
    fn is_zero(&mut self, v: NodeId) -> NodeId {
        let magnitude = self.un(UnaryOp::Abs, v);
        let zero = self.num(0.0);
        self.le(magnitude, zero)
    }
    /// `|v| < EPS`: the reference's test of a parameter it returns the sentinel for.
    fn is_tiny(&mut self, v: NodeId) -> NodeId {
        let magnitude = self.un(UnaryOp::Abs, v);
        let eps = self.num(EPS);
        self.lt(magnitude, eps)
    }
    /// The sentinel where `degenerate`, else `f`.
    fn sentinel_where(&mut self, degenerate: NodeId, f: NodeId) -> NodeId {
        let sentinel = self.num(SENTINEL);
        self.when(degenerate, sentinel, f)
    }
    /// `(1 − t) y1 + t y2`.
    fn lerp(&mut self, t: NodeId, y1: NodeId, y2: NodeId) -> NodeId {
        let one = self.num(1.0);
        let rest = self.sub(one, t);
        let first = self.mul(rest, y1);
        let second = self.mul(t, y2);
        self.add(first, second)
    }
    /// `start op t₁² op t₂² ...`, left to right.
    fn fold_squares(&mut self, start: NodeId, op: BinaryOp, terms: &[NodeId]) -> NodeId {
        terms.iter().fold(start, |f, &t| {
            let t2 = self.square(t);
            self.bin(op, f, t2)
        })
    }
}

impl Build for Context {
    fn num(&mut self, v: f64) -> NodeId {
        self.constant(v)
    }
    fn un(&mut self, op: UnaryOp, a: NodeId) -> NodeId {
        self.unary(op, a)
    }
    fn bin(&mut self, op: BinaryOp, a: NodeId, b: NodeId) -> NodeId {
        self.binary(op, a, b)
    }
    fn when(&mut self, c: NodeId, a: NodeId, b: NodeId) -> NodeId {
        self.select(c, a, b)
    }
    fn truth_of(&self, c: NodeId) -> Option<bool> {
        self.constant_value(c).map(|v| v != 0.0)
    }
}

/// An expansion with the given outputs that faults where `fault` is 1 (no fault node when it
/// folded to 0).
fn expansion(ctx: &Context, outputs: Vec<NodeId>, fault: NodeId) -> Expansion {
    let fault = (ctx.truth_of(fault) != Some(false)).then_some(fault);
    Expansion { outputs, fault }
}

/// An expansion that never faults.
fn infallible(outputs: Vec<NodeId>) -> Option<Expansion> {
    Some(Expansion { outputs, fault: None })
}

/// A function that only returns a value and never faults.
fn value(f: NodeId) -> Option<Expansion> {
    infallible(vec![f])
}

/// The indices of the two axes other than `axis`, in increasing order (the order the
/// reference's formulas use them in).
fn others(axis: usize) -> (usize, usize) {
    match axis {
        0 => (1, 2),
        1 => (0, 2),
        _ => (0, 1),
    }
}
