//! `cargo bench --bench textures`
//!
//! Texture mapping costs at the sizes issue 4 names: uploading a 4096x4096 RGBA8 texture and
//! generating its 13-level mip chain with blits (and, for comparison, on the CPU), a
//! 1920x1080 frame of 100,000 billboards, and 1,000,000 particles updated and drawn at
//! 1920x1080 (additive, and alpha-blended with the GPU sort).

use std::time::{Duration, Instant};

use ashlar::gpu::upload::{self, MipPath};
use ashlar::gpu::{ColorFormat, Commands};
use ashlar::render::SceneRenderer;
use ashlar::scene::{load, CameraDesc, OutputDesc, ParticleBlend, ParticlesDesc, Scene, SceneDesc, SimulationDesc};
use ashlar::{Context, ContextOptions};

fn median(mut v: Vec<Duration>) -> (f64, f64) {
    v.sort();
    (v[v.len() / 2].as_secs_f64() * 1e3, v[0].as_secs_f64() * 1e3)
}

fn main() -> anyhow::Result<()> {
    let ctx = Context::new(&ContextOptions::default().with_validation(false))?;
    println!("device: {}", ctx.info().name);
    let dev = ctx.device();
    let mut cmds = Commands::new(dev, "bench uploads")?;
    let n = 4096u32;
    let pixels: Vec<u8> = (0..n * n).flat_map(|i| [(i % 251) as u8, (i / 4096 % 256) as u8, (i % 7 * 30) as u8, 255]).collect();
    for (label, path) in
        [("upload only (1 level)", MipPath::None), ("upload + blit mip chain", MipPath::Blit), ("upload + CPU mip chain", MipPath::Cpu)]
    {
        let mut times = Vec::new();
        for _ in 0..5 {
            let t = Instant::now();
            let img = upload::texture_by(dev, &mut cmds, n, n, ColorFormat::Rgba8Srgb, &pixels, path, "bench")?;
            times.push(t.elapsed());
            drop(img);
        }
        let (med, min) = median(times);
        println!("4096x4096 RGBA8 sRGB, {label}: median {med:.1} ms, min {min:.1} ms");
    }

    let path = std::path::Path::new("scenes/billboards.toml");
    let mut desc = load::read_scene_file(path)?;
    desc.output.width = 1920;
    desc.output.height = 1080;
    desc.billboards.truncate(1); // the 100,000 alpha-tested trees
    desc.output.msaa = 1;
    let scene = Scene::from_desc(&desc, "scenes".as_ref(), "billboards")?;
    let mut r = SceneRenderer::new(&ctx, &scene)?;
    r.render(&scene)?;
    let mut times = Vec::new();
    for _ in 0..10 {
        let t = Instant::now();
        r.render(&scene)?;
        times.push(t.elapsed());
    }
    let (med, min) = median(times);
    let s = r.stats();
    println!(
        "100,000 billboards (alpha-tested, upright) + ground plane, 1920x1080: median {med:.1} ms, min {min:.1} ms (prepare {:.2} ms)",
        s.prepare.as_secs_f64() * 1e3
    );
    for blend in [ParticleBlend::Additive, ParticleBlend::Alpha] {
        particles(&ctx, blend)?;
    }
    Ok(())
}

/// 1,000,000 particles alive (rate 500,000/s, 2 s lifetimes, 120 warm-up steps), then frames
/// that step once and draw, against frames that only draw. One step is too short against
/// the noise of a draw, so its cost is taken from the warm-up frame: (warm-up - draw) / 120.
fn particles(ctx: &Context, blend: ParticleBlend) -> anyhow::Result<()> {
    let desc = SceneDesc {
        output: OutputDesc { width: 1920, height: 1080, background: vec![0.0, 0.0, 0.0, 1.0], ..Default::default() },
        camera: CameraDesc { eye: [0.0, 1.5, 9.0], target: [0.0, 1.5, 0.0], fov_y: 50.0, ..Default::default() },
        particles: vec![ParticlesDesc {
            rate: 500_000.0,
            lifetime: 2.0,
            radius: 0.2,
            velocity: [0.0, 6.0, 0.0],
            spread: 35.0,
            speed_jitter: 0.4,
            size_start: 0.03,
            size_end: 0.01,
            color_start: [1.0, 0.7, 0.3, 0.5],
            color_end: [0.5, 0.1, 0.0, 0.0],
            blend,
            ..Default::default()
        }],
        simulation: SimulationDesc { step: 1.0 / 60.0, frames: 120 },
        ..Default::default()
    };
    let scene = Scene::from_desc(&desc, ".".as_ref(), "1M particles")?;
    let mut r = SceneRenderer::new(ctx, &scene)?;
    let t = Instant::now();
    r.render(&scene)?;
    let warm = t.elapsed().as_secs_f64() * 1e3;
    let alive = r.read_particles(0)?.iter().filter(|p| p.alive > 0.0).count();
    let (mut both, mut draw) = (Vec::new(), Vec::new());
    for _ in 0..7 {
        r.advance(1);
        let t = Instant::now();
        r.render(&scene)?;
        both.push(t.elapsed());
        let t = Instant::now();
        r.render(&scene)?;
        draw.push(t.elapsed());
    }
    let ((b, bmin), (d, dmin)) = (median(both), median(draw));
    if blend == ParticleBlend::Alpha {
        println!(
            "{alive} particles (alpha, sorted back to front), 1920x1080: update + sort + draw median {b:.1} ms (min {bmin:.1}); \
             sort + draw median {d:.1} ms (min {dmin:.1}); first frame with 120 warm-up steps {warm:.0} ms"
        );
    } else {
        println!(
            "{alive} particles (additive), 1920x1080: update + draw median {b:.1} ms (min {bmin:.1}); draw only median {d:.1} ms \
             (min {dmin:.1}); first frame with 120 warm-up steps {warm:.0} ms, so one update step ~ {:.1} ms",
            (warm - d) / 120.0
        );
    }
    Ok(())
}
