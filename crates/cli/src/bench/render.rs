//! `wrmr bench render`: ray-cast frames of models at several sizes and thread counts, each
//! beside the dense ray march of the same frame (every sample, the whole tape), as the
//! median of a few runs; and with `--slides`, the time, count and bytes of slide matrices.

use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Instant;

use render::slides::Grid;
use render::{Camera, Frame, Settings};
use serde_json::json;

#[derive(clap::Args)]
pub struct RenderArgs {
    /// HyperFun `.hf` models.
    #[arg(required = true)]
    files: Vec<PathBuf>,
    /// Square frame sizes, in pixels on a side.
    #[arg(long, value_delimiter = ',', default_value = "512,1024")]
    sizes: Vec<usize>,
    /// Thread counts.
    #[arg(long, value_delimiter = ',', default_value = "1,2")]
    threads: Vec<usize>,
    /// Timed runs per figure; the median is reported.
    #[arg(long, default_value_t = 3)]
    runs: usize,
    /// Skip the dense anchor.
    #[arg(long)]
    no_dense: bool,
    /// Slide grids to time instead of frames, such as 22x22,30x30,45x45 (on every thread).
    #[arg(long, value_delimiter = ',')]
    slides: Vec<String>,
    /// The size of each slide.
    #[arg(long, default_value = "160x120")]
    slide_size: String,
    /// Print one JSON object per measurement, a line each.
    #[arg(long)]
    json: bool,
}

fn median_ms(runs: usize, mut once: impl FnMut() -> Result<Frame, String>) -> Result<(f64, Frame), String> {
    let mut times = Vec::with_capacity(runs);
    let mut frame = None;
    for _ in 0..runs.max(1) {
        let started = Instant::now();
        frame = Some(once()?);
        times.push(started.elapsed().as_secs_f64() * 1000.0);
    }
    times.sort_by(f64::total_cmp);
    Ok((times[times.len() / 2], frame.expect("one run at least")))
}

pub fn run(args: &RenderArgs) -> Result<ExitCode, String> {
    for path in &args.files {
        let (model, params) =
            crate::load_model(path, None, None)?.ok_or_else(|| format!("{} does not compile", path.display()))?;
        if !args.slides.is_empty() {
            slides(args, path, &model, &params)?;
            continue;
        }
        for &size in &args.sizes {
            let mut settings = Settings::new(size, size, Camera::default());
            settings.params = params.clone();
            for &threads in &args.threads {
                let pool =
                    rayon::ThreadPoolBuilder::new().num_threads(threads.max(1)).build().map_err(|e| e.to_string())?;
                let stop = frep::Cancel::never();
                let pruned = |dense: bool| {
                    let draw = if dense { render::render_dense } else { render::render };
                    pool.install(|| draw(&model, &settings, &stop)).map_err(|e| format!("{}: {e}", path.display()))
                };
                let (ms, frame) = median_ms(args.runs, || pruned(false))?;
                let dense = if args.no_dense { None } else { Some(median_ms(args.runs, || pruned(true))?) };
                let shown = frame.mask().iter().filter(|&&m| m).count();
                let differ =
                    dense.as_ref().map(|(_, d)| d.mask().iter().zip(frame.mask()).filter(|(a, b)| **a != *b).count());
                let dense_ms = dense.as_ref().map(|(ms, _)| *ms);
                if args.json {
                    let line = json!({
                        "file": path.display().to_string(), "size": size, "threads": threads, "ms": ms,
                        "dense_ms": dense_ms, "pixels_hit": shown, "mask_differs": differ,
                    });
                    println!("{line}");
                } else {
                    let anchor = dense_ms.map_or(String::new(), |d| {
                        format!(" (dense {d:.0} ms, {} pixels differ)", differ.unwrap_or(0))
                    });
                    println!(
                        "{} at {size}x{size}, {threads} thread{}: {ms:.0} ms, {shown} pixels hit{anchor}",
                        path.display(),
                        if threads == 1 { "" } else { "s" }
                    );
                }
            }
        }
    }
    Ok(ExitCode::SUCCESS)
}

fn slides(args: &RenderArgs, path: &std::path::Path, model: &frep::model::Model, params: &[f64]) -> Result<(), String> {
    let size = crate::render::parse_size(&args.slide_size)?;
    for text in &args.slides {
        let grid = Grid::parse(text)?;
        let started = Instant::now();
        let bytes: usize =
            crate::slides::render_all(model, params, grid, size, render::FULL_STEPS, |_, b| Ok(b.len()))?.iter().sum();
        let seconds = started.elapsed().as_secs_f64();
        if args.json {
            let line = json!({ "file": path.display().to_string(), "grid": [grid.lon, grid.lat], "size": [size.0, size.1],
                "images": grid.len(), "seconds": seconds, "bytes": bytes });
            println!("{line}");
        } else {
            println!(
                "{} slides {text} of {}x{}: {} images in {seconds:.1} s, {bytes} bytes",
                path.display(),
                size.0,
                size.1,
                grid.len()
            );
        }
    }
    Ok(())
}
