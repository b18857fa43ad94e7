//! Texture mapping, the chapter on one sheet: Spot with its texture, procedural textures,
//! environment mapping and a skybox, a mipmapped checkerboard to the horizon, billboards,
//! bump against displacement mapping, and the particle scene at three moments of one
//! simulation. `cargo run --release --example texture_mapping` writes out/texture_mapping.png.

use ashlar::output::{tile, Pixels};
use ashlar::render::SceneRenderer;
use ashlar::scene::{load, Scene};
use ashlar::{Context, ContextOptions};

const SIZE: (u32, u32) = (400, 225);

fn scene(name: &str) -> anyhow::Result<Scene> {
    let path = std::path::Path::new("scenes").join(name);
    let mut desc = load::read_scene_file(&path)?;
    (desc.output.width, desc.output.height) = SIZE;
    Ok(Scene::from_desc(&desc, "scenes".as_ref(), name)?)
}

fn main() -> anyhow::Result<()> {
    let ctx = Context::new(&ContextOptions::default())?;
    let mut tiles = Vec::new();
    for name in ["spot.toml", "procedural.toml", "environment.toml", "horizon.toml", "billboards.toml", "displacement.toml"] {
        let s = scene(name)?;
        let mut r = SceneRenderer::new(&ctx, &s)?;
        tiles.push(r.render(&s)?.to_rgba8());
        println!("{name}: {}", r.stats().pipelines.join(", "));
    }
    // One renderer, the simulation moved on between pictures: 0.5 s, 1.5 s, 2.5 s.
    let mut desc = load::read_scene_file("scenes/particles.toml".as_ref())?;
    (desc.output.width, desc.output.height) = SIZE;
    desc.simulation.frames = 30;
    let s = Scene::from_desc(&desc, "scenes".as_ref(), "particles.toml")?;
    let mut r = SceneRenderer::new(&ctx, &s)?;
    for _ in 0..3 {
        tiles.push(r.render(&s)?.to_rgba8());
        println!("particles.toml at step {}: {}", r.frame_number(), r.stats().passes.join(" -> "));
        r.advance(60);
    }
    std::fs::create_dir_all("out")?;
    Pixels::Ldr(tile(&tiles, 3)).save("out/texture_mapping.png".as_ref())?;
    println!("wrote out/texture_mapping.png");
    Ok(())
}
