//! HyperFun models compiled for the browser, from the same IR the native evaluators run
//! (`frep::model::Model`): [`js`] writes a self-contained ES module that evaluates the model
//! in f64, [`glsl`] a GLSL ES 3.00 fragment shader that ray-marches it, with the step bound
//! that [`lipschitz`] estimates. docs/CODEGEN.md describes both, with the table of which
//! library functions each runs and how ([`implementations`]), and the protected form
//! ([`Options::protected`]) that a viewer who may not read the source receives.

mod emit;
pub mod glsl;
pub mod implementations;
pub mod js;
pub mod lipschitz;
mod pieces;
mod shuffle;
mod sink;
mod steps;

use std::fmt;

/// A back end.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Target {
    JavaScript,
    Glsl,
}

impl fmt::Display for Target {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Target::JavaScript => "JavaScript",
            Target::Glsl => "GLSL",
        })
    }
}

#[derive(Clone, Debug, PartialEq)]
pub enum Error {
    /// The model calls a library function the back end has no port of.
    Unsupported { function: &'static str, target: Target },
    /// The model cannot be compiled for the back end for another reason.
    Model(String),
}

impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Error::Unsupported { function, target } => write!(f, "{function} is not available in {target} yet"),
            Error::Model(message) => f.write_str(message),
        }
    }
}

impl std::error::Error for Error {}

/// What every back end is told besides the model.
#[derive(Clone, Debug, Default)]
pub struct Options {
    /// Short names and minimal whitespace instead of readable output.
    pub compact: bool,
    /// The source file and object, named in the output's header.
    pub source: Option<String>,
    pub object: Option<String>,
    /// The protected form, shuffled by this seed: compact, with no comment or header at all
    /// (so neither `source` nor `object` appears), every step, call and constant array named
    /// by a number, and the steps in a random order the seed picks that keeps each after what
    /// it reads. Compile the model with its parameters fixed
    /// (`lower::compile::Params::Fixed`) first, so they are baked in and folded away.
    pub protected: Option<u64>,
}

impl Options {
    /// Whether the output is compact: asked for, or protected.
    fn is_compact(&self) -> bool {
        self.compact || self.protected.is_some()
    }

    /// The steps to print for `lowered`, the `k`th program of the output: shuffled when
    /// protected (each program by its own seed, so two programs are shuffled differently).
    fn arrange(&self, lowered: steps::Lowered, k: u64) -> steps::Lowered {
        match self.protected {
            Some(seed) => shuffle::shuffle(&lowered, seed.wrapping_add(k.wrapping_mul(0x9e37_79b9_7f4a_7c15))),
            None => lowered,
        }
    }
}

/// The variable name of step `i`: readable names say what it computes (`t12_sqrt`),
/// compact ones are `_` and the index in base 36 (a letter prefix could spell a keyword or a
/// built-in, such as `try` or `tan`).
fn step_name(lowered: &steps::Lowered, i: usize, compact: bool) -> String {
    if compact {
        let mut digits = Vec::new();
        let mut n = i;
        loop {
            digits.push(std::char::from_digit((n % 36) as u32, 36).expect("a base-36 digit"));
            n /= 36;
            if n == 0 {
                break;
            }
        }
        format!("_{}", digits.iter().rev().collect::<String>())
    } else {
        format!("t{i}_{}", lowered.steps[i].describe(&lowered.calls))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use frep::ir::{BinaryOp, Context};

    #[test]
    fn step_names_are_readable_or_short() {
        let mut ctx = Context::new();
        let x = ctx.var(0);
        let mut v = x;
        for _ in 0..1300 {
            v = ctx.binary(BinaryOp::Add, v, x);
        }
        let lowered = steps::Lowered::new(&ctx, &[v]);
        assert_eq!(step_name(&lowered, 12, false), "t12_add");
        assert_eq!(step_name(&lowered, 0, true), "_0");
        assert_eq!(step_name(&lowered, 1297, true), "_101");
    }
}
