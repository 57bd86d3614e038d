//! Fidget's `.vm` text format (one clause per line: `id opcode args...`, the last clause is
//! the output), read into the IR, so standard benchmark expressions such as Prospero run
//! through the same evaluators as HyperFun models.

use std::collections::HashMap;

use crate::ir::{BinaryOp, Context, NodeId, UnaryOp};

/// A parsed `.vm` file: its DAG and the node of its last clause.
pub struct VmModel {
    pub ctx: Context,
    pub root: NodeId,
    /// How many clauses the file has (the figure benchmarks report per point).
    pub clauses: usize,
    /// Whether the file reads `var-z`.
    pub is_3d: bool,
}

/// Why a `.vm` text cannot be read.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct ParseError {
    /// The line (from 1) of the clause at fault, or `None` where the file as a whole is.
    pub line: Option<usize>,
    pub message: String,
}

impl std::fmt::Display for ParseError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self.line {
            Some(line) => write!(f, "line {line}: {}", self.message),
            None => f.write_str(&self.message),
        }
    }
}

impl std::error::Error for ParseError {}

/// Reads a `.vm` text; the error names the line.
pub fn parse(text: &str) -> Result<VmModel, ParseError> {
    let mut ctx = Context::new();
    let mut names: HashMap<&str, NodeId> = HashMap::new();
    let (mut root, mut clauses, mut is_3d) = (None, 0, false);
    for (number, line) in text.lines().enumerate() {
        let line = line.trim();
        if line.is_empty() || line.starts_with('#') {
            continue;
        }
        let at = |message: String| ParseError { line: Some(number + 1), message };
        let mut words = line.split_whitespace();
        let (Some(id), Some(opcode)) = (words.next(), words.next()) else {
            return Err(at(format!("expected `id opcode args`, found `{line}`")));
        };
        let args: Vec<&str> = words.collect();
        let arg = |i: usize| -> Result<NodeId, ParseError> {
            let name = args.get(i).ok_or_else(|| at(format!("`{opcode}` needs {} arguments", i + 1)))?;
            names.get(name).copied().ok_or_else(|| at(format!("`{name}` is not defined before it is used")))
        };
        let unary = |op| -> Result<(UnaryOp, NodeId), ParseError> { Ok((op, arg(0)?)) };
        let node = match opcode {
            "var-x" => ctx.var(0),
            "var-y" => ctx.var(1),
            "var-z" => {
                is_3d = true;
                ctx.var(2)
            }
            "const" => {
                let text = args.first().ok_or_else(|| at("`const` needs a number".into()))?;
                let v: f64 = text.parse().map_err(|_| at(format!("`{text}` is not a number")))?;
                ctx.constant(v)
            }
            "add" | "sub" | "mul" | "div" | "max" | "min" | "atan2" | "mod" => {
                let op = match opcode {
                    "add" => BinaryOp::Add,
                    "sub" => BinaryOp::Sub,
                    "mul" => BinaryOp::Mul,
                    "div" => BinaryOp::Div,
                    "max" => BinaryOp::Max,
                    "min" => BinaryOp::Min,
                    "atan2" => BinaryOp::Atan2,
                    _ => BinaryOp::Mod,
                };
                let (a, b) = (arg(0)?, arg(1)?);
                ctx.binary(op, a, b)
            }
            _ => {
                let op = match opcode {
                    "neg" => UnaryOp::Neg,
                    "abs" => UnaryOp::Abs,
                    "square" => UnaryOp::Square,
                    "sqrt" => UnaryOp::Sqrt,
                    "exp" => UnaryOp::Exp,
                    "ln" => UnaryOp::Ln,
                    "sin" => UnaryOp::Sin,
                    "cos" => UnaryOp::Cos,
                    "tan" => UnaryOp::Tan,
                    "asin" => UnaryOp::Asin,
                    "acos" => UnaryOp::Acos,
                    "atan" => UnaryOp::Atan,
                    "floor" => UnaryOp::Floor,
                    "ceil" => UnaryOp::Ceil,
                    _ => return Err(at(format!("unknown opcode `{opcode}`"))),
                };
                let (op, a) = unary(op)?;
                ctx.unary(op, a)
            }
        };
        names.insert(id, node);
        root = Some(node);
        clauses += 1;
    }
    let root = root.ok_or_else(|| ParseError { line: None, message: "the file has no clause".into() })?;
    Ok(VmModel { ctx, root, clauses, is_3d })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_quarter_circle() {
        let m = parse("# comment\nx var-x\ny var-y\nxx square x\nyy square y\nr add xx yy\none const 1\nf sub r one\n")
            .unwrap();
        assert_eq!(m.clauses, 7);
        assert!(!m.is_3d);
        assert_eq!(m.ctx.eval(&[m.root], &[0.6, 0.8], &[]), vec![0.0]);
        assert_eq!(m.ctx.eval(&[m.root], &[0.0, 0.0], &[]), vec![-1.0]);
    }

    #[test]
    fn errors_name_the_line() {
        assert_eq!(
            parse("a var-x\nb add a c").err().unwrap().to_string(),
            "line 2: `c` is not defined before it is used"
        );
        let unknown = parse("a frobnicate").err().unwrap();
        assert_eq!(unknown, ParseError { line: Some(1), message: "unknown opcode `frobnicate`".into() });
        assert_eq!(unknown.to_string(), "line 1: unknown opcode `frobnicate`");
        assert_eq!(parse("# nothing").err().unwrap().line, None);
    }

    #[test]
    fn the_shared_models_parse() {
        let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../../shared/models/prospero");
        let Ok(entries) = std::fs::read_dir(&dir) else {
            eprintln!("skipping: {} is absent", dir.display());
            return;
        };
        for entry in entries {
            let path = entry.unwrap().path();
            if path.extension().is_some_and(|e| e == "vm") {
                let text = std::fs::read_to_string(&path).unwrap();
                let m = parse(&text).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
                let expected = text.lines().filter(|l| !l.trim().is_empty() && !l.starts_with('#')).count();
                assert_eq!(m.clauses, expected, "{}", path.display());
            }
        }
    }
}
