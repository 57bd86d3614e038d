//! The sizes of the outputs without their text (`js::byte_length`, `glsl::shader_byte_length`)
//! are exactly the byte lengths of the text, for every example and corpus model and a model
//! calling each ported library function, readable, compact and protected.

mod common;

use codegen::lipschitz::{Estimate, CELLS};
use codegen::{glsl, js, Options};
use frep::model::Model;

use common::{cases, model_calling, Lcg};

/// Step bounds of many lengths and digits, as real estimates print them.
fn estimate(random: &mut Lcg) -> Estimate {
    let cells = (0..CELLS.pow(3)).map(|_| 10f64.powf(random.uniform(-3.0, 4.0))).collect::<Vec<_>>();
    let bound = cells.iter().cloned().fold(0.0, f64::max);
    Estimate {
        cells,
        bound,
        largest_gradient: random.uniform(0.0, 50.0),
        largest_difference: 1.0 / 3.0,
        settings: 3,
        samples: 107_811,
    }
}

fn check(name: &str, model: &Model, scene: &glsl::Scene, random: &mut Lcg) {
    let estimate = estimate(random);
    for (compact, protected) in [(false, None), (true, None), (false, Some(7))] {
        let options =
            Options { compact, source: Some(format!("{name}.hf")), object: Some("my_model".into()), protected };
        let module = js::generate(model, &options);
        assert_eq!(
            js::byte_length(model, &options),
            module.map(|text| text.len()),
            "{name}, compact {compact}, protected {protected:?}: JavaScript"
        );
        let shader = glsl::shader(model, &options, scene, &estimate);
        let length = glsl::shader_byte_length(model, &options, scene, &estimate);
        assert_eq!(length, shader.map(|text| text.len()), "{name}, compact {compact}, protected {protected:?}: GLSL");
    }
}

#[test]
fn sizes_are_the_byte_lengths_of_the_text_for_every_model() {
    let mut random = Lcg(11);
    let cases = cases();
    assert!(cases.iter().filter(|c| c.is_example).count() >= 10);
    for case in &cases {
        let scene = glsl::Scene { bbox: [-10.0, -10.0, -10.0, 10.0, 10.0, 10.0], params: case.specs.clone() };
        check(&case.name, &case.model, &scene, &mut random);
    }
    for function in hyperfun::library::functions() {
        let scene = glsl::Scene { bbox: [-2.0, -1.5, -1.0, 2.0, 1.5, 1.0], params: Vec::new() };
        check(function.name, &model_calling(function), &scene, &mut random);
    }
}
