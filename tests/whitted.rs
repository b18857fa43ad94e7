//! Whitted ray tracing in compute shaders, checked against what must hold: the three
//! structures agree with each other and with the CPU's traversal, a mirror shows what is
//! behind the camera, glass inverts the image behind it, total internal reflection sets in
//! at the critical angle, depth 1 matches the rasterizer, a lit plane far from the origin has
//! no acne, pictures are deterministic across tilings, and nothing raster-only is built.

mod common;

use std::path::PathBuf;

use ashlar::output::Pixels;
use ashlar::render::SceneRenderer;
use ashlar::scene::*;
use ashlar::trace::accel::Ray;
use ashlar::trace::TraceScene;
use common::*;
use glam::Vec3;

fn traced(mut desc: SceneDesc, depth: u32) -> SceneDesc {
    desc.render = RenderDesc { integrator: Integrator::Whitted, max_depth: depth, ..Default::default() };
    desc
}

fn cube_faces() -> [PathBuf; 6] {
    let d = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/data/cube");
    ["px", "nx", "py", "ny", "pz", "nz"].map(|n| d.join(format!("{n}.png")))
}

fn unlit(rgb: [f32; 3]) -> MaterialDesc {
    material(ShadingModel::Unlit, rgb)
}

fn rotated(translate: [f64; 3], scale: [f64; 3], euler: [f64; 3]) -> TransformDesc {
    TransformDesc {
        translate,
        scale: ScaleDesc::PerAxis(scale),
        rotate: Some(RotationDesc { euler: Some(euler), ..Default::default() }),
        ..Default::default()
    }
}

/// The bunny, and spheres instanced around it, under a perspective camera.
fn hit_scene(kind: Acceleration) -> SceneDesc {
    let mut d = SceneDesc {
        output: OutputDesc { width: 48, height: 40, format: OutputFormat::Hdr, ..Default::default() },
        camera: CameraDesc { eye: [0.0, 0.15, 0.45], target: [-0.02, 0.1, 0.0], fov_y: 40.0, ..Default::default() },
        materials: [("m".to_string(), unlit([1.0; 3]))].into(),
        objects: vec![obj("stanford-bunny.obj", "m", at([0.0; 3], 1.0)), {
            let mut o = primitive(Primitive::Sphere, "m", at([0.0; 3], 1.0));
            o.instances = (0..6).map(|i| at([-0.15 + 0.06 * i as f64, 0.05 + 0.02 * (i % 2) as f64, 0.05], 0.025)).collect();
            o
        }],
        ..Default::default()
    };
    d.render = RenderDesc { integrator: Integrator::Whitted, acceleration: kind, max_depth: 1, ..Default::default() };
    d
}

/// Each pixel's primary hit from the GPU: (scene instance, t) or None.
fn gpu_hits(desc: &SceneDesc) -> Vec<Option<(u32, f32)>> {
    let scene = Scene::from_desc(desc, &assets(), "hits").unwrap_or_else(|e| panic!("{e}"));
    let ctx = context();
    let mut r = SceneRenderer::hits(&ctx, &scene).unwrap_or_else(|e| panic!("{e}"));
    let px = hdr(r.render(&scene).unwrap_or_else(|e| panic!("{e}")));
    let hits = px
        .pixels()
        .map(|p| (p.0[3] > 0.0).then(|| (r.instance_of_slot(p.0[0].to_bits()).expect("a slot of the top level"), p.0[2])))
        .collect();
    drop(r);
    finish(ctx);
    hits
}

/// The compute-shader traversal of all three structures returns the same closest hit for the
/// same rays, and the BVH's agrees with the CPU twin's on rays built the same way.
#[test]
fn the_three_structures_and_the_cpu_find_the_same_hits() {
    let kinds = [Acceleration::Bvh, Acceleration::Spheres, Acceleration::Grid];
    let hits: Vec<_> = kinds.iter().map(|k| gpu_hits(&hit_scene(*k))).collect();
    let n = hits[0].len();
    let seen = hits[0].iter().filter(|h| h.is_some()).count();
    assert!(seen > n / 8, "the camera sees the scene ({seen} of {n})");
    for (k, h) in kinds.iter().zip(&hits).skip(1) {
        let same = h.iter().zip(&hits[0]).filter(|(a, b)| match (a, b) {
            (None, None) => true,
            (Some((ia, ta)), Some((ib, tb))) => ia == ib && (ta - tb).abs() <= 1e-6 * ta.abs(),
            _ => false,
        });
        assert_eq!(same.count(), n, "{k:?} against the BVH on the GPU");
    }
    // The CPU twin with the camera's rays through the pixel centres.
    let desc = hit_scene(Acceleration::Bvh);
    let scene = Scene::from_desc(&desc, &assets(), "hits").unwrap();
    let cpu = TraceScene::build(&scene, Acceleration::Bvh);
    let (w, h) = (desc.output.width, desc.output.height);
    let proj = scene.camera.projection_matrix(w as f64 / h as f64).as_dmat4();
    let inv = (proj * scene.camera.view_relative()).inverse().as_mat4();
    let mut agree = 0;
    for y in 0..h {
        for x in 0..w {
            let ndc = glam::Vec2::new((x as f32 + 0.5) / w as f32, (y as f32 + 0.5) / h as f32) * 2.0 - 1.0;
            let p = inv * glam::Vec4::new(ndc.x, ndc.y, 1.0, 1.0);
            let ray = Ray::new(Vec3::ZERO, p.truncate() / p.w).unwrap();
            let want = cpu.accel.closest(&ray, 0.0, f32::INFINITY).map(|s| (s.instance, s.hit.t));
            let got = hits[0][(y * w + x) as usize];
            agree += match (want, got) {
                (None, None) => 1,
                (Some((ia, ta)), Some((ib, tb))) => (ia == ib && (ta - tb).abs() <= 1e-4 * ta) as usize,
                _ => 0,
            };
        }
    }
    // Rays rounded differently on the two sides may pass either side of a silhouette.
    assert!(agree as f64 >= 0.995 * n as f64, "GPU and CPU agree on {agree} of {n} pixels");
}

/// An orthographic camera at a mirror ball in a six-colour environment: head on it reflects
/// the face behind the camera (+z, blue), near the top the sky face (+y, green).
#[test]
fn a_mirror_reflects_what_is_behind_the_camera() {
    let mirror = MaterialDesc {
        model: ShadingModel::Phong,
        diffuse: [0.0; 3],
        specular: [1.0; 3],
        environment: EnvironmentMode::Reflect,
        ..Default::default()
    };
    let desc = traced(
        SceneDesc {
            output: OutputDesc { width: 33, height: 33, format: OutputFormat::Hdr, ..Default::default() },
            camera: CameraDesc { projection: Projection::Orthographic, height: Some(2.5), far: Some(10.0), ..Default::default() },
            materials: [("m".to_string(), mirror)].into(),
            objects: vec![primitive(Primitive::Sphere, "m", at([0.0; 3], 1.0))],
            environment: Some(EnvironmentDesc { faces: Some(cube_faces()), skybox: false, ..Default::default() }),
            ..Default::default()
        },
        2,
    );
    let img = hdr(render_desc(&desc).0);
    let c = img.get_pixel(16, 16).0;
    assert!(c[2] > 0.99 && c[0] < 0.01 && c[1] < 0.01, "{c:?}");
    let top = img.get_pixel(16, 5).0;
    assert!(top[1] > 0.99 && top[2] < 0.01, "{top:?}");
    // Depth 1 has no reflection: the black ball (no lights, no diffuse).
    let flat = hdr(render_desc(&SceneDesc { render: RenderDesc { max_depth: 1, ..desc.render.clone() }, ..desc }).0);
    assert!(flat.get_pixel(16, 16).0[..3].iter().all(|v| *v < 1e-6));
}

/// A wall behind a glass ball, green above and red below: through the ball's middle the
/// image is upside down.
#[test]
fn a_glass_sphere_inverts_the_image_behind_it() {
    let glass = MaterialDesc {
        model: ShadingModel::Phong,
        diffuse: [1.0; 3],
        specular: [0.0; 3],
        environment: EnvironmentMode::Refract,
        ior: 1.5,
        ..Default::default()
    };
    let wall = |rgb, y| {
        primitive(Primitive::Plane, if rgb == 0 { "green" } else { "red" }, rotated([0.0, y, -4.0], [6.0, 1.0, 3.0], [90.0, 0.0, 0.0]))
    };
    let desc = traced(
        SceneDesc {
            output: OutputDesc { width: 41, height: 41, format: OutputFormat::Hdr, ..Default::default() },
            camera: CameraDesc { eye: [0.0, 0.0, 6.0], target: [0.0; 3], fov_y: 30.0, ..Default::default() },
            materials: [
                ("glass".to_string(), glass),
                ("green".to_string(), unlit([0.0, 1.0, 0.0])),
                ("red".to_string(), unlit([1.0, 0.0, 0.0])),
            ]
            .into(),
            objects: vec![primitive(Primitive::Sphere, "glass", at([0.0; 3], 1.0)), wall(0, 3.0), wall(1, -3.0)],
            ..Default::default()
        },
        4,
    );
    let img = hdr(render_desc(&desc).0);
    let px = |x, y| img.get_pixel(x, y).0;
    // Outside the ball (its edge is about 8 pixels from the centre): upright.
    assert!(px(20, 2)[1] > 0.9 && px(20, 38)[0] > 0.9, "above {:?}, below {:?}", px(20, 2), px(20, 38));
    // Through it, near the middle: inverted.
    assert!(px(20, 17)[0] > 0.9 && px(20, 17)[1] < 0.1, "just above the centre sees red: {:?}", px(20, 17));
    assert!(px(20, 23)[1] > 0.9 && px(20, 23)[0] < 0.1, "just below sees green: {:?}", px(20, 23));
}

/// A right-angled glass prism: light entering its front face meets the hypotenuse at 45
/// degrees. Total internal reflection sets in where sin 45 = 1/n, n = sqrt 2: just below,
/// the camera sees through to the wall behind (green); just above, the wall to the side (red).
#[test]
fn total_internal_reflection_sets_in_at_the_critical_angle() {
    let dir = common::out_dir();
    std::fs::create_dir_all(&dir).unwrap();
    let prism = dir.join("prism.obj");
    // Cross-section in x-z: A(-1, 1), B(1, 1), C(1, -1); extruded along y.
    // Flat faces: each with its own normal (averaged vertex normals would bend the rays).
    let text = "v -1 -1 1\nv 1 -1 1\nv 1 -1 -1\nv -1 1 1\nv 1 1 1\nv 1 1 -1\n\
                vn 0 0 1\nvn 1 0 0\nvn -0.70710678 0 -0.70710678\nvn 0 -1 0\nvn 0 1 0\n\
                f 1//1 2//1 5//1\nf 1//1 5//1 4//1\nf 2//2 3//2 6//2\nf 2//2 6//2 5//2\n\
                f 3//3 1//3 4//3\nf 3//3 4//3 6//3\nf 1//4 3//4 2//4\nf 4//5 5//5 6//5\n";
    std::fs::write(&prism, text).unwrap();
    let see = |ior: f32| {
        let glass = MaterialDesc {
            model: ShadingModel::Phong,
            diffuse: [1.0; 3],
            specular: [0.0; 3],
            environment: EnvironmentMode::Refract,
            ior,
            ..Default::default()
        };
        let desc = traced(
            SceneDesc {
                output: OutputDesc { width: 9, height: 9, format: OutputFormat::Hdr, ..Default::default() },
                camera: CameraDesc {
                    projection: Projection::Orthographic,
                    eye: [0.4, 0.0, 5.0],
                    target: [0.4, 0.0, 0.0],
                    height: Some(0.4),
                    far: Some(50.0),
                    ..Default::default()
                },
                materials: [
                    ("glass".to_string(), glass),
                    ("green".to_string(), unlit([0.0, 1.0, 0.0])),
                    ("red".to_string(), unlit([1.0, 0.0, 0.0])),
                ]
                .into(),
                objects: vec![
                    obj(prism.to_str().unwrap(), "glass", at([0.0; 3], 1.0)),
                    primitive(Primitive::Plane, "green", rotated([0.0, 0.0, -8.0], [20.0, 1.0, 20.0], [90.0, 0.0, 0.0])),
                    primitive(Primitive::Plane, "red", rotated([8.0, 0.0, 0.0], [20.0, 1.0, 20.0], [0.0, 0.0, 90.0])),
                ],
                ..Default::default()
            },
            6,
        );
        hdr(render_desc(&desc).0).get_pixel(4, 4).0
    };
    let below = see(1.40);
    let above = see(1.43);
    assert!(below[1] > 0.9 && below[0] < 0.1, "n = 1.40 < sqrt 2 transmits: {below:?}");
    assert!(above[0] > 0.9 && above[1] < 0.1, "n = 1.43 > sqrt 2 reflects totally: {above:?}");
}

fn diffuse_scene(floor: bool, shadow: bool) -> SceneDesc {
    let mut objects = vec![primitive(Primitive::Sphere, "m", at([0.0, 1.0, 0.0], 1.0))];
    if floor {
        objects.push(primitive(Primitive::Plane, "m", at([0.0; 3], 4.0)));
    }
    SceneDesc {
        output: OutputDesc { width: 96, height: 72, format: OutputFormat::Hdr, ..Default::default() },
        camera: CameraDesc { eye: [0.0, 2.5, 6.0], target: [0.0, 0.8, 0.0], fov_y: 40.0, ..Default::default() },
        materials: [("m".to_string(), material(ShadingModel::Lambert, [0.8, 0.7, 0.6]))].into(),
        lights: vec![
            LightDesc { kind: LightKind::Ambient, intensity: 0.1, ..Default::default() },
            LightDesc { kind: LightKind::Directional, direction: [-0.5, -1.0, -0.4], shadow, ..Default::default() },
        ],
        objects,
        ..Default::default()
    }
}

/// With nothing to cast a shadow, depth 1 and the rasterizer agree to rounding: the same
/// camera, pixel centres and shading code. With a floor, they differ in the shadows only
/// (hard ray-traced ones against filtered shadow maps): the FLIP error is printed and bounded.
#[test]
fn depth_one_matches_the_rasterizer_on_a_diffuse_scene() {
    let raster = hdr(render_desc(&diffuse_scene(false, false)).0);
    let ray = hdr(render_desc(&traced(diffuse_scene(false, false), 1)).0);
    let n = raster.pixels().count();
    let close = raster.pixels().zip(ray.pixels()).filter(|(a, b)| (0..3).all(|c| (a.0[c] - b.0[c]).abs() <= 2e-3)).count();
    println!("sphere alone: {close} of {n} pixels within 2e-3");
    // Pixels on the silhouette may be covered by one and missed by the other.
    assert!(close as f64 >= 0.99 * n as f64, "{close} of {n}");
    let ldr = |i: &image::Rgba32FImage| ashlar::output::encode(i, Tonemap::None, 1.0, Encoding::Srgb);
    let raster = ldr(&hdr(render_desc(&diffuse_scene(true, true)).0));
    let ray = ldr(&hdr(render_desc(&traced(diffuse_scene(true, false), 1)).0));
    let m = ashlar_harness::metrics::measure(&ray, &raster).unwrap();
    println!("with a floor and shadows: mean FLIP {:.4}, p99 {:.4}", m.flip_mean, m.flip_p99);
    assert!(m.flip_mean < 0.05, "mean FLIP {}", m.flip_mean);
}

/// The same scene at the origin and moved by 1e7 (camera too). A floor alone under a
/// directional light: every floor pixel is the closed form, none darkened by its own shadow
/// rays (no acne). With a sphere over it: its shadow is there (no leak). The two placements
/// give the same picture.
#[test]
fn a_scene_moved_by_1e7_has_no_acne_and_no_leaks() {
    let place = |offset: f64, sphere: bool| {
        let mut d = traced(diffuse_scene(true, false), 2);
        if !sphere {
            d.objects.remove(0);
        }
        d.output.width = 64;
        d.output.height = 48;
        for c in [&mut d.camera.eye, &mut d.camera.target] {
            c[0] += offset;
            c[2] += offset;
        }
        for o in &mut d.objects {
            o.transform.translate[0] += offset;
            o.transform.translate[2] += offset;
        }
        hdr(render_desc(&d).0)
    };
    // Lambert: kd (ambient + E cos theta) on the floor (normal +y), L = (0.5, 1, 0.4) normalized.
    let l = Vec3::new(0.5, 1.0, 0.4).normalize();
    let (lit, dark) = (0.8 * (0.1 + l.y), 0.8 * 0.1);
    let count = |img: &image::Rgba32FImage, v: f32| img.pixels().filter(|p| (p.0[0] - v).abs() < 1e-4).count();
    for offset in [0.0, 1e7] {
        let floor = place(offset, false);
        let background = floor.pixels().filter(|p| p.0[0] == 0.0).count();
        let n = floor.pixels().count();
        assert_eq!(
            count(&floor, lit) + background,
            n,
            "offset {offset}: every floor pixel is lit ({} of {})",
            count(&floor, lit),
            n - background
        );
        assert!(n - background > 1000);
        let with_sphere = place(offset, true);
        let shadowed = count(&with_sphere, dark);
        println!("offset {offset}: {} lit floor pixels alone; {shadowed} in the sphere's shadow", n - background);
        assert!(shadowed > 40, "offset {offset}: the sphere's shadow is there ({shadowed} pixels)");
    }
    let (near, far) = (place(0.0, true), place(1e7, true));
    let differ = near.pixels().zip(far.pixels()).filter(|(a, b)| (0..3).any(|c| (a.0[c] - b.0[c]).abs() > 1e-4)).count();
    assert!(differ <= near.pixels().count() / 100, "{differ} pixels differ between the origin and 1e7");
}

/// The same picture bit for bit, twice and with other tile sizes, with jittered samples.
#[test]
fn pictures_are_deterministic_across_runs_and_tilings() {
    let mut d = traced(diffuse_scene(true, false), 3);
    d.output.width = 40;
    d.output.height = 30;
    d.render.samples_per_pixel = 4;
    d.render.filter = PixelFilter::Gaussian;
    let run = |tile| {
        let mut d = d.clone();
        d.render.tile = Some(tile);
        let (px, stats) = render_desc(&d);
        (hdr(px), stats)
    };
    let (a, sa) = run(8);
    let (b, _) = run(8);
    let (c, sc) = run(64);
    assert!(a.as_raw() == b.as_raw() && a.as_raw() == c.as_raw(), "tiles of 8 twice and 64 give the same bits");
    assert_eq!((sa.trace.as_ref().unwrap().tiles, sc.trace.as_ref().unwrap().tiles), (20, 1));
    let t = sa.trace.unwrap();
    assert_eq!(t.primary_rays, 40 * 30 * 4);
    assert!(t.shadow_rays > 0 && t.nodes_per_ray > 1.0 && t.max_nodes_per_ray as f64 >= t.nodes_per_ray);
}

/// A traced scene builds one compute pipeline and no raster work; a rasterized one no trace
/// buffers; the statistics say so.
#[test]
fn each_integrator_builds_only_its_own_work() {
    let (_, s) = render_desc(&traced(diffuse_scene(true, true), 2));
    assert_eq!(s.pipelines.len(), 1, "{:?}", s.pipelines);
    assert!(s.pipelines[0].starts_with("whitted ray tracing (whitted.comp"), "{:?}", s.pipelines);
    assert!(!s.passes.iter().any(|p| p.contains("shadow") || p == "opaque"), "{:?}", s.passes);
    assert!(
        !s.resources.iter().any(|(n, _)| n.contains("target") || n.contains("shadow") || n.contains("environment")),
        "{:?}",
        s.resources
    );
    assert!(!s.resources.iter().any(|(n, _)| n.contains("grid")), "no grid for a BVH scene");
    // The traced frame is a graph too: reset, the tiles (split into submissions), the copies.
    let names: Vec<&str> = s.graph.iter().map(|l| l.split(':').next().unwrap()).collect();
    assert_eq!(names, ["reset sums", "trace tiles (whitted.comp) [split]", "copy to host"], "{:?}", s.graph);
    assert!(s.graph[1].contains("storage_read lights") && s.graph[1].contains("uniform frame uniforms"), "{:?}", s.graph);
    assert!(s.barriers_per_frame > 0);
    let (_, s) = render_desc(&diffuse_scene(true, true));
    assert!(!s.resources.iter().any(|(n, _)| n.contains("trace")) && s.trace.is_none());
    let mut g = traced(diffuse_scene(true, false), 1);
    g.render.acceleration = Acceleration::Grid;
    let (_, s) = render_desc(&g);
    assert!(s.pipelines[0].contains("whitted.grid.comp") && s.resources.iter().any(|(n, _)| n == "trace grid cells"));
}

#[test]
fn bad_render_settings_name_the_key() {
    let err = |d: SceneDesc| Scene::from_desc(&d, &assets(), "t.toml").err().map(|e| e.to_string()).unwrap_or_default();
    let base = traced(diffuse_scene(false, false), 2);
    let with = |f: &dyn Fn(&mut RenderDesc)| {
        let mut d = base.clone();
        f(&mut d.render);
        err(d)
    };
    assert!(with(&|r| r.samples_per_pixel = 0).contains("render.samples_per_pixel"));
    assert!(with(&|r| r.samples_per_pixel = 2_000_000).contains("1..=1048576"));
    assert!(with(&|r| r.target_error = Some(0.01)).contains("render.target_error"));
    assert!(with(&|r| r.max_depth = 0).contains("render.max_depth"));
    assert!(with(&|r| r.max_depth = 1000).contains("1..=16"));
    assert!(with(&|r| r.tile = Some(3)).contains("render.tile"));
    assert!(err(SceneDesc { objects: vec![], ..base.clone() }).contains("objects: the scene has no geometry"));
    let mut glass = base.clone();
    glass.materials.get_mut("m").unwrap().ior = f32::NAN;
    glass.materials.get_mut("m").unwrap().environment = EnvironmentMode::Refract;
    assert!(err(glass).contains("materials.m.ior"));
    let toml = "[render]\nintegrator = \"photon\"\n";
    let e = toml::from_str::<SceneDesc>(toml).unwrap_err().to_string();
    assert!(e.contains("photon") && e.contains("whitted"), "{e}");
    let toml = "[render]\nacceleration = \"kd\"\n";
    let e = toml::from_str::<SceneDesc>(toml).unwrap_err().to_string();
    assert!(e.contains("kd") && e.contains("grid"), "{e}");
}

/// The demo scene, small: a regression guard (the properties above say it is right).
#[test]
fn the_whitted_scene_matches_its_golden() {
    let (px, stats) = render_desc(&scene_file("whitted.toml", 160, 120));
    let t = stats.trace.expect("traced");
    assert!(t.secondary_rays > 0 && t.shadow_rays > t.primary_rays, "{t}");
    assert_golden("whitted", &ldr(px));
}

/// An orthographic view straight down at an unlit checkerboard: each pixel must converge to
/// its integral over the filter's support, computed on the CPU from the same checker
/// function (`scene::procedural`) on a 192 x 192 grid per pixel. The error falls with the
/// samples, for the box and the Gaussian filter, up to 4096 samples.
#[test]
fn many_samples_converge_to_the_pixel_integral() {
    let n = 8u32;
    let scale = 2.3f32;
    let expected = |px: u32, py: u32, filter: PixelFilter| {
        let (support, grid) = if filter == PixelFilter::Gaussian { (3.0f32, 192) } else { (1.0, 192) };
        let (mut sum, mut weights) = (0.0f64, 0.0f64);
        for j in 0..grid {
            for i in 0..grid {
                let o = (glam::Vec2::new(i as f32 + 0.5, j as f32 + 0.5) / grid as f32 - 0.5) * support;
                let w = if filter == PixelFilter::Gaussian { (-2.0 * o.length_squared()).exp() } else { 1.0 };
                let x = -1.0 + (px as f32 + 0.5 + o.x) / n as f32 * 2.0;
                let z = -1.0 + (py as f32 + 0.5 + o.y) / n as f32 * 2.0;
                // The checker is symmetric under x -> -x and z -> -z: the image's orientation does not matter.
                // Object space: the plane is scaled by 2.
                let q = Vec3::new(x, 0.0, z) * 0.5 * scale;
                let t = ashlar::scene::procedural::filtered_checker(q, Vec3::splat(q.length().max(1.0) * 1e-4));
                sum += (w * (1.0 - t)) as f64;
                weights += w as f64;
            }
        }
        (sum / weights) as f32
    };
    for filter in [PixelFilter::Box, PixelFilter::Gaussian] {
        let mut errors = Vec::new();
        for spp in [16, 256, 4096] {
            let checker = MaterialDesc {
                procedural: Some(ProceduralDesc {
                    kind: procedural::ProceduralKind::Checker,
                    scale,
                    colors: [[1.0; 3], [0.0; 3]],
                    ..Default::default()
                }),
                ..unlit([1.0; 3])
            };
            let mut d = traced(
                SceneDesc {
                    output: OutputDesc { width: n, height: n, format: OutputFormat::Hdr, ..Default::default() },
                    camera: CameraDesc {
                        projection: Projection::Orthographic,
                        eye: [0.0, 5.0, 0.0],
                        target: [0.0; 3],
                        up: [0.0, 0.0, -1.0],
                        height: Some(2.0),
                        far: Some(20.0),
                        ..Default::default()
                    },
                    materials: [("m".to_string(), checker)].into(),
                    objects: vec![primitive(Primitive::Plane, "m", at([0.0; 3], 2.0))],
                    ..Default::default()
                },
                1,
            );
            d.render.samples_per_pixel = spp;
            d.render.filter = filter;
            let img = hdr(render_desc(&d).0);
            let (mut mean, mut most) = (0.0f32, 0.0f32);
            for (x, y, p) in img.enumerate_pixels() {
                let e = (p.0[0] - expected(x, y, filter)).abs();
                mean += e / (n * n) as f32;
                most = most.max(e);
            }
            println!("{filter:?}, {spp} samples: mean error {mean:.4}, max {most:.4}");
            errors.push((mean, most));
        }
        assert!(errors[2].0 < 0.005 && errors[2].1 < 0.02, "{filter:?}: 4096 samples converge ({:?})", errors[2]);
        assert!(errors[2].0 < errors[0].0, "{filter:?}: the error falls with samples ({errors:?})");
    }
}

/// Incoherent rays (random origins and directions, the kind diffuse bounces make) through
/// the bunny and instanced spheres: the GPU's closest and any hits against the CPU twin's,
/// for every structure.
#[test]
fn gpu_ray_queries_match_the_cpu_twin_on_incoherent_rays() {
    use ashlar::trace::{QueryRay, RayQuery};
    let mut state = 0x2545_f491_4f6c_dd1du64;
    let mut next = || {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        (state >> 40) as f32 / (1u64 << 24) as f32
    };
    let ctx = context();
    for kind in [Acceleration::Bvh, Acceleration::Spheres, Acceleration::Grid] {
        let scene = Scene::from_desc(&hit_scene(kind), &assets(), "rays").unwrap_or_else(|e| panic!("{e}"));
        let mut q = RayQuery::new(&ctx, &scene).unwrap_or_else(|e| panic!("{e}"));
        // Camera-relative: the scene sits about 0.47 in front of the eye.
        let center = Vec3::new(-0.02, -0.05, -0.45);
        let rays: Vec<QueryRay> = (0..20_000)
            .map(|_| {
                let o = center + Vec3::new(next() - 0.5, next() - 0.5, next() - 0.5) * 0.3;
                let d = Vec3::new(next() - 0.5, next() - 0.5, next() - 0.5);
                QueryRay::new(o, if d.length() > 1e-3 { d } else { Vec3::X }, 0.0, f32::INFINITY)
            })
            .collect();
        let (closest, _) = q.trace(&rays, false).unwrap_or_else(|e| panic!("{e}"));
        let (any, _) = q.trace(&rays, true).unwrap_or_else(|e| panic!("{e}"));
        let (mut same, mut hits) = (0, 0);
        for (i, r) in rays.iter().enumerate() {
            let ray = Ray::new(Vec3::from(r.origin), Vec3::from(r.dir)).unwrap();
            let want = q.traced().accel.closest(&ray, 0.0, f32::INFINITY).map(|h| (h.instance, h.hit.t));
            let got = closest[i].map(|h| (h.instance, h.t));
            hits += want.is_some() as usize;
            same += match (want, got) {
                (None, None) => 1,
                (Some((a, ta)), Some((b, tb))) => (a == b && (ta - tb).abs() <= 1e-5 * ta.max(1e-3)) as usize,
                _ => 0,
            };
            assert_eq!(any[i].is_some(), closest[i].is_some(), "{kind:?}, ray {i}: any hit against closest hit");
        }
        println!("{kind:?}: {same} of {} rays agree, {hits} hit", rays.len());
        assert!(hits > 2000, "{kind:?}: enough rays hit ({hits})");
        assert!(same as f64 >= 0.999 * rays.len() as f64, "{kind:?}: {same} of {} agree", rays.len());
    }
    finish(ctx);
}

/// 10^6 rays from inside a closed sphere and a closed cube, a quarter of them aimed exactly at
/// vertices, traced on the GPU through every structure: none escapes.
#[test]
fn a_million_rays_from_inside_closed_meshes_never_escape_on_the_gpu() {
    use ashlar::trace::{QueryRay, RayQuery};
    let ctx = context();
    for (name, p) in [("sphere", Primitive::Sphere), ("cube", Primitive::Cube)] {
        for kind in [Acceleration::Bvh, Acceleration::Spheres, Acceleration::Grid] {
            let mut d = traced(
                SceneDesc {
                    materials: [("m".to_string(), unlit([1.0; 3]))].into(),
                    objects: vec![primitive(p, "m", at([0.0; 3], 1.0))],
                    camera: CameraDesc { eye: [0.0; 3], target: [0.0, 0.0, -1.0], ..Default::default() },
                    ..Default::default()
                },
                1,
            );
            d.render.acceleration = kind;
            let scene = Scene::from_desc(&d, &assets(), "inside").unwrap_or_else(|e| panic!("{e}"));
            let mesh = &scene.meshes[0];
            let mut q = RayQuery::new(&ctx, &scene).unwrap_or_else(|e| panic!("{e}"));
            let mut state = 0x9e37_79b9_7f4a_7c15u64;
            let mut next = || {
                state ^= state << 13;
                state ^= state >> 7;
                state ^= state << 17;
                (state >> 40) as f32 / (1u64 << 24) as f32 - 0.5
            };
            let rays: Vec<QueryRay> = (0..1_000_000)
                .map(|i| {
                    let o = Vec3::new(next(), next(), next()) * 0.6;
                    let d = if i % 4 == 0 {
                        Vec3::from(mesh.positions[(i / 4) % mesh.positions.len()]) - o
                    } else {
                        Vec3::new(next(), next(), next())
                    };
                    QueryRay::new(o, if d.length() > 1e-4 { d } else { Vec3::Z }, 0.0, f32::INFINITY)
                })
                .collect();
            let (hits, _) = q.trace(&rays, false).unwrap_or_else(|e| panic!("{e}"));
            let escaped = hits.iter().filter(|h| h.is_none()).count();
            assert_eq!(escaped, 0, "{name}, {kind:?}: {escaped} of {} rays escaped", rays.len());
        }
    }
    finish(ctx);
}

/// A thousand bunnies cost one bunny's structure and a top level of a thousand leaves.
#[test]
fn instancing_costs_one_structure_per_mesh() {
    let one = |n: usize| {
        let mut o = obj("stanford-bunny.obj", "m", at([0.0; 3], 1.0));
        o.instances = (0..n).map(|i| at([(i % 40) as f64 * 0.3, 0.0, (i / 40) as f64 * -0.3], 1.0)).collect();
        let d = traced(SceneDesc { materials: [("m".to_string(), unlit([1.0; 3]))].into(), objects: vec![o], ..Default::default() }, 1);
        let scene = Scene::from_desc(&d, &assets(), "bunnies").unwrap_or_else(|e| panic!("{e}"));
        TraceScene::build(&scene, Acceleration::Bvh)
    };
    let (single, many) = (one(1), one(1000));
    assert_eq!(single.triangle_count(), many.triangle_count(), "the bunny's triangles once");
    let extra = many.structure_bytes() - single.structure_bytes();
    println!("1 bunny: {} bytes of structure; 1000 bunnies: {} more", single.structure_bytes(), extra);
    assert!(extra <= 2000 * 32, "only the top level grows: {extra} bytes");
}

/// A frame whose pixels do not fit a storage buffer is an error naming the limit.
#[test]
fn a_frame_too_large_for_a_storage_buffer_is_an_error_naming_the_limit() {
    let mut d = traced(diffuse_scene(false, false), 1);
    d.output.width = 4096;
    d.output.height = 4096;
    let scene = Scene::from_desc(&d, &assets(), "big.toml").unwrap();
    let ctx = context();
    let e = SceneRenderer::new(&ctx, &scene).err().map(|e| e.to_string()).unwrap_or_default();
    assert!(e.contains("big.toml: output:") && e.contains("maxStorageBufferRange"), "{e}");
    finish(ctx);
}

/// The Fresnel term: a glass ball in a six-colour environment, exact against Schlick. Head on
/// both reflect F0 = ((n - 1) / (n + 1))^2 = 0.04 and agree; towards the rim they part.
#[test]
fn schlick_agrees_with_the_exact_fresnel_term_head_on_only() {
    let glass = MaterialDesc {
        model: ShadingModel::Phong,
        diffuse: [1.0; 3],
        specular: [0.0; 3],
        environment: EnvironmentMode::Fresnel,
        ior: 1.5,
        ..Default::default()
    };
    let render = |fresnel| {
        let mut d = traced(
            SceneDesc {
                output: OutputDesc { width: 33, height: 33, format: OutputFormat::Hdr, ..Default::default() },
                camera: CameraDesc { projection: Projection::Orthographic, height: Some(2.5), far: Some(10.0), ..Default::default() },
                materials: [("m".to_string(), glass.clone())].into(),
                objects: vec![primitive(Primitive::Sphere, "m", TransformDesc { scale: ScaleDesc::Uniform(1.0), ..Default::default() })],
                environment: Some(EnvironmentDesc { faces: Some(cube_faces()), skybox: false, ..Default::default() }),
                ..Default::default()
            },
            6,
        );
        d.render.fresnel = fresnel;
        hdr(render_desc(&d).0)
    };
    let (exact, schlick) = (render(FresnelTerm::Exact), render(FresnelTerm::Schlick));
    let c = |img: &image::Rgba32FImage, x, y| img.get_pixel(x, y).0;
    let centre = (0..3).map(|k| (c(&exact, 16, 16)[k] - c(&schlick, 16, 16)[k]).abs()).fold(0.0, f32::max);
    let rim =
        exact.pixels().zip(schlick.pixels()).map(|(a, b)| (0..3).map(|k| (a.0[k] - b.0[k]).abs()).fold(0.0, f32::max)).fold(0.0, f32::max);
    println!("exact against Schlick: {centre:.2e} head on, up to {rim:.3} towards the rim");
    assert!(centre < 2e-3, "head on: {centre}");
    assert!(rim > 1e-2, "towards the rim the two terms differ: {rim}");
}

/// An orbit of ray-traced frames through `render_sequence` (sink on worker threads) gives the
/// frames one-by-one rendering gives: the instances and top level follow the moving eye, and
/// a frame whose eye did not move keeps them.
#[test]
fn a_ray_traced_orbit_renders_as_a_sequence() {
    use ashlar::render::{render_sequence, SequenceOptions};
    use std::sync::Mutex;
    let orbit = |i: usize| {
        let a = i as f64 * 0.7;
        CameraDesc { eye: [5.0 * a.sin(), 2.5, 5.0 * a.cos()], target: [0.0, 0.8, 0.0], fov_y: 40.0, ..Default::default() }
    };
    let mut d = traced(diffuse_scene(true, false), 2);
    d.output.width = 48;
    d.output.height = 36;
    d.output.format = OutputFormat::Srgb8;
    let ctx = context();
    let mut scene = Scene::from_desc(&d, &assets(), "orbit").unwrap();
    let mut one_by_one = Vec::new();
    {
        let mut r = SceneRenderer::new(&ctx, &scene).unwrap();
        for i in 0..4 {
            scene.set_camera(&orbit(i)).unwrap();
            one_by_one.push(ldr(r.render(&scene).unwrap()));
            assert!(r.stats().trace.as_ref().unwrap().top_level_rebuilt, "the eye moved: frame {i}");
        }
        r.render(&scene).unwrap();
        assert!(!r.stats().trace.as_ref().unwrap().top_level_rebuilt, "the same eye keeps the top level");
    }
    let got = Mutex::new(Vec::new());
    let mut r = SceneRenderer::new(&ctx, &scene).unwrap();
    let options = SequenceOptions { workers: 2, depth: 2, in_flight: 2 };
    render_sequence(
        &mut r,
        &mut scene,
        4,
        options,
        |i, s| s.set_camera(&orbit(i)),
        |i, px| {
            let Pixels::Ldr(img) = px else { panic!("8-bit output") };
            got.lock().unwrap().push((i, img.clone()));
            Ok(())
        },
    )
    .unwrap_or_else(|e| panic!("{e}"));
    let mut got = got.into_inner().unwrap();
    got.sort_by_key(|(i, _)| *i);
    assert_eq!(got.len(), 4);
    for (i, img) in got {
        assert!(img.as_raw() == one_by_one[i].as_raw(), "frame {i} differs from one-by-one rendering");
    }
    drop(r);
    finish(ctx);
}

/// A coarse smooth sphere (16 x 8 segments, radius 1) seen through an orthographic camera
/// from +z, lit by one directional light from `light` (no ambient), Whitted at depth 1;
/// `wall`: a 1e-3-thick wall in the plane x = `wall` cutting through it. Returns the scene
/// and the view's centre and height.
fn terminator_scene(light: [f64; 3], wall: Option<f64>, centre: [f64; 2], height: f64) -> SceneDesc {
    let sphere = MeshDesc { primitive: Some(Primitive::Sphere), segments: 16, rings: 8, ..Default::default() };
    let mut objects = vec![ObjectDesc { mesh: sphere, material: "m".into(), ..Default::default() }];
    if let Some(x) = wall {
        objects.push(primitive(Primitive::Cube, "m", rotated([x, 0.0, 0.0], [0.0005, 2.0, 2.0], [0.0; 3])));
    }
    traced(
        SceneDesc {
            output: OutputDesc {
                width: 96,
                height: 96,
                format: OutputFormat::Hdr,
                background: vec![0.0, 0.0, 0.0, 0.0],
                ..Default::default()
            },
            camera: CameraDesc {
                projection: Projection::Orthographic,
                eye: [centre[0], centre[1], 5.0],
                target: [centre[0], centre[1], 0.0],
                height: Some(height),
                far: Some(20.0),
                ..Default::default()
            },
            materials: [("m".to_string(), material(ShadingModel::Lambert, [1.0; 3]))].into(),
            lights: vec![LightDesc { kind: LightKind::Directional, direction: light.map(|c| -c), ..Default::default() }],
            objects,
            ..Default::default()
        },
        1,
    )
}

/// Per pixel of `d`'s 96 x 96 view, the CPU's closed form on the sphere (object 0): the
/// pixel centre's ray down -z meets a facet; the Lambert term of the light with the
/// interpolated normal there, kd max(0, n.l), is what the shaders evaluate. `None` off the
/// sphere or within 1e-3 of a facet's edge (where f32 and f64 may pick another facet).
fn terminator_closed_form(d: &SceneDesc, scene: &Scene) -> Vec<Option<(f64, glam::DVec3)>> {
    use glam::DVec3;
    let map = scene.camera.pixel_map(96, 96);
    let c = map(DVec3::ZERO);
    let (sx, sy) = (map(DVec3::X).x - c.x, map(DVec3::Y).y - c.y);
    let l = -DVec3::from(d.lights[0].direction).normalize();
    let mesh = &scene.meshes[scene.objects[0].mesh];
    let v = |k: u32| DVec3::from(mesh.positions[k as usize].map(f64::from));
    let n = |k: u32| DVec3::from(mesh.normals[k as usize].map(f64::from));
    let mut out = Vec::new();
    for j in 0..96 {
        for i in 0..96 {
            let o = DVec3::new((i as f64 + 0.5 - c.x) / sx, (j as f64 + 0.5 - c.y) / sy, 10.0);
            let dir = DVec3::NEG_Z;
            let mut best: Option<(f64, DVec3, f64)> = None;
            for t in mesh.indices.chunks_exact(3) {
                let (a, b, cc) = (v(t[0]), v(t[1]), v(t[2]));
                let (e1, e2) = (b - a, cc - a);
                let p = dir.cross(e2);
                let det = e1.dot(p);
                if det.abs() < 1e-12 {
                    continue;
                }
                let s = o - a;
                let u = s.dot(p) / det;
                let q = s.cross(e1);
                let w = dir.dot(q) / det;
                let dist = e2.dot(q) / det;
                if u < 0.0 || w < 0.0 || u + w > 1.0 || dist <= 0.0 || best.is_some_and(|b| b.0 <= dist) {
                    continue;
                }
                let ns = (n(t[0]) * (1.0 - u - w) + n(t[1]) * u + n(t[2]) * w).normalize();
                let edge = u.min(w).min(1.0 - u - w);
                best = Some((dist, ns, edge));
            }
            out.push(best.filter(|b| b.2 > 1e-3).map(|(dist, ns, _)| (ns.dot(l).max(0.0), o + dir * dist)));
        }
    }
    out
}

/// The shadow terminator: on the coarse sphere under a light from the side, shadow rays from
/// the facets hit their neighbours where n.l is small but positive, and those pixels were
/// black (96 of them with the first light, where the closed form is up to 0.165). With the
/// shading point lifted onto the vertices' tangent planes (Hanika 2021) every pixel is the
/// closed form within 1e-3 (measured: 8e-7), and none that the closed form lights is black.
#[test]
fn the_shadow_terminator_of_a_coarse_sphere_is_the_closed_form() {
    for light in [[1.0, 0.3, 0.4], [0.2, -1.0, 0.5], [-0.6, 0.1, 0.15]] {
        let d = terminator_scene(light, None, [0.0, 0.0], 2.4);
        let scene = Scene::from_desc(&d, &assets(), "terminator").unwrap();
        let want = terminator_closed_form(&d, &scene);
        let img = hdr(render_desc(&d).0);
        let (mut worst, mut black, mut compared) = (0.0f64, 0, 0);
        for (k, w) in want.iter().enumerate() {
            let (Some((w, _)), px) = (w, img.get_pixel(k as u32 % 96, k as u32 / 96).0) else { continue };
            if px[3] < 1.0 {
                continue;
            }
            compared += 1;
            worst = worst.max((px[0] as f64 - w).abs());
            if *w > 1e-5 && px[0] == 0.0 {
                black += 1;
            }
        }
        println!("terminator, light from {light:?}: {compared} pixels, worst |L - closed form| {worst:.2e}, {black} black where lit");
        assert!(compared > 3000, "{compared}");
        assert!(black == 0 && worst < 1e-3, "light from {light:?}: worst {worst}, {black} black pixels where the closed form lights");
    }
}

/// The lift must not carry a shadow ray through a thin wall: a wall 1e-3 thick cuts the coarse
/// sphere at x = 0.7, the light beyond it on +x. There the lift, along the vertex normals,
/// leans towards +x by about 0.7 of its length (up to 0.03), across the wall for points
/// within about 0.02 of it. Every sphere pixel behind the wall (x below it by more than a
/// pixel) is black, however close to it; in front of it the closed form. The view is zoomed
/// onto the wall (a pixel is 0.004). Without the check of the segment from the hit to the
/// lifted point, 472 of the 4,491 pixels behind the wall were lit.
#[test]
fn the_lifted_shading_point_does_not_leak_through_a_thin_wall() {
    let wall = 0.7;
    let d = terminator_scene([1.0, 0.3, 0.4], Some(wall), [wall, 0.3], 0.4);
    let scene = Scene::from_desc(&d, &assets(), "thin wall").unwrap();
    let want = terminator_closed_form(&d, &scene);
    let img = hdr(render_desc(&d).0);
    let (mut leaks, mut behind, mut worst_lit) = (0, 0, 0.0f64);
    for (k, w) in want.iter().enumerate() {
        let (Some((w, p)), px) = (w, img.get_pixel(k as u32 % 96, k as u32 / 96).0) else { continue };
        if p.x < wall - 0.005 {
            behind += 1;
            if px[0] != 0.0 {
                leaks += 1;
            }
        } else if p.x > wall + 0.005 {
            worst_lit = worst_lit.max((px[0] as f64 - w).abs());
        }
    }
    println!("thin wall: {behind} pixels behind it, {leaks} lit; in front, worst |L - closed form| {worst_lit:.2e}");
    assert!(behind > 1000, "{behind}");
    assert_eq!(leaks, 0, "light through the wall");
    assert!(worst_lit < 1e-3, "{worst_lit}");
}
