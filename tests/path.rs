//! Path tracing (`render.integrator = "path"`) against closed forms: the white furnace, a
//! camera inside an emitting diffuse sphere, and depth 1 against the Whitted integrator
//! (direct light only, the same shadow rays).

mod common;

use ashlar::scene::*;
use common::*;

fn path(mut d: SceneDesc, depth: u32, spp: u32) -> SceneDesc {
    d.render = RenderDesc { integrator: Integrator::Path, max_depth: depth, samples_per_pixel: spp, ..Default::default() };
    d
}

/// The camera at the centre of a closed unit sphere of material `m`, looking along -z,
/// `size` pixels square: path traced `depth` rays deep with `spp` samples.
fn inside_sphere(m: MaterialDesc, size: u32, depth: u32, spp: u32) -> SceneDesc {
    path(
        SceneDesc {
            output: OutputDesc { width: size, height: size, format: OutputFormat::Hdr, ..Default::default() },
            camera: CameraDesc { eye: [0.0; 3], target: [0.0, 0.0, -1.0], near: 0.01, fov_y: 90.0, ..Default::default() },
            materials: [("m".to_string(), m)].into(),
            objects: vec![primitive(Primitive::Sphere, "m", at([0.0; 3], 1.0))],
            ..Default::default()
        },
        depth,
        spp,
    )
}

/// A white Lambertian sphere in a uniform environment of radiance 1 vanishes: every pixel,
/// sphere or sky, is 1. (A convex surface: each path bounces once and escapes, and a white
/// Lambertian bounce weighs exactly 1, so there is no noise to allow for.)
#[test]
fn a_white_sphere_in_the_white_furnace_disappears() {
    let d = path(
        SceneDesc {
            output: OutputDesc { width: 24, height: 24, format: OutputFormat::Hdr, ..Default::default() },
            materials: [("m".to_string(), material(ShadingModel::Lambert, [1.0; 3]))].into(),
            objects: vec![primitive(Primitive::Sphere, "m", at([0.0; 3], 1.0))],
            environment: Some(EnvironmentDesc { faces: Some(uniform_faces("furnace", [255; 3])), skybox: true, ..Default::default() }),
            ..Default::default()
        },
        8,
        4,
    );
    let (px, stats) = render_desc(&d);
    let img = hdr(px);
    let worst = img.pixels().map(|p| (0..3).map(|c| (p.0[c] - 1.0).abs()).fold(0.0, f32::max)).fold(0.0, f32::max);
    let t = stats.trace.unwrap();
    println!("white furnace: worst |L - 1| {worst:.2e}; {} secondary rays", t.secondary_rays);
    assert!(t.secondary_rays > 0, "the sphere's pixels bounced");
    assert!(worst < 1e-4, "every pixel is 1: worst {worst}");
    assert!(stats.pipelines[0].starts_with("path tracing (path.env.comp"), "{:?}", stats.pipelines);
}

/// The same furnace with a coarse sphere (16 x 8 segments), where the smooth shading normals
/// and the facets' geometric normals differ most (up to about 16 degrees): cosine samples about the
/// shading normal fall below the facet, and went into the sphere, where they were lost (some
/// pixels at 31/32). Folded back above the facet (path.comp), every sample escapes with
/// weight 1: every pixel is 1. A mirror-like coarse sphere likewise.
#[test]
fn a_coarse_smooth_sphere_in_the_white_furnace_loses_no_sample() {
    let env = Some(EnvironmentDesc { faces: Some(uniform_faces("furnace-coarse", [255; 3])), skybox: true, ..Default::default() });
    let coarse = MeshDesc { primitive: Some(Primitive::Sphere), segments: 16, rings: 8, ..Default::default() };
    let white = material(ShadingModel::Lambert, [1.0; 3]);
    let mirror = MaterialDesc { environment: EnvironmentMode::Reflect, specular: [1.0; 3], ..material(ShadingModel::BlinnPhong, [0.0; 3]) };
    for (name, m) in [("lambert", white), ("mirror", mirror)] {
        let d = path(
            SceneDesc {
                output: OutputDesc { width: 32, height: 32, format: OutputFormat::Hdr, ..Default::default() },
                camera: CameraDesc { eye: [0.0, 0.8, 3.0], target: [0.0; 3], fov_y: 45.0, ..Default::default() },
                materials: [("m".to_string(), m)].into(),
                objects: vec![ObjectDesc { mesh: coarse.clone(), material: "m".into(), ..Default::default() }],
                environment: env.clone(),
                ..Default::default()
            },
            8,
            32,
        );
        let (px, stats) = render_desc(&d);
        let img = hdr(px);
        let off: Vec<f32> = img.pixels().map(|p| (0..3).map(|c| (p.0[c] - 1.0).abs()).fold(0.0, f32::max)).collect();
        let worst = off.iter().cloned().fold(0.0, f32::max);
        let lost = off.iter().filter(|e| **e > 1e-3).count();
        println!("coarse sphere ({name}) in the white furnace: worst |L - 1| {worst:.2e}, {lost} pixels off by more than 1e-3");
        assert!(stats.trace.unwrap().secondary_rays > 0);
        assert!(worst < 1e-4, "{name}: every pixel is 1: worst {worst}, {lost} pixels lose light");
    }
}

/// The camera inside a closed diffuse sphere of albedo 1/2 that emits 1/2: the radiance
/// everywhere is Le (1 + rho + rho^2 + ...) = Le / (1 - rho) = 1, less rho^16 for paths cut at
/// 16 rays. Russian roulette keeps the estimate unbiased: the image mean is within 1%. The
/// picture is the same bits with other tiles.
#[test]
fn inside_an_emitting_diffuse_sphere_the_radiance_is_the_closed_form() {
    let glow =
        MaterialDesc { model: ShadingModel::Lambert, diffuse: [0.5; 3], emissive: [0.5; 3], double_sided: true, ..Default::default() };
    let desc = |tile| {
        let mut d = inside_sphere(glow.clone(), 32, 16, 64);
        d.render.tile = tile;
        d
    };
    let img = hdr(render_desc(&desc(None)).0);
    let n = img.pixels().count() as f64;
    let mean = img.pixels().map(|p| p.0[0] as f64).sum::<f64>() / n;
    let want = 1.0 - 0.5f64.powi(16);
    let spread = (img.pixels().map(|p| (p.0[0] as f64 - mean).powi(2)).sum::<f64>() / n).sqrt();
    println!("inside the sphere: mean {mean:.5} (closed form {want:.5}), pixel spread {spread:.4}");
    assert!((mean - want).abs() < 0.01 * want, "mean {mean} against {want}");
    assert!(img.pixels().all(|p| p.0[0].is_finite() && (p.0[0] as f64 - want).abs() < 0.5), "no pixel far off");
    let tiled = hdr(render_desc(&desc(Some(8))).0);
    assert!(tiled.as_raw() == img.as_raw(), "the same bits with tiles of 8");
}

fn lit_scene() -> SceneDesc {
    SceneDesc {
        output: OutputDesc { width: 64, height: 48, format: OutputFormat::Hdr, ..Default::default() },
        camera: CameraDesc { eye: [0.0, 2.5, 6.0], target: [0.0, 0.8, 0.0], fov_y: 40.0, ..Default::default() },
        materials: [("m".to_string(), material(ShadingModel::Lambert, [0.8, 0.7, 0.6]))].into(),
        lights: vec![
            LightDesc { kind: LightKind::Directional, direction: [-0.5, -1.0, -0.4], ..Default::default() },
            LightDesc {
                kind: LightKind::Point,
                position: [2.0, 3.0, 2.0],
                intensity: 4.0,
                attenuation: [1.0, 0.0, 0.3],
                ..Default::default()
            },
        ],
        objects: vec![primitive(Primitive::Sphere, "m", at([0.0, 1.0, 0.0], 1.0)), primitive(Primitive::Plane, "m", at([0.0; 3], 4.0))],
        ..Default::default()
    }
}

/// Depth 1 is direct light only: the same picture as Whitted at depth 1 (the same lights,
/// shadow rays and Lambertian term; lights are in the rasterizer's convention, irradiance pi
/// times their colour against f = kd / pi). More depth only adds light.
#[test]
fn depth_one_is_the_whitted_picture_and_bounces_add_light() {
    let mut whitted = lit_scene();
    whitted.render = RenderDesc { integrator: Integrator::Whitted, max_depth: 1, ..Default::default() };
    let w = hdr(render_desc(&whitted).0);
    let p1 = hdr(render_desc(&path(lit_scene(), 1, 1)).0);
    let worst = w.pixels().zip(p1.pixels()).map(|(a, b)| (0..3).map(|c| (a.0[c] - b.0[c]).abs()).fold(0.0, f32::max)).fold(0.0, f32::max);
    println!("path depth 1 against Whitted depth 1: worst difference {worst:.2e}");
    assert!(worst < 1e-4, "{worst}");
    let p4 = hdr(render_desc(&path(lit_scene(), 4, 16)).0);
    let mean = |i: &image::Rgba32FImage| i.pixels().map(|p| p.0[0] as f64).sum::<f64>() / i.pixels().count() as f64;
    println!("mean red: depth 1 {:.4}, depth 4 {:.4}", mean(&p1), mean(&p4));
    assert!(mean(&p4) > mean(&p1) * 1.05, "interreflection between the sphere and the floor adds light");
}

/// `render.seed` changes the noise and nothing else: another seed, another picture of the
/// same mean; the same seed, the same bits.
#[test]
fn the_seed_changes_the_noise_only() {
    let glow =
        MaterialDesc { model: ShadingModel::Lambert, diffuse: [0.5; 3], emissive: [0.5; 3], double_sided: true, ..Default::default() };
    let render = |seed| {
        let mut d = inside_sphere(glow.clone(), 16, 16, 16);
        d.render.seed = seed;
        hdr(render_desc(&d).0)
    };
    let (a, b, c) = (render(0), render(7), render(7));
    assert!(b.as_raw() == c.as_raw(), "the same seed, the same bits");
    assert!(a.as_raw() != b.as_raw(), "another seed, other noise");
    let mean = |i: &image::Rgba32FImage| i.pixels().map(|p| p.0[0] as f64).sum::<f64>() / i.pixels().count() as f64;
    println!("means: seed 0 {:.4}, seed 7 {:.4}", mean(&a), mean(&b));
    assert!((mean(&a) - mean(&b)).abs() < 0.03, "the same estimate");
}

/// Radiance that overflows (an emitter of 3e38 inside a sphere that reflects it back) never
/// enters the picture: those samples are counted and left out, and every pixel stays finite.
#[test]
fn non_finite_samples_are_counted_and_left_out() {
    let blinding =
        MaterialDesc { model: ShadingModel::Lambert, diffuse: [0.9; 3], emissive: [3.0e38; 3], double_sided: true, ..Default::default() };
    let d = inside_sphere(blinding, 8, 4, 4);
    let (px, stats) = render_desc(&d);
    let t = stats.trace.unwrap();
    println!("{} of {} samples non-finite", t.non_finite_samples, t.primary_rays);
    assert!(t.non_finite_samples > 0, "the overflow was seen");
    assert!(hdr(px).pixels().all(|p| p.0.iter().all(|v| v.is_finite())), "no pixel holds it");
    // A scene without overflow reports none.
    let (_, ok) =
        render_desc(&path(SceneDesc { materials: [("m".to_string(), material(ShadingModel::Lambert, [0.5; 3]))].into(), ..d }, 4, 4));
    assert_eq!(ok.trace.unwrap().non_finite_samples, 0);
}

/// pbrt's integrator test: a point light at the centre of a closed diffuse sphere (radius 1,
/// albedo 1/2, inverse-square falloff). Direct light gives each wall point rho I / r^2; the
/// interreflections of a sphere's interior form a geometric series, so L = rho I / ((1 - rho)
/// r^2) = 1 (less rho^16 for the depth cap). The camera sits beside the light.
#[test]
fn a_point_light_inside_a_diffuse_sphere_gives_the_closed_form() {
    let d = path(
        SceneDesc {
            output: OutputDesc { width: 32, height: 32, format: OutputFormat::Hdr, ..Default::default() },
            camera: CameraDesc { eye: [0.0, 0.0, 0.1], target: [0.0, 0.0, -1.0], near: 0.01, fov_y: 90.0, ..Default::default() },
            materials: [("m".to_string(), material(ShadingModel::Lambert, [0.5; 3]))].into(),
            lights: vec![LightDesc {
                kind: LightKind::Point,
                position: [0.0; 3],
                intensity: 1.0,
                attenuation: [0.0, 0.0, 1.0],
                ..Default::default()
            }],
            // Finely tessellated: the facets' inset (1 - cos of half a facet's angle) is 3e-4.
            objects: vec![ObjectDesc {
                mesh: MeshDesc { primitive: Some(Primitive::Sphere), segments: 128, rings: 64, ..Default::default() },
                material: "m".into(),
                ..Default::default()
            }],
            ..Default::default()
        },
        16,
        64,
    );
    let img = hdr(render_desc(&d).0);
    let n = img.pixels().count() as f64;
    let mean = img.pixels().map(|p| p.0[0] as f64).sum::<f64>() / n;
    let want = 1.0 - 0.5f64.powi(16);
    println!("point light in a diffuse sphere: mean {mean:.5}, closed form {want:.5}");
    assert!((mean - want).abs() < 0.01 * want, "mean {mean} against {want}");
}

/// One material definition (lights.glsl's `model_lobes`): under one directional light, with
/// nothing to reflect light between surfaces, the rasterizer and the path tracer at depth 1
/// give the same picture of a sphere for every shading model that is a reflectance function.
/// (One sample a pixel is the pixel's centre, as the rasterizer shades it, and the light is a
/// delta: no noise to allow for.) Before the models were one code, path-traced Phong was
/// (n + 2) / 2 times the rasterizer's highlight, Blinn-Phong (n + 8) / 8, Ward pi, and pbr
/// differed in its geometry term and diffuse weight. Gouraud (lit per vertex) and wrap (no
/// reflectance function) are the rasterizer's own and left out.
#[test]
fn every_shading_model_looks_the_same_rasterized_and_path_traced() {
    let glossy = |model, shininess| MaterialDesc { specular: [0.5, 0.45, 0.4], shininess, ..material(model, [0.5, 0.3, 0.2]) };
    let pbr = |metallic, roughness| MaterialDesc { metallic, roughness: Some(roughness), ..material(ShadingModel::Pbr, [0.9, 0.6, 0.3]) };
    let models: Vec<(&str, MaterialDesc)> = vec![
        ("lambert", material(ShadingModel::Lambert, [0.7, 0.5, 0.3])),
        ("phong n=40", glossy(ShadingModel::Phong, 40.0)),
        ("blinn-phong n=80", glossy(ShadingModel::BlinnPhong, 80.0)),
        ("blinn-phong n=80 fresnel", MaterialDesc { fresnel: true, ..glossy(ShadingModel::BlinnPhong, 80.0) }),
        ("flat", glossy(ShadingModel::Flat, 20.0)),
        ("ward", MaterialDesc { alpha_x: 0.15, alpha_y: 0.4, ..glossy(ShadingModel::Ward, 1.0) }),
        ("pbr dielectric r=0.4", pbr(0.0, 0.4)),
        ("pbr metal r=0.25", pbr(1.0, 0.25)),
        ("pbr half-metal r=0.7", pbr(0.5, 0.7)),
    ];
    for (name, m) in models {
        let scene = |integrator| SceneDesc {
            output: OutputDesc { width: 64, height: 64, format: OutputFormat::Hdr, ..Default::default() },
            camera: CameraDesc { eye: [0.0, 0.5, 3.2], target: [0.0; 3], fov_y: 45.0, ..Default::default() },
            materials: [("m".to_string(), m.clone())].into(),
            lights: vec![LightDesc { kind: LightKind::Directional, direction: [-0.6, -0.7, -0.5], intensity: 1.5, ..Default::default() }],
            objects: vec![primitive(Primitive::Sphere, "m", at([0.0; 3], 1.0))],
            render: RenderDesc { integrator, max_depth: 1, samples_per_pixel: 1, ..Default::default() },
            ..Default::default()
        };
        let raster = hdr(render_desc(&scene(Integrator::Raster)).0);
        let traced = hdr(render_desc(&scene(Integrator::Path)).0);
        let (mut lit, mut close, mut sum_r, mut sum_p, mut worst) = (0, 0, 0.0f64, 0.0f64, 0.0f32);
        for (a, b) in raster.pixels().zip(traced.pixels()) {
            if a.0[..3].iter().chain(&b.0[..3]).all(|v| *v == 0.0) {
                continue;
            }
            lit += 1;
            let d = (0..3).map(|c| (a.0[c] - b.0[c]).abs() / (1e-2 + a.0[c].abs())).fold(0.0, f32::max);
            close += (d <= 2e-3) as usize;
            worst = worst.max(d);
            sum_r += a.0[..3].iter().map(|v| *v as f64).sum::<f64>();
            sum_p += b.0[..3].iter().map(|v| *v as f64).sum::<f64>();
        }
        println!("{name}: {close} of {lit} pixels within 0.2%, worst {worst:.2e}, path / raster over the sphere {:.5}", sum_p / sum_r);
        assert!(lit > 1500, "{name}: the sphere is in the picture ({lit} pixels)");
        // Pixels on the silhouette may be covered by one and missed by the other.
        assert!(close as f64 >= 0.98 * lit as f64, "{name}: {close} of {lit} pixels agree");
        assert!((sum_p / sum_r - 1.0).abs() < 2e-3, "{name}: path / raster {}", sum_p / sum_r);
    }
}
