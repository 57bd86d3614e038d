//! Placeholder until the evaluator lands (replaced as a whole by its author).

use std::process::ExitCode;

#[derive(clap::Args)]
pub struct Render2dArgs {}

pub fn run(_: &Render2dArgs) -> Result<ExitCode, String> {
    Err("not built yet".into())
}
