//! Depth, culling, transparency and shadows: each asserted from geometry.

mod common;

use ashlar::scene::*;
use common::*;

const RED: [f32; 3] = [1.0, 0.0, 0.0];
const BLUE: [f32; 3] = [0.0, 0.0, 1.0];

fn unlit(colors: &[(&str, [f32; 3], f32)]) -> std::collections::BTreeMap<String, MaterialDesc> {
    colors.iter().map(|(n, c, opacity)| (n.to_string(), MaterialDesc { opacity: *opacity, ..material(ShadingModel::Unlit, *c) })).collect()
}

/// A quad facing +z (a plane rotated up), `half` wide, at distance `z` in front of a camera
/// at the origin looking down -z.
fn facing_quad(material: &str, z: f64, half: f64) -> ObjectDesc {
    let rotate = Some(RotationDesc { euler: Some([90.0, 0.0, 0.0]), ..Default::default() });
    let t = TransformDesc { translate: [0.0, 0.0, -z], rotate, scale: ScaleDesc::Uniform(half), ..Default::default() };
    primitive(Primitive::Plane, material, t)
}

/// Two parallel quads `gap` apart at `distance`; the nearer is red. Returns the fraction of
/// the overlap that shows red.
fn near_quad_wins(distance: f64, gap: f64, near: f64, far: Option<f64>, depth: DepthMapping) -> f64 {
    let desc = SceneDesc {
        output: OutputDesc { width: 64, height: 64, ..Default::default() },
        camera: CameraDesc { eye: [0.0; 3], target: [0.0, 0.0, -1.0], near, far, depth, ..Default::default() },
        materials: unlit(&[("red", RED, 1.0), ("blue", BLUE, 1.0)]),
        lights: vec![],
        // The farther quad is drawn first: the nearer one wins only where its depth is
        // strictly nearer, so depth values that collapse to the same number show blue.
        objects: vec![facing_quad("blue", distance + gap, distance), facing_quad("red", distance, distance)],
        ..Default::default()
    };
    let img = ldr(render_desc(&desc).0);
    count_color(&img, [255, 0, 0]) as f64 / (64.0 * 64.0)
}

#[test]
fn reverse_z_resolves_a_centimetre_at_ten_thousand_units_and_conventional_does_not() {
    // float32 depth near 1e4 with near = 1e-3: reverse-Z keeps ~1e4 * 1.2e-7 = 1.2e-3 of
    // resolution, ten times finer than the 1e-2 gap.
    let reverse = near_quad_wins(1e4, 1e-2, 1e-3, None, DepthMapping::ReverseZ);
    // Conventional depth puts nearly all float precision near the eye: at 1e4 with near
    // 1e-3 one step is ~1e4^2 / 1e-3 * 6e-8 = 6e6 units, so the two quads fight.
    let conventional = near_quad_wins(1e4, 1e-2, 1e-3, Some(1e5), DepthMapping::Conventional);
    println!("red (near) coverage: reverse-Z {reverse:.4}, conventional {conventional:.4}");
    assert!(reverse > 0.999, "reverse-Z must resolve the pair: {reverse}");
    assert!(conventional < 0.9, "conventional depth should z-fight here: {conventional}");
    // Conventional depth does resolve the same pair when near is a sensible fraction.
    let close = near_quad_wins(10.0, 1e-2, 1.0, Some(100.0), DepthMapping::Conventional);
    assert!(close > 0.999, "{close}");
}

#[test]
fn frustum_culling_counts_what_is_outside() {
    // A row of 21 small spheres along x at z = -10: with a 45 degree fov the camera sees
    // |x| < 10 tan(22.5) * aspect = 4.14, so the spheres at |x| <= 4 are drawn.
    let instances: Vec<TransformDesc> = (-10..=10).map(|x| at([x as f64, 0.0, 0.0], 0.2)).collect();
    let mut objects = vec![ObjectDesc {
        mesh: MeshDesc { primitive: Some(Primitive::Sphere), ..Default::default() },
        material: "red".into(),
        transform: at([0.0, 0.0, -10.0], 1.0),
        instances,
        ..Default::default()
    }];
    // One behind the camera.
    objects.push(primitive(Primitive::Cube, "red", at([0.0, 0.0, 10.0], 1.0)));
    let desc = SceneDesc {
        output: OutputDesc { width: 64, height: 64, ..Default::default() },
        camera: CameraDesc { eye: [0.0; 3], target: [0.0, 0.0, -1.0], ..Default::default() },
        materials: unlit(&[("red", RED, 1.0)]),
        lights: vec![],
        objects,
        ..Default::default()
    };
    let (px, stats) = render_desc(&desc);
    println!("{stats}");
    assert_eq!((stats.instances_drawn, stats.instances_culled), (9, 13));
    assert!(count_color(&ldr(px), [255, 0, 0]) > 0);
}

#[test]
fn transparent_objects_are_blended_back_to_front() {
    // Three half-transparent quads listed near to far: drawn in file order the far ones
    // would be hidden by the depth test; sorted, each blends over the one behind it.
    let colors = [("r", RED, 0.5), ("g", [0.0, 1.0, 0.0], 0.5), ("b", BLUE, 0.5)];
    let desc = SceneDesc {
        output: OutputDesc { width: 32, height: 32, format: OutputFormat::Hdr, background: vec![0.0, 0.0, 0.0, 1.0], ..Default::default() },
        camera: CameraDesc { eye: [0.0; 3], target: [0.0, 0.0, -1.0], ..Default::default() },
        materials: unlit(&colors),
        lights: vec![],
        objects: vec![facing_quad("r", 2.0, 5.0), facing_quad("g", 3.0, 5.0), facing_quad("b", 4.0, 5.0)],
        ..Default::default()
    };
    let (px, stats) = render_desc(&desc);
    assert!(stats.passes.iter().any(|p| p.contains("back to front")), "{:?}", stats.passes);
    assert!(stats.pipelines.iter().all(|p| p.contains("+blend")), "{:?}", stats.pipelines);
    let p = hdr(px).get_pixel(16, 16).0;
    // Blue over black, then green over that, then red: c = 0.5 src + 0.5 dst each time.
    let expected = [0.5, 0.25, 0.125];
    for c in 0..3 {
        assert!((p[c] - expected[c]).abs() < 1e-3, "channel {c}: {p:?} vs {expected:?}");
    }
}

#[test]
fn a_shadow_falls_where_the_geometry_puts_it() {
    // A unit cube floating over a floor, the light straight down: the floor under the cube
    // is in shadow, the floor beside it is lit. Seen from straight above, the cube hides
    // its own shadow, so the light is tilted 45 degrees in x: the shadow of the cube
    // (its bottom at y = 1) lands shifted by 1..3 units in +x.
    let floor = material(ShadingModel::Lambert, [1.0, 1.0, 1.0]);
    let desc = SceneDesc {
        output: OutputDesc { width: 128, height: 128, format: OutputFormat::Hdr, ..Default::default() },
        camera: CameraDesc {
            projection: Projection::Orthographic,
            eye: [0.0, 10.0, 0.0],
            target: [0.0, 0.0, 0.0],
            up: [0.0, 0.0, -1.0],
            height: Some(8.0),
            far: Some(20.0),
            ..Default::default()
        },
        materials: [("floor".to_string(), floor.clone()), ("cube".to_string(), floor)].into(),
        lights: vec![LightDesc { kind: LightKind::Directional, direction: [1.0, -1.0, 0.0], shadow: true, ..Default::default() }],
        objects: vec![
            primitive(Primitive::Plane, "floor", at([0.0; 3], 4.0)),
            primitive(Primitive::Cube, "cube", at([-1.0, 2.0, 0.0], 0.5)),
        ],
        ..Default::default()
    };
    let (px, stats) = render_desc(&desc);
    assert!(stats.passes[0].starts_with("shadow map"), "{:?}", stats.passes);
    let img = hdr(px);
    // World x maps to pixel (x + 4) / 8 * 128, z likewise (up is -z, so rows follow +z).
    let at_world = |x: f64, z: f64| img.get_pixel(((x + 4.0) / 8.0 * 128.0) as u32, ((z + 4.0) / 8.0 * 128.0) as u32).0[0];
    // The cube spans x in [-1.5, -0.5], y in [1.5, 2.5]; light moving +x, -y: its shadow
    // on y = 0 spans x in [-1.5 + 1.5, -0.5 + 2.5] = [0, 2], z in [-0.5, 0.5].
    let lit = 1.0 / 2f32.sqrt(); // kd * n.l with l at 45 degrees
    for (x, z, shadowed) in
        [(1.0, 0.0, true), (0.3, 0.2, true), (1.8, -0.3, true), (1.0, 1.5, false), (3.0, 0.0, false), (-3.0, 0.0, false)]
    {
        let v = at_world(x, z);
        if shadowed {
            assert!(v < 0.05, "floor at ({x}, {z}) should be in shadow, has {v}");
        } else {
            assert!((v - lit).abs() < 0.02, "floor at ({x}, {z}) should be lit ({lit}), has {v}");
        }
    }
}

/// A floor square to a light straight down (slope 0, where the rasterizer's depth bias is a
/// few units in the last place) is lit everywhere but under the cube, without the stripes
/// of a surface shadowing itself. Seen obliquely, so the cube does not hide its shadow.
#[test]
fn a_floor_square_to_the_light_does_not_shadow_itself() {
    let white = material(ShadingModel::Lambert, [1.0, 1.0, 1.0]);
    let desc = SceneDesc {
        output: OutputDesc { width: 128, height: 96, format: OutputFormat::Hdr, ..Default::default() },
        camera: CameraDesc { eye: [0.0, 5.0, 8.0], target: [0.0, 0.0, 0.0], fov_y: 45.0, ..Default::default() },
        materials: [("floor".to_string(), white.clone()), ("cube".to_string(), white)].into(),
        lights: vec![LightDesc { kind: LightKind::Directional, direction: [0.0, -1.0, 0.0], shadow: true, ..Default::default() }],
        objects: vec![
            primitive(Primitive::Plane, "floor", TransformDesc { scale: ScaleDesc::PerAxis([14.0, 1.0, 10.0]), ..Default::default() }),
            primitive(Primitive::Cube, "cube", at([2.0, 1.0, 0.0], 0.5)),
        ],
        ..Default::default()
    };
    let img = hdr(render_desc(&desc).0);
    // Floor pixels (not the cube, not its shadow, which lies straight below it): all lit at
    // kd * n.l = 1.
    let (mut lit, mut dark) = (0, 0);
    for y in 48..96 {
        for x in 0..40 {
            let v = img.get_pixel(x, y).0[0];
            if v > 0.98 {
                lit += 1
            } else {
                dark += 1
            }
        }
    }
    println!("{lit} lit, {dark} dark floor pixels");
    assert_eq!(dark, 0, "{dark} of {} floor pixels are in the floor's own shadow", lit + dark);
}

/// `wireframe = true` draws the triangles' edges only (polygon mode LINE): the cube's
/// outline and diagonals, the middle of each face left as the background, a fraction of the
/// filled cube's pixels; a pipeline of its own, named so.
#[test]
fn wireframe_materials_draw_the_edges_only() {
    let cube = |wireframe: bool| SceneDesc {
        output: OutputDesc { width: 96, height: 96, ..Default::default() },
        camera: CameraDesc { eye: [2.0, 1.5, 3.0], target: [0.0, 0.0, 0.0], fov_y: 45.0, ..Default::default() },
        materials: [("m".to_string(), MaterialDesc { wireframe, ..material(ShadingModel::Unlit, [1.0, 1.0, 1.0]) })].into(),
        objects: vec![primitive(Primitive::Cube, "m", at([0.0; 3], 1.0))],
        ..Default::default()
    };
    let (filled, _) = render_desc(&cube(false));
    let (wire, stats) = render_desc(&cube(true));
    let lit = |p: ashlar::output::Pixels| ldr(p).pixels().filter(|p| p.0[0] > 127).count();
    let (f, w) = (lit(filled), lit(wire));
    println!("filled {f} px, wireframe {w} px; {:?}", stats.pipelines);
    assert!(stats.pipelines.iter().any(|p| p.contains("unlit+wireframe")), "{:?}", stats.pipelines);
    assert!(w > 150 && w * 3 < f, "filled {f}, wireframe {w}");
}

/// The wireframe overlay (`RenderOptions::wireframe`) by both paths, polygon-mode lines and
/// the barycentric-edge shader: edges in the overlay's colour on the cube only, a fraction of
/// its pixels, the two paths within a third of each other; the edges of a cube hidden
/// behind a wall are not drawn (the wall's own diagonal is).
#[test]
fn the_wireframe_overlay_outlines_what_is_seen_by_lines_and_by_barycentrics() {
    use ashlar::render::passes::wireframe::{WirePath, Wireframe};
    use ashlar::render::RenderOptions;
    let desc = |hidden: bool| {
        let mut objects = vec![primitive(Primitive::Cube, "grey", at([0.0; 3], 1.0))];
        if hidden {
            // A wall between the eye and the cube, covering it.
            objects = vec![
                primitive(Primitive::Cube, "grey", at([0.0; 3], 0.5)),
                primitive(
                    Primitive::Cube,
                    "grey",
                    TransformDesc { translate: [1.0, 0.75, 1.5], scale: ScaleDesc::PerAxis([1.5, 1.5, 0.05]), ..Default::default() },
                ),
            ];
        }
        SceneDesc {
            output: OutputDesc { width: 96, height: 96, msaa: 1, ..Default::default() },
            camera: CameraDesc { eye: [2.0, 1.5, 3.0], target: [0.0, 0.0, 0.0], fov_y: 45.0, ..Default::default() },
            materials: [("grey".to_string(), material(ShadingModel::Lambert, [0.5, 0.5, 0.5]))].into(),
            lights: vec![LightDesc { kind: LightKind::Ambient, intensity: 1.0, ..Default::default() }],
            objects,
            ..Default::default()
        }
    };
    let red = |p: &image::RgbaImage| p.pixels().filter(|p| p.0[0] > 200 && p.0[1] < 60).count();
    let (plain, _) = render_desc(&desc(false));
    let plain = ldr(plain);
    assert_eq!(red(&plain), 0);
    let mut counts = Vec::new();
    for path in [WirePath::Lines, WirePath::Barycentric] {
        let options = RenderOptions { wireframe: Some(Wireframe { color: [1.0, 0.0, 0.0], path }), ..Default::default() };
        let (img, stats) = render_desc_with(&desc(false), &options);
        let img = ldr(img);
        img.save(out_dir().join(format!("wireframe-overlay-{path:?}.png"))).ok();
        let n = red(&img);
        assert!(stats.passes.iter().any(|p| p == "wireframe overlay"), "{:?}", stats.passes);
        let name = if path == WirePath::Lines { "wireframe (lines)" } else { "wireframe (barycentric)" };
        assert!(stats.pipelines.iter().any(|p| p.starts_with(name)), "{:?}", stats.pipelines);
        // Edges only where the cube is (its silhouette's pixels included).
        let background = plain.get_pixel(0, 0);
        let stray = img.enumerate_pixels().filter(|(x, y, p)| {
            red(&image::RgbaImage::from_pixel(1, 1, **p)) == 1
                && [(0i32, 0i32), (1, 0), (-1, 0), (0, 1), (0, -1)].iter().all(|(dx, dy)| {
                    let (qx, qy) = ((*x as i32 + dx).clamp(0, 95) as u32, (*y as i32 + dy).clamp(0, 95) as u32);
                    plain.get_pixel(qx, qy) == background
                })
        });
        assert_eq!(stray.count(), 0, "{path:?}: edges off the cube");
        let cube_px = plain.pixels().filter(|p| *p != background).count();
        println!("{path:?}: {n} edge pixels of {cube_px} cube pixels");
        assert!(n > 100 && n * 3 < cube_px, "{path:?}: {n} of {cube_px}");
        // Behind the wall the small cube's edges are hidden: as many edge pixels as the wall alone.
        let (hidden, _) = render_desc_with(&desc(true), &options);
        let mut wall_only = desc(true);
        wall_only.objects.remove(0);
        let (wall, _) = render_desc_with(&wall_only, &options);
        assert_eq!(red(&ldr(hidden)), red(&ldr(wall)), "{path:?}: hidden edges show");
        counts.push(n);
    }
    assert!(counts[0] * 4 > counts[1] * 3 && counts[1] * 4 > counts[0] * 3, "lines {} vs barycentric {}", counts[0], counts[1]);
}

#[test]
fn the_wireframe_overlay_is_refused_where_nothing_is_rasterized() {
    use ashlar::render::passes::wireframe::Wireframe;
    use ashlar::render::{RenderOptions, SceneRenderer};
    let mut desc = scene_file("whitted.toml", 32, 32);
    desc.render.samples_per_pixel = 1;
    let scene = Scene::from_desc(&desc, &std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("scenes"), "whitted").unwrap();
    let ctx = context();
    let options = RenderOptions { wireframe: Some(Wireframe::default()), ..Default::default() };
    let e = SceneRenderer::with_options(&ctx, &scene, &options).map(|_| ()).unwrap_err().to_string();
    assert!(e.contains("wireframe overlay") && e.contains("whitted"), "{e}");
    finish(ctx);
}
