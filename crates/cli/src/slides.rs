//! `wrmr slides`: the matrix of views around a model (`render::slides`), rendered in parallel
//! as JPEG files `LON_LAT.jpg` (the column and row indices from 0) and an `index.json`
//! manifest of the grid, the size and each column's and row's angles.

use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Instant;

use clap::Args;
use rayon::prelude::*;
use render::encode::{encode, Format};
use render::slides::Grid;
use render::Settings;
use serde_json::json;

#[derive(Args)]
pub struct SlidesArgs {
    file: PathBuf,
    /// Views along longitude and latitude, LONxLAT (each 1 to 90).
    #[arg(long, default_value = "30x30")]
    grid: String,
    /// The size of each image, WIDTHxHEIGHT.
    #[arg(long, default_value = "320x240")]
    size: String,
    /// The folder to write the images and index.json to, created if missing.
    #[arg(short = 'o', long = "output")]
    output: PathBuf,
    /// The parameters a[1], a[2], ... (default: the `@param` defaults of the model, else 0).
    #[arg(short = 'a', value_name = "A1,A2,...", allow_hyphen_values = true)]
    params: Option<String>,
    /// The object to draw (default: `my_model`, else the first object).
    #[arg(long)]
    object: Option<String>,
    /// Samples along the box's diagonal on each ray.
    #[arg(long, default_value_t = render::FULL_STEPS)]
    steps: usize,
    /// Print one JSON object with the count, seconds and bytes.
    #[arg(long)]
    json: bool,
}

/// The file name of view (`i`, `j`).
pub fn file_name(i: usize, j: usize) -> String {
    format!("{i}_{j}.jpg")
}

/// Renders every view of `grid` in parallel as JPEG and hands each to `keep` (from several
/// threads at once); what `keep` returns, row by row.
pub fn render_all<T: Send>(
    model: &frep::model::Model,
    params: &[f64],
    grid: Grid,
    (width, height): (usize, usize),
    steps: usize,
    keep: impl Fn((usize, usize), &[u8]) -> Result<T, String> + Sync,
) -> Result<Vec<T>, String> {
    let go = frep::Cancel::never();
    let cells: Vec<(usize, usize)> = grid.cells().collect();
    cells
        .par_iter()
        .map(|&(i, j)| {
            let mut settings = Settings::new(width, height, grid.camera(i, j));
            settings.params = params.to_vec();
            settings.steps = steps;
            let frame = render::render(model, &settings, &go).map_err(|e| e.to_string())?;
            keep((i, j), &encode(&frame, Format::Jpeg)?)
        })
        .collect()
}

pub fn run(args: &SlidesArgs) -> Result<ExitCode, String> {
    let grid = Grid::parse(&args.grid).map_err(|e| format!("--grid: {e}"))?;
    let (width, height) = crate::render::parse_size(&args.size)?;
    let Some((model, params)) = crate::load_model(&args.file, args.object.as_deref(), args.params.as_deref())? else {
        return Ok(ExitCode::FAILURE);
    };
    std::fs::create_dir_all(&args.output).map_err(|e| format!("cannot create {}: {e}", args.output.display()))?;
    let started = Instant::now();
    let sizes: Vec<usize> = render_all(&model, &params, grid, (width, height), args.steps, |(i, j), bytes| {
        let path = args.output.join(file_name(i, j));
        std::fs::write(&path, bytes).map_err(|e| format!("cannot write {}: {e}", path.display()))?;
        Ok(bytes.len())
    })?;
    let seconds = started.elapsed().as_secs_f64();
    let total: usize = sizes.iter().sum();
    let manifest = json!({
        "grid": [grid.lon, grid.lat],
        "size": [width, height],
        "format": "jpeg",
        "files": "{lon}_{lat}.jpg",
        "longitudes": (0..grid.lon).map(|i| grid.longitude(i)).collect::<Vec<_>>(),
        "latitudes": (0..grid.lat).map(|j| grid.latitude(j)).collect::<Vec<_>>(),
        "distance": render::camera::default_distance(),
        "fov": render::camera::DEFAULT_FOV,
    });
    let index = args.output.join("index.json");
    std::fs::write(&index, format!("{manifest:#}\n")).map_err(|e| format!("cannot write {}: {e}", index.display()))?;
    if args.json {
        println!("{}", json!({ "images": grid.len(), "seconds": seconds, "bytes": total }));
    } else {
        println!(
            "{}: {} images of {width}x{height} in {seconds:.1} s, {total} bytes",
            args.output.display(),
            grid.len()
        );
    }
    Ok(ExitCode::SUCCESS)
}
