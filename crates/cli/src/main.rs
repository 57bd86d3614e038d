//! The `wrmr` command line: argument parsing and output, over the library crates.

mod bench;
mod convert;
mod eval;
mod log;
mod mesh;
mod render;
mod slides;
mod user;

use std::net::SocketAddr;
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
    /// Polygonise a model and write the mesh (OBJ, X3D, STL, PLY or glTF binary).
    Mesh(mesh::MeshArgs),
    /// Render an image of a model (PNG or JPEG).
    Render(render::RenderArgs),
    /// Render a matrix of views around a model, for the image slider.
    Slides(slides::SlidesArgs),
    /// Convert a model to a JavaScript module or a GLSL ray-marching shader.
    Convert(convert::ConvertArgs),
    /// Measure the evaluators.
    #[command(subcommand)]
    Bench(bench::Bench),
    /// Run the web environment: the editor and viewer at http://ADDR/ and the JSON API.
    Serve {
        /// The address to listen on; port 0 picks a free one.
        #[arg(long, default_value = "127.0.0.1:8080")]
        addr: SocketAddr,
        /// The folder of the model database (default: the user's data folder, `.../wrmr`).
        #[arg(long)]
        data: Option<PathBuf>,
        /// How many days the activity log keeps an entry.
        #[arg(long, value_name = "N", default_value_t = 365, value_parser = clap::value_parser!(u32).range(1..))]
        log_retention_days: u32,
        /// A proxy serves this server over TLS: the session cookie is `Secure`, and an account
        /// must exist (the proxy's requests come from loopback).
        #[arg(long, env = "WRMR_BEHIND_TLS", value_parser = clap::builder::BoolishValueParser::new())]
        behind_tls: bool,
    },
    /// Show the activity log of a data folder: who did what with which model, when, from where.
    Log(log::LogArgs),
    /// Manage the accounts of a data folder.
    #[command(subcommand)]
    User(user::UserCommand),
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Check { files } => check(&files),
        Command::Eval(args) => eval::run(&args),
        Command::Mesh(args) => mesh::run(&args),
        Command::Convert(args) => convert::run(&args),
        Command::Render(args) => render::run(&args),
        Command::Slides(args) => slides::run(&args),
        Command::Bench(bench) => bench::run(&bench),
        Command::Serve { addr, data, log_retention_days, behind_tls } => {
            let limits = server::ServerLimits { activity_retention_days: log_retention_days, ..Default::default() };
            server::run(addr, data, behind_tls, limits).map(|()| ExitCode::SUCCESS).map_err(|e| e.to_string())
        }
        Command::Log(args) => log::run(&args),
        Command::User(command) => user::run(&command),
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
        format!(
            "{}: the file is not UTF-8 text (invalid byte at offset {})",
            path.display(),
            e.utf8_error().valid_up_to()
        )
    })?;
    Ok(SourceFile::new(path.display().to_string(), text))
}

/// Compiles a source and prints its diagnostics to stderr.
pub(crate) fn compile_reporting(source: &SourceFile) -> Compiled {
    let compiled = compile(source);
    eprint!("{}", source.render_all(&compiled.diagnostics));
    compiled
}

/// Comma-separated numbers of an option; the error names the option.
pub(crate) fn numbers(text: &str, what: &str) -> Result<Vec<f64>, String> {
    text.split(',')
        .map(|t| t.trim().parse::<f64>().map_err(|_| format!("{what} `{text}`: `{t}` is not a number")))
        .collect()
}

/// Compiles a model file for the fast evaluators, with its parameters: those given as
/// `A1,A2,...`, else the model's `@param` defaults. `None` when it does not compile (the
/// diagnostics are printed).
pub(crate) fn load_model(
    path: &PathBuf,
    object: Option<&str>,
    params: Option<&str>,
) -> Result<Option<(frep::model::Model, Vec<f64>)>, String> {
    let source = read_source(path)?;
    let Some(program) = compile_reporting(&source).program else { return Ok(None) };
    let object = program.select(object).map_err(|e| e.to_string())?;
    let a_dim = program.objects[object].a_dim();
    let params = match params {
        Some(text) => {
            let values = numbers(text, "-a")?;
            if values.len() > a_dim {
                return Err(format!("the model takes a[{a_dim}], but -a gives {} values", values.len()));
            }
            values
        }
        None => hyperfun::params::defaults(&hyperfun::params::parse(&source.text).0, a_dim),
    };
    let model = lower::compile::compile_model(&program, object).map_err(|e| format!("{}: {e}", path.display()))?;
    Ok(Some((model, params)))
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
