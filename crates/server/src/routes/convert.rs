//! `/api/convert`: a model as the JavaScript module or the GLSL ray-marching shader of
//! `crates/codegen`, for the converter page and the viewer's client-side display modes.
//!
//! The work runs on the evaluation pool: compiling is cheap, but the shader's step bounds
//! sample the model's gradient on a grid once per parameter setting, which for a heavy model
//! takes seconds. The estimate is made one setting at a time, with the deadline checked in
//! between, and a model whose single setting would exceed [`ESTIMATE_BUDGET`] is refused.

use axum::extract::State;
use axum::http::header::CONTENT_TYPE;
use axum::response::{IntoResponse, Response};
use axum::routing::post;
use axum::Router;
use codegen::lipschitz::{self, Estimate};
use codegen::{glsl, js, Options};
use frep::model::Model;
use lower::compile::compile_model;
use hyperfun::SourceFile;
use serde::Deserialize;
use serde_json::json;

use crate::analysis;
use crate::error::ApiError;
use crate::extract::Json;
use crate::pool::Deadline;
use crate::state::{Limits, SharedState};

/// The box the shader traces: that of every example, as the viewer shows.
const BOX: [f64; 6] = [-10.0, -10.0, -10.0, 10.0, 10.0, 10.0];
/// Points the step-bound estimate samples per parameter setting (`lipschitz`: 33³).
const ESTIMATE_SAMPLES: usize = 33 * 33 * 33;
/// The most tape operations times samples one setting of the estimate may cost: about a
/// second of a core for the gradient evaluator (a 28,000-operation model).
const ESTIMATE_BUDGET: usize = 1_000_000_000;

pub fn router() -> Router<SharedState> {
    Router::new().route("/api/convert", post(convert))
}

#[derive(Clone, Copy, Deserialize, PartialEq)]
#[serde(rename_all = "lowercase")]
enum To {
    Js,
    Glsl,
}

#[derive(Deserialize)]
struct ConvertRequest {
    source: String,
    to: To,
    #[serde(default)]
    compact: bool,
    #[serde(default)]
    object: Option<String>,
}

async fn convert(State(state): State<SharedState>, Json(req): Json<ConvertRequest>) -> Result<Response, ApiError> {
    state.limits.check_source(&req.source)?;
    let limits = state.limits.clone();
    let to = req.to;
    let code = state.pool.run(move |deadline| generate(&req, &limits, deadline)).await?;
    let content_type = match to {
        To::Js => "text/javascript; charset=utf-8",
        To::Glsl => "text/plain; charset=utf-8",
    };
    Ok(([(CONTENT_TYPE, content_type)], code).into_response())
}

fn generate(req: &ConvertRequest, limits: &Limits, deadline: &Deadline) -> Result<String, ApiError> {
    let file = SourceFile::new("model.hf", req.source.as_str());
    let Some(program) = hyperfun::compile(&file).program else {
        let mut error = ApiError::bad_request("the model does not compile");
        error.diagnostics = Some(json!(analysis::report(&req.source).diagnostics));
        return Err(error);
    };
    let object = program.select(req.object.as_deref()).map_err(|e| ApiError::invalid(e.to_string()))?;
    let model = compile_model(&program, object).map_err(|e| ApiError::invalid(e.to_string()))?;
    let operations = model.tape().len();
    if operations > limits.operations {
        return Err(ApiError::invalid(format!(
            "the model is too complex to convert: {operations} operations; the limit is {}",
            limits.operations
        ))
        .with_detail(json!({ "operations": operations, "limit": limits.operations })));
    }
    let options = Options { compact: req.compact, source: None, object: Some(program.objects[object].name.clone()) };
    let code = match req.to {
        To::Js => js::generate(&model, &options),
        To::Glsl => {
            let (params, _) = hyperfun::params::parse(&req.source);
            let scene = glsl::Scene { bbox: BOX, params };
            let estimate = estimate(&model, &scene, || deadline.check())?;
            glsl::shader(&model, &options, &scene, &estimate)
        }
    };
    code.map_err(|e| ApiError::invalid(e.to_string()))
}

/// `lipschitz::estimate` over every parameter setting, one at a time, `check`ing the deadline
/// in between.
/// A cell's bound is the largest slope around it over all settings, so the bounds of the
/// settings taken one by one combine by their maximum into exactly the bounds of all at once.
fn estimate(
    model: &Model,
    scene: &glsl::Scene,
    check: impl Fn() -> Result<(), ApiError>,
) -> Result<Estimate, ApiError> {
    let operations = model.shape_tape().len();
    if operations.saturating_mul(ESTIMATE_SAMPLES) > ESTIMATE_BUDGET {
        return Err(ApiError::invalid(format!(
            "the model is too complex for the ray-marching shader: its shape is {operations} operations; \
             the limit is {}",
            ESTIMATE_BUDGET / ESTIMATE_SAMPLES
        ))
        .with_detail(json!({ "operations": operations, "limit": ESTIMATE_BUDGET / ESTIMATE_SAMPLES })));
    }
    let settings = lipschitz::settings(&scene.params, model.a_dim);
    check()?;
    let mut all = lipschitz::estimate(model, scene.bbox, &settings[..1]);
    for setting in &settings[1..] {
        check()?;
        all = merge(all, lipschitz::estimate(model, scene.bbox, std::slice::from_ref(setting)));
    }
    check()?;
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

    #[test]
    fn estimates_made_one_setting_at_a_time_equal_the_estimate_of_all_at_once() {
        let source = "-- @param a[1] r 1..8 = 3\n-- @param a[2] k 0.1..4 = 1\n\
                      m(x[3], a[2]) { m = a[1]^2 - x[1]^2 - (a[2] * x[2])^2 - x[3]^2 * x[1]; }\n";
        let program = hyperfun::compile(&SourceFile::new("t.hf", source)).program.unwrap();
        let model = compile_model(&program, 0).unwrap();
        let (params, _) = hyperfun::params::parse(source);
        let scene = glsl::Scene { bbox: BOX, params };
        let settings = lipschitz::settings(&scene.params, model.a_dim);
        assert_eq!(settings.len(), 5);
        assert_eq!(estimate(&model, &scene, || Ok(())).unwrap(), lipschitz::estimate(&model, BOX, &settings));
    }
}
