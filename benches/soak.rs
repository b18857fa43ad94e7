//! `cargo bench --bench soak`: a scene rendered 10,000 times by one renderer, then 1,000
//! renderers made, used once and dropped, with the validation layer on: resident memory (the
//! process's VmRSS) and device memory (the allocator's live allocations and blocks) at the
//! start and end of each phase, and the validation messages (there must be none).
//! `ASHLAR_SOAK_FRAMES` and `ASHLAR_SOAK_RENDERERS` change the counts; `ASHLAR_SOAK_VALIDATION=0`
//! runs without the layer (to tell its bookkeeping from Ashlar's).

use std::time::Instant;

use ashlar::render::SceneRenderer;
use ashlar::scene::{load, Scene};
use ashlar::{Context, ContextOptions};

fn rss_kib() -> u64 {
    let status = std::fs::read_to_string("/proc/self/status").unwrap_or_default();
    status.lines().find(|l| l.starts_with("VmRSS:")).and_then(|l| l.split_whitespace().nth(1)).and_then(|v| v.parse().ok()).unwrap_or(0)
}

fn count(var: &str, default: usize) -> usize {
    std::env::var(var).ok().and_then(|v| v.parse().ok()).unwrap_or(default)
}

fn main() -> anyhow::Result<()> {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut desc = load::read_scene_file(&root.join("scenes/shadows.toml"))?;
    desc.output.width = 64;
    desc.output.height = 48;
    let scene = Scene::from_desc(&desc, &root.join("scenes"), "soak")?;
    let validation = std::env::var("ASHLAR_SOAK_VALIDATION").map_or(true, |v| v != "0");
    let ctx = Context::new(&ContextOptions::default().with_validation(validation))?;
    println!("device: {}; scene: scenes/shadows.toml at 64 x 48, validation {}", ctx.info().name, if validation { "on" } else { "off" });
    println!("| phase | count | seconds | RSS start MiB | RSS end MiB | RSS change | device allocations start | end | device block MiB start | end |");
    println!("|---|---|---|---|---|---|---|---|---|---|");
    let row = |phase: &str, n: usize, secs: f64, rss: (u64, u64), dev: (ashlar::gpu::DeviceMemory, ashlar::gpu::DeviceMemory)| {
        let mib = |k: u64| k as f64 / 1024.0;
        println!(
            "| {phase} | {n} | {secs:.1} | {:.1} | {:.1} | {:+.1}% | {} | {} | {:.1} | {:.1} |",
            mib(rss.0),
            mib(rss.1),
            100.0 * (rss.1 as f64 - rss.0 as f64) / rss.0.max(1) as f64,
            dev.0.allocations,
            dev.1.allocations,
            dev.0.block_bytes as f64 / (1 << 20) as f64,
            dev.1.block_bytes as f64 / (1 << 20) as f64
        );
    };

    let frames = count("ASHLAR_SOAK_FRAMES", 10_000);
    let mut r = SceneRenderer::new(&ctx, &scene)?;
    // Warm up: the first frames fill caches that then stay.
    for _ in 0..100 {
        r.render(&scene)?;
    }
    let (rss0, dev0, t) = (rss_kib(), ctx.device_memory(), Instant::now());
    for _ in 0..frames {
        r.render(&scene)?;
    }
    row("frames", frames, t.elapsed().as_secs_f64(), (rss0, rss_kib()), (dev0, ctx.device_memory()));
    drop(r);

    let renderers = count("ASHLAR_SOAK_RENDERERS", 1_000);
    for _ in 0..10 {
        SceneRenderer::new(&ctx, &scene)?.render(&scene)?;
    }
    let (rss0, dev0, t) = (rss_kib(), ctx.device_memory(), Instant::now());
    for _ in 0..renderers {
        SceneRenderer::new(&ctx, &scene)?.render(&scene)?;
    }
    row("renderers made, used, dropped", renderers, t.elapsed().as_secs_f64(), (rss0, rss_kib()), (dev0, ctx.device_memory()));
    let report = ctx.report();
    println!("validation: {} errors, {} warnings", report.errors(), report.warnings());
    anyhow::ensure!(report.errors() == 0 && report.warnings() == 0, "validation messages: {:?}", report.messages());
    Ok(())
}
