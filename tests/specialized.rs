//! The scene-specialized forward shaders: lights grouped by kind with constant counts, the
//! normal matrix derived from a 3x4 instance matrix, and readback into reused memory.
//! Each picture is checked against a property or a CPU-made twin, not against itself.

mod common;

use ashlar::output::Pixels;
use ashlar::render::SceneRenderer;
use ashlar::scene::*;
use common::*;

fn render_with(ctx: &ashlar::Context, desc: &SceneDesc) -> image::Rgba32FImage {
    let scene = Scene::from_desc(desc, &assets(), "test scene").unwrap_or_else(|e| panic!("{e}"));
    let mut r = SceneRenderer::new(ctx, &scene).unwrap_or_else(|e| panic!("{e}"));
    hdr(r.render(&scene).unwrap_or_else(|e| panic!("{e}")))
}

fn spot(position: [f64; 3], direction: [f64; 3], color: [f32; 3], shadow: bool) -> LightDesc {
    LightDesc {
        kind: LightKind::Spot,
        position,
        direction,
        color,
        inner_angle: 20.0,
        outer_angle: 35.0,
        attenuation: [1.0, 0.0, 0.05],
        shadow,
        ..Default::default()
    }
}

/// A floor with a sphere and a cube over it, HDR, lit by `lights`.
fn stage(lights: Vec<LightDesc>) -> SceneDesc {
    SceneDesc {
        output: OutputDesc { width: 96, height: 96, format: OutputFormat::Hdr, ..Default::default() },
        camera: CameraDesc { eye: [0.0, 4.0, 5.0], target: [0.0, 0.0, 0.0], fov_y: 45.0, ..Default::default() },
        materials: [(
            "m".to_string(),
            MaterialDesc { specular: [0.3; 3], shininess: 30.0, ..material(ShadingModel::BlinnPhong, [0.7; 3]) },
        )]
        .into(),
        lights,
        objects: vec![
            primitive(Primitive::Plane, "m", at([0.0, 0.0, 0.0], 6.0)),
            primitive(Primitive::Sphere, "m", at([-0.8, 0.8, 0.0], 0.7)),
            primitive(Primitive::Cube, "m", at([1.0, 0.5, 0.5], 0.5)),
        ],
        ..Default::default()
    }
}

/// Light is additive: the picture under all lights is the sum of the pictures under each
/// alone. The scene lists five lights of every group in an order unlike the light buffer's
/// (spot, shadowed directional, point, shadowed spot, directional), so a light read with
/// another's kind, count or shadow layer would break the sum.
#[test]
fn lights_of_every_kind_add_up_and_keep_their_own_shadows() {
    let sun = |direction, color, shadow| LightDesc { kind: LightKind::Directional, direction, color, shadow, ..Default::default() };
    let lights = vec![
        spot([2.5, 3.0, 1.0], [-0.6, -1.0, -0.2], [3.0, 2.0, 1.0], false),
        sun([-0.3, -1.0, -0.4], [0.6, 0.6, 0.5], true),
        LightDesc { kind: LightKind::Point, position: [0.0, 2.5, 2.0], color: [0.5, 0.8, 1.0], ..Default::default() },
        spot([-2.0, 3.5, 2.0], [0.5, -1.0, -0.5], [1.0, 2.0, 3.0], true),
        sun([0.7, -0.5, -0.2], [0.2, 0.1, 0.3], false),
    ];
    let ctx = context();
    let all = render_with(&ctx, &stage(lights.clone()));
    let mut sum = vec![0.0f32; all.as_raw().len()];
    for (i, l) in lights.iter().enumerate() {
        let alone = render_with(&ctx, &stage(vec![l.clone()]));
        assert!(alone.pixels().any(|p| p.0[..3].iter().any(|c| *c > 0.01)), "light {i} lights something");
        sum.iter_mut().zip(alone.as_raw()).for_each(|(s, a)| *s += a);
        if l.shadow {
            // The shadow is really there: without it, some of the floor is brighter.
            let unshadowed = render_with(&ctx, &stage(vec![LightDesc { shadow: false, ..l.clone() }]));
            let brighter = alone.pixels().zip(unshadowed.pixels()).filter(|(a, u)| u.0[0] > a.0[0] + 0.05).count();
            assert!(brighter > 96 * 96 / 100, "light {i} casts a visible shadow ({brighter} pixels)");
        }
    }
    let mut worst = 0.0f32;
    for (px, (a, s)) in all.as_raw().chunks(4).zip(sum.chunks(4)).enumerate() {
        for c in 0..3 {
            let err = (a[c] - s[c]).abs() / (1e-3 + s[c].abs());
            assert!(err < 1e-4, "pixel {px} channel {c}: all lights {} against the sum of each alone {}", a[c], s[c]);
            worst = worst.max(err);
        }
    }
    println!("worst relative difference, all lights against the sum of each: {worst:.2e}");
    finish(ctx);
}

/// A UV sphere of radius 1 as OBJ text, each vertex mapped by `place` (position, normal):
/// the CPU applies a transform to make the twin of what the GPU is asked to do.
fn sphere_obj(place: impl Fn([f64; 3]) -> ([f64; 3], [f64; 3])) -> String {
    let (seg, rings) = (48, 24);
    let mut s = String::new();
    for ring in 0..=rings {
        let th = std::f64::consts::PI * ring as f64 / rings as f64;
        for k in 0..seg {
            let ph = std::f64::consts::TAU * k as f64 / seg as f64;
            let (p, n) = place([th.sin() * ph.cos(), th.cos(), -th.sin() * ph.sin()]);
            s += &format!("v {} {} {}\nvn {} {} {}\n", p[0], p[1], p[2], n[0], n[1], n[2]);
        }
    }
    let v = |ring: usize, k: usize| ring * seg + k % seg + 1;
    for ring in 0..rings {
        for k in 0..seg {
            let (a, b, c, d) = (v(ring, k), v(ring, k + 1), v(ring + 1, k), v(ring + 1, k + 1));
            s += &format!("f {a}//{a} {c}//{c} {b}//{b}\nf {b}//{b} {c}//{c} {d}//{d}\n");
        }
    }
    s
}

/// An ellipsoid made by scaling a sphere on the GPU shades like one whose vertices and
/// normals were transformed on the CPU: positions by S, normals by S^-1 (the inverse
/// transpose), renormalized. The shader derives its normal matrix from the 3x4 placement.
#[test]
fn a_non_uniform_scale_shades_like_the_ellipsoid_baked_on_the_cpu() {
    let s = [0.5, 1.5, 1.0];
    let dir = out_dir().join("specialized");
    std::fs::create_dir_all(&dir).unwrap();
    let unit = dir.join("unit-sphere.obj");
    let baked = dir.join("baked-ellipsoid.obj");
    std::fs::write(&unit, sphere_obj(|p| (p, p))).unwrap();
    std::fs::write(
        &baked,
        sphere_obj(|p| {
            let n = [p[0] / s[0], p[1] / s[1], p[2] / s[2]];
            let len = (n[0] * n[0] + n[1] * n[1] + n[2] * n[2]).sqrt();
            ([p[0] * s[0], p[1] * s[1], p[2] * s[2]], [n[0] / len, n[1] / len, n[2] / len])
        }),
    )
    .unwrap();
    let scene = |file: &std::path::Path, scale: ScaleDesc| SceneDesc {
        output: OutputDesc { width: 128, height: 128, format: OutputFormat::Hdr, ..Default::default() },
        camera: CameraDesc { eye: [1.5, 1.0, 4.0], target: [0.0, 0.0, 0.0], fov_y: 50.0, ..Default::default() },
        materials: [("m".to_string(), MaterialDesc { specular: [0.5; 3], shininess: 20.0, ..material(ShadingModel::Phong, [0.6; 3]) })]
            .into(),
        lights: vec![LightDesc { kind: LightKind::Directional, direction: [-1.0, -0.3, -0.6], ..Default::default() }],
        objects: vec![obj(file.to_str().unwrap(), "m", TransformDesc { scale, ..Default::default() })],
        ..Default::default()
    };
    let ctx = context();
    let gpu = render_with(&ctx, &scene(&unit, ScaleDesc::PerAxis(s)));
    let cpu = render_with(&ctx, &scene(&baked, ScaleDesc::Uniform(1.0)));
    let covered = cpu.pixels().filter(|p| p.0[3] > 0.5 && p.0[0] > 0.0).count();
    let differ = gpu.pixels().zip(cpu.pixels()).filter(|(g, c)| (0..3).any(|i| (g.0[i] - c.0[i]).abs() > 2e-3)).count();
    let worst =
        gpu.pixels().zip(cpu.pixels()).map(|(g, c)| (0..3).map(|i| (g.0[i] - c.0[i]).abs()).fold(0.0, f32::max)).fold(0.0, f32::max);
    println!("{differ} of {covered} lit pixels differ by more than 2e-3 (worst {worst:.2e})");
    assert!(covered > 2000, "the ellipsoid is in view ({covered} pixels)");
    // Only silhouette pixels may differ, where f32 rounding of the two vertex sets moves an edge.
    assert!(differ * 100 <= covered, "{differ} of {covered} pixels differ");
    finish(ctx);
}

/// `render_into` writes into the caller's pixels without reallocating them, and gives what
/// `render` gives: for 8-bit, float and CPU tone-mapped outputs, rasterized and ray traced.
#[test]
fn render_into_reuses_the_callers_pixels() {
    let ctx = context();
    let cases = [(OutputFormat::Srgb8, Tonemap::None), (OutputFormat::Hdr, Tonemap::None), (OutputFormat::Srgb8, Tonemap::Aces)];
    // The rasterizer and the ray tracer alike.
    for (integrator, (format, tonemap)) in [Integrator::Raster, Integrator::Whitted].into_iter().flat_map(|i| cases.map(|c| (i, c))) {
        let mut desc = stage(vec![LightDesc { kind: LightKind::Directional, direction: [-0.3, -1.0, -0.4], ..Default::default() }]);
        desc.output.format = format;
        desc.output.tonemap = tonemap;
        desc.render.integrator = integrator;
        let scene = Scene::from_desc(&desc, &assets(), "test scene").unwrap();
        let mut r = SceneRenderer::new(&ctx, &scene).unwrap();
        let first = r.render(&scene).unwrap();
        let mut reused = r.render(&scene).unwrap();
        let ptr = |p: &Pixels| match p {
            Pixels::Ldr(i) => i.as_ptr() as usize,
            Pixels::Hdr(i) => i.as_ptr() as usize,
        };
        let before = ptr(&reused);
        // Scribble on it: every pixel must be written again.
        match &mut reused {
            Pixels::Ldr(i) => i.iter_mut().for_each(|v| *v = 7),
            Pixels::Hdr(i) => i.iter_mut().for_each(|v| *v = -7.0),
        }
        r.render_into(&scene, &mut reused).unwrap();
        assert_eq!(ptr(&reused), before, "{format:?}/{tonemap:?}: the same memory");
        assert_eq!(reused, first, "{format:?}/{tonemap:?}: the same pixels as render");
        // Pixels of another kind or size are replaced, not misread.
        let mut wrong = Pixels::Ldr(image::RgbaImage::new(3, 2));
        r.render_into(&scene, &mut wrong).unwrap();
        assert_eq!(wrong, first, "{format:?}/{tonemap:?}: replaced pixels");
    }
    finish(ctx);
}

/// A frame whose camera, lights and placements are the last frame's reuses its CPU work and
/// buffer writes; any change is seen: each picture equals a fresh renderer's of that scene.
#[test]
fn unchanged_frames_reuse_their_data_and_changed_ones_do_not() {
    let ctx = context();
    let sun = LightDesc { kind: LightKind::Directional, direction: [-0.3, -1.0, -0.4], shadow: true, ..Default::default() };
    let mut scene = Scene::from_desc(&stage(vec![sun.clone()]), &assets(), "test scene").unwrap();
    let fresh = |scene: &Scene| {
        let mut r = SceneRenderer::new(&ctx, scene).unwrap();
        hdr(r.render(scene).unwrap())
    };
    let mut r = SceneRenderer::new(&ctx, &scene).unwrap();
    let first = hdr(r.render(&scene).unwrap());
    assert!(!r.stats().frame_data_reused, "the first frame has nothing to reuse");
    let again = hdr(r.render(&scene).unwrap());
    assert!(r.stats().frame_data_reused, "nothing changed");
    assert_eq!(again, first);

    scene.set_light(0, &LightDesc { color: [0.2, 0.4, 1.0], ..sun.clone() }).unwrap();
    let relit = hdr(r.render(&scene).unwrap());
    assert!(!r.stats().frame_data_reused, "a light changed");
    assert_ne!(relit, first);
    assert_eq!(relit, fresh(&scene), "the new light is used");

    scene.objects[1].transforms[0] =
        glam::DMat4::from_translation(glam::DVec3::new(0.8, 0.9, 0.3)) * glam::DMat4::from_scale(glam::DVec3::splat(0.7));
    let moved = hdr(r.render(&scene).unwrap());
    assert!(!r.stats().frame_data_reused, "an instance moved");
    assert_eq!(moved, fresh(&scene), "the sphere is drawn where it is now");
    let moved_again = hdr(r.render(&scene).unwrap());
    assert!(r.stats().frame_data_reused);
    assert_eq!(moved_again, moved);
    finish(ctx);
}
