//! The shading models of chapters 5 and 6 side by side on the Stanford bunny, under the same
//! three lights: `cargo run --release --example shading_models` writes out/shading-models.png.

use ashlar::output::{tile, Pixels};
use ashlar::render::SceneRenderer;
use ashlar::scene::*;
use ashlar::{Context, ContextOptions};

fn main() -> anyhow::Result<()> {
    let ctx = Context::new(&ContextOptions::default())?;
    let mut tiles = Vec::new();
    for model in ShadingModel::ALL {
        let m = MaterialDesc {
            model,
            diffuse: [0.8, 0.5, 0.35],
            shininess: 40.0,
            roughness: Some(0.35),
            alpha_x: 0.08,
            alpha_y: 0.4,
            wrap: 0.6,
            ..Default::default()
        };
        let desc = SceneDesc {
            output: OutputDesc { width: 320, height: 240, msaa: 4, background: vec![0.02, 0.02, 0.03], ..Default::default() },
            camera: CameraDesc { eye: [0.0, 0.65, 1.75], target: [0.0, 0.33, 0.0], fov_y: 40.0, ..Default::default() },
            materials: [("m".to_string(), m)].into(),
            lights: vec![
                LightDesc { kind: LightKind::Ambient, color: [0.08, 0.08, 0.1], ..Default::default() },
                LightDesc { kind: LightKind::Directional, direction: [-0.4, -0.7, -0.6], ..Default::default() },
                LightDesc {
                    kind: LightKind::Point,
                    position: [1.5, 1.2, 1.5],
                    color: [0.4, 0.5, 0.9],
                    attenuation: [1.0, 0.0, 0.4],
                    ..Default::default()
                },
            ],
            objects: vec![ObjectDesc {
                mesh: MeshDesc { obj: Some("stanford-bunny.obj".into()), ..Default::default() },
                material: "m".into(),
                transform: TransformDesc { translate: [0.15, -0.33, 0.0], scale: ScaleDesc::Uniform(6.0), ..Default::default() },
                ..Default::default()
            }],
            ..Default::default()
        };
        let scene = Scene::from_desc(&desc, "assets".as_ref(), model.name())?;
        let mut r = SceneRenderer::new(&ctx, &scene)?;
        tiles.push(r.render(&scene)?.to_rgba8());
        println!("{:<12} {:.1} ms", model.name(), r.stats().render.as_secs_f64() * 1e3);
    }
    std::fs::create_dir_all("out")?;
    Pixels::Ldr(tile(&tiles, 3)).save("out/shading-models.png".as_ref())?;
    println!("wrote out/shading-models.png: {}", ShadingModel::ALL.map(|m| m.name()).join(", "));
    Ok(())
}
