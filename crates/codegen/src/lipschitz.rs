//! Estimates of a model's Lipschitz constant over the cells of a box, for the ray marcher's
//! step `|f| / L`: HyperFun fields are not distance fields, so the step needs a bound on how
//! fast f can change where the ray is.
//!
//! f is sampled on a grid with frep's `GradientEval`, for every parameter setting given.
//! A cell's slope is the largest gradient magnitude at the samples on it and the largest
//! difference quotient |f(p) - f(q)| / |p - q| between neighbouring samples in it (which
//! also sees jumps of the field that gradients do not). Its bound is [`SAFETY`] times the
//! largest slope of the cell and its neighbours, so a step no longer than a cell, from
//! anywhere in the cell, stays where the bound holds. docs/CODEGEN.md gives the argument
//! and its limits.
//!
//! HyperFun's set operations are differentiated exactly (frep's `RUnion`, `RIntersection`):
//! `f1 + f2 ± r`, r = sqrt(f1² + f2²), has slopes 1 ± f_i / r in [0, 2] and, with
//! (f1, f2) = r (cos t, sin t), a gradient in (f1, f2) of length sqrt(3 ± 2 (cos t + sin t))
//! <= 1 + √2. So a union or intersection of operands with Lipschitz constants L1 and L2 has
//! one of at most (1 + √2) sqrt(L1² + L2²), and (2 + √2) L for parallel gradients of L each
//! (`x | x` is 2x + √2 |x|): steeper than either operand, which the samples see.

use frep::eval::{BulkEvaluator, Grad, GradientEval};
use frep::model::Model;

/// The padding over the largest sampled slope.
pub const SAFETY: f64 = 2.0;

/// Cells per axis.
pub const CELLS: usize = 8;

/// Sample intervals per cell and axis.
const SAMPLES_PER_CELL: usize = 4;

#[derive(Clone, Debug, PartialEq)]
pub struct Estimate {
    /// The bound of cell (i, j, k) at `(i * CELLS + j) * CELLS + k`, i along x; 0 where the
    /// field is flat there (or nothing finite was sampled).
    pub cells: Vec<f64>,
    /// The largest of them.
    pub bound: f64,
    pub largest_gradient: f64,
    pub largest_difference: f64,
    /// How many parameter settings and points in all were sampled.
    pub settings: usize,
    pub samples: usize,
}

/// Samples `model`'s f on the grid of `CELLS * 4 + 1` points per axis spanning `bbox`
/// (x0, y0, z0, x1, y1, z1), for each parameter setting in `settings`.
pub fn estimate(model: &Model, bbox: [f64; 6], settings: &[Vec<f64>]) -> Estimate {
    let n = CELLS * SAMPLES_PER_CELL + 1;
    let mut eval = GradientEval::new(&model.shape_tape());
    let step: Vec<f64> = (0..3).map(|k| (bbox[k + 3] - bbox[k]) / (n - 1) as f64).collect();
    let index = |i: usize, j: usize, l: usize| (i * n + j) * n + l;
    let mut columns: Vec<Vec<f32>> = (0..3).map(|_| Vec::with_capacity(n * n * n)).collect();
    for i in 0..n {
        for j in 0..n {
            for l in 0..n {
                for (k, c) in [i, j, l].into_iter().enumerate() {
                    columns[k].push((bbox[k] + step[k] * c as f64) as f32);
                }
            }
        }
    }
    let vars: Vec<&[f32]> = columns.iter().map(Vec::as_slice).collect();
    let mut values = vec![Grad::default(); n * n * n];
    let mut slope = vec![0.0f64; CELLS * CELLS * CELLS];
    let cell = |c: [usize; 3]| (c[0] * CELLS + c[1]) * CELLS + c[2];
    let (mut largest_gradient, mut largest_difference) = (0.0f64, 0.0f64);
    for setting in settings {
        let params: Vec<f32> = setting.iter().map(|&v| v as f32).collect();
        eval.eval(&vars, &params, &mut [values.as_mut_slice()]);
        for i in 0..n {
            for j in 0..n {
                for l in 0..n {
                    let at = [i, j, l];
                    let g = values[index(i, j, l)];
                    let magnitude = g.d.iter().map(|&d| (d as f64) * (d as f64)).sum::<f64>().sqrt();
                    if magnitude.is_finite() {
                        largest_gradient = largest_gradient.max(magnitude);
                        // A sample on a cell border counts for the cells on both sides.
                        let owners = at.map(|c| {
                            let c = c / SAMPLES_PER_CELL;
                            (c.saturating_sub(1), c.min(CELLS - 1))
                        });
                        for a in owners[0].0..=owners[0].1 {
                            for b in owners[1].0..=owners[1].1 {
                                for c in owners[2].0..=owners[2].1 {
                                    let sample_in = |k: usize, c: usize| {
                                        (c * SAMPLES_PER_CELL..=(c + 1) * SAMPLES_PER_CELL).contains(&at[k])
                                    };
                                    if sample_in(0, a) && sample_in(1, b) && sample_in(2, c) {
                                        let s = &mut slope[cell([a, b, c])];
                                        *s = s.max(magnitude);
                                    }
                                }
                            }
                        }
                    }
                    // The edges from this sample to its next neighbours lie in one cell each.
                    for k in 0..3 {
                        if at[k] + 1 == n {
                            continue;
                        }
                        let mut next = at;
                        next[k] += 1;
                        let quotient = ((values[index(next[0], next[1], next[2])].v - g.v) as f64).abs() / step[k];
                        if quotient.is_finite() {
                            largest_difference = largest_difference.max(quotient);
                            let owner = at.map(|c| (c / SAMPLES_PER_CELL).min(CELLS - 1));
                            let s = &mut slope[cell(owner)];
                            *s = s.max(quotient);
                        }
                    }
                }
            }
        }
    }
    // Each cell's bound covers its neighbours too.
    let mut cells = vec![0.0f64; slope.len()];
    for i in 0..CELLS {
        for j in 0..CELLS {
            for l in 0..CELLS {
                let around = |c: usize| c.saturating_sub(1)..=(c + 1).min(CELLS - 1);
                let mut largest = 0.0f64;
                for a in around(i) {
                    for b in around(j) {
                        for c in around(l) {
                            largest = largest.max(slope[cell([a, b, c])]);
                        }
                    }
                }
                cells[cell([i, j, l])] = SAFETY * largest;
            }
        }
    }
    let bound = cells.iter().copied().fold(0.0, f64::max);
    Estimate {
        cells,
        bound,
        largest_gradient,
        largest_difference,
        settings: settings.len(),
        samples: settings.len() * n * n * n,
    }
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
        lower::compile::compile_model(&program, 0).unwrap()
    }

    const BOX: [f64; 6] = [-1.0, -1.0, -1.0, 1.0, 1.0, 1.0];

    #[test]
    fn a_linear_field_has_its_slope_padded_everywhere() {
        let m = model("m(x[3], a[1]) { m = 3 * x[1] - 4 * x[2] * a[1]; }");
        let e = estimate(&m, BOX, &[vec![1.0]]);
        assert!((e.largest_gradient - 5.0).abs() < 1e-5, "{e:?}");
        assert!(e.cells.iter().all(|&c| (c - 10.0).abs() < 1e-4), "{e:?}");
        // A parameter setting with a steeper field raises the bound.
        let e = estimate(&m, BOX, &[vec![1.0], vec![2.0]]);
        assert!((e.bound - 2.0 * 73f64.sqrt()).abs() < 1e-4, "{e:?}");
        assert_eq!(e.samples, 2 * 33 * 33 * 33);
    }

    #[test]
    fn cells_see_their_neighbours_and_no_further() {
        // Slope 2|x|, 2 at the x = 1 end: the last two layers of cells along x see the
        // last samples, the first layers only the gentle middle of the box.
        let m = model("m(x[3], a[1]) { m = x[1] * x[1]; }");
        let e = estimate(&m, BOX, &[vec![]]);
        let at = |i: usize| e.cells[(i * CELLS + 3) * CELLS + 3];
        assert!((at(CELLS - 1) - 4.0).abs() < 1e-4 && (at(CELLS - 2) - 4.0).abs() < 1e-4, "{e:?}");
        // Cell 3 spans x in -0.25..0; with its neighbours, up to |x| = 0.5: slope 1.
        assert!((at(3) - 2.0).abs() < 1e-4, "{e:?}");
    }

    #[test]
    fn set_operations_reach_their_derived_slopes() {
        // Along x = y (> 0 for the union, < 0 for the intersection), orthogonal unit gradients
        // give 1 + √2; one gradient twice gives 2 + √2. The grid has points on those lines.
        let cases = [
            ("x[1] | x[2]", 1.0 + 2f64.sqrt()),
            ("x[1] & x[2]", 1.0 + 2f64.sqrt()),
            ("x[1] | x[1]", 2.0 + 2f64.sqrt()),
        ];
        for (body, slope) in cases {
            let e = estimate(&model(&format!("m(x[3], a[1]) {{ m = {body}; }}")), BOX, &[vec![]]);
            assert!(e.largest_gradient <= slope + 1e-5 && e.largest_gradient >= slope - 1e-5, "{body}: {e:?}");
        }
    }

    #[test]
    fn jumps_count_through_the_differences() {
        // A step of height 1 between samples 1/16 apart: a slope of at least 16.
        let m = model("m(x[3], a[1]) { m = floor(x[1] + 0.01); }");
        let e = estimate(&m, BOX, &[vec![]]);
        assert_eq!(e.largest_gradient, 0.0);
        assert!((e.largest_difference - 16.0).abs() < 1e-4, "{e:?}");
    }

    #[test]
    fn settings_vary_one_parameter_at_a_time() {
        let (specs, _) = hyperfun::params::parse("-- @param a[2] r 1..3 = 2\n");
        assert_eq!(settings(&specs, 2), vec![vec![0.0, 2.0], vec![0.0, 1.0], vec![0.0, 3.0]]);
    }
}
