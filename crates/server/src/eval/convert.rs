//! Conversion: a model as the JavaScript module or the GLSL ray-marching shader of
//! `crates/codegen`, for the converter page and the viewer's client-side display modes.
//!
//! The work runs on the evaluation pool: compiling is cheap, but the shader's step bounds
//! sample the model's gradient on a grid once per parameter setting, which for a heavy model
//! takes seconds. The estimate is made one setting at a time, with the job's token looked at
//! in between, and a model whose single setting would exceed [`ESTIMATE_BUDGET`] is refused.

use codegen::lipschitz::{self, Estimate};
use codegen::{glsl, js, Options, Target};
use frep::model::Model;
use frep::Cancel;
use hyperfun::SourceFile;
use lower::compile::{compile_within, Budget, Params};

use crate::eval::error::{Complexity, EvalError};
use crate::eval::meshing::DEFAULT_BOUNDS;
use crate::eval::model::{self, ModelRequest};

/// Points the step-bound estimate samples per parameter setting (`lipschitz`: 33³).
const ESTIMATE_SAMPLES: usize = 33 * 33 * 33;
/// The most tape operations times samples one setting of the estimate may cost: about a
/// second of a core for the gradient evaluator (a 28,000-operation model).
const ESTIMATE_BUDGET: usize = 1_000_000_000;

/// The model as `target`'s code, `compact` or readable: diagnostics (as `/api/compile` reports
/// them) if it does not compile, too complex past `operations` tape operations or past the
/// shader estimate's budget, invalid for an unknown object or a function the target lacks.
pub(crate) fn generate(
    req: &ModelRequest,
    target: Target,
    compact: bool,
    operations: usize,
    cancel: &Cancel,
) -> Result<String, EvalError> {
    let source = req.source();
    let file = SourceFile::new("model.hf", source);
    let Some(program) = hyperfun::compile(&file).program else {
        return Err(EvalError::DoesNotCompile { diagnostics: model::report(source).diagnostics });
    };
    let object = program.select(req.object()).map_err(|e| EvalError::Invalid(e.to_string()))?;
    let budget = Budget { cancel: cancel.clone(), ..Budget::default() };
    let model =
        compile_within(&program, object, Params::Inputs, budget).map_err(|e| model::lowering_error(&file, e))?;
    let count = model.tape().len();
    if count > operations {
        return Err(EvalError::TooComplex { what: Complexity::Conversion, operations: count, limit: operations });
    }
    let options = Options { compact, object: Some(program.objects[object].name.clone()), ..Default::default() };
    let code = match target {
        Target::JavaScript => js::generate(&model, &options),
        Target::Glsl => {
            let (params, _) = hyperfun::params::parse(source);
            // The box the shader traces: that of every example, as the viewer shows.
            let scene = glsl::Scene { bbox: DEFAULT_BOUNDS, params };
            let estimate = estimate(&model, &scene, cancel)?;
            glsl::shader(&model, &options, &scene, &estimate)
        }
    };
    code.map_err(|e| EvalError::Invalid(e.to_string()))
}

/// `lipschitz::estimate` over every parameter setting, one at a time, looking at the token in
/// between.
/// A cell's bound is the largest slope around it over all settings, so the bounds of the
/// settings taken one by one combine by their maximum into exactly the bounds of all at once.
fn estimate(model: &Model, scene: &glsl::Scene, cancel: &Cancel) -> Result<Estimate, EvalError> {
    let operations = model.shape_tape().len();
    if operations.saturating_mul(ESTIMATE_SAMPLES) > ESTIMATE_BUDGET {
        let limit = ESTIMATE_BUDGET / ESTIMATE_SAMPLES;
        return Err(EvalError::TooComplex { what: Complexity::Shader, operations, limit });
    }
    let settings = lipschitz::settings(&scene.params, model.a_dim);
    cancel.check()?;
    let mut all = lipschitz::estimate(model, scene.bbox, &settings[..1]);
    for setting in &settings[1..] {
        cancel.check()?;
        all = merge(all, lipschitz::estimate(model, scene.bbox, std::slice::from_ref(setting)));
    }
    cancel.check()?;
    Ok(all)
}

fn merge(a: Estimate, b: Estimate) -> Estimate {
    Estimate {
        cells: a.cells.iter().zip(&b.cells).map(|(x, y)| x.max(*y)).collect(),
        bound: a.bound.max(b.bound),
        largest_gradient: a.largest_gradient.max(b.largest_gradient),
        largest_difference: a.largest_difference.max(b.largest_difference),
        settings: a.settings + b.settings,
        samples: a.samples + b.samples,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use lower::compile::compile_model;

    #[test]
    fn estimates_made_one_setting_at_a_time_equal_the_estimate_of_all_at_once() {
        let source = "-- @param a[1] r 1..8 = 3\n-- @param a[2] k 0.1..4 = 1\n\
                      m(x[3], a[2]) { m = a[1]^2 - x[1]^2 - (a[2] * x[2])^2 - x[3]^2 * x[1]; }\n";
        let program = hyperfun::compile(&SourceFile::new("t.hf", source)).program.unwrap();
        let model = compile_model(&program, 0).unwrap();
        let (params, _) = hyperfun::params::parse(source);
        let scene = glsl::Scene { bbox: DEFAULT_BOUNDS, params };
        let settings = lipschitz::settings(&scene.params, model.a_dim);
        assert_eq!(settings.len(), 5);
        let all_at_once = lipschitz::estimate(&model, DEFAULT_BOUNDS, &settings);
        assert_eq!(estimate(&model, &scene, &Cancel::never()).unwrap(), all_at_once);
    }
}
