//! From a model's source to what the API reports and evaluates: the compile [`Report`]
//! (diagnostics with line and column, `@param` specs, objects), the [`ModelRequest`] that names
//! a model with its parameters and object (and the [`ModelKey`] caches know it by), and a
//! [`Prepared`] model, compiled with its parameter values and held to the complexity limit, for
//! the evaluators.

use frep::model::Model;
use frep::tape::Tape;
use frep::Cancel;
use hyperfun::params::{self, ParamSpec};
use hyperfun::{Diagnostic, SourceFile};
use lower::compile::{compile_within, Budget, CompileError, Params};
use serde::Serialize;

use crate::eval::error::{Complexity, EvalError};
use crate::limits::{check_source, SourceTooLarge};

/// The name diagnostics refer to the source by.
const SOURCE_NAME: &str = "model.hf";

#[derive(Debug, Serialize)]
pub(crate) struct Report {
    pub(crate) ok: bool,
    pub(crate) diagnostics: Vec<DiagnosticJson>,
    pub(crate) params: Vec<ParamSpec>,
    pub(crate) objects: Vec<String>,
    pub(crate) s_dim: usize,
}

/// A diagnostic at 1-based lines and columns (columns count characters); the end is just past
/// the span.
#[derive(Clone, Debug, Serialize, PartialEq)]
pub(crate) struct DiagnosticJson {
    pub(crate) line: usize,
    pub(crate) col: usize,
    pub(crate) end_line: usize,
    pub(crate) end_col: usize,
    pub(crate) severity: &'static str,
    pub(crate) message: String,
}

/// Compiles a source for its diagnostics; malformed `@param` lines are warnings.
pub(crate) fn report(source: &str) -> Report {
    let file = SourceFile::new(SOURCE_NAME, source);
    let compiled = hyperfun::compile(&file);
    let (specs, problems) = params::parse(source);
    let mut diagnostics = to_json(&file, &compiled.diagnostics);
    diagnostics.extend(problems.into_iter().map(|(line, message)| DiagnosticJson {
        line,
        col: 1,
        end_line: line,
        end_col: file.line_text(line).chars().count() + 1,
        severity: "warning",
        message: format!("@param: {message}"),
    }));
    diagnostics.sort_by_key(|d| (d.line, d.col));
    let (objects, s_dim) = match &compiled.program {
        Some(program) => {
            let main = program.select(None).map_or(0, |i| program.objects[i].s_dim());
            (program.objects.iter().map(|o| o.name.clone()).collect(), main)
        }
        None => (Vec::new(), 0),
    };
    Report { ok: compiled.program.is_some(), diagnostics, params: specs, objects, s_dim }
}

fn to_json(file: &SourceFile, diagnostics: &[Diagnostic]) -> Vec<DiagnosticJson> {
    diagnostics
        .iter()
        .map(|d| {
            let (start, end) = (file.line_col(d.span.start), file.line_col(d.span.end));
            DiagnosticJson {
                line: start.line,
                col: start.col,
                end_line: end.line,
                end_col: end.col,
                severity: d.severity.as_str(),
                message: d.message.clone(),
            }
        })
        .collect()
}

/// A model to evaluate: its source, within the size limit, the values of its parameters and
/// the object.
#[derive(Clone, Debug)]
pub(crate) struct ModelRequest {
    source: String,
    /// Values of `a[1..]`; missing ones take their `@param` default (or 0), extra ones are
    /// ignored.
    params: Option<Vec<f64>>,
    /// The object to evaluate; by default `my_model` or the first.
    object: Option<String>,
}

/// What a compiled model depends on: the source, the parameter values (by their bits) and the
/// object as named.
#[derive(Clone, Debug, Hash, PartialEq, Eq)]
pub(crate) struct ModelKey {
    source: String,
    params: Option<Vec<u64>>,
    object: Option<String>,
}

impl ModelKey {
    /// The bytes the key holds.
    pub(crate) fn bytes(&self) -> usize {
        self.source.len() + 8 * self.params.as_ref().map_or(0, Vec::len) + self.object.as_ref().map_or(0, String::len)
    }
}

/// A model compiled for evaluation with fixed parameters, within the limits.
pub(crate) struct Prepared {
    pub(crate) model: Model,
    /// Every output: `f`, `s[1..]`, `fault`.
    pub(crate) tape: Tape,
}

/// The bytes of one IR node with its share of the context's tables, for the estimate of a
/// compiled model's memory.
const IR_NODE_BYTES: usize = 64;

impl Prepared {
    /// About how much memory the model takes.
    pub(crate) fn estimated_bytes(&self) -> usize {
        self.model.ctx.len() * IR_NODE_BYTES + self.tape.len() * std::mem::size_of::<frep::tape::Instr>()
    }
}

impl ModelRequest {
    /// The model `source` with `params` and `object`; refused past `source_limit` bytes.
    pub(crate) fn new(
        source: String,
        params: Option<Vec<f64>>,
        object: Option<String>,
        source_limit: usize,
    ) -> Result<ModelRequest, SourceTooLarge> {
        check_source(&source, source_limit)?;
        Ok(ModelRequest { source, params, object })
    }

    pub(crate) fn source(&self) -> &str {
        &self.source
    }

    pub(crate) fn params(&self) -> Option<&[f64]> {
        self.params.as_deref()
    }

    pub(crate) fn object(&self) -> Option<&str> {
        self.object.as_deref()
    }

    pub(crate) fn key(&self) -> ModelKey {
        ModelKey {
            source: self.source.clone(),
            params: self.params.as_ref().map(|p| p.iter().map(|v| v.to_bits()).collect()),
            object: self.object.clone(),
        }
    }

    /// The values of the parameters of `program`'s object `object`: those given, and for the
    /// others their `@param` default (or 0).
    pub(crate) fn param_values(&self, program: &hyperfun::checked::Program, object: usize) -> Vec<f64> {
        let (specs, _) = params::parse(&self.source);
        let mut values = params::defaults(&specs, program.objects[object].a_dim());
        for (value, given) in values.iter_mut().zip(self.params.iter().flatten()) {
            *value = *given;
        }
        values
    }

    /// Compiles the model for evaluation: diagnostics if it does not compile, invalid for an
    /// unknown object or past the lowering's budget, too complex past `operations` tape
    /// operations, cancelled when `cancel` is.
    pub(crate) fn prepare(&self, operations: usize, cancel: &Cancel) -> Result<Prepared, EvalError> {
        let file = SourceFile::new(SOURCE_NAME, self.source.as_str());
        let compiled = hyperfun::compile(&file);
        let Some(program) = compiled.program else {
            return Err(EvalError::DoesNotCompile { diagnostics: to_json(&file, &compiled.diagnostics) });
        };
        let object = program.select(self.object.as_deref()).map_err(|e| EvalError::Invalid(e.to_string()))?;
        let values = self.param_values(&program, object);
        let budget = Budget { cancel: cancel.clone(), ..Budget::default() };
        let model =
            compile_within(&program, object, Params::Fixed(&values), budget).map_err(|e| lowering_error(&file, e))?;
        let tape = model.tape();
        if tape.len() > operations {
            return Err(EvalError::TooComplex {
                what: Complexity::Evaluation,
                operations: tape.len(),
                limit: operations,
            });
        }
        Ok(Prepared { model, tape })
    }
}

/// What a client is told when the lowering of a model that compiled fails: cancelled (the
/// pool answers its time limit), or invalid with the reason and, past the budget, the line
/// where the work ran out.
pub(crate) fn lowering_error(file: &SourceFile, error: CompileError) -> EvalError {
    match error {
        CompileError::Cancelled => EvalError::Cancelled,
        CompileError::OverBudget { span, .. } => {
            EvalError::Invalid(format!("{error} at line {}", file.line_col(span.start).line))
        }
        _ => EvalError::Invalid(error.to_string()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_broken_model_reports_where() {
        let report = report("m(x[3], a[1])\n{\n  m = q;\n}\n-- @param a[1] r 0..1 = 5\n");
        assert!(!report.ok);
        let first = &report.diagnostics[0];
        assert_eq!((first.line, first.col, first.end_line, first.end_col, first.severity), (3, 7, 3, 8, "error"));
        assert!(first.message.contains('q'));
        assert_eq!(report.diagnostics[1].line, 5);
        assert_eq!(report.diagnostics[1].severity, "warning");
        assert!(report.objects.is_empty());
    }

    #[test]
    fn a_good_model_reports_objects_params_and_attributes() {
        let report = report("-- @param a[1] r 0.5..3 = 1 (radius)\nball(x[3], a[1], s[3]) { ball = a[1] - x[1]; }\n");
        assert!(report.ok, "{:?}", report.diagnostics);
        assert_eq!(report.objects, ["ball"]);
        assert_eq!(report.s_dim, 3);
        assert_eq!((report.params[0].index, report.params[0].description.as_str()), (1, "radius"));
    }
}
