//! Shared by the integration tests: a validated context, and golden-image checks through
//! the library's own comparison code.
#![allow(dead_code)]

use std::path::PathBuf;
use std::sync::Arc;

use ashlar::gpu::DebugReport;
use ashlar::{Context, ContextOptions};
use ashlar_harness::golden::{self, Thresholds};
use image::RgbaImage;

/// A context with the validation layer on. No device is a failure, never a skip: CI must
/// really render.
pub fn context() -> Context {
    let _ = env_logger::builder().is_test(true).try_init();
    match Context::new(&ContextOptions::default().with_validation(true)) {
        Ok(ctx) => ctx,
        Err(e) => panic!("no Vulkan context for the tests: {e}"),
    }
}

/// Drops the context (and so, once every resource is gone, the device and instance) and
/// fails if the validation layer reported any error, leaks at destruction included.
pub fn finish(ctx: Context) {
    let report = ctx.report();
    drop(ctx);
    assert_no_validation_errors(&report);
}

/// No validation error and no warning (but those `gpu::debug::ALLOWED_WARNINGS` lists, each
/// with its reason).
pub fn assert_no_validation_errors(report: &Arc<DebugReport>) {
    assert_eq!(report.errors(), 0, "validation errors:\n{}", report.messages().join("\n"));
    assert_eq!(report.warnings(), 0, "validation warnings:\n{}", report.messages().join("\n"));
}

/// The repository's root: the library's folder, two above the program's (whose tests
/// share this file).
pub fn root() -> PathBuf {
    let manifest = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    if env!("CARGO_PKG_NAME") == "ashlar" {
        manifest
    } else {
        manifest.join("../..")
    }
}

/// A harness suite of four scenes, one a verdict each: a golden of another scene (fail), a
/// golden not there (fail; `new/visibility.png` relative to the suite), a scene file not
/// there (error), and a good one (pass).
pub fn four_verdicts_suite() -> String {
    let (s, g) = (root().join("scenes"), root().join("tests/golden/suite"));
    format!(
        "[[scenes]]\nname = \"wrong-golden\"\nscene = \"{s}/shadows.toml\"\ngolden = \"{g}/visibility.png\"\n\
         [[scenes]]\nname = \"missing-golden\"\nscene = \"{s}/visibility.json\"\ngolden = \"new/visibility.png\"\n\
         [[scenes]]\nname = \"broken-scene\"\nscene = \"nope.toml\"\ngolden = \"x.png\"\n\
         [[scenes]]\nname = \"good\"\nscene = \"{s}/visibility.json\"\ngolden = \"{g}/visibility.png\"\n",
        s = s.display(),
        g = g.display()
    )
}

pub fn out_dir() -> PathBuf {
    root().join("target/test-output")
}

/// Compares with `tests/golden/NAME.png` through the harness's own verdict, at the default
/// thresholds: at most 0.1% of pixels may differ by more than 2 levels in any channel
/// (llvmpipe's sRGB rounding differs by one bit between CPUs) and the mean FLIP error must
/// stay below 0.01. On failure `target/test-output/NAME-{actual,difference}.png` are
/// written (the difference is the FLIP heat map). A missing golden fails unless
/// ASHLAR_BLESS=1.
pub fn assert_golden(name: &str, actual: &RgbaImage) {
    let golden = root().join(format!("tests/golden/{name}.png"));
    let bless = std::env::var("ASHLAR_BLESS").is_ok_and(|v| v == "1");
    let verdict = golden::check(actual, &golden, &Thresholds::default(), bless).unwrap_or_else(|e| panic!("{name}: {e}"));
    println!("{name}: {verdict}");
    if !verdict.passed() {
        let files = golden::write_evidence(name, actual, &golden, &out_dir()).unwrap_or_default();
        panic!("{name}: {verdict}; see {files:?}");
    }
}

/// How many pixels have exactly this RGB colour.
pub fn count_color(img: &RgbaImage, rgb: [u8; 3]) -> usize {
    img.pixels().filter(|p| p.0[..3] == rgb).count()
}

use ashlar::output::Pixels;
use ashlar::render::{RenderOptions, RenderStats, SceneRenderer};
use ashlar::scene::{MaterialDesc, MeshDesc, ObjectDesc, Primitive, Scene, SceneDesc, ShadingModel, TransformDesc};

pub fn assets() -> PathBuf {
    root().join("assets")
}

/// A shipped scene file, `scenes/NAME`, resized for a test. Its paths are relative to
/// `scenes/`, which `render_desc`'s base (`assets/`) resolves alike (`../assets/...`).
pub fn scene_file(name: &str, width: u32, height: u32) -> SceneDesc {
    let path = root().join("scenes").join(name);
    let mut desc = ashlar::scene::load::read_scene_file(&path).unwrap_or_else(|e| panic!("{e}"));
    desc.output.width = width;
    desc.output.height = height;
    desc
}

/// Checks and renders a scene built in code, once, with validation on.
pub fn render_desc(desc: &SceneDesc) -> (Pixels, RenderStats) {
    render_desc_with(desc, &RenderOptions::default())
}

/// `render_desc` with the renderer's options (where displacement and patches run).
#[allow(dead_code)]
pub fn render_desc_with(desc: &SceneDesc, options: &RenderOptions) -> (Pixels, RenderStats) {
    let scene = Scene::from_desc(desc, &assets(), "test scene").unwrap_or_else(|e| panic!("{e}"));
    let ctx = context();
    let mut r = SceneRenderer::with_options(&ctx, &scene, options).unwrap_or_else(|e| panic!("{e}"));
    let px = r.render(&scene).unwrap_or_else(|e| panic!("{e}"));
    let stats = r.stats().clone();
    drop(r);
    finish(ctx);
    (px, stats)
}

pub fn material(model: ShadingModel, diffuse: [f32; 3]) -> MaterialDesc {
    MaterialDesc { model, diffuse, ..Default::default() }
}

pub fn primitive(p: Primitive, material: &str, transform: TransformDesc) -> ObjectDesc {
    ObjectDesc { mesh: MeshDesc { primitive: Some(p), ..Default::default() }, material: material.into(), transform, ..Default::default() }
}

pub fn obj(file: &str, material: &str, transform: TransformDesc) -> ObjectDesc {
    ObjectDesc {
        mesh: MeshDesc { obj: Some(file.into()), ..Default::default() },
        material: material.into(),
        transform,
        ..Default::default()
    }
}

pub fn at(translate: [f64; 3], scale: f64) -> TransformDesc {
    TransformDesc { translate, scale: ashlar::scene::ScaleDesc::Uniform(scale), ..Default::default() }
}

pub fn ldr(p: Pixels) -> RgbaImage {
    match p {
        Pixels::Ldr(i) => i,
        Pixels::Hdr(_) => panic!("expected 8-bit pixels"),
    }
}

pub fn hdr(p: Pixels) -> image::Rgba32FImage {
    match p {
        Pixels::Hdr(i) => i,
        Pixels::Ldr(_) => panic!("expected float pixels"),
    }
}

/// Six 4x4 faces of one colour (sRGB 8-bit), written for the test.
pub fn uniform_faces(name: &str, rgb: [u8; 3]) -> [std::path::PathBuf; 6] {
    let dir = out_dir().join(name);
    std::fs::create_dir_all(&dir).unwrap();
    ["px", "nx", "py", "ny", "pz", "nz"].map(|f| {
        let p = dir.join(format!("{f}.png"));
        image::RgbImage::from_pixel(4, 4, image::Rgb(rgb)).save(&p).unwrap();
        p
    })
}
