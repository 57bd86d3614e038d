//! The JavaScript back end: a self-contained ES module computing a model in f64 with exactly
//! the operations of `frep::ir` (`UnaryOp::apply`, `BinaryOp::apply`), so it agrees with the
//! native `PointEval` up to the last bits of the transcendental functions.
//!
//! The module exports `evaluate(x, a)`, returning `{ f, s, fault }`, and
//! `evaluateBatch(xs, ys, zs, a, outF, outS)` over `Float32Array`s, plus `dims`, `params`
//! and `attributes` (the sizes of `x`, `a` and `s`). Both run one function, `model`, that
//! has one `const` per IR step.

pub mod runtime;

use std::fmt::Write;

use frep::ir::{BinaryOp, UnaryOp};
use frep::model::Model;

use crate::emit::{self, Emitter};
use crate::sink::{Length, Sink};
use crate::steps::{Call, Lowered, Step, Value};
use crate::{Error, Options, Target};

/// The ES module of `model`.
pub fn generate(model: &Model, options: &Options) -> Result<String, Error> {
    write(model, options)
}

/// The bytes of [`generate`]'s module, without writing its text.
pub fn byte_length(model: &Model, options: &Options) -> Result<usize, Error> {
    write::<Length>(model, options).map(|length| length.0)
}

fn write<O: Sink>(model: &Model, options: &Options) -> Result<O, Error> {
    let lowered = options.arrange(Lowered::new(&model.ctx, &model.outputs), 0);
    let functions = lowered.functions();
    if let Some(missing) = functions.iter().find(|f| !runtime::has(f)) {
        return Err(Error::Unsupported { function: missing, target: Target::JavaScript });
    }
    let mut needed: Vec<&str> = helpers(&lowered);
    needed.extend(functions);
    let mut w = Writer { out: O::default(), compact: options.is_compact() };
    if options.protected.is_none() {
        w.header(model, options);
    }
    w.line("");
    w.line(&format!("export const dims = {};", model.x_dim));
    w.line(&format!("export const params = {};", model.a_dim));
    w.line(&format!("export const attributes = {};", model.s_dim));
    w.comment("");
    w.comment("---- runtime: the operations and library functions the model uses ----");
    w.raw(&runtime::code(&needed, options.is_compact()));
    w.model(&lowered);
    w.entry_points(model, &lowered);
    Ok(w.out)
}

/// The runtime helpers the steps' operations need.
fn helpers(lowered: &Lowered) -> Vec<&'static str> {
    let mut needed = Vec::new();
    for step in &lowered.steps {
        let helper = match step {
            Step::Unary(UnaryOp::Round, _) => "hf_round",
            Step::Unary(UnaryOp::Not, _) | Step::Binary(BinaryOp::And | BinaryOp::Or, _, _) => "hf_truth",
            Step::Binary(BinaryOp::Min, _, _) => "hf_min",
            Step::Binary(BinaryOp::Max, _, _) => "hf_max",
            Step::Binary(BinaryOp::Pow, _, _) => "hf_pow",
            _ => continue,
        };
        if !needed.contains(&helper) {
            needed.push(helper);
        }
    }
    needed
}

/// A JavaScript number literal for `v`, parenthesised where a sign could bind wrongly.
fn literal(v: f64, compact: bool) -> String {
    let text = if v.is_nan() {
        "NaN".to_string()
    } else if v.is_infinite() {
        if v > 0.0 { "Infinity" } else { "-Infinity" }.to_string()
    } else {
        let text = format!("{v:?}");
        match text.strip_suffix(".0") {
            Some(whole) if compact => whole.to_string(),
            _ => text,
        }
    };
    if text.starts_with('-') {
        format!("({text})")
    } else {
        text
    }
}

/// A JavaScript string literal.
fn string_literal(s: &str) -> String {
    let mut out = String::from("\"");
    for c in s.chars() {
        match c {
            '"' | '\\' => {
                out.push('\\');
                out.push(c);
            }
            c if (c as u32) < 0x20 || c == '\u{2028}' || c == '\u{2029}' => {
                let _ = write!(out, "\\u{:04x}", c as u32);
            }
            c => out.push(c),
        }
    }
    out.push('"');
    out
}

struct Writer<O> {
    out: O,
    compact: bool,
}

impl<O: Sink> Writer<O> {
    fn line(&mut self, text: &str) {
        if self.compact && text.is_empty() {
            return;
        }
        self.out.push_str(text);
        self.out.push_str("\n");
    }

    /// A comment line, only in readable output.
    fn comment(&mut self, text: &str) {
        if !self.compact {
            if text.is_empty() {
                self.out.push_str("\n");
            } else {
                self.line(&format!("// {text}"));
            }
        }
    }

    fn raw(&mut self, code: &str) {
        self.out.push_str(code);
    }

    /// Indented one level inside a function body, in readable output.
    fn stmt(&mut self, text: &str) {
        if self.compact {
            self.out.push_str(text);
            self.out.push_str("\n");
        } else {
            self.line(&format!("  {text}"));
        }
    }

    fn header(&mut self, model: &Model, options: &Options) {
        let source = options.source.as_deref().unwrap_or("a HyperFun model");
        let object = options.object.as_deref().map(|o| format!(", object `{o}`")).unwrap_or_default();
        // The provenance line stays in compact output too: it says what the file is.
        self.line(&format!("// Generated by wrmr from {source}{object}; do not edit."));
        self.comment(&format!(
            "evaluate(x, a) -> {{ f, s, fault }} in f64, x with {} items, a with {}, s with {};",
            model.x_dim, model.a_dim, model.s_dim
        ));
        self.comment("evaluateBatch(xs, ys, zs, a, outF, outS) writes f (and s, if outS is given) per point.");
        self.comment("A point faults where the reference interpreter reports an error; its f and s are then");
        self.comment("not meaningful. The model is a solid where f >= 0.");
    }

    /// `function model(x1, .., a, out)`, with the constant arrays it reads before it.
    fn model(&mut self, lowered: &Lowered) {
        let sep = if self.compact { "," } else { ", " };
        let mut steps = Steps { compact: self.compact, constants: Vec::new() };
        // The body is written aside: the constants it reads, found as it is written, come first.
        let mut body = Writer { out: O::default(), compact: self.compact };
        for k in 0..lowered.a_dim {
            body.stmt(&format!("const a{} = a[{k}] ?? 0;", k + 1));
        }
        let outputs = emit::walk(&mut steps, lowered, self.compact, |statement| body.stmt(&statement));
        for (j, out) in outputs.iter().enumerate() {
            body.stmt(&format!("out[{j}] = {out};"));
        }
        for (_, line) in &steps.constants {
            self.line(line);
        }
        self.comment("");
        self.comment("---- the model: f, s[1..] and the fault flag (1 or 0) into out ----");
        let vars: Vec<String> = (0..lowered.x_dim).map(|k| format!("x{}", k + 1)).collect();
        let mut params = vars;
        params.extend(["a".to_string(), "out".to_string()]);
        self.line(&format!("function model({}) {{", params.join(sep)));
        self.out.append(body.out);
        self.line("}");
    }

    fn entry_points(&mut self, model: &Model, lowered: &Lowered) {
        let (n, s) = (lowered.outputs.len(), model.s_dim);
        let sep = if self.compact { "," } else { ", " };
        let point: Vec<String> = (0..lowered.x_dim).map(|k| format!("x[{k}] ?? 0")).collect();
        let batch: Vec<String> =
            (0..lowered.x_dim).map(|k| ["xs[i]", "ys[i]", "zs[i]"].get(k).unwrap_or(&"0").to_string()).collect();
        let args = |coordinates: Vec<String>| {
            let mut all = coordinates;
            all.extend(["a".to_string(), "out".to_string()]);
            all.join(sep)
        };
        self.comment("");
        self.comment("The model at one point x (missing coordinates and parameters read 0).");
        self.line("export function evaluate(x, a = []) {");
        self.stmt(&format!("const out = new Float64Array({n});"));
        self.stmt(&format!("model({});", args(point)));
        self.stmt(&format!(
            "return {{ f: out[0], s: Array.from(out.subarray(1, {})), fault: out[{}] !== 0 }};",
            1 + s,
            1 + s
        ));
        self.line("}");
        self.comment("");
        self.comment("The model at the points (xs[i], ys[i], zs[i]): f into outF, and s[j] into outS[j] if given.");
        self.line("export function evaluateBatch(xs, ys, zs, a = [], outF, outS) {");
        self.stmt(&format!("const out = new Float64Array({n});"));
        self.stmt("for (let i = 0; i < outF.length; i++) {");
        self.stmt(&format!("  model({});", args(batch)));
        self.stmt("  outF[i] = out[0];");
        self.stmt(&format!("  if (outS) for (let j = 0; j < {s}; j++) outS[j][i] = out[1 + j];"));
        self.stmt("}");
        self.line("}");
    }
}

/// How JavaScript spells the model's steps.
struct Steps {
    compact: bool,
    /// Hoisted constant arrays, `k` and their position: their items' bits and declarations.
    constants: Vec<(Vec<u64>, String)>,
}

impl Steps {
    fn sep(&self) -> &'static str {
        if self.compact {
            ","
        } else {
            ", "
        }
    }
}

impl Emitter for Steps {
    const DECLARE: &'static str = "const";

    /// Coordinates are `x1, x2, ..`, parameters `a1, a2, ..` (1-based as in HyperFun).
    fn leaf(&self, v: Value) -> String {
        match v {
            Value::Var(k) => format!("x{}", k + 1),
            Value::Param(k) => format!("a{}", k + 1),
            Value::Const(c) => literal(c, self.compact),
            Value::Step(_) => unreachable!("steps are named by the walk"),
        }
    }

    fn unary(&mut self, op: UnaryOp, a: &str) -> String {
        unary(op, a)
    }

    fn binary(&mut self, op: BinaryOp, a: &str, b: &str) -> String {
        binary(op, a, b)
    }

    fn select(&self, c: &str, a: &str, b: &str) -> String {
        format!("{c} !== 0 ? {a} : {b}")
    }

    fn constant_array(&mut self, items: &[f64]) -> String {
        let bits: Vec<u64> = items.iter().map(|v| v.to_bits()).collect();
        let i = self.constants.iter().position(|(b, _)| *b == bits).unwrap_or_else(|| {
            let list: Vec<String> = items.iter().map(|&v| literal(v, self.compact)).collect();
            let line = format!("const k{} = [{}];", self.constants.len(), list.join(self.sep()));
            self.constants.push((bits, line));
            self.constants.len() - 1
        });
        format!("k{i}")
    }

    fn local_array(&self, name: &str, items: &[String]) -> String {
        format!("const {name} = [{}];", items.join(self.sep()))
    }

    fn string(&self, s: &str) -> String {
        string_literal(s)
    }

    fn call(&mut self, c: usize, call: &Call, args: &[String]) -> Vec<String> {
        let mut lines = Vec::new();
        if !self.compact {
            lines.push(format!("// {}", call.callee.name()));
        }
        lines.push(format!("const c{c} = {}({});", call.callee.name(), args.join(self.sep())));
        lines
    }

    fn output(&self, c: usize, source: Option<(usize, usize)>) -> String {
        match source {
            // A faulting call has NaN in every output.
            None => format!("c{c} ?? NaN"),
            Some((arg, item)) => format!("c{c} === null ? NaN : c{c}_{arg}[{item}]"),
        }
    }
}

fn unary(op: UnaryOp, a: &str) -> String {
    let call = |f: &str| format!("{f}({a})");
    match op {
        UnaryOp::Neg => format!("-{a}"),
        UnaryOp::Abs => call("Math.abs"),
        UnaryOp::Square => format!("{a} * {a}"),
        UnaryOp::Sqrt => call("Math.sqrt"),
        UnaryOp::Exp => call("Math.exp"),
        UnaryOp::Ln => call("Math.log"),
        UnaryOp::Log10 => call("Math.log10"),
        UnaryOp::Sin => call("Math.sin"),
        UnaryOp::Cos => call("Math.cos"),
        UnaryOp::Tan => call("Math.tan"),
        UnaryOp::Asin => call("Math.asin"),
        UnaryOp::Acos => call("Math.acos"),
        UnaryOp::Atan => call("Math.atan"),
        UnaryOp::Sinh => call("Math.sinh"),
        UnaryOp::Cosh => call("Math.cosh"),
        UnaryOp::Tanh => call("Math.tanh"),
        UnaryOp::Floor => call("Math.floor"),
        UnaryOp::Ceil => call("Math.ceil"),
        UnaryOp::Trunc => call("Math.trunc"),
        UnaryOp::Round => call("hf_round"),
        UnaryOp::Not => format!("hf_truth({a}) ? 0 : 1"),
        UnaryOp::IsNan => format!("{a} !== {a} ? 1 : 0"),
    }
}

fn binary(op: BinaryOp, a: &str, b: &str) -> String {
    match op {
        BinaryOp::Add => format!("{a} + {b}"),
        BinaryOp::Sub => format!("{a} - {b}"),
        BinaryOp::Mul => format!("{a} * {b}"),
        BinaryOp::Div => format!("{a} / {b}"),
        BinaryOp::Min => format!("hf_min({a}, {b})"),
        BinaryOp::Max => format!("hf_max({a}, {b})"),
        BinaryOp::Atan2 => format!("Math.atan2({a}, {b})"),
        BinaryOp::Pow => format!("hf_pow({a}, {b})"),
        // JavaScript's % is C's fmod.
        BinaryOp::Mod => format!("{a} % {b}"),
        BinaryOp::Lt => format!("{a} < {b} ? 1 : 0"),
        BinaryOp::Le => format!("{a} <= {b} ? 1 : 0"),
        BinaryOp::Eq => format!("Math.abs({a} - {b}) < 1e-6 ? 1 : 0"),
        BinaryOp::And => format!("hf_truth({a}) && hf_truth({b}) ? 1 : 0"),
        BinaryOp::Or => format!("hf_truth({a}) || hf_truth({b}) ? 1 : 0"),
        // The reference's order of operations, so the f64 results are the same bits.
        BinaryOp::RUnion => format!("{a} + {b} + Math.sqrt({a} * {a} + {b} * {b})"),
        BinaryOp::RIntersection => format!("{a} + {b} - Math.sqrt({a} * {a} + {b} * {b})"),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn literals_round_trip_and_keep_their_sign_apart() {
        assert_eq!(literal(1.0, false), "1.0");
        assert_eq!(literal(1.0, true), "1");
        assert_eq!(literal(-0.0, false), "(-0.0)");
        assert_eq!(literal(-2.5, true), "(-2.5)");
        assert_eq!(literal(1e-7, false), "1e-7");
        assert_eq!(literal(f64::NEG_INFINITY, false), "(-Infinity)");
        assert_eq!(literal(f64::NAN, false), "NaN");
        assert_eq!(literal(0.1 + 0.2, false), "0.30000000000000004");
        assert_eq!(string_literal("a\"b\\\n"), "\"a\\\"b\\\\\\u000a\"");
    }
}
