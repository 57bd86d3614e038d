//! A compiled model: the IR of a shape's outputs (`f`, the attributes `s`, and `fault`) and
//! the sizes of its inputs and attributes, as a language's lowering builds it.

use crate::ir::{Context, NodeId};
use crate::tape::Tape;

/// A compiled model: outputs `f`, the attributes `s[1..]`, and `fault`, which is 1 where the
/// source language's semantics report a runtime fault (there `f` and `s` are NaN).
#[derive(Clone, Debug)]
pub struct Model {
    pub ctx: Context,
    pub outputs: Vec<NodeId>,
    /// The sizes of the coordinates `x`, the parameters `a` and the attributes `s`.
    pub x_dim: usize,
    pub a_dim: usize,
    pub s_dim: usize,
}

impl Model {
    pub fn f(&self) -> NodeId {
        self.outputs[0]
    }

    pub fn s(&self) -> &[NodeId] {
        &self.outputs[1..1 + self.s_dim]
    }

    pub fn fault(&self) -> NodeId {
        self.outputs[1 + self.s_dim]
    }

    /// The tape of every output: `f`, then `s`, then `fault`.
    pub fn tape(&self) -> Tape {
        Tape::new(&self.ctx, &self.outputs)
    }

    /// The tape of `f` alone, for meshers and renderers that only need the shape.
    pub fn shape_tape(&self) -> Tape {
        Tape::new(&self.ctx, &[self.f()])
    }
}
