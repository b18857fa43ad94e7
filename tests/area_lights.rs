//! Area lights (emissive surfaces) in the path tracer against closed forms: the radiance of
//! a white Lambertian floor under a square and under a disc emitter, by each of the three
//! `render.light_sampling` strategies, one-sidedness, and invariance under a move.

mod common;

use std::f64::consts::PI;

use ashlar::render::RenderStats;
use ashlar::scene::*;
use common::*;

const HEIGHT: f64 = 1.0;
const RADIANCE: f32 = 2.0;
const ALBEDO: f32 = 0.5;

/// A floor of albedo 1/2 and an emitter of radiance 2 at height 1 above the origin, facing
/// down (`facing_down`) or up; the camera halfway between, looking straight down at the
/// origin through a 2-degree field, so every pixel sees the floor within 0.01 of the axis.
fn floor_under(light: MeshDesc, half_size: f64, facing_down: bool, offset: [f64; 3], sampling: LightSampling, spp: u32) -> SceneDesc {
    let shift = |p: [f64; 3]| [p[0] + offset[0], p[1] + offset[1], p[2] + offset[2]];
    let glow = MaterialDesc {
        model: ShadingModel::Lambert,
        diffuse: [0.0; 3],
        emissive: [1.0; 3],
        emissive_strength: RADIANCE,
        ..Default::default()
    };
    let flip = RotationDesc { euler: Some([if facing_down { 180.0 } else { 0.0 }, 0.0, 0.0]), ..Default::default() };
    SceneDesc {
        output: OutputDesc { width: 16, height: 16, format: OutputFormat::Hdr, ..Default::default() },
        camera: CameraDesc {
            eye: shift([0.0, 0.5 * HEIGHT, 0.0]),
            target: shift([0.0; 3]),
            up: [0.0, 0.0, -1.0],
            fov_y: 2.0,
            near: 0.01,
            ..Default::default()
        },
        materials: [("floor".to_string(), material(ShadingModel::Lambert, [ALBEDO; 3])), ("glow".to_string(), glow)].into(),
        objects: vec![
            primitive(Primitive::Plane, "floor", at(shift([0.0; 3]), 50.0)),
            ObjectDesc {
                mesh: light,
                material: "glow".into(),
                transform: TransformDesc {
                    translate: shift([0.0, HEIGHT, 0.0]),
                    rotate: Some(flip),
                    scale: ScaleDesc::Uniform(half_size),
                    ..Default::default()
                },
                ..Default::default()
            },
        ],
        render: RenderDesc {
            integrator: Integrator::Path,
            max_depth: 2,
            samples_per_pixel: spp,
            light_sampling: sampling,
            ..Default::default()
        },
        ..Default::default()
    }
}

fn square() -> MeshDesc {
    MeshDesc { primitive: Some(Primitive::Plane), ..Default::default() }
}

fn disc() -> MeshDesc {
    MeshDesc { primitive: Some(Primitive::Disc), segments: 256, ..Default::default() }
}

/// The image's mean red and the standard error of that mean (from the spread of pixels).
fn mean_and_error(d: &SceneDesc) -> (f64, f64, RenderStats) {
    let (px, stats) = render_desc(d);
    let img = hdr(px);
    let v: Vec<f64> = img.pixels().map(|p| p.0[0] as f64).collect();
    assert!(v.iter().all(|x| x.is_finite()));
    let n = v.len() as f64;
    let mean = v.iter().sum::<f64>() / n;
    let var = v.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1.0);
    (mean, (var / n).sqrt(), stats)
}

/// Radiance of a Lambertian point on the axis of a square of half side a at height h
/// (the corner-rectangle form factor, four times): rho L (4/pi) X/sqrt(1+X^2) atan(X/sqrt(1+X^2)), X = a/h.
fn square_closed_form(a: f64) -> f64 {
    let x = a / HEIGHT;
    let s = x / (1.0 + x * x).sqrt();
    ALBEDO as f64 * RADIANCE as f64 * 4.0 / PI * s * s.atan()
}

/// Under a disc of radius r: rho L r^2 / (h^2 + r^2).
fn disc_closed_form(r: f64) -> f64 {
    ALBEDO as f64 * RADIANCE as f64 * r * r / (HEIGHT * HEIGHT + r * r)
}

/// Light sampling, BSDF sampling and their MIS combination are three unbiased estimators of
/// the same integral: each must match the closed form within 4 standard errors (and 1.5%,
/// the disc's polygon and the floor's 0.01 off-axis spread are far below that).
#[test]
fn the_floor_under_a_square_and_a_disc_light_matches_the_closed_form() {
    for (name, mesh, size, want) in [("square", square(), 0.5, square_closed_form(0.5)), ("disc", disc(), 0.5, disc_closed_form(0.5))] {
        for (sampling, spp) in [(LightSampling::Mis, 64), (LightSampling::Lights, 64), (LightSampling::Bsdf, 1024)] {
            let (mean, se, stats) = mean_and_error(&floor_under(mesh.clone(), size, true, [0.0; 3], sampling, spp));
            let rel = (mean - want) / want;
            println!(
                "{name} {sampling:?} {spp} spp: {mean:.5} against {want:.5} ({:+.3}%, standard error {:.3}%)",
                100.0 * rel,
                100.0 * se / want
            );
            assert!((mean - want).abs() < 4.0 * se + 1e-4 && rel.abs() < 0.015, "{name} {sampling:?}: {mean} against {want}");
            assert!(stats.pipelines[0].starts_with("path tracing (path.area.comp"), "{:?}", stats.pipelines);
        }
    }
}

/// An emitter facing away lights nothing: the floor is black (exactly, every sample).
#[test]
fn an_emitter_lights_only_the_side_it_faces() {
    let (px, _) = render_desc(&floor_under(square(), 0.5, false, [0.0; 3], LightSampling::Mis, 16));
    let img = hdr(px);
    assert!(img.pixels().all(|p| p.0[0] == 0.0 && p.0[1] == 0.0), "the floor under an upward emitter is black");
}

/// The same scene 1e4 away: the emitters are placed camera-relative as the instances are,
/// so the floor's radiance is the same within the noise.
#[test]
fn area_lights_far_from_the_origin_light_the_same() {
    let (near, se, _) = mean_and_error(&floor_under(square(), 0.5, true, [0.0; 3], LightSampling::Mis, 64));
    let (far, se_far, _) = mean_and_error(&floor_under(square(), 0.5, true, [1.0e4, -2.0e3, 5.0e3], LightSampling::Mis, 64));
    println!("at the origin {near:.5}, 1e4 away {far:.5}");
    assert!((near - far).abs() < 4.0 * (se + se_far) + 1e-4, "{near} against {far}");
}

/// The rasterizer and the Whitted tracer show an emitter as its radiance.
#[test]
fn other_integrators_show_emitters_as_their_colour() {
    for integrator in [Integrator::Raster, Integrator::Whitted] {
        let mut d = floor_under(square(), 0.5, true, [0.0; 3], LightSampling::Mis, 1);
        d.camera.target = [0.0, 2.0, 0.0];
        d.render.integrator = integrator;
        let img = hdr(render_desc(&d).0);
        let c = img.get_pixel(8, 8).0;
        assert!((c[0] - RADIANCE).abs() < 1e-3, "{integrator:?}: {c:?}");
    }
}

#[test]
fn bad_emitters_and_polygons_name_the_key() {
    let err = |d: SceneDesc| Scene::from_desc(&d, &assets(), "t.toml").err().map(|e| e.to_string()).unwrap_or_default();
    let base = floor_under(square(), 0.5, true, [0.0; 3], LightSampling::Mis, 1);
    let with = |f: &dyn Fn(&mut MaterialDesc)| {
        let mut d = base.clone();
        f(d.materials.get_mut("glow").unwrap());
        err(d)
    };
    assert!(with(&|m| m.emissive = [-1.0, 0.0, 0.0]).contains("materials.glow.emissive"));
    assert!(with(&|m| m.emissive_strength = f32::NAN).contains("materials.glow.emissive_strength"));
    assert!(with(&|m| m.emissive_strength = -2.0).contains("materials.glow.emissive_strength"));
    assert!(with(&|m| {
        m.emissive = [10.0; 3];
        m.emissive_strength = 1e38
    })
    .contains("overflows"));
    let mut flat = base.clone();
    flat.objects[1].mesh = MeshDesc { polygons: vec![vec![[0.0; 3], [1.0, 0.0, 0.0], [2.0, 0.0, 0.0]]], ..Default::default() };
    let e = err(flat);
    assert!(e.contains("objects[1].mesh.polygons") && e.contains("no area"), "{e}");
    let mut both = base.clone();
    both.objects[1].mesh.polygons = vec![vec![[0.0; 3], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]]];
    assert!(err(both).contains("exactly one of obj"));
    let toml = "[materials.m]\nemission = [1, 2, 3]\nemission_strength = 4\n";
    let d: SceneDesc = toml::from_str(toml).unwrap();
    assert_eq!((d.materials["m"].emissive, d.materials["m"].emissive_strength), ([1.0, 2.0, 3.0], 4.0));
}

/// 100,000 samples a pixel (the running means keep their precision): the floor's radiance
/// is the closed form within 5 standard errors (from the spread of 8 pixels), about 0.1%.
/// Light sampling alone, one bounce: two rays a sample.
#[test]
fn a_hundred_thousand_samples_converge_to_the_closed_form() {
    let mut d = floor_under(square(), 0.5, true, [0.0; 3], LightSampling::Lights, 100_000);
    d.render.max_depth = 1;
    d.output.width = 4;
    d.output.height = 2;
    let (mean, se, stats) = mean_and_error(&d);
    let want = square_closed_form(0.5);
    let t = stats.trace.unwrap();
    println!("100k samples: {mean:.6} against {want:.6} ({:+.4}%, standard error {:.4}%)", 100.0 * (mean - want) / want, 100.0 * se / want);
    assert_eq!((t.error.min_samples, t.error.max_samples), (100_000, 100_000));
    assert!((mean - want).abs() < 5.0 * se + 2e-5 * want, "{mean} against {want}");
}

/// A square emitter of side `side` facing down 100 above the floor (radiance 2 x 100^2 /
/// side^2, so its power, and the floor's radiance, is the same at every size), the camera
/// `distance` from the origin on the diagonal (x, 0.5 + x, 0) looking at the floor below the
/// light through a field that sees 0.01 of it. Camera-relative coordinates are exact in f32
/// (x an integer), and the light is high enough that where a ray 1e6 long lands on the floor
/// (an f32 step there is 0.06) changes its irradiance by 1e-6: what is measured is the
/// emitter, not the floor's own rounding.
const TINY_HEIGHT: f64 = 100.0;

fn tiny_emitter(side: f64, distance: f64) -> SceneDesc {
    let mut d = floor_under(square(), 0.5 * side, true, [0.0; 3], LightSampling::Mis, 4);
    d.materials.get_mut("glow").unwrap().emissive_strength = (RADIANCE as f64 * TINY_HEIGHT * TINY_HEIGHT / (side * side)) as f32;
    d.objects[1].transform.translate = [0.0, TINY_HEIGHT, 0.0];
    d.output.width = 8;
    d.output.height = 8;
    if distance > 0.0 {
        let x = (distance / 2f64.sqrt()).round();
        d.camera.eye = [x, 0.5 + x, 0.0];
        d.camera.up = [0.0, 1.0, 0.0];
    }
    let eye = glam::DVec3::from(d.camera.eye);
    d.camera.fov_y = 2.0 * (0.005 / eye.length()).atan().to_degrees();
    d
}

/// Emitters from 1e-3 down to 1e-8 on a side, seen by cameras 0, 2, 1e3 and 1e6 away: the
/// floor gets the closed form within 0.3% (3 times the 1.1e-3 standard error the defect was
/// measured with; the 0.01 of floor the camera sees varies by 1e-8), whatever the camera's
/// position. With areas from camera-relative f32 vertices a side of 1e-6 two units away lit
/// the floor to 0.967, and sides below an f32 step lit nothing.
#[test]
fn tiny_emitters_keep_their_power_wherever_the_camera_is() {
    for side in [1e-3, 1e-4, 1e-5, 1e-6, 1e-7, 1e-8] {
        // The square's exact form (rho L A / (pi h^2) to 1e-10 and below).
        let x = 0.5 * side / TINY_HEIGHT;
        let s = x / (1.0 + x * x).sqrt();
        let radiance = RADIANCE as f64 * TINY_HEIGHT * TINY_HEIGHT / (side * side);
        let want = ALBEDO as f64 * radiance * 4.0 / PI * s * s.atan();
        let mut seen = Vec::new();
        for distance in [0.0, 2.0, 1e3, 1e6] {
            let (mean, se, _) = mean_and_error(&tiny_emitter(side, distance));
            let rel = mean / want - 1.0;
            println!("side {side:e}, camera {distance:e} away: {mean:.6} ({:+.4}%, standard error {:.4}%)", 100.0 * rel, 100.0 * se / want);
            assert!(rel.abs() < 3e-3 + 3.0 * se / want, "side {side:e}, camera {distance:e} away: {mean} against {want}");
            seen.push(mean);
        }
        let (lo, hi) = seen.iter().fold((f64::MAX, f64::MIN), |(lo, hi), &m| (lo.min(m), hi.max(m)));
        assert!(hi / lo - 1.0 < 3e-3, "side {side:e}: {seen:?} by camera position");
    }
}

/// A lamp panel (the 1 x 1 emitter) with an explicit point light of the same power just
/// under it, drawn by the rasterizer and Whitted: by default the panel lights the floor too
/// (its far-field spot), so the floor gets about twice the light, the renderer lists the
/// added light and the scene warns once of the doubled lamp. With `far_field_light = false`
/// the panel is only seen: the floor is the picture of the explicit light alone, pixel for
/// pixel, with no added light and no warning.
#[test]
fn an_emitter_over_an_explicit_light_lights_once_when_it_is_only_seen() {
    for integrator in [Integrator::Raster, Integrator::Whitted] {
        let mut lamp = floor_under(square(), 0.5, true, [0.0; 3], LightSampling::Mis, 1);
        lamp.render.integrator = integrator;
        // The far field's intensity: colour L A / pi at unit distance.
        let c = RADIANCE / std::f32::consts::PI;
        lamp.lights = vec![LightDesc {
            kind: LightKind::Point,
            position: [0.0, 0.99, 0.0],
            color: [c; 3],
            attenuation: [0.0, 0.0, 1.0],
            ..Default::default()
        }];
        let mut alone = lamp.clone();
        alone.objects.truncate(1);
        let mut seen_only = lamp.clone();
        seen_only.materials.get_mut("glow").unwrap().far_field_light = false;

        let scene = Scene::from_desc(&lamp, &assets(), "lamp").unwrap();
        assert_eq!(scene.emitter_lights.len(), 1, "{integrator:?}: the panel adds its spot");
        assert_eq!(scene.warnings.len(), 1, "{integrator:?}: {:?}", scene.warnings);
        assert!(scene.warnings[0].contains("lights[0]") && scene.warnings[0].contains("far_field_light = false"), "{}", scene.warnings[0]);
        let (doubled, stats) = render_desc(&lamp);
        let listed = stats.to_string();
        assert!(listed.contains("lights added by emitters") && listed.contains("lights[1] from \"objects[1]\""), "{listed}");
        let quiet = Scene::from_desc(&seen_only, &assets(), "lamp").unwrap();
        assert!(quiet.emitter_lights.is_empty() && quiet.warnings.is_empty(), "{:?}", quiet.warnings);
        let (once, stats) = render_desc(&seen_only);
        assert!(!stats.to_string().contains("lights added by emitters"));
        let (alone_px, _) = render_desc(&alone);
        let (once, doubled, alone_px) = (hdr(once), hdr(doubled), hdr(alone_px));
        assert_eq!(once, alone_px, "{integrator:?}: a panel that is only seen adds no light");
        let mean = |img: &image::Rgba32FImage| img.pixels().map(|p| p.0[0] as f64).sum::<f64>() / img.pixels().len() as f64;
        let ratio = mean(&doubled) / mean(&alone_px);
        println!("{integrator:?}: the panel with its far-field spot gives {ratio:.3} times the explicit light's");
        assert!((ratio - 2.0).abs() < 0.05, "{integrator:?}: {ratio}");
    }
}
