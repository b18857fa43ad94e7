//! `cargo bench --bench scene [-- --frames N]`
//!
//! The bunny (69,451 triangles) at 1920x1080, Blinn-Phong, three lights (one casting a
//! shadow), 4x MSAA: median frame time over N frames and the time of each phase. Then the
//! same bunny unlit, whose statistics must show that only the unlit pipeline was built.

use std::time::Duration;

use ashlar::render::{RenderStats, SceneRenderer};
use ashlar::scene::*;
use ashlar::{Context, ContextOptions};

fn arg(name: &str, default: usize) -> usize {
    let args: Vec<String> = std::env::args().collect();
    args.iter().position(|a| a == name).and_then(|i| args.get(i + 1)).and_then(|v| v.parse().ok()).unwrap_or(default)
}

fn bunny(model: ShadingModel, lights: Vec<LightDesc>) -> SceneDesc {
    SceneDesc {
        output: OutputDesc { width: 1920, height: 1080, msaa: 4, background: vec![0.05, 0.05, 0.06], ..Default::default() },
        camera: CameraDesc { eye: [0.0, 0.9, 2.2], target: [0.0, 0.35, 0.0], fov_y: 40.0, ..Default::default() },
        materials: [("m".to_string(), MaterialDesc { model, diffuse: [0.8, 0.5, 0.35], shininess: 40.0, ..Default::default() })].into(),
        lights,
        objects: vec![ObjectDesc {
            mesh: MeshDesc { obj: Some("stanford-bunny.obj".into()), ..Default::default() },
            material: "m".into(),
            transform: TransformDesc { translate: [0.15, -0.33, 0.0], scale: ScaleDesc::Uniform(6.0), ..Default::default() },
            ..Default::default()
        }],
        ..Default::default()
    }
}

fn ms(d: Duration) -> f64 {
    d.as_secs_f64() * 1e3
}

/// Renders `frames` frames; returns the stats of the median frame by total time.
fn run(ctx: &Context, desc: &SceneDesc, frames: usize) -> anyhow::Result<(Vec<RenderStats>, RenderStats)> {
    let scene = Scene::from_desc(desc, "assets".as_ref(), "bench")?;
    let mut r = SceneRenderer::new(ctx, &scene)?;
    let built = r.stats().clone();
    r.render(&scene)?; // warm-up: lavapipe compiles shaders on first use
    let mut all = Vec::new();
    for _ in 0..frames {
        r.render(&scene)?;
        all.push(r.stats().clone());
    }
    all.sort_by_key(|s| s.prepare + s.render + s.readback);
    Ok((all, built))
}

fn main() -> anyhow::Result<()> {
    let frames = arg("--frames", 20).max(5);
    let ctx = Context::new(&ContextOptions::default().with_validation(false))?;
    println!("device: {}", ctx.info().name);
    let lights = vec![
        LightDesc { kind: LightKind::Ambient, color: [0.08, 0.08, 0.1], ..Default::default() },
        LightDesc { kind: LightKind::Directional, direction: [-0.4, -0.8, -0.5], shadow: true, ..Default::default() },
        LightDesc {
            kind: LightKind::Point,
            position: [1.5, 1.2, 1.5],
            color: [0.4, 0.5, 0.9],
            attenuation: [1.0, 0.0, 0.4],
            ..Default::default()
        },
    ];
    for (name, desc) in [
        ("blinn_phong, 3 lights, 1 shadow, MSAA 4", bunny(ShadingModel::BlinnPhong, lights.clone())),
        ("unlit, MSAA 4", bunny(ShadingModel::Unlit, vec![])),
    ] {
        let (all, built) = run(&ctx, &desc, frames)?;
        let (med, min) = (&all[all.len() / 2], &all[0]);
        let total = |s: &RenderStats| ms(s.prepare + s.render + s.readback);
        println!("\nbunny 1920x1080, {name}: {frames} frames");
        println!("  frame: median {:.2} ms, min {:.2} ms", total(med), total(min));
        println!(
            "  median frame by phase: prepare {:.2} ms, render (record + GPU) {:.2} ms, readback {:.2} ms",
            ms(med.prepare),
            ms(med.render),
            ms(med.readback)
        );
        println!(
            "  once: load {:.2} ms, upload {:.2} ms, pipelines {:.2} ms",
            ms(built.load),
            ms(built.upload),
            ms(built.pipeline_creation)
        );
        println!("  pipelines built: {}", built.pipelines.join(", "));
        println!("  passes: {}", built.passes.join(" -> "));
        if desc.materials.values().all(|m| m.model == ShadingModel::Unlit) {
            anyhow::ensure!(
                built.pipelines.len() == 1 && built.pipelines[0].starts_with("unlit"),
                "an unlit scene must build only the unlit pipeline"
            );
        }
    }
    Ok(())
}
