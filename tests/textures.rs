//! Texture mapping: mip chains, filtering against a supersampled reference, maps, errors.

mod common;

use std::path::PathBuf;

use ashlar::gpu::mipmaps;
use ashlar::gpu::upload::{self, MipPath};
use ashlar::gpu::{ColorFormat, Commands};
use ashlar::scene::*;
use ashlar_harness::sweep::{self, Reference};
use common::*;

fn data(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/data").join(name)
}

fn tex(file: PathBuf) -> TextureDesc {
    TextureDesc { file, ..Default::default() }
}

/// Mean of each channel in linear light.
fn mean(pixels: &[u8], format: ColorFormat) -> [f64; 4] {
    let mut sum = [0f64; 4];
    for p in pixels.chunks(4) {
        for c in 0..4 {
            let v = p[c] as f32 / 255.0;
            let lin = if format == ColorFormat::Rgba8Srgb && c < 3 { ashlar::output::srgb_to_linear(v) } else { v };
            sum[c] += lin as f64;
        }
    }
    sum.map(|s| s / (pixels.len() / 4) as f64)
}

#[test]
fn every_mip_level_keeps_the_base_mean_on_both_paths() {
    let ctx = context();
    let dev = ctx.device();
    let mut cmds = Commands::new(dev, "mip test").unwrap();
    let spot = image::open(assets().join("spot/spot_texture.png")).unwrap().to_rgba8();
    let odd = image::RgbaImage::from_fn(300, 7, |x, y| image::Rgba([(x * 7 % 256) as u8, (y * 40) as u8, ((x ^ y) % 256) as u8, 255]));
    let checker = image::open(assets().join("checker.png")).unwrap().to_rgba8();
    for (name, img, format) in [
        ("spot 1024x1024 sRGB", &spot, ColorFormat::Rgba8Srgb),
        ("300x7 linear", &odd, ColorFormat::Rgba8Unorm),
        ("checker 256x256 sRGB", &checker, ColorFormat::Rgba8Srgb),
    ] {
        for path in [MipPath::Blit, MipPath::Cpu] {
            let (w, h) = img.dimensions();
            let image = upload::texture_by(dev, &mut cmds, w, h, format, img.as_raw(), path, name).unwrap();
            assert_eq!(image.desc.mip_levels, mipmaps::level_count(w, h));
            let base = mean(img.as_raw(), format);
            let mut worst = 0f64;
            for level in 1..image.desc.mip_levels {
                let px = upload::read_level(dev, &mut cmds, &image, level).unwrap();
                let (lw, lh) = mipmaps::level_size(w, h, level);
                assert_eq!(px.len(), (lw * lh * 4) as usize);
                let m = mean(&px, format);
                worst = worst.max((0..4).map(|c| (m[c] - base[c]).abs()).fold(0.0, f64::max));
            }
            println!("{name}, {path:?}: {} levels, worst level-mean deviation {worst:.4} (of 1)", image.desc.mip_levels);
            // The CPU chain is an exact area average (deviation is 8-bit rounding); blits
            // sample bilinearly, which at odd sizes drops part of each footprint.
            let bound = match (path, w % 2 == 0 && h % 2 == 0) {
                (MipPath::Cpu, _) => 0.01,
                (_, true) => 0.01,
                _ => 0.05,
            };
            assert!(worst < bound, "{name} {path:?}: {worst}");
        }
    }
    drop(cmds);
    finish(ctx);
}

fn horizon() -> SceneDesc {
    let floor = MaterialDesc {
        model: ShadingModel::Unlit,
        diffuse: [1.0; 3],
        diffuse_map: Some(TextureDesc { scale: [24.0, 24.0], ..tex(assets().join("checker.png")) }),
        ..Default::default()
    };
    SceneDesc {
        // Small: any anisotropy above 1 takes lavapipe (Mesa 22.3) onto a slow path, about
        // 40,000 times the cost of trilinear filtering (docs/harness.md has the sweep).
        output: OutputDesc { width: 48, height: 27, background: vec![0.5, 0.5, 0.5, 1.0], ..Default::default() },
        camera: CameraDesc { eye: [0.0, 0.6, 10.0], target: [0.0, 0.0, -10.0], fov_y: 50.0, near: 0.05, ..Default::default() },
        materials: [("floor".to_string(), floor)].into(),
        lights: vec![],
        objects: vec![primitive(
            Primitive::Plane,
            "floor",
            TransformDesc { scale: ScaleDesc::PerAxis([20.0, 1.0, 20.0]), ..Default::default() },
        )],
        ..Default::default()
    }
}

#[test]
fn a_checkerboard_to_the_horizon_without_mips_with_mips_and_with_anisotropy() {
    // The seed's aliasing argument, measured: against an 8x8-supersampled render that
    // point-samples the base level (mip none), each filter's error and cost.
    let ctx = context();
    let reference = Reference::Settings(vec![("supersampling".into(), "8".into()), ("mip".into(), "none".into())]);
    let grid = vec![sweep::parse_axis("mip=none,nearest,linear").unwrap()];
    let mut points = sweep::run_sweep(&ctx, &horizon(), &assets(), &grid, &reference, 3).unwrap();
    // One anisotropic point, timed once: lavapipe takes seconds per frame for it.
    let grid = vec![sweep::parse_axis("mip=linear").unwrap(), sweep::parse_axis("anisotropy=16").unwrap()];
    points.extend(sweep::run_sweep(&ctx, &horizon(), &assets(), &grid, &reference, 1).unwrap());
    sweep::set_ratios(&mut points);
    print!("{}", sweep::table(&points));
    let flip = |l: &str| points.iter().find(|p| p.label() == l).unwrap().metrics.flip_mean;
    assert!(flip("mip=nearest") < 0.8 * flip("mip=none"), "mipmaps must cut the aliasing");
    assert!(flip("mip=linear") < 0.8 * flip("mip=none"), "mipmaps must cut the aliasing");
    // At full size anisotropy beats trilinear (docs/harness.md); lavapipe's anisotropic
    // filter at this tiny size only reliably beats no filtering, so that is asserted.
    assert!(flip("mip=linear anisotropy=16") < flip("mip=none"));
    finish(ctx);
}

#[test]
fn spot_renders_with_its_own_texture() {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("scenes/spot.toml");
    let mut desc = load::read_scene_file(&path).unwrap();
    desc.output.width = 240;
    desc.output.height = 180;
    let scene = Scene::from_desc(&desc, path.parent().unwrap(), "spot").unwrap();
    let ctx = context();
    let mut r = ashlar::render::SceneRenderer::new(&ctx, &scene).unwrap();
    let img = ldr(r.render(&scene).unwrap());
    let stats = r.stats().clone();
    assert!(
        stats.resources.iter().any(|(n, _)| n.contains("spot_texture.png 1024x1024") && n.contains("11 levels (Blit)")),
        "{:?}",
        stats.resources
    );
    assert!(!stats.resources.iter().any(|(n, _)| n == "tangents"), "no normal map, no tangent stream");
    assert!(stats.pipelines.iter().any(|p| p.contains("blinn_phong+diffuse_map")), "{:?}", stats.pipelines);
    drop(r);
    finish(ctx);
    assert_golden("spot-textured", &img);
}

/// A plane seen from above, lit from +x at 45 degrees, with the given material.
fn lit_plane(m: MaterialDesc) -> f32 {
    let desc = SceneDesc {
        output: OutputDesc { width: 32, height: 32, format: OutputFormat::Hdr, ..Default::default() },
        camera: CameraDesc { eye: [0.0, 3.0, 0.0], target: [0.0; 3], up: [0.0, 0.0, -1.0], ..Default::default() },
        materials: [("m".to_string(), m)].into(),
        lights: vec![LightDesc { kind: LightKind::Directional, direction: [-1.0, -1.0, 0.0], ..Default::default() }],
        objects: vec![primitive(Primitive::Plane, "m", at([0.0; 3], 1.0))],
        ..Default::default()
    };
    hdr(render_desc(&desc).0).get_pixel(16, 16).0[0]
}

#[test]
fn normal_and_bump_maps_tilt_the_surface_the_right_way() {
    let base = MaterialDesc { model: ShadingModel::Lambert, diffuse: [1.0; 3], ..Default::default() };
    let plain = lit_plane(base.clone());
    let flat = lit_plane(MaterialDesc { normal_map: Some(tex(data("normal-flat.png"))), ..base.clone() });
    let tilted = lit_plane(MaterialDesc { normal_map: Some(tex(data("normal-tilted-u.png"))), ..base.clone() });
    // The plane's u runs along +x: a normal tilted towards +u faces the light from +x.
    let ramp = |s: f32| lit_plane(MaterialDesc { bump_map: Some(tex(data("ramp.png"))), bump_scale: s, ..base.clone() });
    let (up, down) = (ramp(0.5), ramp(-0.5));
    println!("N.L: plain {plain}, flat normal map {flat}, tilted {tilted}; bump rising along +x {up}, falling {down}");
    assert!((plain - std::f32::consts::FRAC_1_SQRT_2).abs() < 1e-3);
    assert!((flat - plain).abs() < 0.01, "a flat normal map changes nothing");
    assert!(tilted > plain + 0.2, "tilted towards +u faces the +x light");
    // Height rising along +x tilts the normal towards -x, away from the light.
    assert!(up < plain - 0.05 && down > plain + 0.05, "bump: {up} {plain} {down}");
}

#[test]
fn maps_cost_nothing_where_unused_and_bad_textures_are_errors() {
    let (_, s) = render_desc(&SceneDesc {
        output: OutputDesc { width: 16, height: 16, ..Default::default() },
        materials: [("m".to_string(), material(ShadingModel::BlinnPhong, [1.0; 3]))].into(),
        lights: vec![LightDesc::default()],
        objects: vec![primitive(Primitive::Sphere, "m", at([0.0; 3], 1.0))],
        ..Default::default()
    });
    assert!(!s.resources.iter().any(|(n, _)| n.starts_with("texture") || n == "tangents"), "{:?}", s.resources);

    let with =
        |m: MaterialDesc, o: ObjectDesc| SceneDesc { materials: [("m".to_string(), m)].into(), objects: vec![o], ..Default::default() };
    let err = |d: SceneDesc| Scene::from_desc(&d, &assets(), "t.toml").err().map(|e| e.to_string()).unwrap_or_default();
    let sphere = primitive(Primitive::Sphere, "m", at([0.0; 3], 1.0));
    let m = |t: TextureDesc| MaterialDesc { diffuse_map: Some(t), ..Default::default() };
    let e = err(with(m(tex(data("nope.png"))), sphere.clone()));
    assert!(e.contains("materials.m.diffuse_map.file") && e.contains("nope.png"), "{e}");
    let e = err(with(m(tex(data("malformed.obj"))), sphere.clone()));
    assert!(e.contains("malformed.obj"), "{e}");
    let e = err(with(m(tex(data("too-wide.png"))), sphere.clone()));
    assert!(e.contains("too-wide.png") && e.to_lowercase().contains("limit"), "{e}");
    let e = err(with(m(TextureDesc { anisotropy: 32.0, ..tex(assets().join("checker.png")) }), sphere.clone()));
    assert!(e.contains("diffuse_map.anisotropy"), "{e}");
    let bunny = obj("stanford-bunny.obj", "m", at([0.0; 3], 1.0));
    let e = err(with(MaterialDesc { normal_map: Some(tex(data("normal-flat.png"))), ..Default::default() }, bunny.clone()));
    assert!(e.contains("objects[0].mesh") && e.contains("normal_map") && e.contains("no texture coordinates"), "{e}");
    // A projector gives the bunny texture coordinates.
    let projected = ObjectDesc { mesh: MeshDesc { uv: UvSource::Spherical, ..bunny.mesh.clone() }, ..bunny };
    assert!(err(with(MaterialDesc { normal_map: Some(tex(data("normal-flat.png"))), ..Default::default() }, projected)).is_empty());
    let e = err(with(
        MaterialDesc { model: ShadingModel::Gouraud, diffuse_map: Some(tex(assets().join("checker.png"))), ..Default::default() },
        sphere.clone(),
    ));
    assert!(e.contains("gouraud"), "{e}");
    let e = err(with(MaterialDesc { model: ShadingModel::Unlit, bump_map: Some(tex(data("ramp.png"))), ..Default::default() }, sphere));
    assert!(e.contains("unlit"), "{e}");
}
