//! The checked program: every name resolved to a slot, an array, a library function or an
//! earlier object, and every size known. Interpreters and compilers start from here.

use crate::ast::{BinaryOp, CompareOp, LogicOp, UnaryOp};
use crate::diag::Span;
use crate::library::Function;

/// The array slots every object has: its three parameters come first.
pub const X: usize = 0;
pub const A: usize = 1;
pub const S: usize = 2;

#[derive(Clone, Debug)]
pub struct Program {
    /// In file order; an object only calls objects before it.
    pub objects: Vec<Object>,
}

#[derive(Clone, Debug)]
pub struct Object {
    /// As written in the source.
    pub name: String,
    /// `x`, `a`, `s` (implicitly `s[1]` when the header has none), then the declared arrays.
    pub arrays: Vec<ArrayInfo>,
    /// Scalar variables, by slot.
    pub vars: Vec<String>,
    pub body: Vec<Stmt>,
    pub result: Expr,
    pub span: Span,
}

impl Object {
    pub fn x_dim(&self) -> usize {
        self.arrays[X].size
    }

    pub fn a_dim(&self) -> usize {
        self.arrays[A].size
    }

    pub fn s_dim(&self) -> usize {
        self.arrays[S].size
    }
}

#[derive(Clone, Debug, PartialEq, Eq)]
pub struct ArrayInfo {
    pub name: String,
    pub size: usize,
}

#[derive(Clone, Debug)]
pub enum Stmt {
    Assign {
        var: usize,
        value: Expr,
    },
    AssignItem {
        array: usize,
        index: Expr,
        value: Expr,
    },
    /// `arr = [e1, ..., eN];`, evaluated left to right.
    AssignList {
        array: usize,
        items: Vec<Expr>,
    },
    /// `arr = other;` for arrays of one size.
    CopyArray {
        array: usize,
        from: usize,
        span: Span,
    },
    If {
        cond: Expr,
        then: Vec<Stmt>,
        otherwise: Vec<Stmt>,
    },
    While {
        cond: Expr,
        body: Vec<Stmt>,
        span: Span,
    },
}

#[derive(Clone, Debug)]
pub struct Expr {
    pub kind: ExprKind,
    pub span: Span,
}

#[derive(Clone, Debug)]
pub enum ExprKind {
    Const(f64),
    Var(usize),
    Item {
        array: usize,
        index: Box<Expr>,
    },
    Call {
        function: &'static Function,
        args: Vec<Arg>,
    },
    /// A call of an earlier object with the caller's arrays as `x`, `a` and `s`; the callee's
    /// `s` is copied back into the caller's `s` argument.
    ObjectCall {
        object: usize,
        x: usize,
        a: usize,
        s: usize,
    },
    Unary {
        op: UnaryOp,
        operand: Box<Expr>,
    },
    Binary {
        op: BinaryOp,
        lhs: Box<Expr>,
        rhs: Box<Expr>,
    },
    Compare {
        op: CompareOp,
        lhs: Box<Expr>,
        rhs: Box<Expr>,
    },
    Logic {
        op: LogicOp,
        lhs: Box<Expr>,
        rhs: Box<Expr>,
    },
    Not(Box<Expr>),
}

#[derive(Clone, Debug)]
pub enum Arg {
    Real(Expr),
    /// An array slot of the calling object.
    Array(usize),
    Str(String),
}

impl Program {
    /// The object to evaluate: the one named (ignoring case), or by default `my_model`, or
    /// else the first object, as the original does.
    pub fn select(&self, name: Option<&str>) -> Result<usize, NoSuchObject> {
        let find = |n: &str| self.objects.iter().position(|o| o.name.eq_ignore_ascii_case(n));
        match name {
            Some(n) => find(n).ok_or_else(|| NoSuchObject {
                name: n.to_string(),
                defined: self.objects.iter().map(|o| o.name.clone()).collect(),
            }),
            None => Ok(find("my_model").unwrap_or(0)),
        }
    }
}

/// [`Program::select`] was asked for an object the program does not define.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct NoSuchObject {
    pub name: String,
    /// The names of the objects the program defines, in file order.
    pub defined: Vec<String>,
}

impl std::fmt::Display for NoSuchObject {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "no object named `{}`; the file defines {}", self.name, self.defined.join(", "))
    }
}

impl std::error::Error for NoSuchObject {}
