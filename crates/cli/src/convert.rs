//! `wrmr convert`: a model as a JavaScript module or a GLSL ray-marching shader
//! (crates/codegen, docs/CODEGEN.md).

use std::path::PathBuf;
use std::process::ExitCode;

use clap::{Args, ValueEnum};
use codegen::{glsl, js, Options};

#[derive(Clone, Copy, ValueEnum)]
pub enum To {
    Js,
    Glsl,
}

#[derive(Args)]
pub struct ConvertArgs {
    file: PathBuf,
    /// The output language.
    #[arg(long)]
    to: To,
    /// Write to this file instead of standard output.
    #[arg(short = 'o', value_name = "OUT")]
    output: Option<PathBuf>,
    /// Short names and minimal whitespace.
    #[arg(long)]
    compact: bool,
    /// The object to convert (default: `my_model`, else the first object).
    #[arg(long)]
    object: Option<String>,
    /// The box the shader traces, for --to glsl.
    #[arg(long, value_name = "X0,Y0,Z0,X1,Y1,Z1", default_value = "-10,-10,-10,10,10,10", allow_hyphen_values = true)]
    bbox: String,
}

pub fn run(args: &ConvertArgs) -> Result<ExitCode, String> {
    let source = crate::read_source(&args.file)?;
    let compiled = crate::compile_reporting(&source);
    let Some(program) = compiled.program else {
        return Ok(ExitCode::FAILURE);
    };
    let object = program.select(args.object.as_deref()).map_err(|e| e.to_string())?;
    let model = lower::compile::compile_model(&program, object).map_err(|e| e.to_string())?;
    let options = Options {
        compact: args.compact,
        source: args.file.file_name().map(|n| n.to_string_lossy().into_owned()),
        object: Some(program.objects[object].name.clone()),
        ..Default::default()
    };
    let text = match args.to {
        To::Js => js::generate(&model, &options),
        To::Glsl => {
            let bbox = crate::numbers(&args.bbox, "--bbox")?;
            let bbox: [f64; 6] =
                bbox.try_into().map_err(|_| "--bbox takes six numbers: X0,Y0,Z0,X1,Y1,Z1".to_string())?;
            let (params, _) = hyperfun::params::parse(&source.text);
            glsl::generate(&model, &options, &glsl::Scene { bbox, params })
        }
    }
    .map_err(|e| format!("{}: {e}", source.name))?;
    match &args.output {
        Some(path) => std::fs::write(path, text).map_err(|e| format!("cannot write {}: {e}", path.display()))?,
        None => print!("{text}"),
    }
    Ok(ExitCode::SUCCESS)
}
