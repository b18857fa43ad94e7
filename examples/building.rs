//! Chapter 7: portal culling in a generated building of 120 rooms and several thousand
//! objects (`demo::building`). `cargo run --release --example building`
//! writes the scene as out/building/building.toml (load it with `ashlar render`), renders
//! the corridor camera and a camera in a doorway to out/building/*.png, and prints what
//! portal culling left out.

use std::path::Path;

use ashlar::demo::building::{self, BuildingOptions};
use ashlar::render::SceneRenderer;
use ashlar::scene::Scene;
use ashlar::{Context, ContextOptions};

fn main() -> anyhow::Result<()> {
    let o = BuildingOptions::default();
    let desc = building::building(&o);
    let dir = Path::new("out/building");
    std::fs::create_dir_all(dir)?;
    std::fs::write(dir.join("building.toml"), toml::to_string(&desc)?)?;
    let mut scene = Scene::from_desc(&desc, dir, "building")?;
    let ctx = Context::new(&ContextOptions::default())?;
    let mut r = SceneRenderer::new(&ctx, &scene)?;
    let cameras = building::cameras(&o, &desc, 1, 3);
    for (name, cam) in [("corridor", &cameras[0]), ("room", &cameras[1]), ("doorway", &cameras[4])] {
        scene.set_camera(cam)?;
        let path = dir.join(format!("{name}.png"));
        r.render(&scene)?.save(&path)?;
        println!("wrote {}\n{}\n", path.display(), r.stats().portals.as_ref().map_or(String::new(), |p| p.to_string()));
    }
    println!("wrote {}", dir.join("building.toml").display());
    Ok(())
}
