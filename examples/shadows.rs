//! Shadow mapping (scenes/shadows.toml): the scene with its two shadow maps, beside the same
//! scene with shadows turned off. `cargo run --release --example shadows` writes
//! out/shadows.png.

use ashlar::output::{tile, Pixels};
use ashlar::render::SceneRenderer;
use ashlar::scene::{load, Scene};
use ashlar::{Context, ContextOptions};

fn main() -> anyhow::Result<()> {
    let ctx = Context::new(&ContextOptions::default())?;
    let path = std::path::Path::new("scenes/shadows.toml");
    let mut desc = load::read_scene_file(path)?;
    let mut tiles = Vec::new();
    for shadows in [true, false] {
        desc.lights.iter_mut().for_each(|l| l.shadow &= shadows);
        let scene = Scene::from_desc(&desc, "scenes".as_ref(), "shadows.toml")?;
        let mut r = SceneRenderer::new(&ctx, &scene)?;
        tiles.push(r.render(&scene)?.to_rgba8());
        println!("shadows {}: {}", if shadows { "on" } else { "off" }, r.stats().passes.join(" -> "));
    }
    std::fs::create_dir_all("out")?;
    Pixels::Ldr(tile(&tiles, 2)).save("out/shadows.png".as_ref())?;
    println!("wrote out/shadows.png");
    Ok(())
}
