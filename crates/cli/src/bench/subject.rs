//! The model a `bench eval` or `bench render2d` run measures: a Fidget `.vm` file or an object
//! of a HyperFun `.hf` file with its documented default parameters, and the cube it covers.

use std::path::PathBuf;

use frep::tape::Tape;
use lower::compile::{compile_model, compile_with, Params};
use render::sign_image::Inside;

#[derive(clap::Args)]
pub struct SubjectArgs {
    /// A Fidget `.vm` file (inside where f < 0) or a HyperFun `.hf` model (inside where
    /// f >= 0).
    pub file: PathBuf,
    /// The cube measured, as MIN,MAX on every axis [default: -1,1 for `.vm` (the Prospero
    /// task), HyperFun's -10,10 for `.hf`].
    #[arg(long, value_name = "MIN,MAX", allow_hyphen_values = true)]
    pub bounds: Option<String>,
    /// For `.hf` files: the object to measure (default: `my_model`, else the first).
    #[arg(long)]
    pub object: Option<String>,
}

/// How a HyperFun model's default parameters enter its tape.
#[derive(Clone, Copy)]
pub enum Defaults {
    /// As tape inputs, given at each evaluation (what the interactive paths do).
    Inputs,
    /// As constants, so that interval pruning and simplification see them.
    CompiledIn,
}

/// A loaded model: the tape of its shape and what the benchmarks report about it.
pub struct Subject {
    pub tape: Tape,
    /// The model's size: a `.vm` file's clauses, a HyperFun tape's instructions.
    pub clauses: usize,
    /// How many coordinates `x` the model reads.
    pub x_dim: usize,
    pub inside: Inside,
    /// The parameter values to evaluate with (empty when none or compiled in).
    pub params: Vec<f32>,
    pub bounds: (f64, f64),
}

impl SubjectArgs {
    pub fn load(&self, defaults: Defaults) -> Result<Subject, String> {
        let path = &self.file;
        let mut subject = if path.extension().is_some_and(|e| e == "vm") {
            let text = std::fs::read_to_string(path).map_err(|e| format!("cannot read {}: {e}", path.display()))?;
            let model = frep::vm::parse(&text).map_err(|e| format!("{}: {e}", path.display()))?;
            Subject {
                tape: Tape::new(&model.ctx, &[model.root]),
                clauses: model.clauses,
                x_dim: if model.is_3d { 3 } else { 2 },
                inside: Inside::Negative,
                params: Vec::new(),
                bounds: (-1.0, 1.0),
            }
        } else {
            self.load_hyperfun(defaults)?
        };
        if let Some(text) = &self.bounds {
            subject.bounds = parse_bounds(text)?;
        }
        Ok(subject)
    }

    fn load_hyperfun(&self, defaults: Defaults) -> Result<Subject, String> {
        let path = &self.file;
        let source = crate::read_source(path)?;
        let program =
            crate::compile_reporting(&source).program.ok_or_else(|| format!("{} does not compile", path.display()))?;
        let object = program.select(self.object.as_deref()).map_err(|e| e.to_string())?;
        let values =
            hyperfun::params::defaults(&hyperfun::params::parse(&source.text).0, program.objects[object].a_dim());
        let compiled = match defaults {
            Defaults::Inputs => compile_model(&program, object),
            Defaults::CompiledIn => compile_with(&program, object, Params::Fixed(&values)),
        };
        let model = compiled.map_err(|e| format!("{}: {e}", path.display()))?;
        let params = match defaults {
            Defaults::Inputs => values.iter().map(|&v| v as f32).collect(),
            Defaults::CompiledIn => Vec::new(),
        };
        let tape = model.shape_tape();
        Ok(Subject {
            clauses: tape.len(),
            tape,
            x_dim: model.x_dim,
            inside: Inside::NonNegative,
            params,
            bounds: (-10.0, 10.0),
        })
    }
}

fn parse_bounds(text: &str) -> Result<(f64, f64), String> {
    let parsed =
        text.split_once(',').and_then(|(a, b)| Some((a.trim().parse::<f64>().ok()?, b.trim().parse::<f64>().ok()?)));
    match parsed {
        Some((lo, hi)) if lo.is_finite() && hi.is_finite() && lo < hi => Ok((lo, hi)),
        _ => Err(format!("--bounds {text}: expected MIN,MAX with MIN < MAX")),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bounds_are_two_ordered_numbers() {
        assert_eq!(parse_bounds("-10, 10"), Ok((-10.0, 10.0)));
        for bad in ["1,-1", "1,1", "1", "a,b", "-inf,1"] {
            assert!(parse_bounds(bad).unwrap_err().contains("MIN < MAX"), "{bad}");
        }
    }
}
