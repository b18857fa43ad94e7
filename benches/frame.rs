//! `cargo bench --bench frame [-- --frames N --width W --height H]`
//!
//! The triangle at 1920x1080 with readback: Ashlar against a minimal raw-ash program
//! doing the same frame, in the same process, frames interleaved so that machine noise
//! falls on both alike. Prints start-up split, median and min frame times, and the ratio.

mod baseline;
mod raw_vk;

use std::time::{Duration, Instant};

use ashlar::demo::Triangle;
use ashlar::gpu::shader;
use ashlar::render::{Renderer, TargetDesc};
use ashlar::{Context, ContextOptions};
use image::RgbaImage;

fn arg(name: &str, default: u32) -> u32 {
    let args: Vec<String> = std::env::args().collect();
    args.iter().position(|a| a == name).and_then(|i| args.get(i + 1)).and_then(|v| v.parse().ok()).unwrap_or(default)
}

fn ms(d: Duration) -> f64 {
    d.as_secs_f64() * 1e3
}

struct Stats {
    median: Duration,
    min: Duration,
}

fn stats(mut v: Vec<Duration>) -> Stats {
    v.sort();
    Stats { median: v[v.len() / 2], min: v[0] }
}

fn main() -> anyhow::Result<()> {
    let (frames, width, height) = (arg("--frames", 50).max(20), arg("--width", 1920), arg("--height", 1080));

    let t = Instant::now();
    let ctx = Context::new(&ContextOptions::default().with_validation(false))?;
    let context_time = t.elapsed();
    // The same frame as the baseline: one colour attachment, no depth, no MSAA.
    let desc = TargetDesc { depth: false, ..TargetDesc::new(width, height) };
    let t = Instant::now();
    let mut renderer = Renderer::new(&ctx, desc)?;
    let target_time = t.elapsed();
    let t = Instant::now();
    let triangle = Triangle::new(&ctx, &desc)?;
    let pipeline_time = t.elapsed();

    // SAFETY: the baseline is plain raw-ash code on the system's Vulkan device.
    let mut base = unsafe { baseline::Baseline::new(width, height, shader::TRIANGLE_VERT.spirv(), shader::TRIANGLE_FRAG.spirv()) };

    let mut ashlar_img = RgbaImage::new(width, height);
    let mut base_img = vec![0u8; (width * height * 4) as usize];
    let mut ashlar_frame = |out: &mut RgbaImage| -> anyhow::Result<Duration> {
        let t = Instant::now();
        renderer.render(&[&triangle])?;
        renderer.rgba8_into(out)?;
        Ok(t.elapsed())
    };
    for _ in 0..5 {
        ashlar_frame(&mut ashlar_img)?;
        unsafe { base.frame(&mut base_img) };
    }
    anyhow::ensure!(ashlar_img.as_raw() == &base_img, "Ashlar and the baseline must render the same pixels");

    let (mut a, mut b) = (Vec::new(), Vec::new());
    let mut base_frame = |out: &mut [u8]| {
        let t = Instant::now();
        // SAFETY: as above.
        unsafe { base.frame(out) };
        t.elapsed()
    };
    for i in 0..frames {
        // Alternate who goes first, so neither always runs on a cache warmed by the other.
        if i % 2 == 0 {
            a.push(ashlar_frame(&mut ashlar_img)?);
            b.push(base_frame(&mut base_img));
        } else {
            b.push(base_frame(&mut base_img));
            a.push(ashlar_frame(&mut ashlar_img)?);
        }
    }
    let (a, b) = (stats(a), stats(b));

    println!("triangle {width}x{height} RGBA8 sRGB with readback, {frames} frames each, interleaved, on {}", ctx.info().name);
    println!(
        "start-up (Ashlar): instance {:.2} ms, device {:.2} ms (context total {:.2} ms), target {:.2} ms, pipelines {:.2} ms",
        ms(ctx.timings.instance),
        ms(ctx.timings.device),
        ms(context_time),
        ms(target_time),
        ms(pipeline_time)
    );
    // The baseline starts second, with the loader and driver libraries already mapped.
    println!("start-up (baseline, after Ashlar's): instance + device + resources + pipeline {:.2} ms", ms(base.setup));
    println!("{:<10} {:>12} {:>12}", "", "median ms", "min ms");
    println!("{:<10} {:>12.3} {:>12.3}", "ashlar", ms(a.median), ms(a.min));
    println!("{:<10} {:>12.3} {:>12.3}", "baseline", ms(b.median), ms(b.min));
    println!(
        "ratio ashlar/baseline: median {:.3}, min {:.3} (target <= 1.10)",
        a.median.as_secs_f64() / b.median.as_secs_f64(),
        a.min.as_secs_f64() / b.min.as_secs_f64()
    );
    Ok(())
}
