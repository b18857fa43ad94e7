//! Error against run time: render one scene over a grid of quality settings, compare each
//! with a reference, time each, and tabulate, plot and write CSV.

use std::path::{Path, PathBuf};
use std::time::Instant;

use serde::Serialize;

use super::metrics::{measure, Metrics};
use ashlar::error::{Error, Result};
use ashlar::gpu::Context;
use ashlar::output::Pixels;
use ashlar::render::SceneRenderer;
use ashlar::scene::{Scene, SceneDesc};

/// The settings a sweep can vary, with what each means.
pub const KNOBS: &[(&str, &str)] = &[
    ("msaa", "output.msaa: samples per pixel"),
    ("supersampling", "output.supersampling: render n times larger, box-filter down"),
    ("mip", "every texture map's mipmap mode: none, nearest, linear"),
    ("anisotropy", "every texture map's anisotropy, 1 to 16"),
    ("tessellation", "every material's tessellation level (displacement), 1 to 64"),
    ("spp", "render.samples_per_pixel: ray-traced samples per pixel, 1 to 1048576"),
    ("depth", "render.max_depth: rays in a path from the eye, 1 to 16"),
    ("width", "output.width in pixels"),
    ("height", "output.height in pixels"),
    ("format", "output.format: srgb8 or hdr (float pictures also get a relative MSE)"),
    ("integrator", "render.integrator: raster, whitted, path, radiosity"),
    ("patch_area", "radiosity.max_patch_area"),
    ("tessellation.level", "every patch mesh's patch_level (the CPU's and the GPU's uniform level), 1 to 64"),
    ("tessellation.target_px", "[tessellation] target_px: adaptive patch levels, pixels a piece (0 or none: uniform)"),
    ("tolerance_px", "every curve's tolerance_px"),
];

fn each_map(desc: &mut SceneDesc, mut f: impl FnMut(&mut ashlar::scene::TextureDesc)) {
    for m in desc.materials.values_mut() {
        for t in [&mut m.diffuse_map, &mut m.normal_map, &mut m.bump_map, &mut m.displacement_map].into_iter().flatten() {
            f(t);
        }
    }
}

/// `key=v1,v2,...` -> (key, [v1, v2, ...])
pub fn parse_axis(s: &str) -> Result<(String, Vec<String>)> {
    let (k, v) = s.split_once('=').ok_or_else(|| Error::invalid(format!("sweep setting {s:?}"), "expected key=value[,value...]"))?;
    let values: Vec<String> = v.split(',').map(|x| x.trim().to_string()).filter(|x| !x.is_empty()).collect();
    if values.is_empty() {
        return Err(Error::invalid(format!("sweep setting {s:?}"), "no values"));
    }
    Ok((k.trim().to_string(), values))
}

/// Sets one knob in a scene description.
pub fn apply(desc: &mut SceneDesc, key: &str, value: &str) -> Result<()> {
    let num = || value.parse::<u32>().map_err(|_| Error::invalid(format!("sweep setting {key}={value}"), "expected a whole number"));
    match key {
        "msaa" => desc.output.msaa = num()?,
        "supersampling" => desc.output.supersampling = num()?,
        "mip" => {
            let mode = match value {
                "none" => ashlar::scene::MipMode::None,
                "nearest" => ashlar::scene::MipMode::Nearest,
                "linear" => ashlar::scene::MipMode::Linear,
                _ => return Err(Error::invalid(format!("sweep setting mip={value}"), "expected none, nearest or linear")),
            };
            each_map(desc, |t| t.mipmap = mode);
        }
        "anisotropy" => {
            let a = value.parse::<f32>().map_err(|_| Error::invalid(format!("sweep setting anisotropy={value}"), "expected a number"))?;
            each_map(desc, |t| t.anisotropy = a);
        }
        "spp" => desc.render.samples_per_pixel = num()?,
        "width" => desc.output.width = num()?,
        "height" => desc.output.height = num()?,
        "format" | "integrator" => {
            // The scene format's own names, through serde.
            let bad = |e: toml::de::Error| Error::invalid(format!("sweep setting {key}={value}"), e.to_string());
            let v: toml::Value = toml::Value::String(value.into());
            if key == "format" {
                desc.output.format = v.try_into().map_err(bad)?;
            } else {
                desc.render.integrator = v.try_into().map_err(bad)?;
            }
        }
        "patch_area" => {
            desc.radiosity.max_patch_area =
                Some(value.parse::<f64>().map_err(|_| Error::invalid(format!("sweep setting patch_area={value}"), "expected a number"))?)
        }
        "depth" => desc.render.max_depth = num()?,
        "tessellation.level" => {
            let level = num()?;
            desc.objects.iter_mut().for_each(|o| o.mesh.patch_level = level);
        }
        "tessellation.target_px" | "tolerance_px" => {
            let bad = || Error::invalid(format!("sweep setting {key}={value}"), "expected a number (or none)");
            let x = if value == "none" { None } else { Some(value.parse::<f64>().map_err(|_| bad())?) };
            if key == "tolerance_px" {
                let t = x.ok_or_else(bad)?;
                desc.curves.iter_mut().for_each(|c| c.tolerance_px = t);
            } else {
                desc.tessellation.target_px = x.filter(|t| *t > 0.0);
            }
        }
        "tessellation" => {
            let level = num()?;
            desc.materials.values_mut().for_each(|m| m.tessellation = level);
        }
        _ => {
            let known: Vec<&str> = KNOBS.iter().map(|(k, _)| *k).collect();
            return Err(Error::invalid(format!("sweep setting {key:?}"), format!("unknown; known settings: {}", known.join(", "))));
        }
    }
    Ok(())
}

#[derive(Debug)]
pub enum Reference {
    /// A given image file.
    Image(PathBuf),
    /// The scene rendered with these settings.
    Settings(Vec<(String, String)>),
}

#[derive(Debug, Clone, Serialize, serde::Deserialize)]
pub struct Point {
    /// `key=value` pairs, in grid order.
    pub settings: Vec<(String, String)>,
    pub metrics: Metrics,
    /// Relative MSE of the luminance against the reference, (x - y)^2 / (y^2 + eps) averaged
    /// (`REL_MSE_EPSILON`), when both are float (HDR) pictures.
    pub rel_mse: Option<f64>,
    pub median_ms: f64,
    pub min_ms: f64,
    /// Median time over the cheapest point's median time.
    pub ratio: f64,
}

impl Point {
    pub fn label(&self) -> String {
        self.settings.iter().map(|(k, v)| format!("{k}={v}")).collect::<Vec<_>>().join(" ")
    }
}

/// Renders the scene `repeats` times (after a warm-up frame); returns the last image and the
/// median and minimum frame times (prepare + render + readback).
fn timed(ctx: &Context, desc: &SceneDesc, base: &Path, repeats: usize) -> Result<(Pixels, f64, f64)> {
    let scene = Scene::from_desc(desc, base, "sweep")?;
    let mut r = SceneRenderer::new(ctx, &scene)?;
    let mut img = r.render(&scene)?;
    let mut times = Vec::new();
    for _ in 0..repeats {
        let t = Instant::now();
        img = r.render(&scene)?;
        times.push(t.elapsed().as_secs_f64() * 1e3);
    }
    // No repeats: the one frame's time.
    if times.is_empty() {
        times.push(r.stats().prepare.as_secs_f64() * 1e3 + r.stats().render.as_secs_f64() * 1e3 + r.stats().readback.as_secs_f64() * 1e3);
    }
    times.sort_by(f64::total_cmp);
    Ok((img, times[times.len() / 2], times[0]))
}

fn combinations(grid: &[(String, Vec<String>)]) -> Vec<Vec<(String, String)>> {
    let mut out = vec![Vec::new()];
    for (k, values) in grid {
        out = out.iter().flat_map(|prefix| values.iter().map(move |v| [prefix.clone(), vec![(k.clone(), v.clone())]].concat())).collect();
    }
    out
}

pub fn run_sweep(
    ctx: &Context,
    base: &SceneDesc,
    base_dir: &Path,
    grid: &[(String, Vec<String>)],
    reference: &Reference,
    repeats: usize,
) -> Result<Vec<Point>> {
    let mut points: Vec<Point> =
        run_points(ctx, base, base_dir, grid, reference, repeats, None, &mut |_, _| Ok(()))?.into_iter().map(|(_, p)| p).collect();
    set_ratios(&mut points);
    Ok(points)
}

/// The scene with `settings` applied, in order.
fn with_settings(base: &SceneDesc, settings: &[(String, String)]) -> Result<SceneDesc> {
    let mut d = base.clone();
    for (k, v) in settings {
        apply(&mut d, k, v)?;
    }
    Ok(d)
}

/// The estimated cost of each grid point (pixels times samples of the scene at that setting).
pub fn point_costs(base: &SceneDesc, grid: &[(String, Vec<String>)]) -> Result<Vec<f64>> {
    combinations(grid).iter().map(|settings| Ok(super::shard::desc_cost(&with_settings(base, settings)?))).collect()
}

/// The grid's points numbered in grid order (only those in `only`, when given), each with
/// its ratio left at 0: `set_ratios` sets them once every point is in. `on_point` is called
/// as each point is measured (a shard records it there). Nothing is rendered, the reference
/// neither, when `only` is empty.
#[allow(clippy::too_many_arguments)]
pub fn run_points(
    ctx: &Context,
    base: &SceneDesc,
    base_dir: &Path,
    grid: &[(String, Vec<String>)],
    reference: &Reference,
    repeats: usize,
    only: Option<&[usize]>,
    on_point: &mut dyn FnMut(usize, &Point) -> Result<()>,
) -> Result<Vec<(usize, Point)>> {
    if only.is_some_and(|o| o.is_empty()) {
        return Ok(Vec::new());
    }
    let reference_px = match reference {
        Reference::Image(p) => match image::open(p).map_err(|cause| Error::Encode { path: p.clone(), cause })? {
            image::DynamicImage::ImageRgba32F(i) => Pixels::Hdr(i),
            image::DynamicImage::ImageRgb32F(i) => Pixels::Hdr(image::DynamicImage::ImageRgb32F(i).to_rgba32f()),
            other => Pixels::Ldr(other.to_rgba8()),
        },
        Reference::Settings(s) => timed(ctx, &with_settings(base, s)?, base_dir, 0)?.0,
    };
    let reference_img = reference_px.to_rgba8();
    let mut points = Vec::new();
    for (i, settings) in combinations(grid).into_iter().enumerate() {
        if only.is_some_and(|o| !o.contains(&i)) {
            continue;
        }
        let (px, median_ms, min_ms) = timed(ctx, &with_settings(base, &settings)?, base_dir, repeats)?;
        let metrics = measure(&px.to_rgba8(), &reference_img)?;
        let rel_mse = match (&px, &reference_px) {
            (Pixels::Hdr(a), Pixels::Hdr(b)) => Some(crate::metrics::rel_mse(a, b)?),
            _ => None,
        };
        let point = Point { settings, metrics, rel_mse, median_ms, min_ms, ratio: 0.0 };
        on_point(i, &point)?;
        points.push((i, point));
    }
    Ok(points)
}

/// Each point's median time over the cheapest point's (after merging sweeps, too).
pub fn set_ratios(points: &mut [Point]) {
    let cheapest = points.iter().map(|p| p.median_ms).fold(f64::INFINITY, f64::min);
    for p in points {
        p.ratio = p.median_ms / cheapest;
    }
}

/// The least-squares slope of log sqrt(relMSE) (the RMSE) against log `key` over the points
/// that have both: -1/2 for an unbiased Monte Carlo estimator against samples.
pub fn rmse_slope(points: &[Point], key: &str) -> Option<(f64, usize)> {
    let xy: Vec<(f64, f64)> = points
        .iter()
        .filter_map(|p| {
            let x: f64 = p.settings.iter().find(|(k, _)| k == key)?.1.parse().ok()?;
            let e = p.rel_mse?;
            (x > 0.0 && e > 0.0).then(|| (x.ln(), 0.5 * e.ln()))
        })
        .collect();
    if xy.len() < 2 {
        return None;
    }
    let n = xy.len() as f64;
    let (mx, my) = (xy.iter().map(|p| p.0).sum::<f64>() / n, xy.iter().map(|p| p.1).sum::<f64>() / n);
    let sxx: f64 = xy.iter().map(|p| (p.0 - mx).powi(2)).sum();
    let sxy: f64 = xy.iter().map(|p| (p.0 - mx) * (p.1 - my)).sum();
    (sxx > 0.0).then(|| (sxy / sxx, xy.len()))
}

/// A Markdown table: setting, each metric, time, ratio to the cheapest.
pub fn table(points: &[Point]) -> String {
    let mut s = String::from(
        "| setting | relMSE | FLIP mean | FLIP p99 | PSNR dB | SSIM | max abs | median ms | min ms | time / cheapest |\n|---|---|---|---|---|---|---|---|---|---|\n",
    );
    for p in points {
        let m = &p.metrics;
        s.push_str(&format!(
            "| {} | {} | {:.5} | {:.4} | {:.2} | {:.5} | {} | {:.2} | {:.2} | {:.2} |\n",
            p.label(),
            p.rel_mse.map_or("-".into(), |e| format!("{e:.3e}")),
            m.flip_mean,
            m.flip_p99,
            m.psnr,
            m.ssim,
            m.max_abs,
            p.median_ms,
            p.min_ms,
            p.ratio
        ));
    }
    if let Some((slope, n)) = rmse_slope(points, "spp") {
        s.push_str(&format!(
            "\nRMSE (sqrt relMSE, eps {}) against samples per pixel: log-log slope {slope:.3} (least squares over {n} points; -0.5 for unbiased Monte Carlo)\n",
            ashlar::scene::render_settings::REL_MSE_EPSILON
        ));
    }
    s
}

pub fn csv(points: &[Point]) -> String {
    let mut s = String::from("setting,rel_mse,flip_mean,flip_p95,flip_p99,psnr_db,ssim,max_abs,median_ms,min_ms,ratio\n");
    for p in points {
        let m = &p.metrics;
        s.push_str(&format!(
            "{},{},{},{},{},{},{},{},{},{},{}\n",
            p.label(),
            p.rel_mse.map_or(String::new(), |e| e.to_string()),
            m.flip_mean,
            m.flip_p95,
            m.flip_p99,
            m.psnr,
            m.ssim,
            m.max_abs,
            p.median_ms,
            p.min_ms,
            p.ratio
        ));
    }
    s
}

fn plot_on<DB: plotters::prelude::DrawingBackend>(
    root: plotters::prelude::DrawingArea<DB, plotters::coord::Shift>,
    title: &str,
    points: &[Point],
) -> std::result::Result<(), String> {
    use plotters::prelude::*;
    let e = |x: &dyn std::fmt::Debug| format!("{x:?}");
    root.fill(&WHITE).map_err(|x| e(&x))?;
    // FLIP is 0 for a point equal to the reference: plot it at the axis floor.
    let floor = 1e-5;
    let ys: Vec<f64> = points.iter().map(|p| p.metrics.flip_mean.max(floor)).collect();
    let xs: Vec<f64> = points.iter().map(|p| p.median_ms).collect();
    let (x0, x1) = (xs.iter().copied().fold(f64::INFINITY, f64::min) * 0.7, xs.iter().copied().fold(0.0, f64::max) * 2.4);
    let all_y = ys.iter().copied().chain(points.iter().filter_map(|p| p.rel_mse.map(|r| r.max(floor))));
    let (y0, y1) = (all_y.clone().fold(f64::INFINITY, f64::min) * 0.5, all_y.fold(0.0, f64::max) * 2.0);
    let mut chart = ChartBuilder::on(&root)
        .caption(title, ("sans-serif", 20))
        .margin(15)
        .x_label_area_size(40)
        .y_label_area_size(60)
        .build_cartesian_2d((x0..x1).log_scale(), (y0..y1).log_scale())
        .map_err(|x| e(&x))?;
    chart
        .configure_mesh()
        .x_desc("median frame time (ms)")
        .y_desc("mean FLIP error, relative MSE")
        .x_label_formatter(&|v| format!("{v:.0}"))
        .y_label_formatter(&|v| format!("{v:.0e}"))
        .draw()
        .map_err(|x| e(&x))?;
    chart
        .draw_series(xs.iter().zip(&ys).map(|(x, y)| Circle::new((*x, *y), 5, BLUE.filled())))
        .map_err(|x| e(&x))?
        .label("mean FLIP")
        .legend(|(x, y)| Circle::new((x, y), 5, BLUE.filled()));
    // Relative MSE (float pictures) on the same axes, in red.
    let rel: Vec<(f64, f64)> = points.iter().zip(&xs).filter_map(|(p, x)| p.rel_mse.map(|r| (*x, r.max(floor)))).collect();
    if !rel.is_empty() {
        chart
            .draw_series(rel.iter().map(|(x, y)| TriangleMarker::new((*x, *y), 6, RED.filled())))
            .map_err(|x| e(&x))?
            .label("relative MSE")
            .legend(|(x, y)| TriangleMarker::new((x, y), 6, RED.filled()));
        chart.configure_series_labels().border_style(BLACK).draw().map_err(|x| e(&x))?;
    }
    chart
        .draw_series(
            points.iter().zip(xs.iter().zip(&ys)).map(|(p, (x, y))| Text::new(format!("  {}", p.label()), (*x, *y), ("sans-serif", 13))),
        )
        .map_err(|x| e(&x))?;
    root.present().map_err(|x| e(&x))
}

fn register_font() {
    // The bitmap backend draws text with this font; SVG leaves text to the viewer.
    let _ = plotters::style::register_font("sans-serif", plotters::style::FontStyle::Normal, dejavu::sans::regular());
}

/// Writes the error-against-time plot (log-log) as PNG and SVG.
pub fn plot(points: &[Point], title: &str, png: &Path, svg: &Path) -> Result<()> {
    use plotters::prelude::*;
    register_font();
    let (w, h) = (900u32, 600u32);
    let fail = |path: &Path, m: String| Error::invalid(format!("plot {}", path.display()), m);
    let mut text = String::new();
    plot_on(SVGBackend::with_string(&mut text, (w, h)).into_drawing_area(), title, points).map_err(|m| fail(svg, m))?;
    ashlar::output::write_file(svg, text.as_bytes())?;
    let mut buf = vec![0u8; (w * h * 3) as usize];
    plot_on(BitMapBackend::with_buffer(&mut buf, (w, h)).into_drawing_area(), title, points).map_err(|m| fail(png, m))?;
    let img = image::RgbImage::from_raw(w, h, buf).ok_or_else(|| fail(png, "buffer size".into()))?;
    ashlar::output::Pixels::Ldr(image::DynamicImage::ImageRgb8(img).to_rgba8()).save(png)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn axes_parse_and_combine() {
        let a = parse_axis("msaa=1,4").unwrap();
        let b = parse_axis("supersampling = 1, 2 ,4").unwrap();
        assert_eq!(b, ("supersampling".into(), vec!["1".into(), "2".into(), "4".into()]));
        let c = combinations(&[a, b]);
        assert_eq!(c.len(), 6);
        assert_eq!(c[5], vec![("msaa".into(), "4".into()), ("supersampling".into(), "4".into())]);
        assert!(parse_axis("msaa").is_err() && parse_axis("msaa=").is_err());
        let mut d = SceneDesc::default();
        d.objects.push(ashlar::scene::ObjectDesc {
            mesh: ashlar::scene::MeshDesc { patches: Some("t.bpt".into()), ..Default::default() },
            ..Default::default()
        });
        d.curves.push(Default::default());
        apply(&mut d, "tessellation.level", "12").unwrap();
        apply(&mut d, "tessellation.target_px", "0.5").unwrap();
        apply(&mut d, "tolerance_px", "0.1").unwrap();
        assert_eq!((d.objects.last().unwrap().mesh.patch_level, d.tessellation.target_px, d.curves[0].tolerance_px), (12, Some(0.5), 0.1));
        apply(&mut d, "tessellation.target_px", "none").unwrap();
        assert_eq!(d.tessellation.target_px, None);
        assert!(apply(&mut d, "tolerance_px", "none").is_err());
        assert!(apply(&mut d, "msaa", "x").unwrap_err().to_string().contains("whole number"));
        assert!(apply(&mut d, "fancy", "1")
            .unwrap_err()
            .to_string()
            .contains("known settings: msaa, supersampling, mip, anisotropy, tessellation"));
        apply(&mut d, "supersampling", "4").unwrap();
        assert_eq!(d.output.supersampling, 4);
    }
}
