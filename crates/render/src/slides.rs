//! Image slides: a matrix of views around the model, `lon` columns of longitude (azimuth)
//! by `lat` rows of latitude (elevation), for clients that turn a model by showing the image
//! next to the one in view. Column `i` looks from azimuth `360 * i / lon` degrees (the circle
//! closes: the column after the last is the first); row `j` from elevation
//! `-90 + 180 * j / (lat - 1)`, pole to pole (0 for a single row). Every view is at the
//! viewer's default distance from the origin.

use crate::camera::{default_distance, Camera};

/// Views along each side of a grid.
pub const SIDES: std::ops::RangeInclusive<usize> = 1..=90;

#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct Grid {
    pub lon: usize,
    pub lat: usize,
}

impl Grid {
    pub fn new(lon: usize, lat: usize) -> Result<Grid, String> {
        if !SIDES.contains(&lon) || !SIDES.contains(&lat) {
            return Err(format!(
                "a slide grid has {} to {} views along each side, not {lon} x {lat}",
                SIDES.start(),
                SIDES.end()
            ));
        }
        Ok(Grid { lon, lat })
    }

    /// `LONxLAT`, as `30x30`.
    pub fn parse(text: &str) -> Result<Grid, String> {
        let bad = || format!("`{text}` is not a grid LONxLAT such as 30x30");
        let (a, b) = text.split_once(['x', 'X']).ok_or_else(bad)?;
        Grid::new(a.trim().parse().map_err(|_| bad())?, b.trim().parse().map_err(|_| bad())?)
    }

    pub fn len(&self) -> usize {
        self.lon * self.lat
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The azimuth of column `i`, in degrees.
    pub fn longitude(&self, i: usize) -> f64 {
        360.0 * i as f64 / self.lon as f64
    }

    /// The elevation of row `j`, in degrees.
    pub fn latitude(&self, j: usize) -> f64 {
        if self.lat == 1 {
            0.0
        } else {
            -90.0 + 180.0 * j as f64 / (self.lat - 1) as f64
        }
    }

    pub fn camera(&self, i: usize, j: usize) -> Camera {
        Camera::orbit(self.longitude(i), self.latitude(j), default_distance())
    }

    /// Every `(i, j)`, row by row.
    pub fn cells(&self) -> impl Iterator<Item = (usize, usize)> + '_ {
        (0..self.lat).flat_map(move |j| (0..self.lon).map(move |i| (i, j)))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_grid_spans_the_sphere() {
        let g = Grid::parse("30x22").unwrap();
        assert_eq!((g.lon, g.lat, g.len(), g.cells().count()), (30, 22, 660, 660));
        assert_eq!((g.longitude(0), g.longitude(15), g.latitude(0), g.latitude(21)), (0.0, 180.0, -90.0, 90.0));
        assert_eq!(Grid::new(4, 1).unwrap().latitude(0), 0.0);
        assert!(Grid::parse("0x4").is_err() && Grid::parse("91x4").is_err() && Grid::parse("30").is_err());
        assert!(g.camera(3, 0).view(8, 8).is_ok());
    }
}
