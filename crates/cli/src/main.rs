//! The `wrmr` command line: argument parsing and output, over the library crates.

mod bench;
mod convert;
mod eval;

use std::path::PathBuf;
use std::process::ExitCode;

use clap::{Parser, Subcommand};
use hyperfun::{compile, Compiled, SourceFile};

#[derive(Parser)]
#[command(name = "wrmr", version, about = "Model and render HyperFun volume objects")]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Compile models and report every problem; exit 1 if any has an error.
    Check {
        #[arg(required = true)]
        files: Vec<PathBuf>,
    },
    /// Evaluate a model at points: f and the attributes s.
    Eval(eval::EvalArgs),
    /// Convert a model to a JavaScript module or a GLSL ray-marching shader.
    Convert(convert::ConvertArgs),
    /// Measure the evaluators.
    #[command(subcommand)]
    Bench(bench::Bench),
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Check { files } => check(&files),
        Command::Eval(args) => eval::run(&args),
        Command::Convert(args) => convert::run(&args),
        Command::Bench(bench) => bench::run(&bench),
    };
    match result {
        Ok(code) => code,
        Err(message) => {
            eprintln!("wrmr: {message}");
            ExitCode::FAILURE
        }
    }
}

/// Reads a model file; the error names the file.
pub(crate) fn read_source(path: &PathBuf) -> Result<SourceFile, String> {
    let bytes = std::fs::read(path).map_err(|e| format!("cannot read {}: {e}", path.display()))?;
    let text = String::from_utf8(bytes).map_err(|e| {
        format!("{}: the file is not UTF-8 text (invalid byte at offset {})", path.display(), e.utf8_error().valid_up_to())
    })?;
    Ok(SourceFile::new(path.display().to_string(), text))
}

/// Compiles a source and prints its diagnostics to stderr.
pub(crate) fn compile_reporting(source: &SourceFile) -> Compiled {
    let compiled = compile(source);
    eprint!("{}", source.render_all(&compiled.diagnostics));
    compiled
}

fn check(files: &[PathBuf]) -> Result<ExitCode, String> {
    let mut failed = false;
    for path in files {
        match read_source(path) {
            Ok(source) => failed |= compile_reporting(&source).has_errors(),
            Err(message) => {
                eprintln!("wrmr: {message}");
                failed = true;
            }
        }
    }
    Ok(if failed { ExitCode::FAILURE } else { ExitCode::SUCCESS })
}
