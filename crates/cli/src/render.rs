//! `wrmr render`: one image of a model through the viewer's camera (or from a given azimuth
//! and elevation), as PNG or JPEG by the output's extension.

use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Instant;

use clap::Args;
use render::camera::{default_distance, Camera};
use render::encode::{encode, Format};
use render::{Cut, Settings};
use serde_json::json;

#[derive(Args)]
pub struct RenderArgs {
    file: PathBuf,
    /// The output file: .png, .jpg or .jpeg.
    #[arg(short = 'o', long = "output")]
    output: PathBuf,
    /// The image size, WIDTHxHEIGHT.
    #[arg(long, default_value = "800x600")]
    size: String,
    /// Look from AZIMUTH,ELEVATION degrees (and optionally DISTANCE from the origin) instead
    /// of the viewer's starting point of view.
    #[arg(long, allow_hyphen_values = true)]
    view: Option<String>,
    /// The parameters a[1], a[2], ... (default: the `@param` defaults of the model, else 0).
    #[arg(short = 'a', value_name = "A1,A2,...", allow_hyphen_values = true)]
    params: Option<String>,
    /// The object to draw (default: `my_model`, else the first object).
    #[arg(long)]
    object: Option<String>,
    /// The box that clips the model: as `wrmr mesh -b` (default -10..10).
    #[arg(short = 'b', long = "bounds", allow_hyphen_values = true)]
    bounds: Option<String>,
    /// A cross-section PX,PY,PZ,NX,NY,NZ: the part on the normal's side of the plane through
    /// the point is cut away.
    #[arg(long, allow_hyphen_values = true)]
    cut: Option<String>,
    /// Samples along the box's diagonal on each ray.
    #[arg(long, default_value_t = render::FULL_STEPS)]
    steps: usize,
    /// Print one JSON object with the size, milliseconds and bytes.
    #[arg(long)]
    json: bool,
}

/// `WIDTHxHEIGHT`.
pub fn parse_size(text: &str) -> Result<(usize, usize), String> {
    let bad = || format!("--size `{text}`: give WIDTHxHEIGHT, such as 800x600");
    let (w, h) = text.split_once(['x', 'X']).ok_or_else(bad)?;
    let (w, h): (usize, usize) = (w.trim().parse().map_err(|_| bad())?, h.trim().parse().map_err(|_| bad())?);
    if w == 0 || h == 0 || w > render::cast::MAX_SIDE || h > render::cast::MAX_SIDE {
        return Err(format!("--size `{text}`: each side must be 1 to {} pixels", render::cast::MAX_SIDE));
    }
    Ok((w, h))
}

/// The format of an output file's extension.
pub fn output_format(path: &std::path::Path) -> Result<Format, String> {
    let extension = path.extension().and_then(|e| e.to_str()).unwrap_or("");
    Format::from_extension(extension)
        .ok_or_else(|| format!("{}: the output must end in .png, .jpg or .jpeg", path.display()))
}

fn camera(view: Option<&str>) -> Result<Camera, String> {
    let Some(text) = view else { return Ok(Camera::default()) };
    match crate::numbers(text, "--view")?.as_slice() {
        [az, el] => Ok(Camera::orbit(*az, *el, default_distance())),
        [az, el, d] if *d > 0.0 => Ok(Camera::orbit(*az, *el, *d)),
        _ => Err(format!("--view `{text}`: give AZIMUTH,ELEVATION or AZIMUTH,ELEVATION,DISTANCE (positive)")),
    }
}

fn cut(text: Option<&str>) -> Result<Option<Cut>, String> {
    let Some(text) = text else { return Ok(None) };
    match crate::numbers(text, "--cut")?.as_slice() {
        [px, py, pz, nx, ny, nz] => Ok(Some(Cut { point: [*px, *py, *pz], normal: [*nx, *ny, *nz] })),
        _ => Err(format!("--cut `{text}`: give PX,PY,PZ,NX,NY,NZ")),
    }
}

pub fn run(args: &RenderArgs) -> Result<ExitCode, String> {
    let format = output_format(&args.output)?;
    let (width, height) = parse_size(&args.size)?;
    let mut settings = Settings::new(width, height, camera(args.view.as_deref())?);
    settings.cut = cut(args.cut.as_deref())?;
    settings.steps = args.steps;
    if let Some(text) = &args.bounds {
        let (lo, hi) = crate::mesh::parse_bounds(text)?;
        settings.bounds = [lo, hi];
    }
    let Some((model, params)) = crate::load_model(&args.file, args.object.as_deref(), args.params.as_deref())? else {
        return Ok(ExitCode::FAILURE);
    };
    settings.params = params;
    let started = Instant::now();
    let frame = render::render(&model, &settings, &frep::Cancel::never()).map_err(|e| e.to_string())?;
    let ms = started.elapsed().as_secs_f64() * 1000.0;
    let bytes = encode(&frame, format)?;
    std::fs::write(&args.output, &bytes).map_err(|e| format!("cannot write {}: {e}", args.output.display()))?;
    let shown = frame.mask().iter().filter(|&&m| m).count();
    if args.json {
        println!(
            "{}",
            json!({ "width": width, "height": height, "ms": ms, "bytes": bytes.len(), "pixels_hit": shown })
        );
    } else {
        println!(
            "{}: {width}x{height} in {ms:.0} ms, {} bytes, the model on {shown} pixels",
            args.output.display(),
            bytes.len()
        );
    }
    Ok(ExitCode::SUCCESS)
}
