//! The stiff and extreme cases (tests/stiff/): every HDR output is checked for NaN and
//! infinity, compared with its golden and with what the case must show.

mod common;

use std::path::PathBuf;

use ashlar::render::SceneRenderer;
use ashlar::scene::*;
use ashlar_harness::golden::{self, Thresholds};
use common::*;
use image::Rgba32FImage;

fn stiff_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/stiff")
}

fn non_finite(img: &Rgba32FImage) -> usize {
    img.pixels().flat_map(|p| p.0).filter(|v| !v.is_finite()).count()
}

fn max_value(img: &Rgba32FImage) -> f32 {
    img.pixels().flat_map(|p| p.0[..3].to_vec()).fold(0.0, f32::max)
}

fn centre(img: &Rgba32FImage) -> [f32; 4] {
    img.get_pixel(img.width() / 2, img.height() / 2).0
}

#[test]
fn every_stiff_scene_is_finite_matches_its_golden_and_shows_what_it_must() {
    let ctx = context();
    let mut names: Vec<String> = std::fs::read_dir(stiff_dir())
        .unwrap()
        .filter_map(|e| e.ok()?.file_name().into_string().ok())
        .filter(|n| n.ends_with(".toml") && n != "suite.toml")
        .collect();
    names.sort();
    assert!(names.len() >= 12, "{names:?}");
    let mut images = std::collections::HashMap::new();
    let bless = std::env::var("ASHLAR_BLESS").is_ok_and(|v| v == "1");
    for name in &names {
        let scene = Scene::load(&stiff_dir().join(name)).unwrap_or_else(|e| panic!("{e}"));
        let mut r = SceneRenderer::new(&ctx, &scene).unwrap_or_else(|e| panic!("{name}: {e}"));
        let img = hdr(r.render(&scene).unwrap());
        assert_eq!(non_finite(&img), 0, "{name}: NaN or infinite pixels");
        let stem = name.trim_end_matches(".toml");
        let golden_path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join(format!("tests/golden/stiff/{stem}.png"));
        let ldr = ashlar::output::Pixels::Hdr(img.clone()).to_rgba8();
        let v = golden::check(&ldr, &golden_path, &Thresholds::default(), bless).unwrap();
        println!("{stem}: max {:.3e}, centre {:?}; {v}", max_value(&img), centre(&img));
        assert!(v.passed(), "{stem}: {v}");
        images.insert(stem.to_string(), img);
    }

    let img = |n: &str| &images[n];
    assert_eq!(max_value(img("intensity-zero")), 0.0, "zero intensity is black");
    let huge = max_value(img("intensity-huge"));
    assert!(huge > 1e29 && huge.is_finite(), "1e30 light: {huge}");
    // Inside a closed sphere a light reaches none of the outside: ambient only, 0.1 * kd 0.7.
    assert!((centre(img("light-inside"))[0] - 0.07).abs() < 1e-4, "{:?}", centre(img("light-inside")));
    // N.L = 0 exactly gives nothing; 1e-7 below the plane gives almost nothing.
    assert!(max_value(img("grazing")) < 1e-5, "{}", max_value(img("grazing")));
    // A light on the surface: no pixel centre lands exactly on it, but the spot it touches is
    // a finite peak far above the rest of the sphere (1/d^2 falloff).
    let touch = img("light-at-surface");
    let peak = (30..34).flat_map(|y| (30..34).map(move |x| (x, y))).map(|(x, y)| touch.get_pixel(x, y).0[0]).fold(0.0, f32::max);
    let rim = touch.get_pixel(32, 6).0[0];
    assert!(peak == max_value(touch) && peak > 10.0 && rim < 0.5, "peak {peak} (max {}), rim {rim}", max_value(touch));
    assert_eq!(img("output-1x1").dimensions(), (1, 1));
    assert!(centre(img("output-1x1"))[0] > 0.5, "the 1x1 output sees the lit sphere centre");
    assert_eq!(img("output-16384-wide").dimensions(), (16384, 4));
    // Scaling object, camera and light by 1e-6 or 1e6 changes nothing visible.
    for s in ["scale-1e-6", "scale-1e6"] {
        let (a, b) = (img(s), img("scale-1"));
        let max = a.pixels().zip(b.pixels()).flat_map(|(p, q)| (0..4).map(move |c| (p.0[c] - q.0[c]).abs())).fold(0.0, f32::max);
        println!("{s} vs scale 1: max abs difference {max:.2e}");
        // Measured: 1.9e-6 (1e-6) and 3.3e-6 (1e6).
        assert!(max < 1e-4, "{s}: max abs difference {max}");
    }
    finish(ctx);
}

#[test]
fn the_stiff_suite_runs_through_the_harness() {
    let ctx = context();
    let suite = ashlar_harness::suite::Suite::load(&stiff_dir().join("suite.toml")).unwrap();
    let report =
        ashlar_harness::run::run_suite(&ctx, &suite, &out_dir().join("stiff-harness"), ashlar_harness::run::RunOptions::default()).unwrap();
    assert!(report.success(), "{:?}", report.results.iter().map(|r| format!("{}: {}", r.name, r.message)).collect::<Vec<_>>());
    finish(ctx);
}

/// Two parallel quads `rel` of their distance `d` apart; the nearer (red) drawn second.
/// Returns whether it covers the whole view.
fn resolves(r: &mut SceneRenderer, scene: &mut Scene, d: f64, rel: f64) -> bool {
    let quad = |z: f64| {
        let t = TransformDesc {
            translate: [0.0, 0.0, -z],
            rotate: Some(RotationDesc { euler: Some([90.0, 0.0, 0.0]), ..Default::default() }),
            scale: ScaleDesc::Uniform(d),
            ..Default::default()
        };
        ashlar::scene::transform::matrix(&t).unwrap()
    };
    scene.objects[0].transforms = vec![quad(d * (1.0 + rel))];
    scene.objects[1].transforms = vec![quad(d)];
    let img = ldr(r.render(scene).unwrap());
    count_color(&img, [255, 0, 0]) == (img.width() * img.height()) as usize
}

#[test]
fn parallel_surfaces_1e_5_apart_resolve_at_every_decade_from_1e_3_to_1e7() {
    // near = 1e-4, geometry from 1e-3 out to 1e7, reverse-Z into D32_SFLOAT. float32 depth
    // gives ~1.2e-7 relative resolution, so 1e-5 should hold with a margin near 100x.
    let unlit = |c: [f32; 3]| MaterialDesc { model: ShadingModel::Unlit, diffuse: c, ..Default::default() };
    let desc = SceneDesc {
        output: OutputDesc { width: 16, height: 16, ..Default::default() },
        camera: CameraDesc { eye: [0.0; 3], target: [0.0, 0.0, -1.0], near: 1e-4, ..Default::default() },
        materials: [("blue".to_string(), unlit([0.0, 0.0, 1.0])), ("red".to_string(), unlit([1.0, 0.0, 0.0]))].into(),
        lights: vec![],
        objects: vec![primitive(Primitive::Plane, "blue", at([0.0; 3], 1.0)), primitive(Primitive::Plane, "red", at([0.0; 3], 1.0))],
        ..Default::default()
    };
    let mut scene = Scene::from_desc(&desc, &assets(), "depth decades").unwrap();
    let ctx = context();
    let mut r = SceneRenderer::new(&ctx, &scene).unwrap();
    let mut worst_margin = f64::INFINITY;
    for e in -3..=7 {
        let d = 10f64.powi(e);
        assert!(resolves(&mut r, &mut scene, d, 1e-5), "separation 1e-5 fails at distance {d:e}");
        // Halve the separation until the pair fights: the smallest that resolved sets the margin.
        let mut rel = 1e-5;
        while rel > 1e-9 && resolves(&mut r, &mut scene, d, rel / 2.0) {
            rel /= 2.0;
        }
        let margin = 1e-5 / rel;
        worst_margin = worst_margin.min(margin);
        println!("distance {d:>7.0e}: smallest resolved relative separation {rel:.2e}, margin {margin:.0}x");
    }
    println!("worst margin over the decades: {worst_margin:.0}x");
    assert!(worst_margin >= 32.0, "margin {worst_margin}");
    drop(r);
    finish(ctx);
}
