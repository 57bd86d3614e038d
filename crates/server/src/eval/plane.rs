//! Cross-sections: the model sampled at the pixel centres of a square on a plane, as the RGBA
//! picture the viewer fills a cut face with: the attribute colour where the point is inside,
//! transparent outside.

use frep::eval::{BatchEval, BulkEvaluator};
use frep::Cancel;

use crate::eval::error::EvalError;
use crate::eval::model::Prepared;
use crate::wire::{slice_header, unit_byte};

/// The pixel colour of models without an RGB attribute `s[3]`: the viewer's and the ray caster's.
const DEFAULT_COLOUR: [u8; 3] = render::DEFAULT_COLOUR;
/// Pixels along each side.
const SIZES: std::ops::RangeInclusive<usize> = 8..=512;
/// The half side of the square by default.
pub(crate) const DEFAULT_EXTENT: f64 = 10.0;

/// A square of side `2 * extent` centred at `origin`, spanned by the unit axes `u` and `v`.
#[derive(Debug)]
pub(crate) struct Plane {
    origin: [f64; 3],
    u: [f64; 3],
    v: [f64; 3],
    extent: f64,
    size: usize,
}

impl Plane {
    /// The plane through `point` with `normal`, in-plane axes `u = normalize(helper x n)` with
    /// `helper` the z axis (the x axis when the normal is within about 25 degrees of z) and
    /// `v = n x u`; invalid for values out of range.
    pub(crate) fn new(point: [f64; 3], normal: [f64; 3], extent: f64, size: usize) -> Result<Plane, EvalError> {
        let invalid = |message: &str| EvalError::Invalid(message.to_string());
        if !SIZES.contains(&size) {
            return Err(EvalError::Invalid(format!(
                "the resolution must be {} to {} pixels, not {size}",
                SIZES.start(),
                SIZES.end()
            )));
        }
        if !point.iter().all(|c| c.is_finite()) {
            return Err(invalid("the point must be finite"));
        }
        if !(extent.is_finite() && extent > 0.0) {
            return Err(invalid("the extent must be a positive number"));
        }
        let n = normalize(normal).ok_or_else(|| invalid("the normal must be a finite, non-zero vector"))?;
        let helper = if n[2].abs() > 0.9 { [1.0, 0.0, 0.0] } else { [0.0, 0.0, 1.0] };
        let u = normalize(cross(helper, n)).expect("helper is far from the normal");
        Ok(Plane { origin: point, u, v: cross(n, u), extent, size })
    }

    /// The centre of a pixel: row 0 at `v = +extent`, column 0 at `u = -extent`.
    fn at(&self, row: usize, col: usize) -> [f64; 3] {
        let step = 2.0 * self.extent / self.size as f64;
        let a = -self.extent + (col as f64 + 0.5) * step;
        let b = self.extent - (row as f64 + 0.5) * step;
        std::array::from_fn(|k| self.origin[k] + a * self.u[k] + b * self.v[k])
    }
}

/// The `WRSL` picture of the model on the plane, a row at a time so that the token is looked
/// at often.
pub(crate) fn slice(prepared: &Prepared, plane: &Plane, cancel: &Cancel) -> Result<Vec<u8>, EvalError> {
    let n = plane.size;
    let as_f32 = |a: [f64; 3]| a.map(|c| c as f32);
    let mut out = slice_header(n as u32, as_f32(plane.u), as_f32(plane.v));
    let mut eval = BatchEval::new(&prepared.tape);
    let s_dim = prepared.model.s_dim;
    // Outputs: f, s[1..], fault.
    let mut values = vec![vec![0f32; n]; s_dim + 2];
    let mut coords = [vec![0f32; n], vec![0f32; n], vec![0f32; n]];
    for row in 0..n {
        cancel.check()?;
        let [xs, ys, zs] = &mut coords;
        for (col, ((x, y), z)) in xs.iter_mut().zip(ys.iter_mut()).zip(zs.iter_mut()).enumerate() {
            [*x, *y, *z] = as_f32(plane.at(row, col));
        }
        let mut outputs: Vec<&mut [f32]> = values.iter_mut().map(Vec::as_mut_slice).collect();
        eval.eval(&[&coords[0], &coords[1], &coords[2]], &[], &mut outputs);
        for (col, (&f, &fault)) in values[0].iter().zip(&values[s_dim + 1]).enumerate() {
            let inside = f >= 0.0 && fault == 0.0;
            if !inside {
                out.extend_from_slice(&[0; 4]);
                continue;
            }
            let rgb = if s_dim >= 3 { std::array::from_fn(|k| unit_byte(values[1 + k][col])) } else { DEFAULT_COLOUR };
            out.extend_from_slice(&rgb);
            out.push(255);
        }
    }
    Ok(out)
}

fn cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]
}

fn normalize(a: [f64; 3]) -> Option<[f64; 3]> {
    let length = a.iter().map(|c| c * c).sum::<f64>().sqrt();
    (length.is_finite() && length > 0.0).then(|| a.map(|c| c / length))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_axes_follow_the_contract() {
        let z = Plane::new([0.0; 3], [0.0, 0.0, 2.0], 10.0, 8).unwrap();
        assert_eq!((z.u, z.v), ([0.0, -1.0, 0.0], [1.0, 0.0, 0.0]));
        let y = Plane::new([0.0; 3], [0.0, -1.0, 0.0], 10.0, 8).unwrap();
        assert_eq!((y.u, y.v), ([1.0, 0.0, 0.0], [0.0, 0.0, 1.0]));
        // Row 0, column 0 is the top left pixel centre.
        let p = y.at(0, 0);
        assert!((p[0] + 8.75).abs() < 1e-12 && (p[2] - 8.75).abs() < 1e-12);
    }

    #[test]
    fn out_of_range_values_are_refused() {
        assert!(Plane::new([0.0; 3], [0.0; 3], 1.0, 8).is_err());
        assert!(Plane::new([0.0; 3], [0.0, 0.0, 1.0], 0.0, 8).is_err());
        assert!(Plane::new([0.0; 3], [0.0, 0.0, 1.0], 1.0, 7).is_err());
        assert!(Plane::new([f64::NAN, 0.0, 0.0], [0.0, 0.0, 1.0], 1.0, 8).is_err());
    }
}
