//! `cargo bench --bench patches`: Newell's teapot from its 32 Bezier patches, tessellated on
//! the CPU at levels 1..64: the largest deviation from the exact surface (object units, and
//! pixels in a 512-pixel-high view of the whole teapot), the largest normal angle, the
//! triangles, the tessellation time and the median raster frame time (of 5) with the CPU's
//! mesh and with the GPU's tessellation shaders; then adaptive levels (`target_px`) against
//! uniform ones at the same error; then curves: tolerance against segments and frame time.

use std::time::Instant;

use ashlar::render::patch_levels::{self, LevelRule};
use ashlar::render::{DisplacementPath, RenderOptions, SceneRenderer};
use ashlar::scene::patches::{parse, tessellate, tessellation_error, BezierPatch};
use ashlar::scene::*;
use ashlar::{Context, ContextOptions};

fn main() -> anyhow::Result<()> {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    let patches = parse(&std::fs::read_to_string(root.join("assets/teapot.bpt"))?).map_err(anyhow::Error::msg)?;
    let ctx = Context::new(&ContextOptions::default())?;
    // The view: 512 pixels high over a field of 40 degrees at distance 8 (the teapot is
    // about 6.4 wide, 3.2 high): one object unit is 512 / (2 * 8 * tan 20) pixels.
    let px_per_unit = 512.0 / (2.0 * 8.0 * 20f64.to_radians().tan());
    println!("device: {}; 1 object unit = {px_per_unit:.1} px", ctx.info().name);
    println!("| level | triangles | max deviation | in px | max normal angle (deg) | tessellate ms | frame ms, CPU mesh | frame ms, GPU tessellation |");
    println!("|---|---|---|---|---|---|---|---|");
    let mut uniform = Vec::new();
    for level in [1, 2, 4, 8, 16, 32, 64] {
        let t = Instant::now();
        let mesh = tessellate(&patches, level);
        let tess_ms = t.elapsed().as_secs_f64() * 1e3;
        let (dev, angle) = tessellation_error(&patches, level);
        let desc = teapot(level, None);
        let cpu = frame_ms(&ctx, &desc, root, DisplacementPath::Cpu)?.0;
        let gpu = frame_ms(&ctx, &desc, root, DisplacementPath::Auto)?.0;
        uniform.push((level, dev * px_per_unit, 2 * 32 * level * level));
        println!(
            "| {level} | {} | {dev:.2e} | {:.3} | {angle:.3} | {tess_ms:.2} | {cpu:.2} | {gpu:.2} |",
            mesh.indices.len() / 3,
            dev * px_per_unit,
        );
    }
    // Adaptive: each patch's error at the coarser of its inner levels (its outer levels are
    // no coarser for edges of any length on screen; a collapsed edge gets level 1 and has no
    // length), in pixels.
    let scene = Scene::from_desc(&teapot(8, None), &root.join("assets"), "bench")?;
    let cam = &scene.camera;
    let view_proj = cam.projection_matrix(1.0).as_dmat4() * cam.view_relative() * glam::DMat4::from_translation(-cam.eye);
    println!();
    println!(
        "| target_px | triangles | max deviation px | frame ms | uniform level at least as good | its triangles | adaptive / uniform |"
    );
    println!("|---|---|---|---|---|---|---|");
    for target in [8.0, 4.0, 2.0, 1.0, 0.5] {
        let rule = LevelRule { target_px: Some(target as f32), max_level: 64.0, viewport: glam::Vec2::splat(512.0), cull: true };
        let (mut tris, mut worst) = (0u64, 0.0f64);
        for p in &patches {
            let clip: [glam::Vec4; 16] = std::array::from_fn(|i| (view_proj * p.0[i].extend(1.0)).as_vec4());
            let Some(l) = patch_levels::levels(&clip, 8.0, &rule) else { continue };
            tris += patch_levels::triangles(&l);
            let coarsest = l.inner[0].min(l.inner[1]) as u32;
            worst = worst.max(tessellation_error(std::slice::from_ref::<BezierPatch>(p), coarsest).0 * px_per_unit);
        }
        let (ms, stats_tris) = frame_ms(&ctx, &teapot(8, Some(target)), root, DisplacementPath::Auto)?;
        assert_eq!(stats_tris, tris, "the renderer's count and this one's");
        let better = uniform.iter().find(|(_, e, _)| *e <= worst);
        let (l, t) = better.map_or(("none up to 64".to_string(), 0), |(l, _, t)| (l.to_string(), *t));
        let ratio = if t > 0 { format!("{:.2}", tris as f64 / t as f64) } else { "-".into() };
        println!("| {target} | {tris} | {worst:.3} | {ms:.2} | {l} | {t} | {ratio} |");
    }
    curves(&ctx, root)?;
    Ok(())
}

fn teapot(level: u32, target_px: Option<f64>) -> SceneDesc {
    SceneDesc {
        output: OutputDesc { width: 512, height: 512, ..Default::default() },
        camera: CameraDesc { eye: [0.0, -8.0, 1.6], target: [0.0, 0.0, 1.6], up: [0.0, 0.0, 1.0], fov_y: 40.0, ..Default::default() },
        materials: [("m".to_string(), MaterialDesc::default())].into(),
        lights: vec![LightDesc { kind: LightKind::Directional, direction: [-0.3, 0.8, -0.6], ..Default::default() }],
        objects: vec![ObjectDesc {
            mesh: MeshDesc { patches: Some("teapot.bpt".into()), patch_level: level, ..Default::default() },
            material: "m".into(),
            ..Default::default()
        }],
        tessellation: TessellationDesc { target_px, ..Default::default() },
        ..Default::default()
    }
}

/// The median of 5 frames (after one to warm up), and the GPU patches' triangles.
fn frame_ms(ctx: &Context, desc: &SceneDesc, root: &std::path::Path, path: DisplacementPath) -> anyhow::Result<(f64, u64)> {
    let scene = Scene::from_desc(desc, &root.join("assets"), "bench")?;
    let mut r = SceneRenderer::with_options(ctx, &scene, &RenderOptions { displacement: path, ..Default::default() })?;
    Ok((median_ms(&mut r, &scene)?, r.stats().bezier_patches[2]))
}

/// The median of 5 frames, after one to warm up.
fn median_ms(r: &mut SceneRenderer, scene: &Scene) -> anyhow::Result<f64> {
    r.render(scene)?;
    let mut times: Vec<f64> = (0..5)
        .map(|_| {
            let t = Instant::now();
            r.render(scene).map(|_| t.elapsed().as_secs_f64() * 1e3)
        })
        .collect::<ashlar::Result<_>>()?;
    times.sort_by(f64::total_cmp);
    Ok(times[2])
}

/// The six curve forms of examples/curves_and_surfaces.rs as lines at 512 x 512, each
/// tolerance: segments a frame and the median frame time.
fn curves(ctx: &Context, root: &std::path::Path) -> anyhow::Result<()> {
    use ashlar::curves::{CurveBasis, CurveDesc};
    let pts = [[-1.5, -0.5, 0.0], [-1.0, 0.6, 0.0], [-0.4, -0.6, 0.0], [0.0, 0.2, 0.0], [0.5, 0.7, 0.0], [1.0, -0.4, 0.0], [1.5, 0.4, 0.0]];
    println!();
    println!("| tolerance px | segments (6 curves) | frame ms |");
    println!("|---|---|---|");
    for tol in [4.0, 1.0, 0.25, 0.0625, 0.015625] {
        let curves = [
            CurveBasis::Interpolating,
            CurveBasis::Bezier,
            CurveBasis::Bspline,
            CurveBasis::CatmullRom,
            CurveBasis::Nurbs,
            CurveBasis::Hermite,
        ]
        .into_iter()
        .enumerate()
        .map(|(i, basis)| {
            let mut points: Vec<[f64; 3]> = pts.iter().map(|p| [p[0], p[1] + i as f64 * 0.5 - 1.25, p[2]]).collect();
            if basis == CurveBasis::Hermite {
                points.pop();
            }
            CurveDesc { basis, points, tolerance_px: tol, ..Default::default() }
        })
        .collect();
        let desc = SceneDesc {
            output: OutputDesc { width: 512, height: 512, ..Default::default() },
            camera: CameraDesc { eye: [0.0, 0.0, 5.0], target: [0.0, 0.0, 0.0], fov_y: 40.0, ..Default::default() },
            curves,
            ..Default::default()
        };
        let scene = Scene::from_desc(&desc, &root.join("assets"), "bench")?;
        let mut r = SceneRenderer::new(ctx, &scene)?;
        let ms = median_ms(&mut r, &scene)?;
        println!("| {tol} | {} | {ms:.2} |", r.stats().line_segments);
    }
    Ok(())
}
