//! Chapter 7: the z-buffer, frustum culling and transparency sorted back to front
//! (scenes/visibility.json). `cargo run --release --example visibility` writes
//! out/visibility.png and prints what was drawn and culled.

use ashlar::render::SceneRenderer;
use ashlar::scene::Scene;
use ashlar::{Context, ContextOptions};

fn main() -> anyhow::Result<()> {
    let ctx = Context::new(&ContextOptions::default())?;
    let scene = Scene::load("scenes/visibility.json".as_ref())?;
    let mut r = SceneRenderer::new(&ctx, &scene)?;
    let pixels = r.render(&scene)?;
    std::fs::create_dir_all("out")?;
    pixels.save("out/visibility.png".as_ref())?;
    println!("wrote out/visibility.png\n{}", r.stats());
    Ok(())
}
