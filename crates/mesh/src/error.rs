//! The crate's one error type: why meshing, checking, reading or writing a mesh failed, each
//! [`Error`] with a message that says what went wrong and where.

use std::fmt;
use std::io;

use crate::grid::MAX_RESOLUTION;
use crate::io::Format;

/// Why a mesh could not be made, read or written, or why it is not a valid one.
#[derive(Debug)]
pub enum Error {
    /// Meshing stopped early: its [`frep::Cancel`] was raised or passed its deadline.
    Cancelled,
    /// The resolution is 0 or above [`MAX_RESOLUTION`].
    Resolution(usize),
    /// A box corner or the iso-value is not finite, or the box is empty on some axis.
    BadBox,
    /// The cells are too small for f32 coordinates this far from the origin to keep vertices
    /// apart.
    Precision { cell: f64, magnitude: f64 },
    /// The mesh would have more triangles than its budget.
    TooManyTriangles { limit: usize },
    /// The mesh breaks the [`crate::Mesh`] invariants or does not bound a solid.
    Invalid(Defect),
    /// Reading or writing failed.
    Io(io::Error),
    /// The input is well-formed so far but larger than [`crate::io::ReadLimits`] allow.
    TooLarge { what: &'static str, count: u64, limit: u64 },
    /// The mesh is too large for a format's counters.
    TooLargeFor { format: Format, what: &'static str, count: u64 },
    /// A reader found its input broken at `at`.
    Malformed { format: &'static str, at: Location, message: String },
    /// There is no reader for this format.
    Unsupported(Format),
}

/// What is wrong with a mesh, naming the triangle, vertex or edge.
#[derive(Clone, Debug, PartialEq)]
pub enum Defect {
    /// Triangle `triangle` uses vertex `vertex`, but there are only `vertices`.
    VertexOutOfRange {
        triangle: usize,
        vertex: u32,
        vertices: usize,
    },
    RepeatedVertex {
        triangle: usize,
        corners: [u32; 3],
    },
    UnusedVertex(usize),
    /// The directed edge `from -> to` is used by two triangles.
    EdgeUsedTwice {
        from: u32,
        to: u32,
    },
    /// No triangle runs the edge `from -> to` the other way: the surface is open there.
    OpenEdge {
        from: u32,
        to: u32,
    },
    /// The triangles around the vertex form more than one fan.
    Pinched(u32),
    NoArea {
        triangle: usize,
        corners: [u32; 3],
    },
    /// Two vertices at the same position.
    Coincident {
        first: usize,
        second: usize,
        at: [f32; 3],
    },
    /// A list of normals or colours that is neither empty nor one per vertex.
    AttributeCount {
        what: &'static str,
        count: usize,
        vertices: usize,
    },
    /// A position, normal or colour that is not finite.
    NotFinite {
        what: &'static str,
        vertex: usize,
        value: [f32; 3],
    },
}

/// Where in its input a reader found a problem.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Location {
    /// A 1-based line number (OBJ).
    Line(usize),
    /// A 0-based byte offset (STL).
    Byte(usize),
}

impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter) -> fmt::Result {
        match self {
            Error::Cancelled => write!(f, "meshing was cancelled"),
            Error::Resolution(r) => write!(f, "resolution {r} is not between 1 and {MAX_RESOLUTION} cells"),
            Error::BadBox => {
                write!(f, "the box must be finite and non-empty on every axis, and the iso-value finite")
            }
            Error::Precision { cell, magnitude } => write!(
                f,
                "cells of {cell:e} are too small for f32 coordinates of magnitude {magnitude:e}: \
                 lower the resolution or move the box nearer the origin"
            ),
            Error::TooManyTriangles { limit } => {
                write!(f, "the mesh would have more than {limit} triangles: lower the resolution")
            }
            Error::Invalid(defect) => write!(f, "invalid mesh: {defect}"),
            Error::Io(error) => write!(f, "cannot read or write the mesh: {error}"),
            Error::TooLarge { what, count, limit } => {
                write!(f, "the mesh is too large: {count} {what}, at most {limit} allowed")
            }
            Error::TooLargeFor { format, what, count } => write!(f, "{count} {what} are more than {format} can hold"),
            Error::Malformed { format, at, message } => write!(f, "{format} {at}: {message}"),
            Error::Unsupported(format) => write!(f, "{format} files cannot be read"),
        }
    }
}

impl fmt::Display for Defect {
    fn fmt(&self, f: &mut fmt::Formatter) -> fmt::Result {
        match self {
            Defect::VertexOutOfRange { triangle, vertex, vertices } => {
                write!(f, "triangle {triangle} uses vertex {vertex}, but there are {vertices}")
            }
            Defect::RepeatedVertex { triangle, corners } => {
                write!(f, "triangle {triangle} {corners:?} repeats a vertex")
            }
            Defect::UnusedVertex(v) => write!(f, "vertex {v} is used by no triangle"),
            Defect::EdgeUsedTwice { from, to } => write!(f, "edge {from}->{to} is used twice in the same direction"),
            Defect::OpenEdge { from, to } => write!(f, "edge {from}->{to} has no triangle on its other side"),
            Defect::Pinched(v) => write!(f, "vertex {v} is pinched: its triangles form more than one fan"),
            Defect::NoArea { triangle, corners } => write!(f, "triangle {triangle} {corners:?} has no area"),
            Defect::Coincident { first, second, at } => write!(f, "vertices {first} and {second} are both at {at:?}"),
            Defect::AttributeCount { what, count, vertices } => write!(f, "{count} {what} for {vertices} vertices"),
            Defect::NotFinite { what, vertex, value } => write!(f, "the {what} of vertex {vertex} is {value:?}"),
        }
    }
}

impl fmt::Display for Location {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Location::Line(line) => write!(f, "line {line}"),
            Location::Byte(offset) => write!(f, "byte {offset}"),
        }
    }
}

impl std::error::Error for Error {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match self {
            Error::Io(error) => Some(error),
            _ => None,
        }
    }
}

impl From<frep::Cancelled> for Error {
    fn from(_: frep::Cancelled) -> Self {
        Error::Cancelled
    }
}

impl From<io::Error> for Error {
    fn from(error: io::Error) -> Self {
        Error::Io(error)
    }
}

impl From<Defect> for Error {
    fn from(defect: Defect) -> Self {
        Error::Invalid(defect)
    }
}
