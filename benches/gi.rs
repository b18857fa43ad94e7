//! `cargo bench --bench gi`: global illumination on the Cornell box. Path tracing at
//! 512x512: samples per second and Mrays/s of a 16-sample frame, then progressive rendering
//! at 128x128 until the picture's own estimate says relMSE 1e-2 and 1e-3 (the times an
//! equal-time comparison uses), with the projection of the same to 512x512 from the measured
//! rate. Radiosity at about 1k and 10k patches: time per shooting step, and the steps and
//! time to unshot fractions 1e-1, 3e-2 and 1e-2.

use std::time::Instant;

use ashlar::gi::radiosity::Solver;
use ashlar::render::SceneRenderer;
use ashlar::scene::*;
use ashlar::{Context, ContextOptions};

fn cornell(size: u32, spp: u32) -> anyhow::Result<SceneDesc> {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut d = load::read_scene_file(&root.join("scenes/cornell-box.toml"))?;
    d.output.width = size;
    d.output.height = size;
    d.output.format = OutputFormat::Hdr;
    d.render.samples_per_pixel = spp;
    d.render.max_depth = 8;
    Ok(d)
}

fn load(d: &SceneDesc) -> anyhow::Result<Scene> {
    Ok(Scene::from_desc(d, std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes").as_path(), "cornell-box.toml")?)
}

fn main() -> anyhow::Result<()> {
    let ctx = Context::new(&ContextOptions::default())?;
    println!("device: {}", ctx.info().name);

    // A 512x512 frame of 16 samples.
    let scene = load(&cornell(512, 16)?)?;
    let mut r = SceneRenderer::new(&ctx, &scene)?;
    r.render(&scene)?; // warm-up
    let t = Instant::now();
    r.render(&scene)?;
    let secs = t.elapsed().as_secs_f64();
    let ts = r.stats().trace.clone().expect("traced");
    let samples = 512.0 * 512.0 * 16.0;
    let rate = samples / secs;
    println!(
        "path 512x512, 16 spp: {secs:.2} s, {:.3} M samples/s, {:.2} Mrays/s ({} primary, {} shadow, {} secondary), estimated relMSE {:.3e}",
        rate / 1e6,
        ts.mrays_per_s,
        ts.primary_rays,
        ts.shadow_rays,
        ts.secondary_rays,
        ts.error.rel_mse
    );
    for target in [1e-2, 1e-3] {
        let spp = ts.error.samples_for(target);
        println!("  projected at 512x512: relMSE {target:.0e} needs about {spp:.0} spp, {:.0} s at this rate", spp * 512.0 * 512.0 / rate);
    }
    drop(r);

    // Progressive at 128x128 until the estimate reaches each target.
    let scene = load(&cornell(128, 8)?)?;
    let mut r = SceneRenderer::new(&ctx, &scene)?;
    let t = Instant::now();
    r.render(&scene)?;
    for target in [1e-2, 1e-3] {
        loop {
            let e = r.stats().trace.as_ref().expect("traced").error;
            if e.rel_mse <= target {
                println!(
                    "path 128x128: estimated relMSE {:.3e} <= {target:.0e} at {:.0} spp after {:.2} s",
                    e.rel_mse,
                    e.mean_samples,
                    t.elapsed().as_secs_f64()
                );
                break;
            }
            // Half again as many samples each step.
            r.render_more(&scene, (e.mean_samples as u32 / 2).max(8))?;
        }
    }
    drop(r);

    // Radiosity.
    // Patches come in powers of 4 per triangle: these areas give 824 and 13,184.
    for (label, area) in [("about 1k patches", 4000.0), ("about 10k patches", 400.0)] {
        let mut d = cornell(64, 1)?;
        d.render.integrator = Integrator::Radiosity;
        d.radiosity.max_patch_area = Some(area);
        let scene = load(&d)?;
        let mut s = Solver::new(&scene, &scene.radiosity).map_err(|(k, p)| anyhow::anyhow!("{k}: {p}"))?;
        s.solve(1e-2, 40_000);
        let r = &s.report;
        let per_step = r.solve_time.as_secs_f64() * 1e3 / r.steps.len().max(1) as f64;
        println!(
            "radiosity, {label}: {} patches, meshed in {:.1} ms, {per_step:.3} ms a shooting step ({} shadow rays in all, {:.2} M rays/s)",
            r.patches,
            r.mesh_time.as_secs_f64() * 1e3,
            r.shadow_rays,
            r.shadow_rays as f64 / r.solve_time.as_secs_f64() / 1e6
        );
        for goal in [1e-1, 3e-2, 1e-2] {
            match r.steps.iter().position(|st| st.unshot <= goal) {
                Some(i) => println!("  unshot {goal:.0e}: {} steps, {:.2} s", i + 1, r.steps[i].elapsed.as_secs_f64()),
                None => println!(
                    "  unshot {goal:.0e}: not within {} steps (unshot {:.3e} after {:.1} s)",
                    r.steps.len(),
                    r.unshot(),
                    r.solve_time.as_secs_f64()
                ),
            }
        }
    }
    Ok(())
}
