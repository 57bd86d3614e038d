//! The attribute functions of LANGUAGE.md §7.4 that map a value or a colour to a colour:
//! the table lookups `hfA_LookUpTable` and `hfA_SmoothLookUpTable`, the Catmull-Rom
//! `hfA_Spline`, and the conversions `hfA_RGBToHSV` and `hfA_HSVToRGB`.

use super::attributes::{normalise, output_and_inputs};
use super::sizes::{at_least, exactly};
use super::{Args, Eval, Fault, FaultKind, Function, Param};

/// The Catmull-Rom basis: row k gives the coefficient of t^(3-k) from four knots.
const CATMULL_ROM: [[f64; 4]; 4] =
    [[-0.5, 1.5, -1.5, 0.5], [1.0, -2.5, 2.0, -0.5], [-0.5, 0.0, 0.5, 0.0], [0.0, 1.0, 0.0, 0.0]];

/// `hfA_Spline(s, knots, v, vmin, vmax)`: a Catmull-Rom spline through knots of size(s) items
/// each, at (v - vmin)/(vmax - vmin); the first or last knot outside 0..1.
fn spline(args: &mut Args) -> Eval {
    let x = normalise("hfA_Spline", args.real(2), args.real(3), args.real(4))?;
    let (s, [knots]) = output_and_inputs(args, 0, [1]);
    let n = s.len();
    let count = knots.len() / n;
    if x < 0.0 {
        s.copy_from_slice(&knots[..n]);
    } else if x > 1.0 {
        s.copy_from_slice(&knots[(count - 1) * n..count * n]);
    } else {
        let spans = count as i64 - 3;
        let x = x * spans as f64;
        let mut span = x as i64;
        // At x = 1 exactly the original steps back three spans, and extrapolates from there.
        if span >= spans {
            span = spans - 3;
        }
        if span < 0 {
            return Err(Fault::new(
                FaultKind::IndexOutOfRange,
                format!(
                    "hfA_Spline: at the upper bound, {count} knots make the original read before \
                     the first knot (6 or more work)"
                ),
            ));
        }
        let x = x - span as f64;
        let first = span as usize * n;
        for (i, si) in s.iter_mut().enumerate() {
            let knot = |k: usize| knots[first + k * n + i];
            let c = CATMULL_ROM.map(|row| row[0] * knot(0) + row[1] * knot(1) + row[2] * knot(2) + row[3] * knot(3));
            *si = ((c[0] * x + c[1]) * x + c[2]) * x + c[3];
        }
    }
    Ok(1.0)
}

fn check_spline(sizes: &[usize]) -> Result<(), String> {
    at_least(sizes, 0, "the output", 1)?;
    at_least(sizes, 1, "the knot array", 4 * sizes[0])
}

/// `hfA_LookUpTable` and `hfA_SmoothLookUpTable` (t, out, colormap, entries): the colour of
/// the interval entries[i] <= t < entries[i+1], constant or blended towards colour i+1. As in
/// the original, t below the first entry, like t past the last, ends with the last colour:
/// the first colour it writes is then overwritten.
fn lookup_table(args: &mut Args, smooth: bool) -> Eval {
    let t = args.real(0);
    let (out, [colormap, entries]) = output_and_inputs(args, 1, [2, 3]);
    let dim = out.len();
    let colour = |i: usize| &colormap[dim * i..dim * (i + 1)];
    let mut filled = false;
    if t < entries[0] {
        out.copy_from_slice(colour(0));
    } else if let Some(i) = (0..entries.len() - 1).find(|&i| t >= entries[i] && t < entries[i + 1]) {
        filled = true;
        if smooth {
            let l = (t - entries[i]) / (entries[i + 1] - entries[i]);
            for (j, o) in out.iter_mut().enumerate() {
                *o = (1.0 - l) * colour(i)[j] + l * colour(i + 1)[j];
            }
        } else {
            out.copy_from_slice(colour(i));
        }
    }
    if !filled {
        out.copy_from_slice(colour(entries.len() - 1));
    }
    Ok(1.0)
}

fn check_lookup_table(sizes: &[usize]) -> Result<(), String> {
    at_least(sizes, 3, "the entry table", 1)?;
    at_least(sizes, 2, "the colour map", sizes[1] * sizes[3])
}

/// `hfA_RGBToHSV(rgb, hsv)`: hue in degrees 0..360, saturation and value as the inputs' scale.
fn rgb_to_hsv(args: &mut Args) -> Eval {
    let (hsv, [rgb]) = output_and_inputs(args, 1, [0]);
    let (r, g, b) = (rgb[0], rgb[1], rgb[2]);
    let min = |a: f64, b: f64| if a < b { a } else { b };
    let max = |a: f64, b: f64| if a > b { a } else { b };
    let (lo, hi) = (min(r, min(g, b)), max(r, max(g, b)));
    let delta = hi - lo;
    let s = if hi > 0.0 { delta / hi } else { 0.0 };
    let mut h = 0.0;
    if delta > 0.0 {
        if hi == r && hi != g {
            h += (g - b) / delta;
        }
        if hi == g && hi != b {
            h += 2.0 + (b - r) / delta;
        }
        if hi == b && hi != r {
            h += 4.0 + (r - g) / delta;
        }
        h *= 60.0;
    }
    hsv.copy_from_slice(&[h, s, hi]);
    Ok(1.0)
}

/// Hue turns up to which the original's one-turn-at-a-time wrap is followed step by step.
const MAX_HUE_TURNS: f64 = 1024.0;

/// Brings a hue into 0..360 as the original does, by adding or subtracting 360 repeatedly.
/// Beyond [`MAX_HUE_TURNS`] the remainder is taken at once (the original would spin for ever
/// where subtracting 360 no longer changes h); an infinite hue is a fault.
fn wrap_hue(h: f64) -> Eval {
    if h.is_infinite() {
        return Err(Fault::domain("hfA_HSVToRGB", format_args!("the hue is {h}")));
    }
    if h.abs() > 360.0 * MAX_HUE_TURNS {
        return Ok(h.rem_euclid(360.0));
    }
    let mut h = h;
    while h < 0.0 {
        h += 360.0;
    }
    while h > 360.0 {
        h -= 360.0;
    }
    Ok(h)
}

/// `hfA_HSVToRGB(hsv, rgb)`: the inverse of `hfA_RGBToHSV`, hue in degrees.
fn hsv_to_rgb(args: &mut Args) -> Eval {
    let (rgb, [hsv]) = output_and_inputs(args, 1, [0]);
    let (s, v) = (hsv[1], hsv[2]);
    let h = wrap_hue(hsv[0])?;
    let (r, g, b) = if h < 120.0 {
        ((120.0 - h) / 60.0, h / 60.0, 0.0)
    } else if h < 240.0 {
        (0.0, (240.0 - h) / 60.0, (h - 120.0) / 60.0)
    } else {
        ((h - 240.0) / 60.0, 0.0, (360.0 - h) / 60.0)
    };
    // `c < 1 ? c : 1`, so NaN becomes 1 as in the original.
    let cap = |c: f64| if c < 1.0 { c } else { 1.0 };
    let blend = |c: f64| (1.0 - s + s * cap(c)) * v;
    rgb.copy_from_slice(&[blend(r), blend(g), blend(b)]);
    Ok(1.0)
}

fn check_colour_conversion(sizes: &[usize]) -> Result<(), String> {
    at_least(sizes, 0, "the input colour", 3)?;
    exactly(sizes, 1, "the output colour", 3)
}

use Param::{Array as A, ArrayOut as Out, Real as R};

const LOOKUP_PARAMS: &[Param] = &[R, Out, A, A];

pub(super) const FUNCTIONS: &[Function] = &[
    Function {
        name: "hfA_LookUpTable",
        params: LOOKUP_PARAMS,
        check_sizes: check_lookup_table,
        eval: |args| lookup_table(args, false),
    },
    Function {
        name: "hfA_SmoothLookUpTable",
        params: LOOKUP_PARAMS,
        check_sizes: check_lookup_table,
        eval: |args| lookup_table(args, true),
    },
    Function { name: "hfA_Spline", params: &[Out, A, R, R, R], check_sizes: check_spline, eval: spline },
    Function { name: "hfA_RGBToHSV", params: &[A, Out], check_sizes: check_colour_conversion, eval: rgb_to_hsv },
    Function { name: "hfA_HSVToRGB", params: &[A, Out], check_sizes: check_colour_conversion, eval: hsv_to_rgb },
];

#[cfg(test)]
mod tests {
    use super::super::{arr, call, items_of, sizes_ok, Arg};
    use super::*;

    const NAN3: [f64; 3] = [f64::NAN; 3];

    fn spline_call(n: usize, knots: &[f64], v: f64) -> (Eval, Vec<f64>) {
        let mut args = [arr(&vec![f64::NAN; n]), arr(knots), Arg::Real(v), Arg::Real(0.0), Arg::Real(1.0)];
        let r = call("hfA_Spline", &mut args);
        (r, items_of(&args[0]))
    }

    #[test]
    fn spline_is_catmull_rom() {
        // Hermite form: p1 = 0, p2 = 1, tangents (p2 - p0)/2 = 0.5 and (p3 - p1)/2 = 0; at
        // t = 1/2 the basis is (1/2, 1/8, 1/2, -1/8), so the value is 1/16 + 1/2.
        assert_eq!(spline_call(1, &[0.0, 0.0, 1.0, 0.0], 0.5), (Ok(1.0), vec![0.5625]));
        // Equally spaced collinear knots give the line itself, here two components at once:
        // knot i is (i, 10 + 10 i); at v = 1/2 of 3 spans, 1/2 into span 1, past knot 2.
        let knots: Vec<f64> = (0..6).flat_map(|i| [f64::from(i), 10.0 + 10.0 * f64::from(i)]).collect();
        let (_, s) = spline_call(2, &knots, 0.5);
        assert!((s[0] - 2.5).abs() < 1e-12 && (s[1] - 35.0).abs() < 1e-12, "{s:?}");
        let (_, s) = spline_call(2, &knots, 0.0);
        assert!((s[0] - 1.0).abs() < 1e-12 && (s[1] - 20.0).abs() < 1e-12, "{s:?}");
        // Outside 0..1: the first and last knots.
        assert_eq!(spline_call(2, &knots, -0.1).1, [0.0, 10.0]);
        assert_eq!(spline_call(2, &knots, 1.1).1, [5.0, 60.0]);
    }

    #[test]
    fn spline_at_the_upper_bound_follows_the_original() {
        // At exactly 1 the original goes back to span 0 at parameter 3: on the line of knots
        // 0, 1, 2, ... that is knot 1 + 3 = 4, not the end knot.
        let knots: Vec<f64> = (0..6).map(f64::from).collect();
        let (_, s) = spline_call(1, &knots, 1.0);
        assert!((s[0] - 4.0).abs() < 1e-12, "{s:?}");
        // With 4 or 5 knots it would read before the first knot.
        for count in [4, 5] {
            let (r, _) = spline_call(1, &knots[..count], 1.0);
            assert_eq!(r.unwrap_err().kind, FaultKind::IndexOutOfRange);
            assert_eq!(spline_call(1, &knots[..count], 0.999).0, Ok(1.0));
        }
        let mut args = [arr(&[0.0]), arr(&knots), Arg::Real(0.5), Arg::Real(1.0), Arg::Real(1.0)];
        assert_eq!(call("hfA_Spline", &mut args).unwrap_err().kind, FaultKind::DivisionByZero);
        assert_eq!(
            sizes_ok("hfA_Spline", &[3, 11, 0, 0, 0]),
            Err("the knot array (argument 2) must have at least 12 items, not 11".into())
        );
    }

    fn table_call(name: &str, t: f64) -> Vec<f64> {
        let mut args = [Arg::Real(t), arr(&[f64::NAN; 2]), arr(&[1.0, 2.0, 3.0, 4.0, 5.0, 6.0]), arr(&[0.0, 0.5, 1.0])];
        assert_eq!(call(name, &mut args), Ok(1.0));
        items_of(&args[1])
    }

    #[test]
    fn lookup_table_is_piecewise_constant() {
        let name = "hfA_LookUpTable";
        assert_eq!(table_call(name, 0.0), [1.0, 2.0]);
        assert_eq!(table_call(name, 0.25), [1.0, 2.0]);
        assert_eq!(table_call(name, 0.5), [3.0, 4.0]);
        assert_eq!(table_call(name, 0.99), [3.0, 4.0]);
        // From the last entry on, the last colour.
        assert_eq!(table_call(name, 1.0), [5.0, 6.0]);
        assert_eq!(table_call(name, 7.0), [5.0, 6.0]);
        // Below the first entry the original writes the first colour and then the last.
        assert_eq!(table_call(name, -1.0), [5.0, 6.0]);
        assert_eq!(table_call(name, f64::NAN), [5.0, 6.0]);
    }

    #[test]
    fn smooth_lookup_table_is_piecewise_linear() {
        let name = "hfA_SmoothLookUpTable";
        assert_eq!(table_call(name, 0.0), [1.0, 2.0]);
        assert_eq!(table_call(name, 0.25), [2.0, 3.0]);
        assert_eq!(table_call(name, 0.5), [3.0, 4.0]);
        assert_eq!(table_call(name, 0.875), [4.5, 5.5]);
        assert_eq!(table_call(name, 1.0), [5.0, 6.0]);
        assert_eq!(table_call(name, -1.0), [5.0, 6.0]);
        assert_eq!(sizes_ok(name, &[0, 2, 6, 3]), Ok(()));
        assert_eq!(
            sizes_ok(name, &[0, 2, 5, 3]),
            Err("the colour map (argument 3) must have at least 6 items, not 5".into())
        );
        assert!(sizes_ok(name, &[0, 2, 6, 0]).is_err());
    }

    fn convert(name: &str, input: [f64; 3]) -> Vec<f64> {
        let mut args = [arr(&input), arr(&NAN3)];
        assert_eq!(call(name, &mut args), Ok(1.0));
        items_of(&args[1])
    }

    #[test]
    fn rgb_to_hsv_gives_degrees() {
        let hsv = |r, g, b| convert("hfA_RGBToHSV", [r, g, b]);
        assert_eq!(hsv(1.0, 0.0, 0.0), [0.0, 1.0, 1.0]);
        assert_eq!(hsv(1.0, 1.0, 0.0), [60.0, 1.0, 1.0]);
        assert_eq!(hsv(0.0, 1.0, 0.0), [120.0, 1.0, 1.0]);
        assert_eq!(hsv(0.0, 1.0, 1.0), [180.0, 1.0, 1.0]);
        assert_eq!(hsv(0.0, 0.0, 1.0), [240.0, 1.0, 1.0]);
        // Magenta comes out as -60 rather than 300, as in the original.
        assert_eq!(hsv(1.0, 0.0, 1.0), [-60.0, 1.0, 1.0]);
        assert_eq!(hsv(0.5, 0.5, 0.5), [0.0, 0.0, 0.5]);
        assert_eq!(hsv(0.0, 0.0, 0.0), [0.0, 0.0, 0.0]);
        // Max 0.8 (blue), min 0.2: h = 60 (4 + (0.2 - 0.4)/0.6) = 220, s = 0.6/0.8.
        let v = hsv(0.2, 0.4, 0.8);
        assert!((v[0] - 220.0).abs() < 1e-12 && (v[1] - 0.75).abs() < 1e-15 && v[2] == 0.8, "{v:?}");
    }

    #[test]
    fn hsv_to_rgb_inverts_it() {
        let rgb = |h, s, v| convert("hfA_HSVToRGB", [h, s, v]);
        assert_eq!(rgb(0.0, 1.0, 1.0), [1.0, 0.0, 0.0]);
        assert_eq!(rgb(360.0, 1.0, 1.0), [1.0, 0.0, 0.0]);
        assert_eq!(rgb(120.0, 1.0, 1.0), [0.0, 1.0, 0.0]);
        assert_eq!(rgb(240.0, 1.0, 1.0), [0.0, 0.0, 1.0]);
        assert_eq!(rgb(300.0, 1.0, 1.0), [1.0, 0.0, 1.0]);
        assert_eq!(rgb(-60.0, 1.0, 1.0), [1.0, 0.0, 1.0]);
        assert_eq!(rgb(420.0, 1.0, 1.0), [1.0, 1.0, 0.0]);
        assert_eq!(rgb(77.0, 0.0, 0.25), [0.25; 3]);
        let v = rgb(220.0, 0.75, 0.8);
        assert!((v[0] - 0.2).abs() < 1e-15 && (v[1] - 0.4).abs() < 1e-15 && (v[2] - 0.8).abs() < 1e-15, "{v:?}");
        // Far hues wrap without spinning: 10^20 is 0 mod 40 and 1 mod 9, so 280 mod 360,
        // where red is (280 - 240)/60 and blue is capped at 1.
        let v = rgb(1e20, 1.0, 1.0);
        assert!((v[0] - 2.0 / 3.0).abs() < 1e-15 && v[1] == 0.0 && v[2] == 1.0, "{v:?}");
        assert_eq!(rgb(360.0 * 5000.0 + 120.0, 1.0, 1.0), [0.0, 1.0, 0.0]);
        // NaN hue: the original's comparisons make red and blue 1.
        assert_eq!(rgb(f64::NAN, 1.0, 1.0), [1.0, 0.0, 1.0]);
        let mut args = [arr(&[f64::INFINITY, 1.0, 1.0]), arr(&NAN3)];
        assert_eq!(call("hfA_HSVToRGB", &mut args).unwrap_err().kind, FaultKind::Domain);
    }

    #[test]
    fn rgb_hsv_round_trip() {
        let steps = [0.0, 0.1, 0.35, 0.5, 0.8, 1.0];
        for r in steps {
            for g in steps {
                for b in steps {
                    let hsv = convert("hfA_RGBToHSV", [r, g, b]);
                    let back = convert("hfA_HSVToRGB", [hsv[0], hsv[1], hsv[2]]);
                    for (x, y) in back.iter().zip([r, g, b]) {
                        assert!((x - y).abs() < 1e-12, "{:?} -> {hsv:?} -> {back:?}", [r, g, b]);
                    }
                }
            }
        }
        assert_eq!(sizes_ok("hfA_RGBToHSV", &[3, 3]), Ok(()));
        assert_eq!(
            sizes_ok("hfA_HSVToRGB", &[3, 4]),
            Err("the output colour (argument 2) must have 3 items, not 4".into())
        );
        assert!(sizes_ok("hfA_HSVToRGB", &[2, 3]).is_err());
    }
}
