//! The Cornell box by all four integrators, each against a converged path-traced reference:
//! the rasterizer and the Whitted tracer (lit by the light's far field, a shadowed spot),
//! the path tracer at 64 samples a pixel, and radiosity drawn by the rasterizer. The top row
//! is the pictures, the bottom row their FLIP maps against the reference; the times and
//! errors are printed as a table.
//! `cargo run --release --example global_illumination` writes
//! out/global_illumination.png and out/global_illumination.md.

use std::time::Instant;

use ashlar::output::{tile, Pixels};
use ashlar::render::SceneRenderer;
use ashlar::scene::*;
use ashlar::{Context, ContextOptions};
use ashlar_harness::metrics::{flip_heatmap, measure, rel_mse};

const SIZE: u32 = 160;

fn cornell(integrator: Integrator, spp: u32) -> anyhow::Result<SceneDesc> {
    let mut d = load::read_scene_file("scenes/cornell-box.toml".as_ref())?;
    d.output.width = SIZE;
    d.output.height = SIZE;
    d.output.format = OutputFormat::Hdr;
    d.render.integrator = integrator;
    d.render.samples_per_pixel = spp;
    if matches!(integrator, Integrator::Raster | Integrator::Radiosity) {
        d.output.msaa = 4;
    }
    Ok(d)
}

/// Renders once; the float picture, the seconds it took (for radiosity, the solve too) and
/// the renderer's own statistics line.
fn render(ctx: &Context, d: &SceneDesc) -> anyhow::Result<(image::Rgba32FImage, f64, String)> {
    let t = Instant::now();
    let scene = Scene::from_desc(d, "scenes".as_ref(), "cornell-box.toml")?;
    let mut r = SceneRenderer::new(ctx, &scene)?;
    let Pixels::Hdr(img) = r.render(&scene)? else { anyhow::bail!("expected float pixels") };
    let secs = t.elapsed().as_secs_f64();
    let s = r.stats();
    let note = match (&s.trace, &s.radiosity) {
        (Some(t), _) if d.render.integrator == Integrator::Path => {
            format!("estimated relMSE {:.2e}, {:.2} Mrays/s", t.error.rel_mse, t.mrays_per_s)
        }
        (Some(t), _) => format!("{:.2} Mrays/s", t.mrays_per_s),
        (_, Some(r)) => format!("{} patches, {} steps, unshot {:.1e}", r.report.patches, r.report.steps.len(), r.report.unshot()),
        _ => format!("{} triangles drawn", s.triangles_drawn),
    };
    Ok((img, secs, note))
}

fn main() -> anyhow::Result<()> {
    let ctx = Context::new(&ContextOptions::default())?;
    println!("rendering the reference (path tracing, 1024 samples a pixel)...");
    let (reference, ref_secs, ref_note) = render(&ctx, &cornell(Integrator::Path, 1024)?)?;
    let reference_ldr = Pixels::Hdr(reference.clone()).to_rgba8();
    let runs = [
        ("raster (far-field spot)", cornell(Integrator::Raster, 1)?),
        ("whitted (far-field spot, 4 spp)", cornell(Integrator::Whitted, 4)?),
        ("path (64 spp)", cornell(Integrator::Path, 64)?),
        ("radiosity", cornell(Integrator::Radiosity, 1)?),
    ];
    let mut pictures = Vec::new();
    let mut maps = Vec::new();
    let mut table = String::from("| integrator | time s | relMSE | FLIP mean | notes |\n|---|---|---|---|---|\n");
    for (name, d) in &runs {
        let (img, secs, note) = render(&ctx, d)?;
        let ldr = Pixels::Hdr(img.clone()).to_rgba8();
        let m = measure(&ldr, &reference_ldr)?;
        let e = rel_mse(&img, &reference)?;
        table.push_str(&format!("| {name} | {secs:.2} | {e:.3e} | {:.4} | {note} |\n", m.flip_mean));
        maps.push(flip_heatmap(&ldr, &reference_ldr)?);
        pictures.push(ldr);
    }
    table.push_str(&format!("\nreference: path tracing, 1024 samples a pixel, {SIZE} x {SIZE}, {ref_secs:.1} s, {ref_note}\n"));
    pictures.extend(maps);
    std::fs::create_dir_all("out")?;
    Pixels::Ldr(tile(&pictures, 4)).save("out/global_illumination.png".as_ref())?;
    std::fs::write("out/global_illumination.md", &table)?;
    println!("{table}wrote out/global_illumination.png (top: raster, whitted, path, radiosity; bottom: FLIP against the reference)");
    Ok(())
}
