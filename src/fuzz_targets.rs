//! The entry points the fuzzers drive (`fuzz/`, cargo-fuzz and libFuzzer) and their
//! regression tests replay (`tests/fuzz.rs`, every corpus file and every crash kept): each
//! takes arbitrary bytes and must return, whatever they hold, without a panic, a hang or an
//! unbounded allocation. Errors are the expected answer to most inputs.

use std::path::Path;

use crate::scene::{load, obj, patches, texture, ColorSpace, Scene};

/// Scenes are checked against a folder that holds nothing, so that a relative file name
/// finds no file; absolute names are read through the same limits as any scene's.
const NO_FILES: &str = "/nonexistent/ashlar-fuzz";

fn check_scene(desc: &crate::scene::SceneDesc) {
    if let Ok(scene) = Scene::from_desc(desc, Path::new(NO_FILES), "fuzz") {
        // What a renderer derives on the CPU before any GPU work: the plan.
        let _ = crate::render::plan::FramePlan::new(&scene);
    }
}

/// A scene file in TOML, parsed and checked.
pub fn scene_toml(data: &[u8]) {
    if let Ok(d) = std::str::from_utf8(data).map_err(|_| ()).and_then(|t| load::parse_toml(t).map_err(|_| ())) {
        check_scene(&d);
    }
}

/// A scene file in JSON, parsed and checked.
pub fn scene_json(data: &[u8]) {
    if let Ok(d) = std::str::from_utf8(data).map_err(|_| ()).and_then(|t| load::parse_json(t).map_err(|_| ())) {
        check_scene(&d);
    }
}

/// A Wavefront OBJ.
pub fn obj(data: &[u8]) {
    if let Ok(mut m) = obj::parse(data, "fuzz.obj") {
        m.ensure_normals();
        let _ = m.bounds();
    }
}

/// Newell's bicubic patch format, tessellated at a small level.
pub fn patches(data: &[u8]) {
    if let Ok(p) = std::str::from_utf8(data).map_err(|_| ()).and_then(|t| patches::parse(t).map_err(|_| ())) {
        if p.len() <= 4096 {
            let _ = patches::tessellate(&p, 2);
        }
    }
}

/// An image file of any format the decoder knows, within its limits.
pub fn texture(data: &[u8]) {
    if let Ok(img) = texture::decode_image(data, "fuzz") {
        let _ = texture::from_image(img, "fuzz", ColorSpace::Srgb);
    }
}
