//! Conversion: a model as the JavaScript module or the GLSL ray-marching shader of
//! `crates/codegen`, for the converter page and the viewer's client-side display modes, in
//! one of two [`Form`]s: open (the parameters free, the object named) or protected, for a
//! viewer who may have the shape but not the source: the parameters baked in and the
//! constants folded with them, and codegen's protected output (no comment or header, every
//! name a number, the steps in an order a seed shuffles).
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

/// What the code keeps of the model.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) enum Form {
    /// The parameters free (`a`), the object named; `compact` or readable.
    Open { compact: bool },
    /// Only the shape with the request's parameter values (or the defaults): nothing of the
    /// source's names, comments or parameters; `seed` shuffles the steps.
    Protected { seed: u64 },
}

/// The model as `target`'s code in `form`: diagnostics (as `/api/compile` reports them) if it
/// does not compile, too complex past `operations` tape operations or past the shader
/// estimate's budget, invalid for an unknown object or a function the target lacks.
pub(crate) fn generate(
    req: &ModelRequest,
    target: Target,
    form: Form,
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
    let values = req.param_values(&program, object);
    let params = match form {
        Form::Open { .. } => Params::Inputs,
        Form::Protected { .. } => Params::Fixed(&values),
    };
    let mut model = compile_within(&program, object, params, budget).map_err(|e| model::lowering_error(&file, e))?;
    let count = model.tape().len();
    if count > operations {
        return Err(EvalError::TooComplex { what: Complexity::Conversion, operations: count, limit: operations });
    }
    let (options, specs) = match form {
        Form::Open { compact } => {
            let object = Some(program.objects[object].name.clone());
            (Options { compact, object, ..Options::default() }, hyperfun::params::parse(source).0)
        }
        Form::Protected { seed } => {
            // The values are constants of the model now: the code takes no parameters.
            model.a_dim = 0;
            (Options { protected: Some(seed), ..Options::default() }, Vec::new())
        }
    };
    let code = match target {
        Target::JavaScript => js::generate(&model, &options),
        Target::Glsl => {
            // The box the shader traces: that of every example, as the viewer shows.
            let scene = glsl::Scene { bbox: DEFAULT_BOUNDS, params: specs };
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

    /// A model with a marker in a comment, an unusual constant, and names of its own.
    const MARKED: &str = "-- SECRET-MARKER-7f3a: the widget's shape\n\
        -- @param a[1] spread 1..5 = 3 (how far the lobes reach)\n\
        secretWidget(x[3], a[1], s[3])\n{\n  array centre[3];\n  centre = [0, 0, 0];\n\
        lobeRadius = 0.7316529 * a[1] * 4;\n  s = [0.9, 0.2, 0.1];\n\
        secretWidget = hfSphere(x, centre, lobeRadius);\n}\n";

    fn code(target: Target, form: Form, params: Option<Vec<f64>>) -> String {
        let req = ModelRequest::new(MARKED.into(), params, None, 1 << 20).unwrap();
        generate(&req, target, form, 100_000, &Cancel::never()).unwrap()
    }

    #[test]
    fn the_protected_form_holds_nothing_of_the_source_but_the_shape() {
        let secrets = ["SECRET-MARKER-7f3a", "0.7316529", "secretWidget", "lobeRadius", "centre", "spread", "lobes"];
        let lines: Vec<&str> = MARKED.lines().map(str::trim).filter(|l| l.len() >= 8).collect();
        for target in [Target::JavaScript, Target::Glsl] {
            let open = code(target, Form::Open { compact: false }, None);
            // The open form does show what the protected one must not: the test can fail.
            assert!(open.contains("0.7316529") && open.contains("secretWidget"), "{target}: {open}");
            let protected = code(target, Form::Protected { seed: 7 }, None);
            for secret in secrets.iter().chain(&lines) {
                assert!(!protected.contains(secret), "{target}: the protected form holds `{secret}`:\n{protected}");
            }
            // The parameter is baked in: another value is other code, and none is left free.
            assert_ne!(protected, code(target, Form::Protected { seed: 7 }, Some(vec![2.0])), "{target}");
            // Another seed, another order of the same steps.
            let reshuffled = code(target, Form::Protected { seed: 8 }, None);
            assert_ne!(reshuffled, protected, "{target}");
        }
        assert!(code(Target::JavaScript, Form::Protected { seed: 7 }, None).contains("export const params = 0;"));
    }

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
