//! Every expansion against its reference implementation at random arguments, as constants, as
//! variables and mixed; and the folding of constant parameters.

use super::*;
use frep::ir::Node;
use hyperfun::library::{self, Arg};

/// A deterministic random source (SplitMix64) and the values drawn so far for the current
/// case, which later values sometimes repeat so that equalities (a1 = a2, a point on a bound)
/// occur.
struct Gen {
    state: u64,
    drawn: Vec<f64>,
}

impl Gen {
    fn new(seed: u64) -> Gen {
        Gen { state: seed, drawn: Vec::new() }
    }

    fn next(&mut self) -> u64 {
        self.state = self.state.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.state;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    }

    fn chance(&mut self, p: f64) -> bool {
        ((self.next() >> 11) as f64 / (1u64 << 53) as f64) < p
    }

    fn below(&mut self, n: usize) -> usize {
        (self.next() % n as u64) as usize
    }

    fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * ((self.next() >> 11) as f64 / (1u64 << 53) as f64)
    }

    fn keep(&mut self, v: f64) -> f64 {
        self.drawn.push(v);
        v
    }

    /// An earlier value of this case, if any, with probability `p`.
    fn repeat(&mut self, p: f64) -> Option<f64> {
        if self.drawn.is_empty() || !self.chance(p) {
            return None;
        }
        let k = self.below(self.drawn.len());
        Some(self.drawn[k])
    }

    /// A coordinate in [-10, 10].
    fn coordinate(&mut self) -> f64 {
        let v = self.repeat(0.05).unwrap_or_else(|| self.uniform(-10.0, 10.0));
        self.keep(v)
    }

    /// A parameter: mostly in [-10, 10], often 0, at the EPS threshold, an integer, not finite
    /// or vanishingly small, or a repeat.
    fn param(&mut self) -> f64 {
        if let Some(v) = self.repeat(0.15) {
            return self.keep(v);
        }
        let sign = if self.chance(0.5) { 1.0 } else { -1.0 };
        let v = match self.below(32) {
            0..=3 => 0.0,
            4 => -0.0,
            5 => sign * EPS * [0.5, 1.0, 1.5][self.below(3)],
            6 | 7 => self.below(9) as f64 - 4.0,
            8 => [f64::NAN, f64::INFINITY, f64::NEG_INFINITY, 1e-60, 1e300][self.below(5)],
            _ => self.uniform(-10.0, 10.0),
        };
        self.keep(v)
    }

    /// A positive size (a blob's radius, a space map's influence), sometimes any parameter.
    fn size(&mut self) -> f64 {
        if self.chance(0.3) {
            self.param()
        } else {
            let v = self.uniform(0.1, 6.0);
            self.keep(v)
        }
    }

    fn real(&mut self) -> Arg {
        Arg::Real(self.param())
    }

    fn reals(&mut self, n: usize) -> Vec<Arg> {
        (0..n).map(|_| self.real()).collect()
    }

    fn point(&mut self, n: usize) -> Vec<f64> {
        (0..n).map(|_| self.coordinate()).collect()
    }

    /// Near `v`: `v` itself sometimes, else within 4 of it.
    fn near(&mut self, v: f64) -> f64 {
        let w = if self.chance(0.2) { v } else { v + self.uniform(-4.0, 4.0) };
        self.keep(w)
    }

    fn array(&mut self, n: usize, mut item: impl FnMut(&mut Gen) -> f64) -> Arg {
        Arg::Array((0..n).map(|_| item(self)).collect())
    }
}

/// The point, a centre (sometimes the point itself) and `reals` parameters.
fn centred(g: &mut Gen, reals: usize) -> Vec<Arg> {
    let x = g.point(3);
    let centre: Vec<f64> = x.iter().map(|&v| if g.chance(0.3) { v } else { g.coordinate() }).collect();
    let mut args = vec![Arg::Array(x), Arg::Array(centre)];
    args.extend(g.reals(reals));
    args
}

/// The point, a centre and `n` sizes (mostly positive: the sentinel for any degenerate one
/// must not crowd out the ordinary values).
fn sized(g: &mut Gen, n: usize) -> Vec<Arg> {
    let mut args = centred(g, 0);
    args.extend((0..n).map(|_| Arg::Real(g.size())));
    args
}

/// A blob sum's arguments: a point of 3 or 4 items, 1-4 blobs near it (or centred at it), `per_blob` arrays of
/// sizes and the threshold.
fn blobs(g: &mut Gen, per_blob: usize) -> Vec<Arg> {
    let size = 3 + g.below(2);
    let x = g.point(size);
    let n = 1 + g.below(4);
    let centres: Vec<[f64; 3]> =
        (0..n).map(|_| if g.chance(0.3) { [x[0], x[1], x[2]] } else { [0, 1, 2].map(|k| g.near(x[k])) }).collect();
    let mut args = vec![Arg::Array(x)];
    args.extend((0..3).map(|k| Arg::Array(centres.iter().map(|c| c[k]).collect())));
    for _ in 0..per_blob {
        args.push(g.array(n, Gen::size));
    }
    args.push(g.real());
    args
}

/// A transformation's arguments: a point of 3-5 items, then `reals` parameters.
fn moving(g: &mut Gen, reals: usize) -> Vec<Arg> {
    let n = 3 + g.below(3);
    let mut args = vec![Arg::Array(g.point(n))];
    args.extend(g.reals(reals));
    args
}

/// A taper's arguments: the interval is often empty, the point often at its end.
fn taper(g: &mut Gen) -> Vec<Arg> {
    let mut args = moving(g, 4);
    let a1 = g.param();
    let empty = g.chance(0.3);
    args[1] = Arg::Real(a1);
    if empty {
        args[2] = Arg::Real(a1);
    }
    if let Arg::Array(x) = &mut args[0] {
        for v in &mut x[..3] {
            if g.chance(0.3) {
                *v = a1;
            }
        }
    }
    args
}

/// A space map's arguments: a point, and 1-3 control triples whose targets lie near it.
fn space_map(g: &mut Gen) -> Vec<Arg> {
    let x = g.point(3);
    let n = 3 * (1 + g.below(3));
    let source = g.array(n, Gen::coordinate);
    let target = g.array(n, |g| {
        let c = g.below(3);
        g.near(x[c])
    });
    let b = g.array(n, |g| {
        let s = g.size();
        if g.chance(0.3) {
            -s
        } else {
            s
        }
    });
    vec![Arg::Array(x), source, target, b]
}

/// An attribute array of `n` items in [0, 1].
fn colours(g: &mut Gen, n: usize) -> Arg {
    g.array(n, |g| g.uniform(0.0, 1.0))
}

/// A value that is 0 (or -0, or just around 0) often: a shape's value at a boundary.
fn field(g: &mut Gen) -> Arg {
    let v = match g.below(8) {
        0 => 0.0,
        1 => -0.0,
        2 => g.uniform(-2.0 * EPS, 2.0 * EPS),
        _ => g.uniform(-10.0, 10.0),
    };
    Arg::Real(g.keep(v))
}

/// An `op` of `hfA_Union`: one of its mixes, a value truncated to one, or none of them.
fn union_op(g: &mut Gen) -> Arg {
    let ops = [-1.0, -0.5, 0.0, 0.7, 1.0, 2.0, 2.9, 3.0, 4.0, 4.5, 5.0, f64::NAN];
    Arg::Real(if g.chance(0.8) { ops[g.below(ops.len())] } else { g.param() })
}

/// What a function does with degenerate arguments, which the generator must provoke.
#[derive(Clone, Copy, PartialEq)]
enum Degenerate {
    Never,
    Sentinel,
    Fault,
}

type Generator = fn(&mut Gen) -> Vec<Arg>;

use Degenerate::{Fault, Never, Sentinel};

const CASES: &[(&str, Degenerate, Generator)] = &[
    ("hfSphere", Never, |g| centred(g, 1)),
    ("hfEllipsoid", Sentinel, |g| centred(g, 3)),
    ("hfCylinderX", Never, |g| centred(g, 1)),
    ("hfCylinderY", Never, |g| centred(g, 1)),
    ("hfCylinderZ", Never, |g| centred(g, 1)),
    ("hfEllCylX", Sentinel, |g| centred(g, 2)),
    ("hfEllCylY", Sentinel, |g| centred(g, 2)),
    ("hfEllCylZ", Sentinel, |g| centred(g, 2)),
    ("hfTorusX", Never, |g| centred(g, 2)),
    ("hfTorusY", Never, |g| centred(g, 2)),
    ("hfTorusZ", Never, |g| centred(g, 2)),
    ("hfBlock", Sentinel, |g| sized(g, 3)),
    ("hfConeX", Fault, |g| centred(g, 1)),
    ("hfConeY", Fault, |g| centred(g, 1)),
    ("hfConeZ", Fault, |g| centred(g, 1)),
    ("hfEllConeX", Fault, |g| centred(g, 2)),
    ("hfEllConeY", Fault, |g| centred(g, 2)),
    ("hfEllConeZ", Fault, |g| centred(g, 2)),
    ("hfSuperell", Sentinel, |g| sized(g, 5)),
    ("hfBlobby", Never, |g| blobs(g, 2)),
    ("hfMetaBall", Never, |g| blobs(g, 2)),
    ("hfSoft", Fault, |g| blobs(g, 1)),
    ("hfNoiseG", Never, |g| {
        let mut args = vec![Arg::Array(g.point(3))];
        args.extend(g.reals(3));
        args
    }),
    ("hfBlendUni", Fault, |g| vec![field(g), field(g), g.real(), g.real(), g.real()]),
    ("hfBlendInt", Fault, |g| vec![field(g), field(g), g.real(), g.real(), g.real()]),
    ("hfShift3D", Never, |g| moving(g, 3)),
    ("hfScale3D", Fault, |g| moving(g, 3)),
    ("hfRotate3DX", Never, |g| moving(g, 1)),
    ("hfRotate3DY", Never, |g| moving(g, 1)),
    ("hfRotate3DZ", Never, |g| moving(g, 1)),
    ("hfTwistX", Fault, |g| moving(g, 4)),
    ("hfTwistY", Fault, |g| moving(g, 4)),
    ("hfTwistZ", Fault, |g| moving(g, 4)),
    ("hfStretch3D", Fault, |g| {
        let size = 3 + g.below(2);
        let mut args = vec![Arg::Array(g.point(size)), Arg::Array(g.point(3))];
        args.extend(g.reals(3));
        args
    }),
    ("hfTaperX", Fault, taper),
    ("hfTaperY", Fault, taper),
    ("hfTaperZ", Fault, taper),
    ("hfSpaceMapCubic", Fault, space_map),
    ("hfSpaceMapExp", Fault, space_map),
    ("hfA_SetColor", Never, |g| {
        let size = 3 + g.below(3);
        let s = colours(g, size);
        vec![field(g), s, g.real(), g.real(), g.real()]
    }),
    ("hfA_SetAttributes", Never, |g| {
        let (n, m) = (1 + g.below(5), 1 + g.below(5));
        vec![field(g), colours(g, n), colours(g, m)]
    }),
    ("hfA_Union", Never, |g| {
        let n = 1 + g.below(4);
        let (m1, m2) = (n + g.below(2), n + g.below(2));
        let (out, c1, c2) = (colours(g, n), colours(g, m1), colours(g, m2));
        vec![field(g), field(g), out, c1, c2, union_op(g)]
    }),
    ("hfA_Lerp", Fault, |g| lerp(g)),
    ("hfA_Cerp", Fault, |g| lerp(g)),
    ("hfA_Clamp", Never, |g| g.reals(3)),
    ("hfA_Step", Never, |g| g.reals(2)),
    ("hfA_Pulse", Never, |g| g.reals(3)),
    ("hfA_SmoothStep", Fault, |g| {
        // The fault needs f = a = b.
        let mut args = g.reals(6);
        let a = g.param();
        for k in [3, 5] {
            if g.chance(0.3) {
                args[k] = Arg::Real(a);
            }
        }
        args[4] = Arg::Real(a);
        args
    }),
    ("hfA_Floor", Never, |g| g.reals(1)),
    ("hfA_Modulo", Fault, |g| g.reals(2)),
    ("hfA_Wave", Never, |g| g.reals(4)),
];

fn lerp(g: &mut Gen) -> Vec<Arg> {
    let n = 1 + g.below(4);
    let s = g.array(n, |_| f64::NAN);
    let m = n + g.below(2);
    let (s1, s2) = (colours(g, m), colours(g, n));
    vec![s, s1, s2, g.real(), g.real(), g.real()]
}

/// Random argument sets per function and per way of passing them.
const CASES_PER_FUNCTION: usize = 3000;

fn close(found: f64, expected: f64) -> bool {
    found == expected
        || (found.is_nan() && expected.is_nan())
        || (found - expected).abs() <= 1e-12 * found.abs().max(expected.abs())
}

/// What the reference implementation did with one argument set.
enum Outcome {
    Value(f64),
    Fault,
}

/// Expands `function` on `values`, each passed as a variable with probability
/// `variable_share` and otherwise as a constant, evaluates the expansion with `Context::eval`
/// and compares its outputs and fault flag with the reference implementation.
fn check(function: &'static Function, values: &[Arg], variable_share: f64, g: &mut Gen) -> Result<Outcome, String> {
    let mut ctx = Context::new();
    let mut vars = Vec::new();
    let mut node = |ctx: &mut Context, v: f64| {
        if g.chance(variable_share) {
            vars.push(v);
            ctx.var(vars.len() as u32 - 1)
        } else {
            ctx.constant(v)
        }
    };
    let args: Vec<CallArg> = values
        .iter()
        .map(|a| match a {
            Arg::Real(v) => CallArg::Real(node(&mut ctx, *v)),
            Arg::Array(items) => CallArg::Array(items.iter().map(|&v| node(&mut ctx, v)).collect()),
            Arg::Str(s) => CallArg::Str(s.clone()),
        })
        .collect();
    let count = Call { callee: library_callee(function), args: args.clone() }.output_count();
    let expansion = library_call(&mut ctx, function, args);
    if !ctx.calls().is_empty() {
        return Err("not expanded".into());
    }
    if expansion.outputs.len() != count {
        return Err(format!("{} outputs, not {count}", expansion.outputs.len()));
    }
    let mut roots = expansion.outputs.clone();
    roots.extend(expansion.fault);
    let found = ctx.eval(&roots, &vars, &[]);
    let fault = if expansion.fault.is_some() { found[count] } else { 0.0 };
    let mut reference_args = values.to_vec();
    match (function.eval)(&mut library::Args(&mut reference_args)) {
        Err(_) if fault == 1.0 => Ok(Outcome::Fault),
        Err(e) => Err(format!("the reference faults ({e}), the expansion's fault flag is {fault}")),
        Ok(_) if fault != 0.0 => Err(format!("the expansion's fault flag is {fault}, the reference does not fault")),
        Ok(v) => {
            let mut expected = vec![v];
            for (arg, param) in reference_args.iter().zip(function.params) {
                if let (true, Arg::Array(items)) = (param.writes(), arg) {
                    expected.extend_from_slice(items);
                }
            }
            match (0..count).find(|&k| !close(found[k], expected[k])) {
                Some(k) => Err(format!("output {k} is {}, the reference's {}", found[k], expected[k])),
                None => Ok(Outcome::Value(v)),
            }
        }
    }
}

#[test]
fn expansions_match_their_reference_implementations() {
    for (index, &(name, degenerate, generate)) in CASES.iter().enumerate() {
        let function = library::lookup(name).unwrap_or_else(|| panic!("no function {name}"));
        let mut g = Gen::new(index as u64 + 1);
        let (mut sentinels, mut faults) = (0, 0);
        for case in 0..CASES_PER_FUNCTION {
            g.drawn.clear();
            let values = generate(&mut g);
            let sizes: Vec<usize> = values.iter().map(|a| if let Arg::Array(v) = a { v.len() } else { 0 }).collect();
            assert_eq!((function.check_sizes)(&sizes), Ok(()), "{name}: the generator's sizes");
            let variable_share = [0.0, 1.0, 0.5][case % 3];
            match check(function, &values, variable_share, &mut g) {
                Ok(Outcome::Value(v)) => sentinels += usize::from(v == library::SENTINEL),
                Ok(Outcome::Fault) => faults += 1,
                Err(e) => panic!("{name}{values:?} with variable share {variable_share}: {e}"),
            }
        }
        // The degenerate cases are tested only if the generator reaches them, and must not
        // crowd out the ordinary ones.
        let hits = match degenerate {
            Never => sentinels + faults,
            Sentinel => sentinels,
            Fault => faults,
        };
        let rare = CASES_PER_FUNCTION / 100;
        match degenerate {
            Never => assert_eq!(hits, 0, "{name} has no degenerate cases"),
            _ => assert!((rare..CASES_PER_FUNCTION / 2).contains(&hits), "{name}: {hits} degenerate cases"),
        }
    }
}

#[test]
fn every_expansion_is_tested_and_names_a_library_function() {
    let mut expanded: Vec<&str> = EXPANSIONS.iter().map(|(name, _)| *name).collect();
    let mut tested: Vec<&str> = CASES.iter().map(|(name, _, _)| *name).collect();
    expanded.sort();
    tested.sort();
    assert_eq!(expanded, tested);
    for name in expanded {
        assert_eq!(library::lookup(name).map(|f| f.name), Some(name), "canonical spelling");
    }
}

/// The nodes the outputs and the fault flag of `e` need.
fn needed(ctx: &Context, e: &Expansion) -> Vec<Node> {
    let mut roots = e.outputs.clone();
    roots.extend(e.fault);
    let reachable = ctx.reachable(&roots);
    (0..ctx.len()).filter(|&i| reachable[i]).map(|i| ctx.node(NodeId(i as u32))).collect()
}

fn is_select(node: &Node) -> bool {
    matches!(node, Node::Select(..))
}

/// Calls `name` on the point (x, y, z) as variables 0-2 and then `rest`, constant reals.
fn expand_at_point(ctx: &mut Context, name: &str, centred: bool, rest: &[f64]) -> Expansion {
    let p: Vec<NodeId> = (0..3).map(|i| ctx.var(i)).collect();
    let mut args = vec![CallArg::Array(p)];
    if centred {
        let zero = ctx.constant(0.0);
        args.push(CallArg::Array(vec![zero; 3]));
    }
    args.extend(rest.iter().map(|&v| CallArg::Real(ctx.constant(v))));
    library_call(ctx, library::lookup(name).unwrap(), args)
}

#[test]
fn constant_parameters_choose_their_branch_as_the_ir_is_built() {
    let mut ctx = Context::new();
    let e = expand_at_point(&mut ctx, "hfEllipsoid", true, &[2.0, 3.0, 4.0]);
    assert!(e.fault.is_none());
    let nodes = needed(&ctx, &e);
    assert!(!nodes.iter().any(is_select), "no sentinel select: {nodes:?}");
    // x/2, y/3, z/4 (the centre 0 folds away), their squares and three subtractions.
    assert_eq!(nodes.iter().filter(|n| matches!(n, Node::Binary(..) | Node::Unary(..))).count(), 9);

    let e = expand_at_point(&mut ctx, "hfEllipsoid", true, &[2.0, 0.0, 4.0]);
    assert_eq!(ctx.constant_value(e.outputs[0]), Some(library::SENTINEL));

    let e = expand_at_point(&mut ctx, "hfConeZ", true, &[0.0]);
    assert_eq!(e.fault.and_then(|f| ctx.constant_value(f)), Some(1.0), "always faults");
    let e = expand_at_point(&mut ctx, "hfConeZ", true, &[1.5]);
    assert!(e.fault.is_none());

    // A taper over a proper interval never divides by its length 0.
    let e = expand_at_point(&mut ctx, "hfTaperZ", false, &[-1.0, 1.0, 1.0, 2.0]);
    assert!(e.fault.is_none());
    let e = expand_at_point(&mut ctx, "hfTaperZ", false, &[1.0, 1.0, 1.0, 2.0]);
    assert!(e.fault.is_some_and(|f| ctx.constant_value(f).is_none()), "faults at z = 1 only");

    let e = expand_at_point(&mut ctx, "hfBlendUni", false, &[]);
    assert_eq!(e.outputs.len(), 1);
}

#[test]
fn a_constant_union_op_keeps_one_mix() {
    let mut ctx = Context::new();
    let (f1, f2) = (ctx.var(0), ctx.var(1));
    let colour = |ctx: &mut Context, base: u32| CallArg::Array((base..base + 3).map(|i| ctx.var(i)).collect());
    let (out, c1, c2) = (colour(&mut ctx, 2), colour(&mut ctx, 5), colour(&mut ctx, 8));
    let op = ctx.constant(2.0);
    let union = library::lookup("hfA_Union").unwrap();
    let e = library_call(&mut ctx, union, vec![CallArg::Real(f1), CallArg::Real(f2), out, c1, c2, CallArg::Real(op)]);
    let nodes = needed(&ctx, &e);
    // Per item: only f1, only f2, inside the union: three selects.
    assert_eq!(nodes.iter().filter(|n| is_select(n)).count(), 9);
    assert!(!nodes.iter().any(|n| matches!(n, Node::Binary(BinaryOp::Eq, ..))), "op is decided");
}

#[test]
fn functions_without_an_expansion_stay_calls() {
    let mut ctx = Context::new();
    let x = ctx.var(0);
    let args = vec![CallArg::Real(x)];
    let e = library_call(&mut ctx, library::lookup("hfA_NoiseP").unwrap(), args);
    assert_eq!(ctx.calls().len(), 1);
    let fault = e.fault.expect("a call faults where its value is NaN");
    assert_eq!(ctx.node(fault), Node::Unary(UnaryOp::IsNan, e.outputs[0]));
}

#[test]
fn arguments_of_the_wrong_shape_fall_back_to_a_call() {
    let mut ctx = Context::new();
    let r = ctx.constant(1.0);
    let sphere = library::lookup("hfSphere").unwrap();
    let e = library_call(&mut ctx, sphere, vec![CallArg::Real(r), CallArg::Real(r), CallArg::Real(r)]);
    assert_eq!(ctx.calls().len(), 1);
    assert_eq!(e.outputs.len(), 1);
    let shift = library::lookup("hfShift3D").unwrap();
    let e = library_call(&mut ctx, shift, vec![CallArg::Array(vec![r; 2]), CallArg::Real(r)]);
    assert_eq!(ctx.calls().len(), 2);
    assert_eq!(e.outputs.len(), 3);
}
