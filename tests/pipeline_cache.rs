//! The pipeline cache: one per context, shared by its renderers, kept on disk when asked,
//! and never read from a file made for another device or driver.

mod common;

use std::path::{Path, PathBuf};

use ashlar::render::SceneRenderer;
use ashlar::scene::Scene;
use ashlar::{Context, ContextOptions};
use common::*;

fn context_in(dir: &Path) -> Context {
    Context::new(&ContextOptions::default().with_validation(true).with_pipeline_cache(dir)).unwrap_or_else(|e| panic!("{e}"))
}

fn fresh_dir(name: &str) -> PathBuf {
    let dir = out_dir().join("pipeline-cache").join(name);
    let _ = std::fs::remove_dir_all(&dir);
    dir
}

fn render_shadows(ctx: &Context) -> ashlar::output::Pixels {
    let desc = scene_file("shadows.toml", 64, 48);
    let scene = Scene::from_desc(&desc, &PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("scenes"), "shadows.toml").unwrap();
    let mut r = SceneRenderer::new(ctx, &scene).unwrap_or_else(|e| panic!("{e}"));
    r.render(&scene).unwrap_or_else(|e| panic!("{e}"))
}

#[test]
fn the_cache_is_saved_when_the_context_goes_and_loaded_by_the_next() {
    let dir = fresh_dir("roundtrip");
    let ctx = context_in(&dir);
    let status = ctx.pipeline_cache().unwrap();
    assert_eq!(status.loaded_bytes, 0, "nothing to load yet");
    let file = status.file.clone().expect("a persisted cache has a file");
    assert!(file.starts_with(&dir));
    let first = render_shadows(&ctx);
    finish(ctx);
    let saved = std::fs::read(&file).unwrap_or_else(|e| panic!("{}: {e}", file.display()));
    assert!(saved.len() >= 32, "at least the cache header: {} bytes", saved.len());

    let ctx = context_in(&dir);
    let status = ctx.pipeline_cache().unwrap();
    assert_eq!(status.loaded_bytes, saved.len(), "the next context starts from the saved cache");
    assert_eq!(render_shadows(&ctx), first, "the same pictures from a warm cache");
    finish(ctx);
}

#[test]
fn a_cache_file_from_elsewhere_is_ignored_and_replaced() {
    let dir = fresh_dir("foreign");
    let ctx = context_in(&dir);
    let file = ctx.pipeline_cache().unwrap().file.unwrap();
    finish(ctx);
    let good = std::fs::read(&file).unwrap();
    // Another vendor's header, then plain garbage: neither is handed to the driver.
    let mut foreign = good.clone();
    foreign[8] ^= 0xff;
    for bad in [foreign, b"not a pipeline cache".to_vec()] {
        std::fs::write(&file, &bad).unwrap();
        let ctx = context_in(&dir);
        assert_eq!(ctx.pipeline_cache().unwrap().loaded_bytes, 0, "a foreign or broken file is not loaded");
        render_shadows(&ctx);
        finish(ctx);
        assert_eq!(std::fs::read(&file).unwrap()[..32], good[..32], "replaced by this device's cache");
    }
}

#[test]
fn a_cache_that_cannot_be_written_is_an_error_that_names_the_file_and_loses_nothing() {
    let dir = fresh_dir("unwritable");
    std::fs::create_dir_all(dir.parent().unwrap()).unwrap();
    // A file where the folder should be: the cache cannot be saved there.
    std::fs::write(&dir, b"in the way").unwrap();
    let ctx = context_in(&dir);
    let px = render_shadows(&ctx);
    let err = ctx.save_pipeline_cache().expect_err("saving into a file path fails").to_string();
    assert!(err.contains("unwritable"), "the error names the path: {err}");
    assert_eq!(px.dimensions(), (64, 48), "what was rendered is kept");
    finish(ctx);
    assert_eq!(std::fs::read(&dir).unwrap(), b"in the way", "nothing is clobbered");
    std::fs::remove_file(&dir).unwrap();
}

#[test]
fn without_a_folder_the_cache_stays_in_memory() {
    let ctx = Context::new(&ContextOptions { pipeline_cache: None, ..ContextOptions::default().with_validation(true) }).unwrap();
    let status = ctx.pipeline_cache().unwrap();
    assert_eq!((status.file, status.loaded_bytes), (None, 0));
    assert_eq!(ctx.save_pipeline_cache().unwrap(), None);
    finish(ctx);
}
