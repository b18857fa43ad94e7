//! Procedural textures: the GPU's patterns agree with the CPU's at sample points.

mod common;

use ashlar::scene::procedural::{procedural_mix, ProceduralKind};
use ashlar::scene::*;
use common::*;
use glam::Vec3;

const N: u32 = 96;

/// An unlit plane seen from straight above, orthographically, 2 units across: pixel (x, y)
/// sees object-space point (-1 + (x + 0.5) * 2/N, 0, -1 + (y + 0.5) * 2/N).
fn render(kind: ProceduralKind, scale: f32) -> image::Rgba32FImage {
    let p = ProceduralDesc { kind, scale, octaves: 5, turbulence: 1.0, colors: [[0.0; 3], [1.0; 3]] };
    let m = MaterialDesc { model: ShadingModel::Unlit, diffuse: [1.0; 3], procedural: Some(p), ..Default::default() };
    let desc = SceneDesc {
        output: OutputDesc { width: N, height: N, format: OutputFormat::Hdr, ..Default::default() },
        camera: CameraDesc {
            projection: Projection::Orthographic,
            eye: [0.0, 5.0, 0.0],
            target: [0.0; 3],
            up: [0.0, 0.0, -1.0],
            height: Some(2.0),
            far: Some(10.0),
            ..Default::default()
        },
        materials: [("m".to_string(), m)].into(),
        lights: vec![],
        objects: vec![primitive(Primitive::Plane, "m", at([0.0; 3], 1.0))],
        ..Default::default()
    };
    hdr(render_desc(&desc).0)
}

#[test]
fn gpu_and_cpu_procedurals_agree_at_every_pixel() {
    for (kind, scale) in
        [(ProceduralKind::Noise, 4.0), (ProceduralKind::Marble, 2.0), (ProceduralKind::Wood, 1.5), (ProceduralKind::Checker, 3.0)]
    {
        let img = render(kind, scale);
        let texel = 2.0 / N as f32;
        let (mut max, mut off) = (0f32, 0usize);
        for (x, y, px) in img.enumerate_pixels() {
            let p = Vec3::new(-1.0 + (x as f32 + 0.5) * texel, 0.0, -1.0 + (y as f32 + 0.5) * texel);
            let w = Vec3::new(texel, 0.0, texel) * scale;
            let expected = procedural_mix(kind, p * scale, w, 5, 1.0);
            let d = (px.0[0] - expected).abs();
            max = max.max(d);
            // Wood's rings are a sawtooth: a pixel on a ring edge may land either side.
            if d > 1e-4 {
                off += 1;
            }
        }
        let fraction = off as f64 / (N * N) as f64;
        println!("{kind:?}: max |GPU - CPU| {max:.2e}, {off} of {} pixels differ by more than 1e-4", N * N);
        // Measured: at most 5.5e-6 for every pattern.
        let allowed = if kind == ProceduralKind::Wood { 0.005 } else { 0.0 };
        assert!(fraction <= allowed, "{kind:?}: {off} pixels differ (max {max})");
        let mean: f32 = img.pixels().map(|p| p.0[0]).sum::<f32>() / (N * N) as f32;
        assert!(mean > 0.05 && mean < 0.95, "{kind:?} must not be flat: mean {mean}");
    }
}

#[test]
fn the_procedural_scene_matches_its_golden() {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/procedural.toml");
    let mut desc = load::read_scene_file(&path).unwrap();
    desc.output.width = 400;
    desc.output.height = 150;
    let (px, stats) = render_desc(&desc);
    assert!(stats.pipelines.iter().all(|p| p.contains("+procedural")), "{:?}", stats.pipelines);
    assert_golden("procedural", &ldr(px));
}
