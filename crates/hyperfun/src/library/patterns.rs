//! The spatial attribute patterns of LANGUAGE.md §7.4: `hfA_CheckerBoard`, `hfA_Circles`,
//! `hfA_Crackles`, Gardner's noise `hfA_NoiseG`, and Perlin's `hfA_NoiseP` and
//! `hfA_Turbulence` (the noise itself is in `perlin`).

use super::attributes::{at_least, output_and_inputs};
use super::perlin::noise3;
use super::{Args, Eval, Fault, FaultKind, Function, Param};

fn point(x: &[f64]) -> [f64; 3] {
    [x[0], x[1], x[2]]
}

fn check_point(sizes: &[usize], arg: usize) -> Result<(), String> {
    at_least(sizes, arg, "point", 3)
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
    at_least(sizes, 1, "block size", 3)?;
    at_least(sizes, 2, "gap size", 3)?;
    if sizes[4] == sizes[5] {
        at_least(sizes, 3, "output", sizes[4])?;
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
    at_least(sizes, colours, "colour table", sizes[out] * sizes[thresholds].saturating_sub(1))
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
    let k = ((v - v.floor()) * 1000.0).trunc();
    (1.0 + (k * 2.0 * std::f64::consts::PI / 1000.0).sin()) / 2.0
}

/// `hfA_Crackles(x, out, freq, colours, thresholds)`: three Gardner noises of mixed
/// coordinates, with the mean absolute coordinate as phase, summed and cycled, then looked up
/// in the bands (the last matching band wins, as the original does not stop at the first).
fn crackles(args: &mut Args) -> Eval {
    let freq = args.real(2);
    store_end_marker(args, 3, 4);
    let (out, [x, colours, thresholds]) = output_and_inputs(args, 1, [0, 3, 4]);
    let (xt, yt, zt) = (x[0], x[1], x[2]);
    let phase = ((xt * xt).sqrt() + (yt * yt).sqrt() + (zt * zt).sqrt()) / 3.0;
    let signed = |a, b, c| -1.0 + gardner(a, b, c, phase, freq) * 2.0;
    let v = cycle(signed(xt, xt, zt) + signed(yt, yt, xt) + signed(zt, zt, yt));
    band_colour(v, out, colours, thresholds, false);
    Ok(1.0)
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
