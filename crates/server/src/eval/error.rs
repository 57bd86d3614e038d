//! What can go wrong evaluating a model, in the terms of the model and the server's bounds
//! rather than of HTTP: [`EvalError`]. `crate::error` maps each kind to its status and the
//! API's JSON error body, in one place.

use std::fmt;

use crate::eval::model::DiagnosticJson;
use crate::limits::SourceTooLarge;

#[derive(Clone, Debug, PartialEq)]
pub(crate) enum EvalError {
    /// The source does not compile; the diagnostics say where.
    DoesNotCompile { diagnostics: Vec<DiagnosticJson> },
    /// The source is past the size limit.
    SourceTooLarge(SourceTooLarge),
    /// The model is past a complexity limit: `operations` against `limit`.
    TooComplex { what: Complexity, operations: usize, limit: usize },
    /// A value of the request the evaluation cannot use (an unknown object, a resolution or
    /// a box out of range, a camera, a mesh past the triangle limit, a model the code
    /// generator cannot write): a sentence saying why.
    Invalid(String),
    /// The job's token was cancelled: its request went away or its deadline passed. The
    /// pool turns it into [`EvalError::TimeLimit`]; it reaches a client only if work stopped
    /// without its token saying so.
    Cancelled,
    /// The evaluation ran past the time limit, in seconds.
    TimeLimit { seconds: f64 },
    /// Every worker and every place in the queue is taken.
    Busy,
    /// The evaluation panicked; the panic's message.
    Panicked(String),
    /// A failure of the server itself (encoding, a worker that went away); for the log.
    Internal(String),
}

/// Which complexity limit a model is past.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Complexity {
    /// The register tape of every output, before any evaluation.
    Evaluation,
    /// The same, before conversion to code.
    Conversion,
    /// The shape's tape, against the budget of the shader's step-bound estimate.
    Shader,
}

impl EvalError {
    pub(crate) fn internal(cause: impl fmt::Display) -> EvalError {
        EvalError::Internal(cause.to_string())
    }
}

impl From<frep::Cancelled> for EvalError {
    fn from(_: frep::Cancelled) -> EvalError {
        EvalError::Cancelled
    }
}

impl From<SourceTooLarge> for EvalError {
    fn from(e: SourceTooLarge) -> EvalError {
        EvalError::SourceTooLarge(e)
    }
}

impl fmt::Display for EvalError {
    fn fmt(&self, f: &mut fmt::Formatter) -> fmt::Result {
        match self {
            EvalError::DoesNotCompile { .. } => f.write_str("the model does not compile"),
            EvalError::SourceTooLarge(e) => e.fmt(f),
            EvalError::TooComplex { what: Complexity::Evaluation, operations, limit } => {
                write!(f, "the model is too complex: it compiles to {operations} operations; the limit is {limit}")
            }
            EvalError::TooComplex { what: Complexity::Conversion, operations, limit } => {
                write!(f, "the model is too complex to convert: {operations} operations; the limit is {limit}")
            }
            EvalError::TooComplex { what: Complexity::Shader, operations, limit } => write!(
                f,
                "the model is too complex for the ray-marching shader: its shape is {operations} operations; \
                 the limit is {limit}"
            ),
            EvalError::Invalid(message) => f.write_str(message),
            EvalError::Cancelled => f.write_str("an evaluation stopped early"),
            EvalError::TimeLimit { seconds } => write!(f, "the evaluation took longer than the limit of {seconds} s"),
            EvalError::Busy => f.write_str("the server is busy evaluating other models; try again shortly"),
            EvalError::Panicked(_) => f.write_str("the evaluation failed inside the server"),
            EvalError::Internal(cause) => f.write_str(cause),
        }
    }
}
