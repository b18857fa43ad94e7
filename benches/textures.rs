//! `cargo bench --bench textures`
//!
//! Texture mapping costs at the sizes issue 4 names: uploading a 4096x4096 RGBA8 texture and
//! generating its 13-level mip chain with blits (and, for comparison, on the CPU), and a
//! 1920x1080 frame of 100,000 billboards.

use std::time::{Duration, Instant};

use ashlar::gpu::upload::{self, MipPath};
use ashlar::gpu::{ColorFormat, Commands};
use ashlar::render::SceneRenderer;
use ashlar::scene::{load, Scene};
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
    Ok(())
}
