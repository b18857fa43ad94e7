//! Issue 9's defects, each with a test that failed before its fix: checks made before any
//! GPU work, errors that name the input, outputs that leave nothing behind on failure.

mod common;

use std::path::PathBuf;

use ashlar::scene::*;
use common::*;

fn cube_faces() -> [PathBuf; 6] {
    let d = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/data/cube");
    ["px", "nx", "py", "ny", "pz", "nz"].map(|n| d.join(format!("{n}.png")))
}

/// Every model that uses the view vector, one sphere each, seen by an orthographic camera
/// on the z axis `distance` away (far plane moved with it, so the view volume holds the same).
fn ortho_models(distance: f64) -> SceneDesc {
    let shiny = |model| MaterialDesc { model, diffuse: [0.5, 0.3, 0.2], specular: [0.6; 3], shininess: 40.0, ..Default::default() };
    let materials = [
        ("phong", shiny(ShadingModel::Phong)),
        ("blinn", MaterialDesc { fresnel: true, ..shiny(ShadingModel::BlinnPhong) }),
        ("ward", MaterialDesc { alpha_x: 0.1, alpha_y: 0.3, ..shiny(ShadingModel::Ward) }),
        ("pbr", MaterialDesc { roughness: Some(0.3), metallic: 0.5, ..shiny(ShadingModel::Pbr) }),
        ("gouraud", shiny(ShadingModel::Gouraud)),
        ("reflect", MaterialDesc { environment: EnvironmentMode::Reflect, ..shiny(ShadingModel::BlinnPhong) }),
        ("refract", MaterialDesc { environment: EnvironmentMode::Refract, ior: 1.5, ..shiny(ShadingModel::BlinnPhong) }),
        ("fresnel", MaterialDesc { environment: EnvironmentMode::Fresnel, ior: 1.5, ..shiny(ShadingModel::BlinnPhong) }),
    ];
    let objects = materials
        .iter()
        .enumerate()
        .map(|(i, (name, _))| primitive(Primitive::Sphere, name, at([(i % 4) as f64 * 1.1 - 1.65, (i / 4) as f64 * 1.1 - 0.55, 0.0], 0.5)))
        .collect();
    SceneDesc {
        output: OutputDesc { width: 160, height: 80, format: OutputFormat::Hdr, ..Default::default() },
        camera: CameraDesc {
            projection: Projection::Orthographic,
            eye: [0.0, 0.0, distance],
            target: [0.0, 0.0, distance - 1.0],
            height: Some(2.4),
            near: 0.5,
            far: Some(distance + 2.0),
            ..Default::default()
        },
        materials: materials.iter().map(|(n, m)| (n.to_string(), m.clone())).collect(),
        lights: vec![
            LightDesc { direction: [-0.4, -0.5, -1.0], ..Default::default() },
            LightDesc { kind: LightKind::Point, position: [2.0, 2.0, 3.0], intensity: 4.0, ..Default::default() },
        ],
        objects,
        environment: Some(EnvironmentDesc { faces: Some(cube_faces()), ..Default::default() }),
        ..Default::default()
    }
}

/// Issue 9.2: in an orthographic view every view ray is parallel, so moving the eye back
/// along its axis changes nothing that is seen: the pictures must match.
#[test]
fn an_orthographic_picture_does_not_change_when_the_eye_moves_along_its_axis() {
    let near = hdr(render_desc(&ortho_models(3.0)).0);
    let far = hdr(render_desc(&ortho_models(60.0)).0);
    let mut worst = (0.0f32, 0, 0);
    let mut lit = 0;
    for (x, y, p) in near.enumerate_pixels() {
        let q = far.get_pixel(x, y);
        lit += (p.0[0] > 0.05) as usize;
        for c in 0..3 {
            let d = (p.0[c] - q.0[c]).abs();
            if d > worst.0 {
                worst = (d, x, y);
            }
        }
    }
    assert!(lit > 2000, "the spheres are there ({lit} lit pixels)");
    println!("orthographic eye 3 and 60 away: pictures differ by at most {:.2e}", worst.0);
    assert!(worst.0 < 2e-3, "pictures differ by {} at {:?}", worst.0, (worst.1, worst.2));
}

use ashlar::render::{DisplacementPath, RenderOptions};

/// A placement and, with `mirror`, the same placement reflected in the plane x = 0
/// (S T R_z(a) R_y(b) K = T(S t) R_z(-a) R_y(-b) (S K) for S = diag(-1, 1, 1)).
fn placed(t: [f64; 3], z_deg: f64, y_deg: f64, scale: f64, mirror: bool) -> TransformDesc {
    let m = if mirror { -1.0 } else { 1.0 };
    TransformDesc {
        translate: [m * t[0], t[1], t[2]],
        rotate: Some(RotationDesc { euler: Some([0.0, m * y_deg, m * z_deg]), ..Default::default() }),
        scale: ScaleDesc::PerAxis([m * scale, scale, scale]),
        ..Default::default()
    }
}

/// Camera and lights symmetric about the plane x = 0, with asymmetric objects: culled and
/// double-sided, instanced (one instance mirrored, one not), shadow casters and receivers, a
/// displaced sphere. With `mirror` every object is reflected in x = 0 by its transform.
fn mirror_scene(mirror: bool) -> SceneDesc {
    let lit = |d: [f32; 3]| MaterialDesc { specular: [0.4; 3], shininess: 30.0, ..material(ShadingModel::BlinnPhong, d) };
    let bumps = TextureDesc { file: assets().join("bumps.png"), ..Default::default() };
    let materials = [
        ("bunny", lit([0.8, 0.5, 0.3])),
        ("cone", MaterialDesc { double_sided: true, ..lit([0.3, 0.6, 0.8]) }),
        ("rough", MaterialDesc { displacement_map: Some(bumps), displacement_scale: 0.08, tessellation: 8, ..lit([0.7, 0.7, 0.4]) }),
        ("floor", lit([0.5, 0.5, 0.5])),
    ];
    let mut cones = primitive(Primitive::Cone, "cone", placed([0.9, 0.3, 0.3], 35.0, 20.0, 0.4, mirror));
    // Two instances, one of them mirrored within the object itself.
    cones.instances = vec![
        TransformDesc::default(),
        TransformDesc { translate: [0.0, 0.0, -2.5], scale: ScaleDesc::PerAxis([1.0, 1.0, -1.0]), ..Default::default() },
    ];
    SceneDesc {
        output: OutputDesc { width: 160, height: 120, ..Default::default() },
        camera: CameraDesc { eye: [0.0, 1.6, 4.5], target: [0.0, 0.2, 0.0], fov_y: 40.0, ..Default::default() },
        materials: materials.iter().map(|(n, m)| (n.to_string(), m.clone())).collect(),
        lights: vec![
            LightDesc { direction: [0.0, -1.0, -0.5], intensity: 0.6, shadow: true, ..Default::default() },
            LightDesc { kind: LightKind::Point, position: [0.0, 2.0, 2.0], intensity: 0.5, ..Default::default() },
            LightDesc { kind: LightKind::Ambient, intensity: 0.1, ..Default::default() },
        ],
        objects: vec![
            obj("stanford-bunny.obj", "bunny", placed([-0.7, -0.33, 0.0], 10.0, 30.0, 8.0, mirror)),
            cones,
            primitive(Primitive::Sphere, "rough", placed([0.25, 0.35, -0.7], 0.0, 50.0, 0.45, mirror)),
            primitive(Primitive::Plane, "floor", at([0.0, -0.1, 0.0], 6.0)),
        ],
        ..Default::default()
    }
}

fn render_with(desc: &SceneDesc, path: DisplacementPath) -> image::RgbaImage {
    let scene = Scene::from_desc(desc, &assets(), "mirror test").unwrap_or_else(|e| panic!("{e}"));
    let ctx = context();
    let mut r =
        ashlar::render::SceneRenderer::with_options(&ctx, &scene, &RenderOptions { displacement: path, ..Default::default() }).unwrap();
    let img = ldr(r.render(&scene).unwrap());
    drop(r);
    finish(ctx);
    img
}

/// Issue 9.1: a reflected object must look like the reflection of the picture. With camera
/// and lights symmetric about x = 0, the picture of the reflected scene is the picture of
/// the scene flipped left to right, up to the rasterizer's edge rules (which are not
/// symmetric): only pixels on edges may differ.
#[test]
fn mirroring_transforms_render_as_the_mirror_image() {
    for path in [DisplacementPath::Auto, DisplacementPath::Cpu] {
        let plain = render_with(&mirror_scene(false), path);
        let mirrored = render_with(&mirror_scene(true), path);
        let flipped = image::imageops::flip_horizontal(&plain);
        let (w, h) = plain.dimensions();
        let mut differ = 0;
        for (x, y, p) in mirrored.enumerate_pixels() {
            let q = flipped.get_pixel(x, y);
            if (0..3).any(|c| (p.0[c] as i32 - q.0[c] as i32).abs() > 24) {
                differ += 1;
            }
        }
        let share = differ as f64 / (w * h) as f64;
        println!("{path:?}: {differ} pixels ({:.2}%) differ from the flipped picture", share * 100.0);
        if share > 0.002 {
            mirrored.save(out_dir().join(format!("mirror-{path:?}.png"))).unwrap();
            flipped.save(out_dir().join(format!("mirror-{path:?}-expected.png"))).unwrap();
        }
        assert!(share <= 0.002, "{path:?}: {differ} pixels ({:.2}%) differ from the flipped picture", share * 100.0);
    }
}

/// An orthographic camera 5 above the origin looking straight down (image up is -z), its
/// view `height` wide: pixel (x, y) of n sees the floor at ((x + 0.5) / n - 0.5) * height.
fn top_down(height: f64) -> CameraDesc {
    CameraDesc {
        projection: Projection::Orthographic,
        eye: [0.0, 5.0, 0.0],
        target: [0.0, 0.0, 0.0],
        up: [0.0, 0.0, -1.0],
        height: Some(height),
        far: Some(10.0),
        ..Default::default()
    }
}

/// A spot at height `h` over an endless Lambert floor, pointing straight down, seen from
/// above by an orthographic camera `size` wide.
fn spot_floor(inner: f32, outer: f32, exponent: f32, n: u32, size: f64, h: f64) -> SceneDesc {
    SceneDesc {
        output: OutputDesc { width: n, height: n, format: OutputFormat::Hdr, ..Default::default() },
        camera: top_down(size),
        materials: [("floor".to_string(), material(ShadingModel::Lambert, [0.8; 3]))].into(),
        lights: vec![LightDesc {
            kind: LightKind::Spot,
            position: [0.0, h, 0.0],
            direction: [0.0, -1.0, 0.0],
            inner_angle: inner,
            outer_angle: outer,
            exponent,
            ..Default::default()
        }],
        objects: vec![primitive(Primitive::Plane, "floor", at([0.0; 3], 50.0))],
        ..Default::default()
    }
}

/// Issue 9.5: the spot's cone against its closed form, E = kd cos^(P+1) cone(cos), for a
/// smooth cone, a hard one (inner = outer), exponent 0, and outer = 0 (lights nothing).
#[test]
fn spot_cones_match_the_closed_form_at_their_edge_cases() {
    let (n, size, h) = (96u32, 4.0, 1.0);
    for (inner, outer, p) in [(20.0f32, 40.0f32, 2.0f32), (35.0, 35.0, 0.0), (0.0, 0.0, 1.0), (0.0, 30.0, 0.0)] {
        let img = hdr(render_desc(&spot_floor(inner, outer, p, n, size, h)).0);
        let (ci, co) = (inner.to_radians().cos() as f64, outer.to_radians().cos() as f64);
        let mut worst = 0.0f64;
        let mut lit = 0;
        for (x, y, px) in img.enumerate_pixels() {
            let wx = (x as f64 + 0.5) / n as f64 * size - size / 2.0;
            let wz = (y as f64 + 0.5) / n as f64 * size - size / 2.0;
            let c = h / (wx * wx + wz * wz + h * h).sqrt();
            // A pixel whose footprint straddles a hard edge may go either way.
            let pixel_angle = (size / n as f64) / h;
            if inner == outer && outer > 0.0 && (c.acos() - (outer as f64).to_radians()).abs() < pixel_angle {
                continue;
            }
            let cone = if c <= co {
                0.0
            } else if c >= ci {
                1.0
            } else {
                let t = (c - co) / (ci - co);
                t * t * (3.0 - 2.0 * t)
            };
            let want = 0.8 * c.powf(p as f64 + 1.0) * cone;
            let got = px.0[0] as f64;
            assert!(got.is_finite(), "({inner}, {outer}, {p}): not finite at {x},{y}");
            lit += (got > 0.01) as usize;
            worst = worst.max((got - want).abs());
        }
        println!("spot ({inner}, {outer}, P {p}): {lit} lit pixels, off the closed form by at most {worst:.2e}");
        assert!(worst < 1e-5, "spot ({inner}, {outer}, P {p}): off the closed form by {worst}");
        assert_eq!(lit == 0, outer == 0.0, "spot ({inner}, {outer}): {lit} lit pixels");
    }
}

/// Issue 9.15: a frame whose fence wait times out leaves its submission pending. The renderer
/// must refuse work until that is waited out (never reset or destroy what is in flight), and
/// work again after: the validation layer (synchronization included) watches every step.
#[test]
fn a_timed_out_frame_is_waited_out_never_reused() {
    let desc = scene_file("showcase.toml", 640, 480);
    let scene = Scene::from_desc(&desc, &PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("scenes"), "timeout test").unwrap();
    let ctx = context();
    let mut r = ashlar::render::SceneRenderer::new(&ctx, &scene).unwrap();
    let reference = r.render(&scene).unwrap().to_rgba8();
    // No frame of this scene finishes within a microsecond on any device.
    r.set_frame_timeout(std::time::Duration::from_micros(1));
    let e = r.render(&scene).unwrap_err().to_string();
    assert!(e.contains("did not finish within") && e.contains("wait_idle"), "{e}");
    r.set_frame_timeout(ashlar::gpu::commands::FENCE_TIMEOUT);
    let e = r.render(&scene).unwrap_err().to_string();
    assert!(e.contains("timed out and may still be running"), "refused: {e}");
    r.wait_idle().unwrap();
    assert_eq!(r.render(&scene).unwrap().to_rgba8(), reference, "works again, same picture");
    // A timed-out frame dropped at once: the drop waits before destroying anything.
    r.set_frame_timeout(std::time::Duration::from_micros(1));
    assert!(r.render(&scene).is_err());
    drop(r);
    finish(ctx);
}

/// Issue 9.7: `--stats` reports every target image with the memory it really holds: at
/// least its texels (width x height x bytes per texel x samples), never 0.
#[test]
fn stats_report_the_real_size_of_every_target_image() {
    let mut desc = scene_file("showcase.toml", 96, 64);
    desc.output.msaa = 4;
    desc.output.supersampling = 2;
    let (_, stats) = render_desc(&desc);
    let size = |prefix: &str| -> u64 {
        let found: Vec<_> = stats.resources.iter().filter(|(n, _)| n.starts_with(prefix)).collect();
        assert_eq!(found.len(), 1, "{prefix}: {:?}", stats.resources);
        found[0].1
    };
    let (w, h) = (192u64, 128u64);
    for (prefix, texels) in [
        ("target colour", w * h * 4 * 4),
        ("target resolve", w * h * 4),
        ("target depth", w * h * 4 * 4),
        ("target supersampling level 96x64", 96 * 64 * 4),
        ("target readback", 96 * 64 * 4),
    ] {
        let bytes = size(prefix);
        assert!(bytes >= texels && bytes <= texels * 2 + 65536, "{prefix}: {bytes} bytes for {texels} bytes of texels");
    }
    assert!(stats.resources.iter().all(|(n, b)| *b > 0 || n.contains("displaced")), "{:?}", stats.resources);
    assert!(stats.to_string().contains("MiB of memory in all"));
}

/// Issue 9.10: output settings beyond the device are scene errors naming the file, the key,
/// the limit and the value, checked before the target is made.
#[test]
fn device_limit_errors_name_the_scene_file_and_key() {
    let ctx = context();
    let info = ctx.info().clone();
    let limit = info.max_image_dimension_2d;
    let try_output = |o: OutputDesc| -> String {
        let mut desc = scene_file("showcase.toml", 8, 8);
        desc.output = o;
        let scene = Scene::from_desc(&desc, &PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("scenes"), "scenes/limits.toml").unwrap();
        ashlar::render::SceneRenderer::new(&ctx, &scene).err().expect("beyond the device").to_string()
    };
    let base = OutputDesc { width: 64, height: 64, ..Default::default() };
    let bad_msaa = [3u32, 2, 8, 16].into_iter().find(|n| !info.msaa_counts.contains(n)).unwrap();
    let side = (limit / 4).max(1);
    let cases = [
        (OutputDesc { width: limit + 1, ..base.clone() }, vec!["output.width".to_string(), format!("{}", limit + 1), format!("= {limit}")]),
        (OutputDesc { height: limit + 1, ..base.clone() }, vec!["output.height".into(), format!("= {limit}")]),
        (
            OutputDesc { msaa: bad_msaa, ..base.clone() },
            vec!["output.msaa".into(), format!("{bad_msaa}x MSAA is not supported"), format!("{:?}", info.msaa_counts)],
        ),
        (
            OutputDesc { width: side, height: 16, supersampling: 8, ..base.clone() },
            vec!["output.supersampling".into(), format!("{}", side * 8), "at most 4x".into()],
        ),
    ];
    for (output, wanted) in cases {
        let e = try_output(output);
        assert!(e.starts_with("scenes/limits.toml: "), "{e}");
        for w in wanted {
            assert!(e.contains(&w), "{e}: lacks {w:?}");
        }
    }
    // A 16384² float target needs 4 GiB: beyond lavapipe's 2 GiB maxMemoryAllocationSize.
    if 16384u64 * 16384 * 16 > info.max_memory_allocation_size && limit >= 16384 {
        let e = try_output(OutputDesc { width: 16384, height: 16384, format: OutputFormat::Hdr, ..base.clone() });
        assert!(e.starts_with("scenes/limits.toml: output: ") && e.contains("maxMemoryAllocationSize") && e.contains("16384x16384"), "{e}");
    }
    finish(ctx);
}

/// A 150° spot (outer 75°) 2 above a 4 x 4 floor, a cube (half-size `half`, centre `c`)
/// between them, a 256² shadow map; seen from straight above, `n` pixels across the floor.
fn wide_spot(n: u32, c: [f64; 3], half: f64) -> SceneDesc {
    let m = material(ShadingModel::Lambert, [0.8; 3]);
    SceneDesc {
        output: OutputDesc { width: n, height: n, format: OutputFormat::Hdr, ..Default::default() },
        camera: top_down(4.0),
        materials: [("m".to_string(), m)].into(),
        lights: vec![LightDesc {
            kind: LightKind::Spot,
            position: [0.0, 2.0, 0.0],
            direction: [0.0, -1.0, 0.0],
            inner_angle: 70.0,
            outer_angle: 75.0,
            exponent: 0.0,
            shadow: true,
            shadow_resolution: 256,
            ..Default::default()
        }],
        objects: vec![primitive(Primitive::Plane, "m", at([0.0; 3], 2.0)), primitive(Primitive::Cube, "m", at(c, half))],
        ..Default::default()
    }
}

/// Whether the segment from `a` to `b` passes through the box `c` ± `half` (slab test).
fn segment_hits_box(a: [f64; 3], b: [f64; 3], c: [f64; 3], half: f64) -> bool {
    let (mut t0, mut t1) = (0.0f64, 1.0f64);
    for i in 0..3 {
        let d = b[i] - a[i];
        let (lo, hi) = (c[i] - half - a[i], c[i] + half - a[i]);
        if d.abs() < 1e-12 {
            if lo > 0.0 || hi < 0.0 {
                return false;
            }
            continue;
        }
        let (u, v) = ((lo / d).min(hi / d), (lo / d).max(hi / d));
        t0 = t0.max(u);
        t1 = t1.min(v);
    }
    t0 <= t1
}

/// Issue 9.3: a wide spot's shadow map covers what it lights, not its whole cone, so the
/// shadow edge follows the geometry. Checked against the shadow computed exactly (the
/// segment from each floor point to the light against the cube): pixels classified wrong,
/// away from the edge's own pixel, and the map's density from `--stats`.
#[test]
fn a_wide_spot_casts_a_sharp_shadow_where_the_geometry_puts_it() {
    let (n, c, half) = (512u32, [0.35, 0.6, 0.2], 0.25);
    let (img, stats) = render_desc(&wide_spot(n, c, half));
    let img = hdr(img);
    let light = [0.0, 2.0, 0.0];
    let (mut wrong, mut shadowed) = (0, 0);
    for (x, y, p) in img.enumerate_pixels() {
        let (wx, wz) = ((x as f64 + 0.5) / n as f64 * 4.0 - 2.0, (y as f64 + 0.5) / n as f64 * 4.0 - 2.0);
        // The floor seen beside the cube (the cube's top hides some floor from the camera).
        if (wx - c[0]).abs() <= half + 0.05 && (wz - c[2]).abs() <= half + 0.05 {
            continue;
        }
        let cos = 2.0 / (wx * wx + wz * wz + 4.0f64).sqrt();
        let lit_value = 0.8 * cos;
        let exact = segment_hits_box([wx, 0.0, wz], light, c, half);
        // Pixels whose neighbours disagree lie on the edge itself: either answer is right.
        let step = 4.0 / n as f64;
        let edge = [(-1.0, 0.0), (1.0, 0.0), (0.0, -1.0), (0.0, 1.0)]
            .iter()
            .any(|(dx, dz)| segment_hits_box([wx + dx * step, 0.0, wz + dz * step], light, c, half) != exact);
        shadowed += exact as usize;
        let rendered_shadow = (p.0[0] as f64) < 0.5 * lit_value;
        if rendered_shadow != exact && !edge {
            wrong += 1;
        }
    }
    assert!(shadowed > 4000, "the shadow is on the floor ({shadowed} pixels)");
    println!("wide spot: {wrong} pixels off the exact shadow of {shadowed}; {:?}", stats.shadow_texels_per_unit);
    assert!(wrong <= shadowed / 50, "{wrong} pixels off the exact shadow (of {shadowed} shadowed)");
    // The floor spans tan = 1 each side of the axis: 256 texels over 2, not over 2 tan 76°.
    assert_eq!(stats.shadow_texels_per_unit.len(), 1);
    assert!((stats.shadow_texels_per_unit[0] - 128.0).abs() < 0.5, "{:?}", stats.shadow_texels_per_unit);
}

/// Issue 9.4: a JPEG texture (written by another encoder, see assets/README.md) renders: an
/// unlit floor seen from above shows the file's four tile colours, each where a tile is.
#[test]
fn a_jpeg_texture_renders_its_colours() {
    let tex = TextureDesc {
        file: assets().join("tiles.jpg"),
        mag_filter: FilterMode::Nearest,
        min_filter: FilterMode::Nearest,
        mipmap: MipMode::None,
        ..Default::default()
    };
    let m = MaterialDesc { diffuse_map: Some(tex), ..material(ShadingModel::Unlit, [1.0; 3]) };
    let desc = SceneDesc {
        output: OutputDesc { width: 64, height: 64, ..Default::default() },
        camera: top_down(2.0),
        materials: [("tiles".to_string(), m)].into(),
        objects: vec![primitive(Primitive::Plane, "tiles", at([0.0; 3], 1.0))],
        ..Default::default()
    };
    let img = ldr(render_desc(&desc).0);
    let colors = [[200, 60, 40], [40, 160, 70], [50, 80, 200], [230, 200, 60]];
    let mut seen = [0; 4];
    for ty in 0..4 {
        for tx in 0..4 {
            let p = img.get_pixel(tx * 16 + 9, ty * 16 + 9).0;
            let i = colors
                .iter()
                .position(|c| (0..3).all(|k| (p[k] as i32 - c[k]).abs() <= 6))
                .unwrap_or_else(|| panic!("tile {tx},{ty}: {p:?} is none of the file's colours"));
            seen[i] += 1;
        }
    }
    assert_eq!(seen, [4, 4, 4, 4], "each colour on four tiles");
}
