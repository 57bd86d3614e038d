//! The syntax tree the parser builds: objects, statements and expressions with spans, names
//! not yet resolved. The checker turns it into a [`crate::checked::Program`].

use crate::diag::Span;

/// A name as written, with its lower-cased form (the language is case-insensitive).
#[derive(Clone, Debug, PartialEq)]
pub struct Ident {
    pub name: String,
    pub text: String,
    pub span: Span,
}

#[derive(Clone, Debug, PartialEq)]
pub struct Program {
    pub objects: Vec<Object>,
}

/// `name(x[N], a[M] [, s[K]]) { arrays statements name = result; }`
#[derive(Clone, Debug, PartialEq)]
pub struct Object {
    pub name: Ident,
    pub x: ArrayDecl,
    pub a: ArrayDecl,
    pub s: Option<ArrayDecl>,
    pub arrays: Vec<ArrayDecl>,
    pub body: Vec<Stmt>,
    /// The final `name = expr;`; `None` when it is missing (already reported).
    pub result: Option<Expr>,
    pub span: Span,
}

/// `name[size]` in a header or an `array` declaration; the size as written (not yet rounded).
#[derive(Clone, Debug, PartialEq)]
pub struct ArrayDecl {
    pub name: Ident,
    pub size: f64,
    pub size_span: Span,
}

#[derive(Clone, Debug, PartialEq)]
pub enum Stmt {
    /// `v = expr;`
    Assign {
        target: Ident,
        value: Expr,
    },
    /// `arr[index] = expr;`
    AssignItem {
        target: Ident,
        index: Expr,
        value: Expr,
    },
    /// `arr = [e1, ..., eN];` (the original allows only signed numeric constants).
    AssignList {
        target: Ident,
        items: Vec<Expr>,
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

#[derive(Clone, Debug, PartialEq)]
pub struct Expr {
    pub kind: ExprKind,
    pub span: Span,
    /// The height of the tree below this node, bounded by the parser.
    pub depth: u32,
}

#[derive(Clone, Debug, PartialEq)]
pub enum ExprKind {
    Number(f64),
    Str(String),
    Name(Ident),
    Index {
        array: Ident,
        index: Box<Expr>,
    },
    Call {
        callee: Ident,
        args: Vec<Expr>,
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
    /// Only in conditions: a comparison, 1 or 0.
    Compare {
        op: CompareOp,
        lhs: Box<Expr>,
        rhs: Box<Expr>,
    },
    /// Only in conditions: `and` / `or` on truth values.
    Logic {
        op: LogicOp,
        lhs: Box<Expr>,
        rhs: Box<Expr>,
    },
    Not(Box<Expr>),
}

impl Expr {
    pub fn new(kind: ExprKind, span: Span) -> Expr {
        let below = match &kind {
            ExprKind::Number(_) | ExprKind::Str(_) | ExprKind::Name(_) => None,
            ExprKind::Index { index, .. } => Some(index.depth),
            ExprKind::Call { args, .. } => Some(args.iter().map(|a| a.depth).max().unwrap_or(0)),
            ExprKind::Unary { operand, .. } | ExprKind::Not(operand) => Some(operand.depth),
            ExprKind::Binary { lhs, rhs, .. }
            | ExprKind::Compare { lhs, rhs, .. }
            | ExprKind::Logic { lhs, rhs, .. } => Some(lhs.depth.max(rhs.depth)),
        };
        let depth = below.map_or(0, |d| d + 1);
        Expr { kind, span, depth }
    }

    /// A bare name, as array arguments must be.
    pub fn as_name(&self) -> Option<&Ident> {
        match &self.kind {
            ExprKind::Name(id) => Some(id),
            _ => None,
        }
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum UnaryOp {
    Neg,
    Plus,
    /// `~`: set complement, the same as negation.
    Complement,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum BinaryOp {
    Add,
    Sub,
    Mul,
    Div,
    Pow,
    /// `|`
    Union,
    /// `&`
    Intersection,
    /// `\`
    Difference,
    /// `@`: the Cartesian product, computed as the intersection.
    Product,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum CompareOp {
    /// `=`: |a - b| < EPS
    Eq,
    /// `/=`
    Ne,
    Lt,
    Gt,
    Le,
    Ge,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum LogicOp {
    And,
    Or,
}
