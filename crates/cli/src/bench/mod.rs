//! `wrmr bench`: reproducible measurements of the evaluators (figures for docs/BENCHMARKS.md).

mod eval;
mod mesh;
mod render;
mod render2d;
mod subject;

use std::process::ExitCode;

use clap::Subcommand;

#[derive(Subcommand)]
pub enum Bench {
    /// Batch and interval throughput on an N x N x N grid (N x N for 2-D `.vm` files).
    Eval(eval::EvalArgs),
    /// Marching cubes and dual contouring at several resolutions and thread counts, beside
    /// dense passes.
    Mesh(mesh::MeshArgs),
    /// Ray-cast frames beside dense ray marches, and slide matrices.
    Render(render::RenderArgs),
    /// The Prospero task: a 2-D sign image over [-1, 1]^2 with interval pruning.
    Render2d(render2d::Render2dArgs),
}

pub fn run(bench: &Bench) -> Result<ExitCode, String> {
    match bench {
        Bench::Eval(args) => eval::run(args),
        Bench::Mesh(args) => mesh::run(args),
        Bench::Render(args) => render::run(args),
        Bench::Render2d(args) => render2d::run(args),
    }
}
