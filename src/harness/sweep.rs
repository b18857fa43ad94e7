//! Error against run time: render one scene over a grid of quality settings, compare each
//! with a reference, time each, and tabulate, plot and write CSV.

use std::path::{Path, PathBuf};
use std::time::Instant;

use image::RgbaImage;
use serde::Serialize;

use super::metrics::{measure, Metrics};
use crate::error::{Error, Result};
use crate::gpu::Context;
use crate::render::SceneRenderer;
use crate::scene::{Scene, SceneDesc};

/// The settings a sweep can vary, with what each means.
pub const KNOBS: &[(&str, &str)] = &[
    ("msaa", "output.msaa: samples per pixel"),
    ("supersampling", "output.supersampling: render n times larger, box-filter down"),
    ("mip", "every texture map's mipmap mode: none, nearest, linear"),
    ("anisotropy", "every texture map's anisotropy, 1 to 16"),
    ("tessellation", "every material's tessellation level (displacement), 1 to 64"),
    ("spp", "render.samples_per_pixel: ray-traced samples per pixel, 1 to 4096"),
    ("depth", "render.max_depth: rays in a path from the eye, 1 to 16"),
];

fn each_map(desc: &mut SceneDesc, mut f: impl FnMut(&mut crate::scene::TextureDesc)) {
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
                "none" => crate::scene::MipMode::None,
                "nearest" => crate::scene::MipMode::Nearest,
                "linear" => crate::scene::MipMode::Linear,
                _ => return Err(Error::invalid(format!("sweep setting mip={value}"), "expected none, nearest or linear")),
            };
            each_map(desc, |t| t.mipmap = mode);
        }
        "anisotropy" => {
            let a = value.parse::<f32>().map_err(|_| Error::invalid(format!("sweep setting anisotropy={value}"), "expected a number"))?;
            each_map(desc, |t| t.anisotropy = a);
        }
        "spp" => desc.render.samples_per_pixel = num()?,
        "depth" => desc.render.max_depth = num()?,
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

pub enum Reference {
    /// A given image file.
    Image(PathBuf),
    /// The scene rendered with these settings.
    Settings(Vec<(String, String)>),
}

#[derive(Debug, Clone, Serialize)]
pub struct Point {
    /// `key=value` pairs, in grid order.
    pub settings: Vec<(String, String)>,
    pub metrics: Metrics,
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
fn timed(ctx: &Context, desc: &SceneDesc, base: &Path, repeats: usize) -> Result<(RgbaImage, f64, f64)> {
    let scene = Scene::from_desc(desc, base, "sweep")?;
    let mut r = SceneRenderer::new(ctx, &scene)?;
    let mut img = r.render(&scene)?.to_rgba8();
    let mut times = Vec::new();
    for _ in 0..repeats.max(1) {
        let t = Instant::now();
        img = r.render(&scene)?.to_rgba8();
        times.push(t.elapsed().as_secs_f64() * 1e3);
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
    let reference_img = match reference {
        Reference::Image(p) => image::open(p).map_err(|cause| Error::Encode { path: p.clone(), cause })?.to_rgba8(),
        Reference::Settings(s) => {
            let mut d = base.clone();
            for (k, v) in s {
                apply(&mut d, k, v)?;
            }
            timed(ctx, &d, base_dir, 1)?.0
        }
    };
    let mut points = Vec::new();
    for settings in combinations(grid) {
        let mut d = base.clone();
        for (k, v) in &settings {
            apply(&mut d, k, v)?;
        }
        let (img, median_ms, min_ms) = timed(ctx, &d, base_dir, repeats)?;
        let metrics = measure(&img, &reference_img)?;
        points.push(Point { settings, metrics, median_ms, min_ms, ratio: 0.0 });
    }
    set_ratios(&mut points);
    Ok(points)
}

/// Each point's median time over the cheapest point's (after merging sweeps, too).
pub fn set_ratios(points: &mut [Point]) {
    let cheapest = points.iter().map(|p| p.median_ms).fold(f64::INFINITY, f64::min);
    for p in points {
        p.ratio = p.median_ms / cheapest;
    }
}

/// A Markdown table: setting, each metric, time, ratio to the cheapest.
pub fn table(points: &[Point]) -> String {
    let mut s = String::from("| setting | FLIP mean | FLIP p99 | PSNR dB | SSIM | max abs | median ms | min ms | time / cheapest |\n|---|---|---|---|---|---|---|---|---|\n");
    for p in points {
        let m = &p.metrics;
        s.push_str(&format!(
            "| {} | {:.5} | {:.4} | {:.2} | {:.5} | {} | {:.2} | {:.2} | {:.2} |\n",
            p.label(),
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
    s
}

pub fn csv(points: &[Point]) -> String {
    let mut s = String::from("setting,flip_mean,flip_p95,flip_p99,psnr_db,ssim,max_abs,median_ms,min_ms,ratio\n");
    for p in points {
        let m = &p.metrics;
        s.push_str(&format!(
            "{},{},{},{},{},{},{},{},{},{}\n",
            p.label(),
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
    let (y0, y1) = (ys.iter().copied().fold(f64::INFINITY, f64::min) * 0.5, ys.iter().copied().fold(0.0, f64::max) * 2.0);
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
        .y_desc("mean FLIP error")
        .x_label_formatter(&|v| format!("{v:.0}"))
        .y_label_formatter(&|v| format!("{v:.0e}"))
        .draw()
        .map_err(|x| e(&x))?;
    chart.draw_series(xs.iter().zip(&ys).map(|(x, y)| Circle::new((*x, *y), 5, BLUE.filled()))).map_err(|x| e(&x))?;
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
    crate::output::write_file(svg, text.as_bytes())?;
    let mut buf = vec![0u8; (w * h * 3) as usize];
    plot_on(BitMapBackend::with_buffer(&mut buf, (w, h)).into_drawing_area(), title, points).map_err(|m| fail(png, m))?;
    let img = image::RgbImage::from_raw(w, h, buf).ok_or_else(|| fail(png, "buffer size".into()))?;
    crate::output::Pixels::Ldr(image::DynamicImage::ImageRgb8(img).to_rgba8()).save(png)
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
        assert!(apply(&mut d, "msaa", "x").unwrap_err().to_string().contains("whole number"));
        assert!(apply(&mut d, "fancy", "1")
            .unwrap_err()
            .to_string()
            .contains("known settings: msaa, supersampling, mip, anisotropy, tessellation"));
        apply(&mut d, "supersampling", "4").unwrap();
        assert_eq!(d.output.supersampling, 4);
    }
}
