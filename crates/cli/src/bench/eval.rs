//! Placeholder until the evaluator lands (replaced as a whole by its author).

use std::process::ExitCode;

#[derive(clap::Args)]
pub struct EvalArgs {}

pub fn run(_: &EvalArgs) -> Result<ExitCode, String> {
    Err("not built yet".into())
}
