//! One context, several threads: each thread makes its own renderer for its own scene and
//! renders it; the pictures are bit for bit those one thread makes, under the validation
//! layer with synchronization validation on (the queue and the allocator are shared behind
//! locks; each renderer's command pool is its own).

mod common;

use ashlar::render::SceneRenderer;
use ashlar::scene::Scene;
use ashlar::Context;
use common::*;

fn _send_and_sync() {
    fn both<T: Send + Sync>() {}
    fn send<T: Send>() {}
    both::<Context>();
    send::<SceneRenderer>();
    send::<Scene>();
}

fn scenes() -> Vec<Scene> {
    let base = std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("scenes");
    ["shadows.toml", "visibility.json", "curves.toml", "teaset.toml", "showcase.toml", "billboards.toml"]
        .iter()
        .map(|f| Scene::from_desc(&scene_file(f, 96, 72), &base, f).unwrap_or_else(|e| panic!("{e}")))
        .collect()
}

fn render(ctx: &Context, scene: &Scene, frames: usize) -> Vec<image::RgbaImage> {
    let mut r = SceneRenderer::new(ctx, scene).unwrap();
    (0..frames).map(|_| ldr(r.render(scene).unwrap())).collect()
}

#[test]
fn threads_sharing_a_context_make_the_pictures_one_thread_makes() {
    let ctx = context();
    let scenes = scenes();
    let alone: Vec<Vec<image::RgbaImage>> = scenes.iter().map(|s| render(&ctx, s, 3)).collect();
    for round in 0..2 {
        let together: Vec<Vec<image::RgbaImage>> = std::thread::scope(|t| {
            let handles: Vec<_> = scenes.iter().map(|s| t.spawn(|| render(&ctx, s, 3))).collect();
            handles.into_iter().map(|h| h.join().expect("a rendering thread panicked")).collect()
        });
        for (i, (a, b)) in alone.iter().zip(&together).enumerate() {
            assert!(a == b, "round {round}: scene {i} differs when rendered beside the others");
        }
    }
    // A renderer moves to another thread and goes on there.
    let mut r = SceneRenderer::new(&ctx, &scenes[0]).unwrap();
    let first = ldr(r.render(&scenes[0]).unwrap());
    let moved = std::thread::scope(|t| t.spawn(move || ldr(r.render(&scenes[0]).unwrap())).join().unwrap());
    assert_eq!(first, moved);
    finish(ctx);
}
