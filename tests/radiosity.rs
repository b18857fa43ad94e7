//! Radiosity (`render.integrator = "radiosity"`) against closed forms, energy balance,
//! view independence, and the converged path tracer on the Cornell box.

mod common;

use std::f64::consts::PI;

use ashlar::render::SceneRenderer;
use ashlar::scene::*;
use common::*;

fn radiosity(mut d: SceneDesc, max_patch_area: f64, tolerance: f64) -> SceneDesc {
    d.render.integrator = Integrator::Radiosity;
    d.radiosity = RadiosityDesc { max_patch_area: Some(max_patch_area), tolerance, ..Default::default() };
    d
}

/// A 2x2 floor of albedo 1/2 and a 1x1 emitter of radiance 2 facing it from height 1 (it
/// absorbs all it gets back); the camera looks straight down at the floor's centre.
fn floor_under_square() -> SceneDesc {
    let glow =
        MaterialDesc { model: ShadingModel::Lambert, diffuse: [0.0; 3], emissive: [1.0; 3], emissive_strength: 2.0, ..Default::default() };
    SceneDesc {
        output: OutputDesc { width: 8, height: 8, format: OutputFormat::Hdr, ..Default::default() },
        camera: CameraDesc { eye: [0.0, 0.5, 0.0], target: [0.0; 3], up: [0.0, 0.0, -1.0], fov_y: 2.0, near: 0.01, ..Default::default() },
        materials: [("floor".to_string(), material(ShadingModel::Lambert, [0.5; 3])), ("glow".to_string(), glow)].into(),
        objects: vec![
            primitive(Primitive::Plane, "floor", at([0.0; 3], 1.0)),
            primitive(
                Primitive::Plane,
                "glow",
                TransformDesc {
                    translate: [0.0, 1.0, 0.0],
                    rotate: Some(RotationDesc { euler: Some([180.0, 0.0, 0.0]), ..Default::default() }),
                    scale: ScaleDesc::Uniform(0.5),
                    ..Default::default()
                },
            ),
        ],
        ..Default::default()
    }
}

fn mean_red(img: &image::Rgba32FImage) -> f64 {
    img.pixels().map(|p| p.0[0] as f64).sum::<f64>() / img.pixels().count() as f64
}

/// The floor's centre gets rho L F with F the corner-rectangle form factor four times
/// (as tests/area_lights.rs): 0.23946. The patches' disc form factors and the area-weighted
/// vertex average land within 1%.
#[test]
fn the_floor_under_a_square_emitter_matches_the_closed_form() {
    let x = 0.5f64;
    let s = x / (1.0 + x * x).sqrt();
    let want = 0.5 * 2.0 * 4.0 / PI * s * s.atan();
    let (px, stats) = render_desc(&radiosity(floor_under_square(), 0.004, 1e-4));
    let got = mean_red(&hdr(px));
    let r = stats.radiosity.as_ref().unwrap();
    println!("floor centre: {got:.5} against {want:.5} ({:+.2}%); {}", 100.0 * (got - want) / want, r);
    assert!(((got - want) / want).abs() < 0.01, "{got} against {want}");
    assert!(r.report.unshot() <= 1e-4);
    assert!(stats.pipelines.len() == 1 && stats.trace.is_none(), "one display pipeline, nothing traced on the GPU");
}

/// Inside a closed sphere (double-sided: its patches shoot and receive inside), albedo 1/2,
/// emitting 1/2: every patch balances at E / (1 - rho) = 1. Progressive refinement converges to it
/// as the unshot energy goes; the form factors out of each patch sum to about 1.
#[test]
fn a_closed_emitting_sphere_balances_at_e_over_one_minus_rho() {
    let glow =
        MaterialDesc { model: ShadingModel::Lambert, diffuse: [0.5; 3], emissive: [0.5; 3], double_sided: true, ..Default::default() };
    let d = SceneDesc {
        output: OutputDesc { width: 16, height: 16, format: OutputFormat::Hdr, ..Default::default() },
        camera: CameraDesc { eye: [0.0; 3], target: [0.0, 0.0, -1.0], near: 0.01, fov_y: 90.0, ..Default::default() },
        materials: [("m".to_string(), glow)].into(),
        objects: vec![ObjectDesc {
            mesh: MeshDesc { primitive: Some(Primitive::Sphere), segments: 24, rings: 12, ..Default::default() },
            material: "m".into(),
            ..Default::default()
        }],
        ..Default::default()
    };
    let (px, stats) = render_desc(&radiosity(d, 0.05, 1e-3));
    let img = hdr(px);
    let mean = mean_red(&img);
    let worst = img.pixels().map(|p| (p.0[0] as f64 - 1.0).abs()).fold(0.0, f64::max);
    let r = stats.radiosity.unwrap();
    println!("inside the sphere: mean {mean:.4}, worst |L - 1| {worst:.4}; {r}");
    assert!((mean - 1.0).abs() < 0.005 && worst < 0.01, "mean {mean}, worst {worst}");
}

/// The solution does not depend on the view: a renderer solves once, then draws any camera
/// (the same camera twice gives the same bits; the shooting steps do not grow).
#[test]
fn one_solve_serves_every_camera() {
    let mut d = scene_file("cornell-box.toml", 32, 32);
    d.output.format = OutputFormat::Hdr;
    let d = radiosity(d, 20_000.0, 1e-2);
    let mut scene = Scene::from_desc(&d, &assets(), "cornell-box.toml").unwrap();
    let ctx = context();
    let mut r = SceneRenderer::new(&ctx, &scene).unwrap();
    let first = hdr(r.render(&scene).unwrap());
    let steps = r.stats().radiosity.as_ref().unwrap().report.steps.len();
    let again = hdr(r.render(&scene).unwrap());
    assert!(first.as_raw() == again.as_raw(), "the same camera, the same bits");
    let mut cam = d.camera.clone();
    cam.eye = [100.0, 400.0, -300.0];
    scene.set_camera(&cam).unwrap();
    let moved = hdr(r.render(&scene).unwrap());
    assert!(moved.as_raw() != first.as_raw(), "another camera, another picture");
    let rs = r.stats().radiosity.as_ref().unwrap();
    assert_eq!((rs.report.steps.len(), rs.frames), (steps, 3), "no new solve");
    println!("{rs}");
    drop(r);
    finish(ctx);
}

#[test]
fn bad_radiosity_settings_name_the_key() {
    let err = |d: SceneDesc| Scene::from_desc(&d, &assets(), "t.toml").err().map(|e| e.to_string()).unwrap_or_default();
    let base = radiosity(floor_under_square(), 0.01, 1e-3);
    let mut dark = base.clone();
    dark.materials.get_mut("glow").unwrap().emissive = [0.0; 3];
    let e = err(dark);
    assert!(e.contains("render.integrator") && e.contains("emitter"), "{e}");
    let with = |f: &dyn Fn(&mut RadiosityDesc)| {
        let mut d = base.clone();
        f(&mut d.radiosity);
        err(d)
    };
    assert!(with(&|r| r.tolerance = 0.0).contains("radiosity.tolerance"));
    assert!(with(&|r| r.max_patch_area = Some(-1.0)).contains("radiosity.max_patch_area"));
    assert!(with(&|r| r.shadow_rays = 0).contains("radiosity.shadow_rays"));
    assert!(with(&|r| r.max_iterations = 0).contains("radiosity.max_iterations"));
    // Too many patches is found when the renderer meshes the scene.
    let mut fine = base.clone();
    fine.radiosity.max_patch_area = Some(1e-6);
    let scene = Scene::from_desc(&fine, &assets(), "t.toml").unwrap();
    let ctx = context();
    let e = SceneRenderer::new(&ctx, &scene).err().map(|e| e.to_string()).unwrap_or_default();
    assert!(e.contains("radiosity.max_patches") && e.contains("patches"), "{e}");
    finish(ctx);
}

/// The Cornell box (all Lambertian) by radiosity and by the path tracer converged (1024
/// samples a pixel, 8 rays deep): the two solve the same equation, and agree within a mean
/// FLIP of 0.1 (0.087 measured at 824 patches). The difference map (written to target/test-output) is brightest where
/// patches are coarse for what they show: contact shadows under the blocks, the ring the
/// light's back leaves on the ceiling.
#[test]
fn radiosity_and_path_tracing_agree_on_the_cornell_box() {
    let size = 64;
    let mut base = scene_file("cornell-box.toml", size, size);
    base.render.max_depth = 8;
    let mut path = base.clone();
    path.render.samples_per_pixel = 1024;
    let mut rad = radiosity(base, 4000.0, 1e-2);
    rad.radiosity.shadow_rays = 2;
    // The path tracer's box filter integrates each pixel: the display is antialiased too.
    rad.output.msaa = 4;
    rad.output.supersampling = 2;
    let (p, _) = render_desc(&path);
    let (r, stats) = render_desc(&rad);
    let (p, r) = (ldr(p), ldr(r));
    let flip = ashlar_harness::metrics::flip_map(&r, &p).unwrap();
    let mean = flip.iter().map(|&x| x as f64).sum::<f64>() / flip.len() as f64;
    let dir = out_dir();
    std::fs::create_dir_all(&dir).unwrap();
    p.save(dir.join("cornell-path.png")).unwrap();
    r.save(dir.join("cornell-radiosity.png")).unwrap();
    ashlar_harness::metrics::flip_heatmap(&r, &p).unwrap().save(dir.join("cornell-radiosity-vs-path.png")).unwrap();
    println!("Cornell box, radiosity against path tracing: mean FLIP {mean:.4}; {}", stats.radiosity.unwrap());
    assert!(mean < 0.1, "mean FLIP {mean}");
}
