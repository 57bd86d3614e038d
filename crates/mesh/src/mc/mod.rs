//! Polygonisation of a [`Field`]: a closed, consistently oriented manifold mesh of the solid
//! `f >= iso` inside a box, by marching cubes or, with [`Method::Dc`], dual contouring.
//!
//! Both methods run the same pass over the same grid ([`crate::grid`]): blocks pruned by
//! interval bounds, a vertex with a normal on each crossing edge, and each crossing cell's
//! surface loops, whose ambiguous faces the asymptotic decider settles alike for both cells
//! that share them. Marching cubes turns each loop into a polygon: [`triangulate`] splits it
//! with chords no other cell can use, so the mesh is a closed oriented 2-manifold for any
//! samples, and [`surface`] gives the 12 loop variants that cannot be split so a centre vertex.
//! Dual contouring ([`crate::dc`]) instead builds the dual mesh from the loops and the edge
//! vertices. Each cell's surface is built from its faces rather than looked up in Lorensen's
//! tables, which can disagree with the neighbouring cell on an ambiguous face and leave a crack.

mod surface;
#[cfg(test)]
mod tests;
mod triangulate;

use std::sync::Arc;

use frep::Cancel;

use crate::dc;
use crate::field::Field;
use crate::grid::{pass, Grid};
use crate::{Error, Mesh};

pub use crate::grid::pass::Progress;
pub use crate::grid::MAX_RESOLUTION;

/// The most triangles a mesh may have (about 50 bytes each while meshing); beyond, meshing
/// stops with [`Error::TooManyTriangles`].
pub const MAX_TRIANGLES: usize = 1 << 27;

/// What to mesh: the box, the resolution (cells along its longest side), the iso-value, a
/// triangle budget (capped at [`MAX_TRIANGLES`]), the method, and where to report progress.
#[derive(Clone, Debug)]
pub struct McOptions {
    pub lo: [f64; 3],
    pub hi: [f64; 3],
    pub resolution: usize,
    pub iso: f32,
    pub max_triangles: usize,
    pub method: Method,
    pub progress: Option<Arc<Progress>>,
}

impl McOptions {
    pub fn new(lo: [f64; 3], hi: [f64; 3], resolution: usize) -> Self {
        McOptions { lo, hi, resolution, iso: 0.0, max_triangles: MAX_TRIANGLES, method: Method::Mc, progress: None }
    }
}

/// How the surface is built from the grid.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Method {
    /// Marching cubes: vertices on the grid's edges (this module).
    #[default]
    Mc,
    /// Dual contouring: vertices inside the cells, keeping sharp edges ([`crate::dc`]).
    Dc,
}

/// Meshes `field >= opts.iso` over the box at the given resolution by marching cubes,
/// whatever `opts.method` says.
pub fn marching_cubes<F: Field + ?Sized>(field: &F, opts: &McOptions, cancel: &Cancel) -> Result<Mesh, Error> {
    polygonise(field, &McOptions { method: Method::Mc, ..opts.clone() }, cancel)
}

/// Meshes `field >= opts.iso` over the box at the given resolution by `opts.method`. `cancel`
/// is polled between slabs and once all are done, so a cancellation raised before then always
/// gives [`Error::Cancelled`]. Runs on the current rayon pool.
pub fn polygonise<F: Field + ?Sized>(field: &F, opts: &McOptions, cancel: &Cancel) -> Result<Mesh, Error> {
    let grid = Grid::new(field, opts.lo, opts.hi, opts.resolution, opts.iso)?;
    let progress = opts.progress.as_deref();
    if let Some(p) = progress {
        // A unit per slab, and one for joining them.
        p.start(grid.slabs() + 1);
    }
    let limit = opts.max_triangles.min(MAX_TRIANGLES);
    let mesh = match opts.method {
        Method::Mc => surface::assemble(&pass::run::<F, surface::Triangles>(field, &grid, cancel, limit, progress)?),
        Method::Dc => {
            let parts = pass::run::<F, dc::CellLoops>(field, &grid, cancel, limit, progress)?;
            let (hermite, loops) = dc::join(&parts);
            drop(parts);
            let cells = dc::Cells { coords: &grid.coords, margin: grid.margin, cell: grid.cell, iso: grid.iso };
            dc::contour(field, &hermite, &loops, &cells, limit)?
        }
    };
    if let Some(p) = progress {
        p.advance();
    }
    Ok(mesh)
}
