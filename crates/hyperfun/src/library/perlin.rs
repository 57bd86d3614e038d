//! Perlin's gradient noise `noise3` (the original's `perlin.h`, after Ebert et al.,
//! "Texturing and Modeling"), used by `hfA_NoiseP` and `hfA_Turbulence`.
//!
//! The original fills its permutation and gradient tables at the first call from C's `rand()`
//! after `srand(time(NULL))`, so its noise changes from run to run. wrmr fills them the same way
//! from glibc's `rand()` after `srand(1)` (the sequence a program gets without `srand`), which
//! makes the noise fixed. The tables are built once, on first use.

use std::sync::LazyLock;

/// Lattice cells per axis before the tables repeat.
const CELLS: usize = 256;
/// Added to every coordinate so that truncation acts as floor on the usual range.
const OFFSET: f64 = 4096.0;

/// glibc's `rand()` (`random()` with its default 128-byte state, `TYPE_3`): an additive
/// lagged-Fibonacci generator `r[k] = r[k-3] + r[k-31] (mod 2^32)`, seeded by a
/// Park-Miller generator, whose first 310 outputs are discarded; each result is `r[k] >> 1`.
struct GlibcRand {
    state: [u32; 34],
    k: usize,
}

impl GlibcRand {
    fn new(seed: u32) -> GlibcRand {
        let mut r = [0u32; 34];
        // glibc treats a seed of 0 as 1.
        r[0] = seed.max(1);
        for i in 1..31 {
            // 16807 * r[i-1] mod (2^31 - 1), on signed values as glibc computes it.
            let prev = r[i - 1] as i32 as i64;
            let mut word = 16807 * (prev % 127773) - 2836 * (prev / 127773);
            if word < 0 {
                word += 2147483647;
            }
            r[i] = word as u32;
        }
        for i in 31..34 {
            r[i] = r[i - 31];
        }
        let mut generator = GlibcRand { state: r, k: 34 };
        for _ in 34..344 {
            generator.step();
        }
        generator
    }

    /// Advances the lag table by one and returns the new word; the table is a ring of 34.
    fn step(&mut self) -> u32 {
        let at = |back: usize| (self.k + 34 - back) % 34;
        let word = self.state[at(31)].wrapping_add(self.state[at(3)]);
        self.state[self.k % 34] = word;
        self.k += 1;
        word
    }

    /// The next `rand()` value, in `0..2^31`.
    fn next(&mut self) -> i32 {
        (self.step() >> 1) as i32
    }
}

struct Tables {
    /// A permutation of `0..256`, repeated so that `perm[i + j]` needs no wrap.
    perm: [usize; 2 * CELLS + 2],
    /// Unit gradient vectors, repeated like `perm`.
    grad: [[f64; 3]; 2 * CELLS + 2],
}

static TABLES: LazyLock<Tables> = LazyLock::new(|| build_tables(&mut GlibcRand::new(1)));

/// A `rand()` value mapped to `-1..1` in steps of 1/256, as the original draws components.
fn component(rng: &mut GlibcRand) -> f64 {
    f64::from(rng.next() % (2 * CELLS as i32) - CELLS as i32) / CELLS as f64
}

fn build_tables(rng: &mut GlibcRand) -> Tables {
    let mut perm = [0usize; 2 * CELLS + 2];
    let mut grad = [[0.0f64; 3]; 2 * CELLS + 2];
    for i in 0..CELLS {
        perm[i] = i;
        // The original also draws 1-D and 2-D gradients here; only the draws matter to us.
        for _ in 0..3 {
            component(rng);
        }
        let g = [component(rng), component(rng), component(rng)];
        let length = (g[0] * g[0] + g[1] * g[1] + g[2] * g[2]).sqrt();
        grad[i] = [g[0] / length, g[1] / length, g[2] / length];
    }
    for i in (1..CELLS).rev() {
        let j = (rng.next() % CELLS as i32) as usize;
        perm.swap(i, j);
    }
    for i in 0..CELLS + 2 {
        perm[CELLS + i] = perm[i];
        grad[CELLS + i] = grad[i];
    }
    Tables { perm, grad }
}

/// The lattice cell of one coordinate and the offsets from its two corners. Like the
/// original, the integer part truncates toward zero (so below -4096 the offset is negative).
fn cell(v: f64) -> (usize, usize, f64, f64) {
    let t = v + OFFSET;
    let whole = t.trunc();
    // `(int)t & 255` as two's complement; the remainder keeps this defined for any magnitude.
    let b0 = ((whole % CELLS as f64) as i64 & (CELLS as i64 - 1)) as usize;
    let r0 = t - whole;
    (b0, (b0 + 1) % CELLS, r0, r0 - 1.0)
}

fn s_curve(t: f64) -> f64 {
    t * t * (3.0 - 2.0 * t)
}

fn lerp(t: f64, a: f64, b: f64) -> f64 {
    a + t * (b - a)
}

/// The permutation (`0..256` shuffled, then its first 258 items again) and the unit gradient
/// vectors (repeated likewise) `noise3` reads, for ports of it to other languages.
pub fn tables() -> (&'static [usize], &'static [[f64; 3]]) {
    let Tables { perm, grad } = &*TABLES;
    (perm, grad)
}

/// Perlin's `noise3` at `v`: 0 at lattice points, continuous, within ±√3/2.
pub fn noise3(v: [f64; 3]) -> f64 {
    let Tables { perm, grad } = &*TABLES;
    let (bx0, bx1, rx0, rx1) = cell(v[0]);
    let (by0, by1, ry0, ry1) = cell(v[1]);
    let (bz0, bz1, rz0, rz1) = cell(v[2]);
    let (i, j) = (perm[bx0], perm[bx1]);
    let (b00, b10, b01, b11) = (perm[i + by0], perm[j + by0], perm[i + by1], perm[j + by1]);
    let (sx, sy, sz) = (s_curve(rx0), s_curve(ry0), s_curve(rz0));
    let at = |corner: usize, rx: f64, ry: f64, rz: f64| {
        let q = grad[corner];
        rx * q[0] + ry * q[1] + rz * q[2]
    };
    let layer = |bz: usize, rz: f64| {
        let a = lerp(sx, at(b00 + bz, rx0, ry0, rz), at(b10 + bz, rx1, ry0, rz));
        let b = lerp(sx, at(b01 + bz, rx0, ry1, rz), at(b11 + bz, rx1, ry1, rz));
        lerp(sy, a, b)
    };
    lerp(sz, layer(bz0, rz0), layer(bz1, rz1))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn generator_matches_glibc_rand_after_srand_1() {
        // The well-known first outputs of glibc's rand() without srand (or after srand(1)).
        let mut rng = GlibcRand::new(1);
        let first: Vec<i32> = (0..5).map(|_| rng.next()).collect();
        assert_eq!(first, [1804289383, 846930886, 1681692777, 1714636915, 1957747793]);
        // srand(0) is srand(1).
        assert_eq!(GlibcRand::new(0).next(), 1804289383);
    }

    #[test]
    fn tables_are_a_permutation_and_unit_gradients() {
        let tables = &*TABLES;
        let mut seen = [false; CELLS];
        for &p in &tables.perm[..CELLS] {
            assert!(!seen[p], "{p} twice");
            seen[p] = true;
        }
        assert_eq!(tables.perm[CELLS..], tables.perm[..CELLS + 2]);
        for g in &tables.grad[..] {
            let length = (g[0] * g[0] + g[1] * g[1] + g[2] * g[2]).sqrt();
            assert!((length - 1.0).abs() < 1e-12, "{g:?}");
        }
        // Values a C build of the original's initialisation printed with glibc and srand(1).
        assert_eq!((tables.perm[0], tables.perm[1], tables.perm[255]), (87, 194, 161));
        assert_eq!(tables.grad[0], [-0.6273982833382722, -0.7786858126538839, -0.00444963321516505]);
    }

    #[test]
    fn noise_matches_the_original_built_with_glibc() {
        // noise3 of the original's code, compiled with gcc and glibc after srand(1).
        for (v, expected) in [
            ([0.5, 0.25, 0.125], -0.07365316232702758),
            ([1.7, -2.3, 3.9], -0.37089521956158433),
            ([-5000.3, 12.25, 0.75], 0.006797912399023109),
            ([100.1, 200.2, 300.3], -0.26753363977066547),
        ] {
            assert_eq!(noise3(v), expected, "{v:?}");
        }
    }

    #[test]
    fn noise_on_an_axis_segment_is_the_two_gradient_projections() {
        // At (0.5, 0, 0) only the x offsets are non-zero and the y and z weights are 0, so
        // n = (1/2)(0.5 g_a.x) + (1/2)(-0.5 g_b.x) with the gradients of the two corners.
        let Tables { perm, grad } = &*TABLES;
        let b0 = 4096 % CELLS;
        let ga = grad[perm[perm[b0]]];
        let gb = grad[perm[perm[b0 + 1]]];
        let expected = 0.25 * (ga[0] - gb[0]);
        assert!((noise3([0.5, 0.0, 0.0]) - expected).abs() < 1e-15);
    }

    #[test]
    fn noise_is_zero_at_lattice_points() {
        for v in [[0.0, 0.0, 0.0], [3.0, -7.0, 12.0], [-4000.0, 255.0, 256.0], [1e3, 2e3, -3e3]] {
            assert_eq!(noise3(v), 0.0, "{v:?}");
        }
    }

    #[test]
    fn noise_is_bounded_and_deterministic() {
        let bound = 3f64.sqrt() / 2.0;
        let mut largest: f64 = 0.0;
        for i in 0..20_000 {
            let f = f64::from(i);
            let v = [f * 0.0137 - 50.0, (f * 0.731).sin() * 40.0, f * 0.00291 + 7.5];
            let n = noise3(v);
            assert!(n.abs() <= bound, "{v:?}: {n}");
            assert_eq!(n, noise3(v));
            largest = largest.max(n.abs());
        }
        // Not identically zero: the samples reach a good part of the range.
        assert!(largest > 0.4, "{largest}");
    }

    #[test]
    fn noise_is_continuous_across_cell_borders() {
        let h = 1e-9;
        // Ordinary borders, and 255 | 256 where the permutation index wraps around.
        for border in [1.0, 17.0, 255.0, 256.0, -3.0] {
            for (y, z) in [(0.3, 0.7), (10.5, -2.25)] {
                let below = noise3([border - h, y, z]);
                let above = noise3([border + h, y, z]);
                assert!((below - above).abs() < 1e-7, "x = {border}: {below} vs {above}");
                let below = noise3([y, z, border - h]);
                let above = noise3([y, z, border + h]);
                assert!((below - above).abs() < 1e-7, "z = {border}: {below} vs {above}");
            }
        }
    }

    #[test]
    fn noise_is_defined_for_any_input() {
        assert!(noise3([f64::NAN, 0.0, 0.0]).is_nan());
        // Beyond 2^53 every coordinate is a lattice point.
        assert_eq!(noise3([1e300, -1e300, 1e20]), 0.0);
        assert!(noise3([f64::INFINITY, 0.5, 0.5]).is_nan());
    }
}
