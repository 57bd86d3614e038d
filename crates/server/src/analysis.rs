//! From a model's source to what the API reports and evaluates: the compile [`Report`]
//! (diagnostics with line and column, `@param` specs, objects) and a [`Prepared`] model,
//! compiled with its parameter values and held to the complexity limit, for the evaluators.

use frep::model::Model;
use lower::compile::{compile_with, Params};
use frep::tape::Tape;
use hyperfun::params::{self, ParamSpec};
use hyperfun::{Diagnostic, SourceFile};
use serde::{Deserialize, Serialize};
use serde_json::json;

use crate::error::ApiError;
use crate::state::Limits;

/// The name diagnostics refer to the source by.
const SOURCE_NAME: &str = "model.hf";

#[derive(Debug, Serialize)]
pub struct Report {
    pub ok: bool,
    pub diagnostics: Vec<DiagnosticJson>,
    pub params: Vec<ParamSpec>,
    pub objects: Vec<String>,
    pub s_dim: usize,
}

/// A diagnostic at 1-based lines and columns (columns count characters); the end is just past
/// the span.
#[derive(Debug, Serialize, PartialEq)]
pub struct DiagnosticJson {
    pub line: usize,
    pub col: usize,
    pub end_line: usize,
    pub end_col: usize,
    pub severity: &'static str,
    pub message: String,
}

/// Compiles a source for its diagnostics; malformed `@param` lines are warnings.
pub fn report(source: &str) -> Report {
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
    Report {
        ok: compiled.program.is_some(),
        diagnostics,
        params: specs,
        objects,
        s_dim,
    }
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

/// The model part of an evaluation request (mesh, export, slice).
#[derive(Debug, Deserialize)]
pub struct ModelRequest {
    pub source: String,
    /// Values of `a[1..]`; missing ones take their `@param` default (or 0), extra ones are
    /// ignored.
    #[serde(default)]
    pub params: Option<Vec<f64>>,
    /// The object to evaluate; by default `my_model` or the first.
    #[serde(default)]
    pub object: Option<String>,
}

/// A model compiled for evaluation with fixed parameters, within the limits.
pub struct Prepared {
    pub model: Model,
    /// Every output: `f`, `s[1..]`, `fault`.
    pub tape: Tape,
}

impl ModelRequest {
    /// Compiles the model for evaluation: 413 for a source past the limit, 400 with
    /// diagnostics if it does not compile, 422 for an unknown object or a model past the
    /// complexity limit.
    pub fn prepare(&self, limits: &Limits) -> Result<Prepared, ApiError> {
        limits.check_source(&self.source)?;
        let file = SourceFile::new(SOURCE_NAME, self.source.as_str());
        let compiled = hyperfun::compile(&file);
        let Some(program) = compiled.program else {
            let mut error = ApiError::bad_request("the model does not compile");
            error.diagnostics = Some(json!(to_json(&file, &compiled.diagnostics)));
            return Err(error);
        };
        let object = program.select(self.object.as_deref()).map_err(|e| ApiError::invalid(e.to_string()))?;
        let (specs, _) = params::parse(&self.source);
        let mut values = params::defaults(&specs, program.objects[object].a_dim());
        for (value, given) in values.iter_mut().zip(self.params.iter().flatten()) {
            *value = *given;
        }
        let model = compile_with(&program, object, Params::Fixed(&values)).map_err(|e| ApiError::invalid(e.to_string()))?;
        let tape = model.tape();
        if tape.len() > limits.operations {
            return Err(ApiError::invalid(format!(
                "the model is too complex: it compiles to {} operations; the limit is {}",
                tape.len(),
                limits.operations
            ))
            .with_detail(json!({ "operations": tape.len(), "limit": limits.operations })));
        }
        Ok(Prepared { model, tape })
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
