//! `cargo bench --bench scene [-- --frames N --only TEXT]`
//!
//! Scene frames at 1920x1080 with readback: the Stanford bunny (69,451 triangles) lit three
//! ways and unlit, and grids of 1,000 and 10,000 distinct meshes (one OBJ file each, ~110
//! triangles, Lambert). Prints the median frame and its phases, start-up (load, upload,
//! pipelines) and what was built. The unlit scene's statistics must show that only the
//! unlit pipeline was built. `--only` runs the scenes whose name contains TEXT.
//!
//! Scenes a peer can draw (one directional light, Lambert or Blinn-Phong, no shadows) are
//! also drawn by a raw-ash program (`peer_ash.rs`), frames interleaved, with the ratio and
//! the pixels that differ. `--export DIR` writes them for the wgpu peer (`peers/wgpu`) and
//! both pictures as PNG; `--peers` runs only those scenes; `scripts/bench-peers.sh` runs
//! all three programs. `--sequence` instead writes an orbit of the bunny as PNG files, one
//! frame at a time and then with the encoding on worker threads (`render_sequence`).

mod peer_ash;
mod raw_vk;

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use ashlar::render::{RenderStats, SceneRenderer};
use ashlar::scene::*;
use ashlar::{Context, ContextOptions};

fn arg(name: &str) -> Option<String> {
    let args: Vec<String> = std::env::args().collect();
    args.iter().position(|a| a == name).and_then(|i| args.get(i + 1)).cloned()
}

fn material(model: ShadingModel) -> std::collections::BTreeMap<String, MaterialDesc> {
    [("m".to_string(), MaterialDesc { model, diffuse: [0.8, 0.5, 0.35], shininess: 40.0, ..Default::default() })].into()
}

fn bunny(model: ShadingModel, lights: Vec<LightDesc>) -> SceneDesc {
    SceneDesc {
        output: OutputDesc { width: 1920, height: 1080, msaa: 4, background: vec![0.05, 0.05, 0.06], ..Default::default() },
        camera: CameraDesc { eye: [0.0, 0.9, 2.2], target: [0.0, 0.35, 0.0], fov_y: 40.0, ..Default::default() },
        materials: material(model),
        lights,
        objects: vec![ObjectDesc {
            mesh: MeshDesc { obj: Some(PathBuf::from("assets/stanford-bunny.obj")), ..Default::default() },
            material: "m".into(),
            transform: TransformDesc { translate: [0.15, -0.33, 0.0], scale: ScaleDesc::Uniform(6.0), ..Default::default() },
            ..Default::default()
        }],
        ..Default::default()
    }
}

/// A UV sphere of 11 segments and 6 rings (110 triangles), its radius nudged by `i` so
/// that every file holds a different mesh.
fn sphere_obj(i: usize) -> String {
    let (seg, rings) = (11, 6);
    let r = 0.4 + (i % 97) as f64 * 1e-4;
    let mut s = String::new();
    for ring in 0..=rings {
        let th = std::f64::consts::PI * ring as f64 / rings as f64;
        for k in 0..seg {
            let ph = std::f64::consts::TAU * k as f64 / seg as f64;
            let n = [th.sin() * ph.cos(), th.cos(), th.sin() * ph.sin()];
            s += &format!("v {} {} {}\nvn {} {} {}\n", r * n[0], r * n[1], r * n[2], n[0], n[1], n[2]);
        }
    }
    let v = |ring: usize, k: usize| ring * seg + k % seg + 1;
    for ring in 0..rings {
        for k in 0..seg {
            let (a, b, c, d) = (v(ring, k), v(ring, k + 1), v(ring + 1, k), v(ring + 1, k + 1));
            if ring > 0 {
                s += &format!("f {a}//{a} {b}//{b} {c}//{c}\n");
            }
            if ring + 1 < rings {
                s += &format!("f {b}//{b} {d}//{d} {c}//{c}\n");
            }
        }
    }
    s
}

/// `n` distinct sphere meshes on a grid, one OBJ file each (written once, under target/).
fn grid(n: usize) -> anyhow::Result<SceneDesc> {
    let dir = Path::new("target/bench-meshes");
    std::fs::create_dir_all(dir)?;
    let cols = (n as f64).sqrt().ceil() as usize;
    let rows = n.div_ceil(cols);
    let mut objects = Vec::new();
    for i in 0..n {
        let path = dir.join(format!("sphere-{i}.obj"));
        if !path.exists() {
            std::fs::write(&path, sphere_obj(i))?;
        }
        let (x, z) = ((i % cols) as f64 - cols as f64 / 2.0, (i / cols) as f64 - rows as f64 / 2.0);
        objects.push(ObjectDesc {
            mesh: MeshDesc { obj: Some(path), ..Default::default() },
            material: "m".into(),
            transform: TransformDesc { translate: [x, 0.0, z], ..Default::default() },
            ..Default::default()
        });
    }
    let span = cols.max(rows) as f64;
    Ok(SceneDesc {
        output: OutputDesc { width: 1920, height: 1080, background: vec![0.05, 0.05, 0.06], ..Default::default() },
        camera: CameraDesc { eye: [0.0, 0.75 * span, 0.75 * span], target: [0.0, 0.0, 0.0], fov_y: 50.0, ..Default::default() },
        materials: material(ShadingModel::Lambert),
        lights: vec![
            LightDesc { kind: LightKind::Ambient, color: [0.1, 0.1, 0.1], ..Default::default() },
            LightDesc { kind: LightKind::Directional, direction: [-0.4, -0.8, -0.5], ..Default::default() },
        ],
        objects,
        ..Default::default()
    })
}

/// A file name for a scene: `1,000 distinct meshes, lambert` -> `1000-distinct-meshes-lambert`.
fn export_name(name: &str) -> String {
    let kept: String = name.chars().filter(|c| *c != ',').map(|c| if c.is_ascii_alphanumeric() { c } else { '-' }).collect();
    kept.split('-').filter(|p| !p.is_empty()).collect::<Vec<_>>().join("-")
}

type MakeScene<'a> = Box<dyn Fn() -> anyhow::Result<SceneDesc> + 'a>;

/// Frames of Ashlar and the raw-ash peer interleaved (alternating who goes first), wall
/// clock around each whole frame with readback; prints both medians, their ratio and how
/// many pixels differ.
fn against_raw_ash(ctx: &Context, name: &str, desc: &SceneDesc, frames: usize) -> anyhow::Result<()> {
    // Start-up as the wgpu peer measures its own: from the description (files on disk) to a
    // renderer ready to draw, on a device already made.
    let t = Instant::now();
    let scene = Scene::from_desc(desc, ".".as_ref(), "bench")?;
    let mut r = SceneRenderer::new(ctx, &scene)?;
    let startup = t.elapsed();
    let peer_scene = peer_ash::PeerScene::new(&scene);
    // SAFETY: the peer is plain raw-ash code on the system's Vulkan device.
    let mut peer = unsafe { peer_ash::PeerAsh::new(&peer_scene) };
    let background = peer_scene.background;
    let mut ours = r.render(&scene)?;
    let mut theirs = vec![0u8; (desc.output.width * desc.output.height * 4) as usize];
    unsafe { peer.frame(&mut theirs, background) };
    // Ashlar alone first (what the wgpu peer, a process of its own, is compared with), then
    // interleaved with the raw-ash peer.
    let mut alone = Vec::new();
    for _ in 0..frames {
        let t = Instant::now();
        r.render_into(&scene, &mut ours)?;
        alone.push(t.elapsed());
    }
    alone.sort();
    let (mut a, mut b) = (Vec::new(), Vec::new());
    for i in 0..frames {
        let mut ashlar = || -> anyhow::Result<Duration> {
            let t = Instant::now();
            r.render_into(&scene, &mut ours)?;
            Ok(t.elapsed())
        };
        let mut raw = || {
            let t = Instant::now();
            // SAFETY: `theirs` is width x height x 4 bytes.
            unsafe { peer.frame(&mut theirs, background) };
            t.elapsed()
        };
        if i % 2 == 0 {
            a.push(ashlar()?);
            b.push(raw());
        } else {
            b.push(raw());
            a.push(ashlar()?);
        }
    }
    a.sort();
    b.sort();
    let ours = ours.to_rgba8();
    let differ = ours.as_raw().chunks(4).zip(theirs.chunks(4)).filter(|(x, y)| (0..3).any(|c| x[c].abs_diff(y[c]) > 8)).count();
    if let Some(dir) = arg("--export") {
        // For the wgpu peer (peers/wgpu) to draw the same frame and compare with ours, and
        // for people to look at the pictures side by side.
        let dir = Path::new(&dir);
        let name: String = export_name(name);
        // One OBJ file per object, each drawn once: the wgpu peer loads the files itself.
        let objs: Option<Vec<String>> = desc
            .objects
            .iter()
            .map(|o| {
                o.mesh
                    .obj
                    .as_ref()
                    .filter(|_| o.instances.is_empty())
                    .map(|p| std::fs::canonicalize(p).unwrap_or(p.clone()).display().to_string())
            })
            .collect();
        let objs = objs.filter(|_| desc.objects.len() > 1);
        peer_scene.export(dir, &name, objs)?;
        std::fs::write(dir.join(format!("{name}.ashlar.rgba")), ours.as_raw())?;
        ours.save(dir.join(format!("{name}.ashlar.png")))?;
        image::RgbaImage::from_raw(ours.width(), ours.height(), theirs.clone()).unwrap().save(dir.join(format!("{name}.raw-ash.png")))?;
    }
    let (ma, mb) = (a[a.len() / 2], b[b.len() / 2]);
    // For scripts/bench-peers.sh.
    println!("peer-result {} {:.3} {:.3} {:.3}", export_name(name), ms(alone[alone.len() / 2]), ms(ma), ms(mb));
    println!("peer-startup {} {:.3}", export_name(name), ms(startup));
    println!(
        "  against raw ash (same process, interleaved): Ashlar {:.2} ms, raw ash {:.2} ms, ratio {:.3} (min {:.3}; goal <= 1.10); \
         {:.2}% of pixels differ by more than 8 levels; peer start-up {:.1} ms",
        ms(ma),
        ms(mb),
        ma.as_secs_f64() / mb.as_secs_f64(),
        a[0].as_secs_f64() / b[0].as_secs_f64(),
        100.0 * differ as f64 / (ours.width() * ours.height()) as f64,
        ms(peer.setup)
    );
    Ok(())
}

/// An orbit of `frames` frames of the bunny written as PNG files: one by one on this thread,
/// then as a sequence with the encoding and writing on worker threads.
fn orbit_to_files(ctx: &Context, desc: &SceneDesc, frames: usize) -> anyhow::Result<()> {
    use ashlar::render::{render_sequence, SequenceOptions};
    let dir = Path::new("target/bench-orbit");
    std::fs::create_dir_all(dir)?;
    let camera = |i: usize| {
        let a = i as f64 / frames as f64 * std::f64::consts::TAU;
        CameraDesc { eye: [2.35 * a.sin(), 0.9, 2.35 * a.cos()], target: [0.0, 0.35, 0.0], fov_y: 40.0, ..Default::default() }
    };
    let mut scene = Scene::from_desc(desc, ".".as_ref(), "bench")?;
    let mut r = SceneRenderer::new(ctx, &scene)?;
    r.render(&scene)?; // warm-up
    let mut fps = Vec::new();
    let configs = [
        SequenceOptions { workers: 0, depth: 1, in_flight: 1 },
        SequenceOptions { workers: 2, depth: 3, in_flight: 1 },
        SequenceOptions { workers: 2, depth: 3, in_flight: 2 },
        SequenceOptions { workers: 2, depth: 3, in_flight: 3 },
    ];
    for options in configs {
        let stats = render_sequence(
            &mut r,
            &mut scene,
            frames,
            options,
            |i, s| s.set_camera(&camera(i)),
            |i, px| px.save(&dir.join(format!("orbit-{i:03}.png"))),
        )?;
        println!(
            "  {frames} frames to PNG, {} workers, {} in flight: {:.2} frames/s (of {:.0} ms: {:.0} ms preparing and submitting, {:.0} ms waiting)",
            options.workers,
            options.in_flight,
            stats.frames_per_second(),
            ms(stats.elapsed),
            ms(stats.rendering),
            ms(stats.waiting)
        );
        fps.push(stats.frames_per_second());
    }
    let ratios: Vec<String> = fps[1..].iter().map(|f| format!("{:.2}x", f / fps[0])).collect();
    println!("  throughput against one by one: {}", ratios.join(", "));
    Ok(())
}

fn ms(d: Duration) -> f64 {
    d.as_secs_f64() * 1e3
}

struct Run {
    /// Every frame's statistics, sorted by total time.
    frames: Vec<RenderStats>,
    built: RenderStats,
    /// From the description to a renderer: load, upload, pipelines and the rest.
    startup: Duration,
}

fn run(ctx: &Context, desc: &SceneDesc, frames: usize) -> anyhow::Result<Run> {
    let t = Instant::now();
    let scene = Scene::from_desc(desc, ".".as_ref(), "bench")?;
    let mut r = SceneRenderer::new(ctx, &scene)?;
    let startup = t.elapsed();
    let built = r.stats().clone();
    // Warm-up: lavapipe compiles shaders on first use. Later frames reuse these pixels.
    let mut pixels = r.render(&scene)?;
    let mut all = Vec::new();
    for _ in 0..frames {
        r.render_into(&scene, &mut pixels)?;
        all.push(r.stats().clone());
    }
    all.sort_by_key(|s| s.prepare + s.render + s.readback);
    Ok(Run { frames: all, built, startup })
}

fn main() -> anyhow::Result<()> {
    let frames = arg("--frames").and_then(|v| v.parse().ok()).unwrap_or(20usize).max(5);
    let only = arg("--only").unwrap_or_default();
    let peers_only = std::env::args().any(|a| a == "--peers");
    let ctx = Context::new(&ContextOptions::default().with_validation(false))?;
    println!("device: {}", ctx.info().name);
    if let Some(n) = arg("--startup").and_then(|n| n.parse::<usize>().ok()) {
        // Start-up alone: n distinct one-object OBJ files, from description to first frame.
        let desc = grid(n)?;
        let t = Instant::now();
        let scene = Scene::from_desc(&desc, ".".as_ref(), "bench")?;
        let loaded = t.elapsed();
        let mut r = SceneRenderer::new(&ctx, &scene)?;
        let built = t.elapsed();
        r.render(&scene)?;
        let s = r.stats();
        println!(
            "\nstart-up, {n} distinct meshes: load {:.0} ms, renderer {:.0} ms (upload {:.0} ms, pipelines {:.1} ms), first frame {:.0} ms; total {:.0} ms",
            ms(loaded),
            ms(built - loaded),
            ms(s.upload),
            ms(s.pipeline_creation),
            ms(t.elapsed() - built),
            ms(t.elapsed())
        );
        return Ok(());
    }
    if std::env::args().any(|a| a == "--sequence") {
        println!("\norbit of the bunny, blinn_phong, 1 directional, MSAA 4, 1920x1080, written as PNG");
        let sun = LightDesc { kind: LightKind::Directional, direction: [-0.4, -0.8, -0.5], ..Default::default() };
        return orbit_to_files(&ctx, &bunny(ShadingModel::BlinnPhong, vec![sun]), frames);
    }
    let ambient = LightDesc { kind: LightKind::Ambient, color: [0.08, 0.08, 0.1], ..Default::default() };
    let sun = LightDesc { kind: LightKind::Directional, direction: [-0.4, -0.8, -0.5], ..Default::default() };
    let point = LightDesc {
        kind: LightKind::Point,
        position: [1.5, 1.2, 1.5],
        color: [0.4, 0.5, 0.9],
        attenuation: [1.0, 0.0, 0.4],
        ..Default::default()
    };
    let scenes: Vec<(&str, MakeScene)> = vec![
        ("bunny, blinn_phong, 1 directional, MSAA 4", Box::new(|| Ok(bunny(ShadingModel::BlinnPhong, vec![sun.clone()])))),
        (
            "bunny, blinn_phong, 3 lights, 1 shadow, MSAA 4",
            Box::new(|| {
                Ok(bunny(ShadingModel::BlinnPhong, vec![ambient.clone(), LightDesc { shadow: true, ..sun.clone() }, point.clone()]))
            }),
        ),
        ("bunny, unlit, MSAA 4", Box::new(|| Ok(bunny(ShadingModel::Unlit, vec![])))),
        ("1,000 distinct meshes, lambert", Box::new(|| grid(1_000))),
        ("10,000 distinct meshes, lambert", Box::new(|| grid(10_000))),
    ];
    for (name, make) in scenes {
        if !name.contains(only.as_str()) {
            continue;
        }
        let desc = make()?;
        let peer_draws_it = desc.lights.iter().all(|l| matches!(l.kind, LightKind::Ambient | LightKind::Directional) && !l.shadow)
            && desc.materials.values().all(|m| matches!(m.model, ShadingModel::Lambert | ShadingModel::BlinnPhong));
        if peers_only && !peer_draws_it {
            continue;
        }
        let Run { frames: all, built, startup } = run(&ctx, &desc, frames)?;
        let (med, min) = (&all[all.len() / 2], &all[0]);
        let total = |s: &RenderStats| ms(s.prepare + s.render + s.readback);
        println!("\n{name}, 1920x1080: {frames} frames, {} triangles drawn", med.triangles_drawn);
        println!("  frame: median {:.2} ms, min {:.2} ms", total(med), total(min));
        println!(
            "  median frame by phase: prepare {:.2} ms, render (record + GPU) {:.2} ms, readback {:.2} ms",
            ms(med.prepare),
            ms(med.render),
            ms(med.readback)
        );
        println!(
            "  start-up {:.1} ms: load {:.2} ms, upload {:.2} ms, pipelines {:.2} ms",
            ms(startup),
            ms(built.load),
            ms(built.upload),
            ms(built.pipeline_creation)
        );
        println!("  pipelines built: {}", built.pipelines.join(", "));
        println!("  passes: {}", built.passes.join(" -> "));
        if peer_draws_it {
            against_raw_ash(&ctx, name, &desc, frames)?;
        }
        if desc.materials.values().all(|m| m.model == ShadingModel::Unlit) {
            anyhow::ensure!(
                built.pipelines.len() == 1 && built.pipelines[0].starts_with("unlit"),
                "an unlit scene must build only the unlit pipeline"
            );
        }
    }
    Ok(())
}
