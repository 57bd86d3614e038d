//! How well interval evaluation classifies the blocks of a grid (as the mesher does) on a
//! HyperFun model built with `|`, `&` and `\`: compiled to the R-function operations, against
//! the same model with the R-functions written out as arithmetic (how they used to compile),
//! which computes the same values bit for bit but is bounded term by term. On the 512 blocks
//! of 8³ cells of a 64³ grid, term by term decides none; the R-functions' bounds decide 424.

use frep::eval::{BatchEval, BulkEvaluator, IntervalEval, IntervalEvaluator};
use frep::interval::Interval;
use frep::model::Model;
use frep::tape::Tape;
use hyperfun::interp::{evaluate, Limits};
use hyperfun::{compile, SourceFile};
use lower::compile::compile_model;

/// Two overlapping balls, cut to a slab and bored through by a cylinder.
const SET_OPERATIONS: &str = "
my_model(x[3], a[1]) {
    b1 = 16 - (x[1] - 2) * (x[1] - 2) - x[2] * x[2] - x[3] * x[3];
    b2 = 16 - (x[1] + 2) * (x[1] + 2) - x[2] * x[2] - x[3] * x[3];
    slab = 9 - x[3] * x[3];
    hole = 4 - x[1] * x[1] - x[2] * x[2];
    my_model = ((b1 | b2) & slab) \\ hole;
}";

/// The same with the R-functions as arithmetic.
const WRITTEN_OUT: &str = "
my_model(x[3], a[1]) {
    b1 = 16 - (x[1] - 2) * (x[1] - 2) - x[2] * x[2] - x[3] * x[3];
    b2 = 16 - (x[1] + 2) * (x[1] + 2) - x[2] * x[2] - x[3] * x[3];
    slab = 9 - x[3] * x[3];
    hole = 4 - x[1] * x[1] - x[2] * x[2];
    u = b1 + b2 + sqrt(b1 * b1 + b2 * b2);
    i = u + slab - sqrt(u * u + slab * slab);
    my_model = i - hole - sqrt(i * i + hole * hole);
}";

/// Grid points per axis (64 cells over -10..10) and cells per block.
const CELLS: usize = 64;
const BLOCK: usize = 8;

fn coordinate(i: usize) -> f32 {
    (-10.0 + 20.0 * i as f64 / CELLS as f64) as f32
}

fn model(source: &str) -> (hyperfun::checked::Program, Model) {
    let program = compile(&SourceFile::new("t.hf", source)).program.expect("compiles");
    let model = compile_model(&program, 0).unwrap();
    (program, model)
}

/// The number of blocks whose bounds show they hold no surface (all inside or all outside),
/// after checking each such block's grid points against batch evaluation.
fn decided_blocks(model: &Model) -> usize {
    let tape = Tape::new(&model.ctx, &[model.f()]);
    let mut bounds = IntervalEval::new(&tape);
    let mut batch = BatchEval::new(&tape);
    let blocks = CELLS / BLOCK;
    let mut decided = 0;
    for (bx, by, bz) in (0..blocks).flat_map(|x| (0..blocks).flat_map(move |y| (0..blocks).map(move |z| (x, y, z)))) {
        let range = |b: usize| Interval::new(coordinate(b * BLOCK), coordinate((b + 1) * BLOCK));
        let f = bounds.eval(&[range(bx), range(by), range(bz)], &[])[0];
        let inside = !f.maybe_nan && f.lo >= 0.0;
        if !inside && f.hi >= 0.0 {
            continue;
        }
        decided += 1;
        let mut columns: [Vec<f32>; 3] = Default::default();
        for i in 0..=BLOCK {
            for j in 0..=BLOCK {
                for k in 0..=BLOCK {
                    for (c, (b, n)) in columns.iter_mut().zip([(bx, i), (by, j), (bz, k)]) {
                        c.push(coordinate(b * BLOCK + n));
                    }
                }
            }
        }
        let mut values = vec![0.0f32; columns[0].len()];
        batch.eval(&[&columns[0], &columns[1], &columns[2]], &[], &mut [&mut values]);
        assert!(values.iter().all(|&v| (v >= 0.0) == inside), "block {bx},{by},{bz} is not all {inside}: {f:?}");
    }
    decided
}

#[test]
fn set_operations_prune_far_more_blocks_than_their_terms() {
    let (program, fast) = model(SET_OPERATIONS);
    let (_, slow) = model(WRITTEN_OUT);
    // The same values, bit for bit, as each other and as the reference interpreter.
    for i in 0..2000u32 {
        let x: Vec<f64> = (0..3).map(|k| ((i * 7919 + k * 104729) % 4001) as f64 / 200.0 - 10.0).collect();
        let (a, b) = (fast.ctx.eval(&[fast.f()], &x, &[])[0], slow.ctx.eval(&[slow.f()], &x, &[])[0]);
        let reference = evaluate(&program, 0, &x, &[], Limits::default()).f;
        assert!(a.to_bits() == b.to_bits() && a.to_bits() == reference.to_bits(), "at {x:?}: {a}, {b}, {reference}");
    }
    let total = (CELLS / BLOCK).pow(3);
    let (before, after) = (decided_blocks(&slow), decided_blocks(&fast));
    eprintln!("blocks without the surface: {before} of {total} bounded term by term, {after} with the R-functions");
    assert!(after > before, "{after} <= {before}");
    assert!(after * 5 >= total * 4, "only {after} of {total} blocks decided");
}

#[test]
fn a_blend_adds_at_most_its_bump_to_the_union_bounds() {
    let (_, blend) = model("my_model(x[3], a[1]) { my_model = hfBlendUni(x[1], x[2], 0.5, 1, 2); }");
    let (_, union) = model("my_model(x[3], a[1]) { my_model = x[1] | x[2]; }");
    let mut bounds = [&blend, &union].map(|m| IntervalEval::new(&Tape::new(&m.ctx, &[m.f()])));
    let mut seed = 1u64;
    let mut next = || {
        seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        ((seed >> 11) as f64 / (1u64 << 53) as f64 * 40.0 - 20.0) as f32
    };
    for _ in 0..2000 {
        let area: Vec<Interval> = (0..3).map(|_| Interval::new(next(), next())).collect();
        let [b, u] = [0, 1].map(|k| bounds[k].eval(&area, &[])[0]);
        // The bump 0.5 / (1 + x² + (y/2)²) lies in [0, 0.5]: up to rounding, the blend's
        // bounds are the union's, its upper one raised by at most 0.5.
        let slack = 1e-5 * (1.0 + u.lo.abs().max(u.hi.abs()));
        assert!(
            !b.maybe_nan && b.lo >= u.lo - slack && b.hi <= u.hi + 0.5 + slack && b.hi >= u.hi - slack,
            "{area:?}: {b:?} vs {u:?}"
        );
    }
    // Away from both surfaces the bump's bound is as small as the bump: here at most
    // 0.5 / (1 + 10² + 5²).
    let far = [Interval::new(10.0, 20.0), Interval::new(-20.0, -10.0), Interval::new(-1.0, 1.0)];
    let [b, u] = [0, 1].map(|k| bounds[k].eval(&far, &[])[0]);
    assert!(b.hi - u.hi <= 0.5 / 126.0 + 1e-4 && b.lo >= u.lo, "{b:?} vs {u:?}");
}
