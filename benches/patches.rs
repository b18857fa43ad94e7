//! `cargo bench --bench patches`: Newell's teapot from its 32 Bezier patches, tessellated on
//! the CPU at levels 1..64: the largest deviation from the exact surface (object units, and
//! pixels in a 512-pixel-high view of the whole teapot), the largest normal angle, the
//! triangles, the tessellation time and the median raster frame time (of 5).

use std::time::Instant;

use ashlar::render::SceneRenderer;
use ashlar::scene::patches::{parse, tessellate, tessellation_error};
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
    println!("| level | triangles | max deviation | in px | max normal angle (deg) | tessellate ms | frame ms |");
    println!("|---|---|---|---|---|---|---|");
    for level in [1, 2, 4, 8, 16, 32, 64] {
        let t = Instant::now();
        let mesh = tessellate(&patches, level);
        let tess_ms = t.elapsed().as_secs_f64() * 1e3;
        let (dev, angle) = tessellation_error(&patches, level);
        let desc = SceneDesc {
            output: OutputDesc { width: 512, height: 512, ..Default::default() },
            camera: CameraDesc { eye: [0.0, -8.0, 1.6], target: [0.0, 0.0, 1.6], up: [0.0, 0.0, 1.0], fov_y: 40.0, ..Default::default() },
            materials: [("m".to_string(), MaterialDesc::default())].into(),
            lights: vec![LightDesc { kind: LightKind::Directional, direction: [-0.3, 0.8, -0.6], ..Default::default() }],
            objects: vec![ObjectDesc {
                mesh: MeshDesc { patches: Some("teapot.bpt".into()), patch_level: level, ..Default::default() },
                material: "m".into(),
                ..Default::default()
            }],
            ..Default::default()
        };
        let scene = Scene::from_desc(&desc, &root.join("assets"), "bench")?;
        let mut r = SceneRenderer::new(&ctx, &scene)?;
        r.render(&scene)?;
        let mut times: Vec<f64> = (0..5)
            .map(|_| {
                let t = Instant::now();
                r.render(&scene).map(|_| t.elapsed().as_secs_f64() * 1e3)
            })
            .collect::<ashlar::Result<_>>()?;
        times.sort_by(f64::total_cmp);
        println!(
            "| {level} | {} | {dev:.2e} | {:.3} | {angle:.3} | {tess_ms:.2} | {:.2} |",
            mesh.indices.len() / 3,
            dev * px_per_unit,
            times[2]
        );
    }
    Ok(())
}
