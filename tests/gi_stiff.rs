//! Stiff and extreme cases of global illumination: every picture finite, with its error
//! against a closed form or an invariant measured (the figures are in docs/stiff-cases.md).

mod common;

use std::f64::consts::PI;

use ashlar::scene::*;
use common::*;

fn path(d: SceneDesc, depth: u32, spp: u32) -> SceneDesc {
    SceneDesc { render: RenderDesc { integrator: Integrator::Path, max_depth: depth, samples_per_pixel: spp, ..Default::default() }, ..d }
}

fn stats(img: &image::Rgba32FImage) -> (f64, f64, f64) {
    let v: Vec<f64> = img.pixels().map(|p| p.0[0] as f64).collect();
    assert!(img.pixels().all(|p| p.0.iter().all(|c| c.is_finite())), "every pixel finite");
    let n = v.len() as f64;
    let mean = v.iter().sum::<f64>() / n;
    let se = (v.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1.0) / n).sqrt();
    (mean, se, v.iter().cloned().fold(0.0, f64::max))
}

/// A floor of albedo 1/2 under a square emitter of half side `a` and radiance `l` at height
/// 1, its centre at `offset`; the camera halfway, looking down.
fn floor_under(a: f64, l: f32, offset: [f64; 3]) -> SceneDesc {
    let at_ = |p: [f64; 3]| [p[0] + offset[0], p[1] + offset[1], p[2] + offset[2]];
    let glow =
        MaterialDesc { model: ShadingModel::Lambert, diffuse: [0.0; 3], emissive: [1.0; 3], emissive_strength: l, ..Default::default() };
    SceneDesc {
        output: OutputDesc { width: 16, height: 16, format: OutputFormat::Hdr, ..Default::default() },
        camera: CameraDesc {
            eye: at_([0.0, 0.5, 0.0]),
            target: at_([0.0; 3]),
            up: [0.0, 0.0, -1.0],
            fov_y: 2.0,
            near: 0.01,
            ..Default::default()
        },
        materials: [("floor".to_string(), material(ShadingModel::Lambert, [0.5; 3])), ("glow".to_string(), glow)].into(),
        objects: vec![
            primitive(Primitive::Plane, "floor", at(at_([0.0; 3]), 4.0)),
            primitive(
                Primitive::Plane,
                "glow",
                TransformDesc {
                    translate: at_([0.0, 1.0, 0.0]),
                    rotate: Some(RotationDesc { euler: Some([180.0, 0.0, 0.0]), ..Default::default() }),
                    scale: ScaleDesc::Uniform(a),
                    ..Default::default()
                },
            ),
        ],
        ..Default::default()
    }
}

fn square_closed_form(a: f64, l: f64) -> f64 {
    let s = a / (1.0 + a * a).sqrt();
    0.5 * l * 4.0 / PI * s * s.atan()
}

/// A 1e-4-wide emitter of radiance 2e8 (the power of a 1x1 one of radiance 2): light
/// sampling finds it every time (BSDF sampling never would), and the floor gets the closed
/// form within 1%; 1e7 from the origin, the same.
#[test]
fn a_tiny_bright_light_far_from_the_origin_matches_the_closed_form() {
    let (a, l) = (5e-5, 2e8f32);
    let want = square_closed_form(a, l as f64);
    for offset in [[0.0; 3], [1e7, 0.0, -1e7]] {
        let (mean, se, _) = stats(&hdr(render_desc(&path(floor_under(a, l, offset), 2, 16)).0));
        println!(
            "tiny light at {offset:?}: {mean:.5} against {want:.5} ({:+.3}%, standard error {:.3}%)",
            100.0 * (mean - want) / want,
            100.0 * se / want
        );
        assert!(((mean - want) / want).abs() < 0.01, "{mean} against {want}");
    }
}

/// Light grazing the floor (a wall emitter 10 away, seen at 3 degrees): the three
/// strategies agree and every pixel is finite.
#[test]
fn grazing_light_on_a_floor_is_the_same_by_every_strategy() {
    let mut d = floor_under(0.5, 2.0, [0.0; 3]);
    d.objects[1].transform = TransformDesc {
        translate: [10.0, 0.5, 0.0],
        rotate: Some(RotationDesc { euler: Some([0.0, 0.0, 90.0]), ..Default::default() }),
        scale: ScaleDesc::Uniform(0.5),
        ..Default::default()
    };
    d.objects[0].transform = at([0.0; 3], 20.0);
    let mut means = Vec::new();
    for (s, spp) in [(LightSampling::Mis, 256), (LightSampling::Lights, 256), (LightSampling::Bsdf, 4096)] {
        let mut p = path(d.clone(), 2, spp);
        p.render.light_sampling = s;
        let (mean, se, _) = stats(&hdr(render_desc(&p).0));
        println!("grazing, {s:?}: {mean:.3e} (standard error {se:.1e})");
        means.push((mean, se));
    }
    let (m0, s0) = means[0];
    assert!(m0 > 0.0);
    for (m, s) in &means[1..] {
        assert!((m - m0).abs() < 4.0 * (s + s0) + 1e-3 * m0, "{m} against {m0}");
    }
}

/// A closed room with nothing that emits: black, exactly, not NaN.
#[test]
fn a_closed_room_without_light_is_black() {
    let d = SceneDesc {
        output: OutputDesc { width: 8, height: 8, format: OutputFormat::Hdr, ..Default::default() },
        camera: CameraDesc { eye: [0.0; 3], target: [0.0, 0.0, -1.0], near: 0.01, ..Default::default() },
        materials: [("m".to_string(), MaterialDesc { double_sided: true, ..material(ShadingModel::Lambert, [0.9; 3]) })].into(),
        objects: vec![primitive(Primitive::Cube, "m", at([0.0; 3], 2.0))],
        ..Default::default()
    };
    let img = hdr(render_desc(&path(d, 8, 8)).0);
    assert!(img.pixels().all(|p| p.0[0] == 0.0 && p.0[1] == 0.0 && p.0[2] == 0.0), "black");
}

/// Two mirrors facing each other, the camera between them, 16 rays deep: finite, and no
/// brighter than the light that enters.
#[test]
fn facing_mirrors_at_max_depth_stay_finite() {
    let mirror =
        MaterialDesc { specular: [0.95; 3], environment: EnvironmentMode::Reflect, ..material(ShadingModel::BlinnPhong, [0.0; 3]) };
    let d = SceneDesc {
        output: OutputDesc { width: 16, height: 16, format: OutputFormat::Hdr, background: vec![1.0, 1.0, 1.0], ..Default::default() },
        camera: CameraDesc { eye: [0.0, 0.0, 0.0], target: [0.1, 0.0, -1.0], near: 0.01, fov_y: 30.0, ..Default::default() },
        materials: [("mirror".to_string(), mirror)].into(),
        objects: vec![
            primitive(
                Primitive::Plane,
                "mirror",
                TransformDesc {
                    translate: [0.0, 0.0, -1.0],
                    rotate: Some(RotationDesc { euler: Some([90.0, 0.0, 0.0]), ..Default::default() }),
                    ..Default::default()
                },
            ),
            primitive(
                Primitive::Plane,
                "mirror",
                TransformDesc {
                    translate: [0.0, 0.0, 1.0],
                    rotate: Some(RotationDesc { euler: Some([-90.0, 0.0, 0.0]), ..Default::default() }),
                    ..Default::default()
                },
            ),
        ],
        ..Default::default()
    };
    let img = hdr(render_desc(&path(d, 16, 4)).0);
    let (mean, _, max) = stats(&img);
    println!("facing mirrors: mean {mean:.4}, brightest {max:.4}");
    assert!(max <= 1.0 + 1e-5 && mean > 0.0);
}

/// In a uniform environment of radiance 1, whatever does not absorb is invisible: smooth
/// glass of index 1.0001 and 10, a white non-convex open box (albedo 1, long paths under
/// Russian roulette) and a mirror-like GGX (roughness 0) all show 1 within the noise; GGX at
/// roughness 1 loses the energy single scattering loses (about half, as its albedo table says).
#[test]
fn lossless_materials_vanish_in_the_white_furnace() {
    let env = Some(EnvironmentDesc { faces: Some(uniform_faces("stiff-furnace", [255; 3])), skybox: true, ..Default::default() });
    let scene = |m: MaterialDesc, prim: Primitive| SceneDesc {
        output: OutputDesc { width: 16, height: 16, format: OutputFormat::Hdr, ..Default::default() },
        camera: CameraDesc { eye: [0.0, 1.5, 3.0], target: [0.0; 3], fov_y: 30.0, ..Default::default() },
        materials: [("m".to_string(), m)].into(),
        objects: vec![primitive(prim, "m", at([0.0; 3], 1.0))],
        environment: env.clone(),
        ..Default::default()
    };
    let glass = |ior| MaterialDesc { environment: EnvironmentMode::Fresnel, ior, ..material(ShadingModel::BlinnPhong, [1.0; 3]) };
    let ggx = |roughness| MaterialDesc { metallic: 1.0, roughness: Some(roughness), ..material(ShadingModel::Pbr, [1.0; 3]) };
    let white_box = MaterialDesc { double_sided: true, ..material(ShadingModel::Lambert, [1.0; 3]) };
    let mut open_box = scene(white_box, Primitive::Cube);
    // Five faces of the cube: the top one left off, so paths bounce inside before leaving.
    open_box.objects[0].mesh = MeshDesc {
        polygons: vec![
            vec![[-1.0, -1.0, -1.0], [1.0, -1.0, -1.0], [1.0, -1.0, 1.0], [-1.0, -1.0, 1.0]],
            vec![[-1.0, -1.0, -1.0], [-1.0, 1.0, -1.0], [1.0, 1.0, -1.0], [1.0, -1.0, -1.0]],
            vec![[-1.0, -1.0, 1.0], [1.0, -1.0, 1.0], [1.0, 1.0, 1.0], [-1.0, 1.0, 1.0]],
            vec![[-1.0, -1.0, -1.0], [-1.0, -1.0, 1.0], [-1.0, 1.0, 1.0], [-1.0, 1.0, -1.0]],
            vec![[1.0, -1.0, -1.0], [1.0, 1.0, -1.0], [1.0, 1.0, 1.0], [1.0, -1.0, 1.0]],
        ],
        ..Default::default()
    };
    // Index 10 reflects 67% head on and traps light inside for many bounces: noisier.
    let cases = [
        ("glass ior 1.0001", scene(glass(1.0001), Primitive::Sphere), 64),
        ("glass ior 10", scene(glass(10.0), Primitive::Sphere), 256),
        ("white open box", open_box, 64),
        ("GGX roughness 0", scene(ggx(0.0), Primitive::Sphere), 64),
    ];
    for (name, d, spp) in cases {
        let (mean, se, max) = stats(&hdr(render_desc(&path(d, 16, spp)).0));
        println!("{name}: mean {mean:.4} (standard error {se:.1e}), brightest {max:.3}");
        // Within the noise (4 standard errors) and 1% for what paths cut at 16 rays lose.
        assert!((mean - 1.0).abs() < 4.0 * se + 0.01, "{name}: {mean}");
    }
    let (rough, _, _) = stats(&hdr(render_desc(&path(scene(ggx(1.0), Primitive::Sphere), 16, 64)).0));
    // The sphere fills most of the view; GGX's directional albedo at alpha 1 is 0.31 head on
    // and 0.76 at grazing (docs/global-illumination.md), the sky around it 1.
    println!("GGX roughness 1: mean {rough:.4} (the sky's 1 and the sphere's loss)");
    assert!(rough > 0.3 && rough < 0.8, "{rough}");
}

/// `render.clamp` caps each sample's brightest channel: the picture has no sample above it
/// (so no pixel above it), it is darker where light comes in rare bright paths (the clamp is
/// biased), and without it the same scene is brighter.
#[test]
fn the_firefly_clamp_caps_samples_and_is_biased() {
    let base = path(floor_under(5e-5, 2e8, [0.0; 3]), 2, 16);
    let (free, _, free_max) = stats(&hdr(render_desc(&base).0));
    let mut clamped = base.clone();
    clamped.render.clamp = Some(0.1);
    let (mean, _, max) = stats(&hdr(render_desc(&clamped).0));
    println!("clamp 0.1: mean {mean:.4} (brightest {max:.4}); unclamped {free:.4} (brightest {free_max:.4})");
    assert!(max <= 0.1 + 1e-6 && free > 2.0 * mean);
    clamped.render.clamp = Some(f32::NAN);
    let e = Scene::from_desc(&clamped, &assets(), "t.toml").err().map(|e| e.to_string()).unwrap_or_default();
    assert!(e.contains("render.clamp"), "{e}");
}
