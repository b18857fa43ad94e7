//! Each kind of light alone on Spot the cow: ambient, directional, point with 1/(a+bd+cd^2)
//! attenuation, spot with its max(-R.L, 0)^P falloff and cone.
//! `cargo run --release --example lights` writes out/lights.png.

use ashlar::output::{tile, Pixels};
use ashlar::render::SceneRenderer;
use ashlar::scene::*;
use ashlar::{Context, ContextOptions};

fn main() -> anyhow::Result<()> {
    let ctx = Context::new(&ContextOptions::default())?;
    let lights = [
        LightDesc { kind: LightKind::Ambient, color: [0.5, 0.5, 0.5], ..Default::default() },
        LightDesc { kind: LightKind::Directional, direction: [-0.6, -0.5, 0.6], ..Default::default() },
        LightDesc { kind: LightKind::Point, position: [0.9, 0.9, -1.0], attenuation: [0.3, 0.0, 1.0], ..Default::default() },
        LightDesc {
            kind: LightKind::Spot,
            position: [0.6, 2.0, -1.2],
            direction: [-0.3, -1.0, 0.6],
            inner_angle: 10.0,
            outer_angle: 18.0,
            exponent: 2.0,
            ..Default::default()
        },
    ];
    let mut tiles = Vec::new();
    for light in lights {
        let desc = SceneDesc {
            output: OutputDesc { width: 320, height: 240, msaa: 4, background: vec![0.03, 0.03, 0.04], ..Default::default() },
            camera: CameraDesc { eye: [2.4, 0.8, -2.4], target: [0.0, 0.1, 0.2], fov_y: 38.0, ..Default::default() },
            materials: [("cow".to_string(), MaterialDesc { diffuse: [0.85, 0.85, 0.8], shininess: 30.0, ..Default::default() })].into(),
            lights: vec![light.clone()],
            objects: vec![ObjectDesc {
                mesh: MeshDesc { obj: Some("spot/spot_triangulated.obj".into()), ..Default::default() },
                material: "cow".into(),
                ..Default::default()
            }],
            ..Default::default()
        };
        let scene = Scene::from_desc(&desc, "assets".as_ref(), "lights")?;
        tiles.push(SceneRenderer::new(&ctx, &scene)?.render(&scene)?.to_rgba8());
    }
    std::fs::create_dir_all("out")?;
    Pixels::Ldr(tile(&tiles, 4)).save("out/lights.png".as_ref())?;
    println!("wrote out/lights.png: ambient, directional, point, spot");
    Ok(())
}
