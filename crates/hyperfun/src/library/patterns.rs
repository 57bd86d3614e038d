//! The spatial attribute patterns of LANGUAGE.md §7.4: `hfA_CheckerBoard`, `hfA_Circles`,
//! `hfA_Crackles`, Gardner's noise `hfA_NoiseG`, and Perlin's `hfA_NoiseP` and
//! `hfA_Turbulence` (the noise itself is in `perlin`).

use super::attributes::{c_int, output_and_inputs};
use super::perlin::noise3;
use super::sizes::at_least;
use super::{Args, Eval, Fault, FaultKind, Function, Param};

fn point(x: &[f64]) -> [f64; 3] {
    [x[0], x[1], x[2]]
}

fn check_point(sizes: &[usize], arg: usize) -> Result<(), String> {
    at_least(sizes, arg, "the point", 3)
}

/// `hfA_CheckerBoard(x, block, gap, out, c_block, c_gap)`: space is tiled with cells of
/// block + gap along each axis; out is c_block strictly inside the block part of the cell
/// on all three axes, c_gap elsewhere. Colours of different sizes leave out unchanged.
fn checkerboard(args: &mut Args) -> Eval {
    let (out, [x, block, gap, c_block, c_gap]) = output_and_inputs(args, 3, [0, 1, 2, 4, 5]);
    let mut inside = true;
    for axis in 0..3 {
        let period = gap[axis] + block[axis];
        if period == 0.0 {
            return Err(Fault::new(
                FaultKind::DivisionByZero,
                format!("hfA_CheckerBoard: the block size plus the gap is 0 along axis {}", axis + 1),
            ));
        }
        let low = period * (x[axis] / period).floor();
        let high = low + block[axis];
        inside &= x[axis] > low && x[axis] < high;
    }
    if c_block.len() == c_gap.len() {
        let colour = if inside { c_block } else { c_gap };
        out[..colour.len()].copy_from_slice(colour);
    }
    Ok(1.0)
}

fn check_checkerboard(sizes: &[usize]) -> Result<(), String> {
    check_point(sizes, 0)?;
    at_least(sizes, 1, "the block size", 3)?;
    at_least(sizes, 2, "the gap size", 3)?;
    if sizes[4] == sizes[5] {
        at_least(sizes, 3, "the output", sizes[4])?;
    }
    Ok(())
}

/// Before its lookup the original stores 1.1 at colours[n], n being the number of thresholds
/// (perhaps meant as an end marker). That changes the caller's colour table where the index
/// exists; past the table the original writes out of bounds, which wrmr skips.
fn store_end_marker(args: &mut Args, colours: usize, thresholds: usize) {
    let n = args.array(thresholds).len();
    if let Some(item) = args.array_mut(colours).get_mut(n) {
        *item = 1.1;
    }
}

/// Sets out to colour i of `colours` (size(out) items each) for each band
/// thresholds[i] <= v < thresholds[i+1]; with `first_only` the first such band wins,
/// otherwise the last.
fn band_colour(v: f64, out: &mut [f64], colours: &[f64], thresholds: &[f64], first_only: bool) {
    let dim = out.len();
    for (i, band) in thresholds.windows(2).enumerate() {
        if v >= band[0] && v < band[1] {
            out.copy_from_slice(&colours[dim * i..dim * (i + 1)]);
            if first_only {
                break;
            }
        }
    }
}

/// The sizes of a band lookup: one colour of size(out) items per band between thresholds.
fn check_bands(sizes: &[usize], out: usize, colours: usize, thresholds: usize) -> Result<(), String> {
    at_least(sizes, colours, "the colour table", sizes[out] * sizes[thresholds].saturating_sub(1))
}

/// `hfA_Circles(x, out, colours, thresholds)`: the fractional part of the distance from the
/// origin, looked up in the bands.
fn circles(args: &mut Args) -> Eval {
    store_end_marker(args, 2, 3);
    let (out, [x, colours, thresholds]) = output_and_inputs(args, 1, [0, 2, 3]);
    let v = (x[0] * x[0] + x[1] * x[1] + x[2] * x[2]).sqrt() % 1.0;
    band_colour(v, out, colours, thresholds, true);
    Ok(1.0)
}

fn check_circles(sizes: &[usize]) -> Result<(), String> {
    check_point(sizes, 0)?;
    check_bands(sizes, 1, 2, 3)
}

/// Gardner's solid noise with amplitude 1 at (x, y, z), scaled from its range ±(2.17/1.17)³
/// onto 0..1.
fn gardner(x: f64, y: f64, z: f64, phase: f64, freq: f64) -> f64 {
    let (ax, ay, az) = (freq * x, freq * y, freq * z);
    let (sx, sy, sz) = (ax.sin(), ay.sin(), az.sin());
    let second = 1.0 / 1.17;
    let series_x = sx + second * (ax / 1.35 + phase * sz).sin();
    let series_y = sy + second * (ay / 1.35 + phase * sx).sin();
    let series_z = sz + second * (az / 1.35 + phase * sy).sin();
    let product = series_x * series_y * series_z;
    let low = (-(2.17 / 1.17f64)).powf(3.0);
    (product - low) / (-low - low)
}

/// `hfA_NoiseG(x, freq, phase)`.
fn noise_g(args: &mut Args) -> Eval {
    let x = args.array(0);
    Ok(gardner(x[0], x[1], x[2], args.real(2), args.real(1)))
}

/// (1 + sin 2πk/1000)/2 for k the first three decimals of the fractional part of v.
fn cycle(v: f64) -> f64 {
    let k = c_int((v - v.floor()) * 1000.0);
    (1.0 + (k * 2.0 * std::f64::consts::PI / 1000.0).sin()) / 2.0
}

/// `hfA_Crackles(x, out, freq, colours, thresholds)`: three Gardner noises of mixed
/// coordinates, with the mean absolute coordinate as phase, summed and cycled, then looked up
/// in the bands (the last matching band wins, as the original does not stop at the first).
fn crackles(args: &mut Args) -> Eval {
    let freq = args.real(2);
    store_end_marker(args, 3, 4);
    let (out, [x, colours, thresholds]) = output_and_inputs(args, 1, [0, 3, 4]);
    band_colour(crackle_value(point(x), freq), out, colours, thresholds, false);
    Ok(1.0)
}

/// The pattern value of `hfA_Crackles`, in 0..1.
fn crackle_value([x, y, z]: [f64; 3], freq: f64) -> f64 {
    let phase = ((x * x).sqrt() + (y * y).sqrt() + (z * z).sqrt()) / 3.0;
    let signed = |a, b, c| -1.0 + gardner(a, b, c, phase, freq) * 2.0;
    cycle(signed(x, x, z) + signed(y, y, x) + signed(z, z, y))
}

fn check_crackles(sizes: &[usize]) -> Result<(), String> {
    check_point(sizes, 0)?;
    check_bands(sizes, 1, 3, 4)
}

/// `hfA_NoiseP(x)`: Perlin noise, within ±√3/2.
fn noise_p(args: &mut Args) -> Eval {
    Ok(noise3(point(args.array(0))))
}

/// `hfA_Turbulence(x, freq)`: Σ |2·noise3(x·f) - 1| / f over f = freq, freq/2, ... while f >= 1.
fn turbulence(args: &mut Args) -> Eval {
    let x = point(args.array(0));
    let mut freq = args.real(1);
    if freq == f64::INFINITY {
        return Err(Fault::domain("hfA_Turbulence", "an infinite frequency has no last octave"));
    }
    let mut t = 0.0;
    // At most about 1024 octaves, as freq is finite.
    while freq >= 1.0 {
        t += (2.0 * noise3(x.map(|c| c * freq)) - 1.0).abs() / freq;
        freq /= 2.0;
    }
    Ok(t)
}

use Param::{Array as A, ArrayInOut as InOut, Real as R};

pub(super) const FUNCTIONS: &[Function] = &[
    Function {
        name: "hfA_CheckerBoard",
        params: &[A, A, A, InOut, A, A],
        check_sizes: check_checkerboard,
        eval: checkerboard,
    },
    Function { name: "hfA_Crackles", params: &[A, InOut, R, InOut, A], check_sizes: check_crackles, eval: crackles },
    Function { name: "hfA_Circles", params: &[A, InOut, InOut, A], check_sizes: check_circles, eval: circles },
    Function { name: "hfA_NoiseG", params: &[A, R, R], check_sizes: |s| check_point(s, 0), eval: noise_g },
    Function { name: "hfA_NoiseP", params: &[A], check_sizes: |s| check_point(s, 0), eval: noise_p },
    Function { name: "hfA_Turbulence", params: &[A, R], check_sizes: |s| check_point(s, 0), eval: turbulence },
];

#[cfg(test)]
mod tests {
    use super::super::{arr, call, items_of, sizes_ok, Arg};
    use super::*;

    /// hfA_CheckerBoard with blocks of 1 and gaps of 0.5 on every axis, block colour
    /// (1, 1, 1), gap colour (0, 0, 0), out starting at (9, 9, 9, 9).
    fn checker(x: [f64; 3]) -> Vec<f64> {
        let mut args = [arr(&x), arr(&[1.0; 3]), arr(&[0.5; 3]), arr(&[9.0; 4]), arr(&[1.0; 3]), arr(&[0.0; 3])];
        assert_eq!(call("hfA_CheckerBoard", &mut args), Ok(1.0));
        items_of(&args[3])
    }

    #[test]
    fn checkerboard_repeats_block_and_gap() {
        let (block, gap) = (vec![1.0, 1.0, 1.0, 9.0], vec![0.0, 0.0, 0.0, 9.0]);
        // Cells are 1.5 long: (0, 1) block, [1, 1.5] gap, (1.5, 2.5) block, ...
        assert_eq!(checker([0.5, 0.5, 0.5]), block);
        assert_eq!(checker([1.2, 0.5, 0.5]), gap);
        assert_eq!(checker([0.5, 0.5, 1.25]), gap);
        assert_eq!(checker([2.0, 2.4, 1.6]), block);
        // Negative coordinates use the floored cell: -0.2 is in the gap [-0.5, 0].
        assert_eq!(checker([-0.2, 0.5, 0.5]), gap);
        assert_eq!(checker([-1.0, -1.4, 0.5]), block);
        // Block borders are gap (strict comparisons).
        assert_eq!(checker([0.0, 0.5, 0.5]), gap);
        assert_eq!(checker([1.5, 0.5, 0.5]), gap);
    }

    #[test]
    fn checkerboard_degenerate_cases() {
        // Colours of different sizes: out unchanged.
        let mut args = [arr(&[0.5; 3]), arr(&[1.0; 3]), arr(&[0.5; 3]), arr(&[9.0; 3]), arr(&[1.0; 3]), arr(&[0.0; 2])];
        call("hfA_CheckerBoard", &mut args).unwrap();
        assert_eq!(items_of(&args[3]), [9.0; 3]);
        // A cell of length 0 on an axis divides by zero.
        let (block, gap) = (arr(&[1.0, 1.0, 0.5]), arr(&[0.5, 0.5, -0.5]));
        let mut args = [arr(&[0.5; 3]), block, gap, arr(&[9.0; 3]), arr(&[1.0; 3]), arr(&[0.0; 3])];
        let fault = call("hfA_CheckerBoard", &mut args).unwrap_err();
        assert_eq!(fault.kind, FaultKind::DivisionByZero);
        assert!(fault.detail.contains("axis 3"), "{fault}");
        assert_eq!(
            sizes_ok("hfA_CheckerBoard", &[3, 3, 3, 2, 3, 3]),
            Err("the output (argument 4) must have at least 3 items, not 2".into())
        );
        assert_eq!(sizes_ok("hfA_CheckerBoard", &[3, 3, 3, 2, 3, 4]), Ok(()));
        assert_eq!(
            sizes_ok("hfA_CheckerBoard", &[3, 2, 3, 3, 3, 3]),
            Err("the block size (argument 2) must have at least 3 items, not 2".into())
        );
        assert!(sizes_ok("hfA_CheckerBoard", &[2, 3, 3, 3, 3, 3]).is_err());
    }

    /// hfA_Circles at x with bands [0, 0.3), [0.3, 0.6), [0.6, 1) of colours 1, 2 and 3
    /// (three items each: 10, 20, 30 for band 1, ...); returns out and the colour table.
    fn circles_call(x: [f64; 3], thresholds: &[f64]) -> (Vec<f64>, Vec<f64>) {
        let colours = [10.0, 11.0, 12.0, 20.0, 21.0, 22.0, 30.0, 31.0, 32.0];
        let mut args = [arr(&x), arr(&[9.0; 3]), arr(&colours), arr(thresholds)];
        assert_eq!(call("hfA_Circles", &mut args), Ok(1.0));
        (items_of(&args[1]), items_of(&args[2]))
    }

    #[test]
    fn circles_bands_the_distance_from_the_origin() {
        let bands = [0.0, 0.3, 0.6, 1.0];
        // |(3, 4, 12)| = 13, fractional part 0: band 1.
        assert_eq!(circles_call([3.0, 4.0, 12.0], &bands).0, [10.0, 11.0, 12.0]);
        assert_eq!(circles_call([0.0, 0.0, 2.95], &bands).0, [30.0, 31.0, 32.0]);
        // |(0.3, 0.4, 0)| = 0.5: band 2, whose second item the original's 1.1 marker at
        // index 4 (the number of thresholds) has overwritten in the caller's table too.
        let (out, colours) = circles_call([0.3, 0.4, 0.0], &bands);
        assert_eq!(out, [20.0, 1.1, 22.0]);
        assert_eq!(colours, [10.0, 11.0, 12.0, 20.0, 1.1, 22.0, 30.0, 31.0, 32.0]);
        // Outside every band: out unchanged.
        assert_eq!(circles_call([0.3, 0.4, 0.0], &[0.0, 0.25]).0, [9.0; 3]);
        // Overlapping bands: the first match wins.
        assert_eq!(circles_call([0.3, 0.4, 0.0], &[0.0, 1.0, 0.2, 0.9]).0, [10.0, 11.0, 12.0]);
    }

    #[test]
    fn circles_marker_past_the_table_is_skipped() {
        // Scalar colours 5 and 7 for two bands: the marker index 3 is past the table.
        let mut args = [arr(&[0.0, 0.0, 0.75]), arr(&[0.0]), arr(&[5.0, 7.0]), arr(&[0.0, 0.5, 1.0])];
        call("hfA_Circles", &mut args).unwrap();
        assert_eq!(items_of(&args[1]), [7.0]);
        assert_eq!(items_of(&args[2]), [5.0, 7.0]);
        assert_eq!(sizes_ok("hfA_Circles", &[3, 1, 2, 3]), Ok(()));
        assert_eq!(
            sizes_ok("hfA_Circles", &[3, 3, 8, 4]),
            Err("the colour table (argument 3) must have at least 9 items, not 8".into())
        );
    }

    #[test]
    fn noise_g_is_gardners_series() {
        let noise = |x: [f64; 3], freq: f64, phase: f64| {
            call("hfA_NoiseG", &mut [arr(&x), Arg::Real(freq), Arg::Real(phase)]).unwrap()
        };
        // At the origin every sine is 0: the middle of the range.
        assert_eq!(noise([0.0; 3], 0.7, 1.4), 0.5);
        // With phase 0 and freq·x = π/2 on every axis each factor is 1 + sin(π/2.7)/1.17;
        // the range is ±(1 + 1/1.17)³.
        let q = std::f64::consts::FRAC_PI_2;
        let factor = 1.0 + (q / 1.35).sin() / 1.17;
        let c3 = (2.17f64 / 1.17).powi(3);
        let expected = (factor.powi(3) + c3) / (2.0 * c3);
        assert!((noise([q / 2.0; 3], 2.0, 0.0) - expected).abs() < 1e-15);
        // The original's formula compiled with gcc and glibc.
        assert_eq!(noise([0.3, -1.2, 2.5], 0.7, 1.4), 0.3980046302135282);
        for i in 0..2000 {
            let t = f64::from(i) * 0.37;
            let v = noise([t.sin() * 9.0, t * 0.5, -t], 1.3, 2.1);
            assert!((0.0..=1.0).contains(&v), "{v}");
        }
    }

    #[test]
    fn crackles_value_and_bands() {
        // At the origin the three Gardner noises are 1/2, their signed sum 0, and the
        // cycle (1 + sin 0)/2.
        assert_eq!(crackle_value([0.0; 3], 2.0), 0.5);
        // The original's formulas compiled with gcc and glibc.
        assert_eq!(crackle_value([0.3, -1.2, 2.5], 2.0), 0.6182494985118623);
        assert_eq!(crackle_value([1.1, 0.4, -0.9], 3.0), 0.8931442160683094);
        assert_eq!(cycle(2.25), (1.0 + (250.0 * 2.0 * std::f64::consts::PI / 1000.0).sin()) / 2.0);
        // Value 0.5 at the origin: band [0.5, 1), colour 2, whose first item the 1.1
        // marker at index 3 (three thresholds) replaced.
        let crackles = |thresholds: &[f64]| {
            let colours = [10.0, 11.0, 12.0, 20.0, 21.0, 22.0, 30.0, 31.0, 32.0];
            let mut args = [arr(&[0.0; 3]), arr(&[9.0; 3]), Arg::Real(2.0), arr(&colours), arr(thresholds)];
            assert_eq!(call("hfA_Crackles", &mut args), Ok(1.0));
            (items_of(&args[1]), items_of(&args[3]))
        };
        let (out, colours) = crackles(&[0.0, 0.5, 1.0]);
        assert_eq!(out, [1.1, 21.0, 22.0]);
        assert_eq!(colours[3], 1.1);
        // Overlapping bands: unlike hfA_Circles, the last match wins.
        assert_eq!(crackles(&[0.0, 1.0, 0.2, 0.9]).0, [30.0, 31.0, 32.0]);
        assert_eq!(crackles(&[0.6, 1.0]).0, [9.0; 3]);
        assert!(sizes_ok("hfA_Crackles", &[3, 3, 0, 8, 4]).is_err());
        assert_eq!(sizes_ok("hfA_Crackles", &[3, 3, 0, 9, 4]), Ok(()));
    }

    #[test]
    fn noise_p_is_perlin_noise() {
        let noise = |x: &[f64]| call("hfA_NoiseP", &mut [arr(x)]).unwrap();
        assert_eq!(noise(&[2.0, -3.0, 5.0]), 0.0);
        assert_eq!(noise(&[1.7, -2.3, 3.9, 100.0]), noise3([1.7, -2.3, 3.9]));
        assert_ne!(noise(&[1.7, -2.3, 3.9]), 0.0);
        assert_eq!(
            sizes_ok("hfA_NoiseP", &[2]),
            Err("the point (argument 1) must have at least 3 items, not 2".into())
        );
    }

    #[test]
    fn turbulence_sums_octaves() {
        let turbulence = |x: [f64; 3], freq: f64| call("hfA_Turbulence", &mut [arr(&x), Arg::Real(freq)]);
        // At a lattice point every octave's noise is 0, so the sum is 1/4 + 1/2 + 1.
        assert_eq!(turbulence([1.0, 2.0, 3.0], 4.0), Ok(1.75));
        // One octave: |2 n(f·x) - 1| / f.
        let x = [0.3, 0.6, 0.9];
        assert_eq!(turbulence(x, 1.0), Ok((2.0 * noise3(x) - 1.0).abs()));
        assert_eq!(turbulence(x, 1.5), Ok((2.0 * noise3([0.45, 0.9, 1.35]) - 1.0).abs() / 1.5));
        assert_eq!(turbulence(x, 0.99), Ok(0.0));
        assert_eq!(turbulence(x, f64::NAN), Ok(0.0));
        // The original compiled with gcc and glibc, tables after srand(1).
        assert_eq!(turbulence(x, 8.0), Ok(1.740291684581996));
        assert!(turbulence(x, f64::MAX).unwrap().is_finite());
        assert_eq!(turbulence(x, f64::INFINITY).unwrap_err().kind, FaultKind::Domain);
    }
}
