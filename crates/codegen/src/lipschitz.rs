//! An estimate of a model's Lipschitz constant over a box, for the ray marcher's step
//! `|f| / L`: HyperFun fields are not distance fields, so the step needs a bound on how fast
//! f can change.
//!
//! Sampled on a grid with frep's `GradientEval` for every parameter setting given: the
//! largest gradient magnitude at the samples, and the largest difference quotient
//! |f(p) - f(q)| / |p - q| between neighbouring samples (which also sees jumps of the field
//! the gradient does not), times [`SAFETY`] for what lies between the samples.
//! docs/CODEGEN.md gives the argument and its limits.

use frep::compile::Model;
use frep::gradient::{Grad, GradientEval};

/// The padding over the largest sampled slope.
pub const SAFETY: f64 = 2.0;

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Estimate {
    /// The bound to step with: `SAFETY` times the largest slope sampled (1 where the field
    /// is flat or nothing finite was sampled).
    pub bound: f64,
    pub largest_gradient: f64,
    pub largest_difference: f64,
    pub samples: usize,
}

/// Samples `model`'s f on `n`³ grid points spanning `bbox` (x0, y0, z0, x1, y1, z1) for each
/// parameter setting in `settings`.
pub fn estimate(model: &Model, bbox: [f64; 6], settings: &[Vec<f64>], n: usize) -> Estimate {
    let n = n.max(2);
    let mut eval = GradientEval::new(&model.shape_tape());
    let step: Vec<f64> = (0..3).map(|k| (bbox[k + 3] - bbox[k]) / (n - 1) as f64).collect();
    let axis = |k: usize, i: usize| (bbox[k] + step[k] * i as f64) as f32;
    // Point (i, j, l) is at index (i * n + j) * n + l.
    let mut columns = vec![Vec::with_capacity(n * n * n); 3];
    for i in 0..n {
        for j in 0..n {
            for l in 0..n {
                columns[0].push(axis(0, i));
                columns[1].push(axis(1, j));
                columns[2].push(axis(2, l));
            }
        }
    }
    let vars: Vec<&[f32]> = columns.iter().map(Vec::as_slice).collect();
    let mut values = vec![Grad::default(); n * n * n];
    let (mut largest_gradient, mut largest_difference) = (0.0f64, 0.0f64);
    for setting in settings {
        let params: Vec<f32> = setting.iter().map(|&v| v as f32).collect();
        eval.eval(&vars, &params, &mut [values.as_mut_slice()]);
        for (index, g) in values.iter().enumerate() {
            let magnitude = g.d.iter().map(|&d| (d as f64) * (d as f64)).sum::<f64>().sqrt();
            if magnitude.is_finite() {
                largest_gradient = largest_gradient.max(magnitude);
            }
            let (i, j, l) = (index / (n * n), index / n % n, index % n);
            for (k, (position, stride)) in [(i, n * n), (j, n), (l, 1)].into_iter().enumerate() {
                if position + 1 < n {
                    let quotient = ((values[index + stride].v - g.v) as f64).abs() / step[k];
                    if quotient.is_finite() {
                        largest_difference = largest_difference.max(quotient);
                    }
                }
            }
        }
    }
    let slope = largest_gradient.max(largest_difference);
    let bound = if slope > 0.0 { SAFETY * slope } else { 1.0 };
    Estimate { bound, largest_gradient, largest_difference, samples: settings.len() * n * n * n }
}

/// The parameter settings to sample: the defaults, then each documented parameter at the
/// ends of its range with the others at their defaults.
pub fn settings(specs: &[hyperfun::params::ParamSpec], count: usize) -> Vec<Vec<f64>> {
    let defaults = hyperfun::params::defaults(specs, count);
    let mut settings = vec![defaults.clone()];
    for spec in specs.iter().filter(|s| s.index <= count) {
        for end in [spec.min, spec.max] {
            let mut setting = defaults.clone();
            setting[spec.index - 1] = end;
            settings.push(setting);
        }
    }
    settings
}

#[cfg(test)]
mod tests {
    use super::*;

    fn model(source: &str) -> Model {
        let program = hyperfun::compile(&hyperfun::SourceFile::new("t.hf", source)).program.expect("compiles");
        frep::compile::compile_model(&program, 0).unwrap()
    }

    #[test]
    fn a_linear_field_has_its_slope_padded() {
        let m = model("m(x[3], a[1]) { m = 3 * x[1] - 4 * x[2] * a[1]; }");
        let e = estimate(&m, [-1.0, -1.0, -1.0, 1.0, 1.0, 1.0], &[vec![1.0]], 8);
        assert!((e.largest_gradient - 5.0).abs() < 1e-5, "{e:?}");
        assert!((e.bound - 10.0).abs() < 1e-4, "{e:?}");
        // A parameter setting with a steeper field raises the bound.
        let e = estimate(&m, [-1.0, -1.0, -1.0, 1.0, 1.0, 1.0], &[vec![1.0], vec![2.0]], 8);
        assert!((e.largest_gradient - 73f64.sqrt()).abs() < 1e-4, "{e:?}");
        assert_eq!(e.samples, 2 * 512);
    }

    #[test]
    fn jumps_count_through_the_differences() {
        // A step of height 1 between samples 0.25 apart: a slope of at least 4.
        let m = model("m(x[3], a[1]) { m = floor(x[1] + 0.1); }");
        let e = estimate(&m, [-1.0, -1.0, -1.0, 1.0, 1.0, 1.0], &[vec![]], 9);
        assert_eq!(e.largest_gradient, 0.0);
        assert!((e.largest_difference - 4.0).abs() < 1e-5, "{e:?}");
    }

    #[test]
    fn settings_vary_one_parameter_at_a_time() {
        let (specs, _) = hyperfun::params::parse("-- @param a[2] r 1..3 = 2\n");
        assert_eq!(settings(&specs, 2), vec![vec![0.0, 2.0], vec![0.0, 1.0], vec![0.0, 3.0]]);
    }
}
