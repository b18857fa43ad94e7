//! The reference rasterizer (`ashlar::reference`) against the device: the same triangles
//! drawn by both, each pixel's covering triangle compared. Cases in the style of the Vulkan
//! CTS fill-rule tests: a 4 x 4 grid of quads rotated in steps (every interior edge shared),
//! random projected triangles with w in [0.1, 4], and triangles cut by the near plane and
//! running off the sides of the view. Prints the match fractions docs/reference-raster.md
//! reports.

mod common;

use ashlar::gpu::{ColorFormat, CullMode, DepthTest};
use ashlar::reference::clip::ClipVertex;
use ashlar::reference::triangle::{Cull, DepthCompare, Target};
use ashlar::render::passes::colored_mesh::{MeshDraw, MeshDrawDesc, Vertex};
use ashlar::render::{Pass, Renderer, TargetDesc};
use common::*;
use glam::{DVec3, DVec4, Mat4, Vec4};

const W: u32 = 64;
const H: u32 = 48;
/// Reverse-Z with an infinite far plane: clip = (x, y, NEAR, w) for a point sent as
/// (x, y, w), so z / w = NEAR / w, and w < NEAR is in front of the near plane.
const NEAR: f32 = 0.1;
/// Sub-pixel bits lines are snapped to: lavapipe does not snap line ends to its 8 triangle
/// bits (with 8, a line passing 0.0005 px from the corner between two diamonds came out one
/// row off, as the snapped line does; with 12 or more every pixel matches).
const LINE_BITS: u32 = 16;

struct Draw(MeshDraw);

impl Pass for Draw {
    fn name(&self) -> &str {
        "reference triangles"
    }
    fn record(&self, dev: &ash::Device, cmd: ash::vk::CommandBuffer) -> ashlar::Result<()> {
        self.0.record(dev, cmd);
        Ok(())
    }
}

/// (x, y, w) -> (x, y, NEAR, w).
fn projection() -> Mat4 {
    Mat4::from_cols(Vec4::X, Vec4::Y, Vec4::new(0.0, 0.0, 0.0, 1.0), Vec4::new(0.0, 0.0, NEAR, 0.0))
}

/// Triangles of (x, y, w) drawn by the device, their ids (1-based) in the red channel of a
/// float target; one triangle per render when `alone` (the ids then say only covered or not).
fn device_ids(ctx: &ashlar::Context, tris: &[[[f32; 3]; 3]]) -> Vec<u32> {
    let mut vertices = Vec::new();
    for (k, t) in tris.iter().enumerate() {
        let id = (k + 1) as f32 / 4096.0;
        vertices.extend(t.iter().map(|p| Vertex { position: *p, color: [id, 0.0, 0.0], uv: [0.0; 2] }));
    }
    device_image(ctx, 1, &vertices, None).pixels().map(|p| (p.0[0] * 4096.0).round() as u32).collect()
}

/// Draws `vertices` (positions (x, y, w), through `projection`) with the device into a float
/// target of `samples` samples a pixel, as triangles or, with `lines`, line lists in that mode.
fn device_image(
    ctx: &ashlar::Context,
    samples: u32,
    vertices: &[Vertex],
    lines: Option<Option<ash::vk::LineRasterizationModeEXT>>,
) -> image::Rgba32FImage {
    let desc = TargetDesc { depth: false, ..TargetDesc::new(W, H).format(ColorFormat::Rgba32F).samples(samples) };
    let mut r = Renderer::new(ctx, desc).unwrap();
    r.clear = [0.0; 4];
    let indices: Vec<u32> = (0..vertices.len() as u32).collect();
    let desc = MeshDrawDesc {
        name: "reference comparison",
        fragment: ashlar::gpu::shader::COLOR_FRAG,
        cull: CullMode::None,
        depth: DepthTest::Off,
        vertices,
        indices: &indices,
        texture: None,
        lines,
    };
    let mut draw = MeshDraw::new(ctx, &r.desc(), desc).unwrap();
    draw.set_transform(projection()).unwrap();
    r.render(&[&Draw(draw)]).unwrap();
    r.rgba32f().unwrap()
}

/// The same triangles by the reference, in the same order (later ones over earlier, as the
/// device with no depth test), clipped against the whole view volume. (Clipped only by the
/// depth planes, as a GPU with a guard band would, one pixel in 30,451 of the cases that run
/// off the sides differed from lavapipe: it clips the sides too, and snaps the new vertices.)
fn reference_ids(tris: &[[[f32; 3]; 3]]) -> Vec<u32> {
    let mut t = Target::new(W, H, 1, DepthCompare::Greater);
    for (k, tri) in tris.iter().enumerate() {
        let v =
            tri.map(|p| ClipVertex { position: DVec4::new(p[0] as f64, p[1] as f64, NEAR as f64, p[2] as f64), attribute: DVec3::ZERO });
        // No depth test: a separate target per triangle, merged later-over-earlier.
        let mut one = Target::new(W, H, 1, DepthCompare::Greater);
        one.draw(v, (k + 1) as u32, Cull::None);
        for (i, id) in one.id.iter().enumerate() {
            if *id != 0 {
                t.id[i] = *id;
            }
        }
    }
    t.id
}

fn compare(name: &str, ctx: &ashlar::Context, tris: &[[[f32; 3]; 3]]) -> (usize, usize, Vec<(u32, u32)>) {
    let (g, r) = (device_ids(ctx, tris), reference_ids(tris));
    let covered = g.iter().zip(&r).filter(|(a, b)| **a != 0 || **b != 0).count();
    let differ: Vec<(u32, u32)> = (0..(W * H) as usize).filter(|&i| g[i] != r[i]).map(|i| ((i as u32) % W, (i as u32) / W)).collect();
    println!(
        "{name}: {} of {covered} covered pixels match ({:.4}%)",
        covered - differ.len(),
        100.0 * (covered - differ.len()) as f64 / covered.max(1) as f64
    );
    (covered, differ.len(), differ)
}

fn rng(seed: &mut u64) -> f32 {
    *seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
    ((*seed >> 40) as f32) / (1u64 << 24) as f32
}

/// A 4 x 4 grid of quads (two triangles each), rotated about the centre: every interior edge
/// is shared by two triangles, whose samples on it the top-left rule gives to exactly one.
/// At w = 1 the device's and the reference's screen positions are the same numbers.
#[test]
fn a_rotated_grid_of_quads_matches_the_device_exactly() {
    let ctx = context();
    let mut worst = 0;
    for step in 0..12 {
        let a = step as f32 * 7.5f32.to_radians();
        let (s, c) = a.sin_cos();
        let rot = |x: f32, y: f32| [c * x - s * y, s * x + c * y, 1.0];
        let mut tris = Vec::new();
        for j in 0..4 {
            for i in 0..4 {
                let (x0, y0, d) = (-0.7 + i as f32 * 0.35, -0.7 + j as f32 * 0.35, 0.35);
                let q = [rot(x0, y0), rot(x0 + d, y0), rot(x0 + d, y0 + d), rot(x0, y0 + d)];
                tris.push([q[0], q[1], q[2]]);
                tris.push([q[0], q[2], q[3]]);
            }
        }
        let (_, differ, at) = compare(&format!("grid at {:.1} degrees", step as f32 * 7.5), &ctx, &tris);
        assert!(differ == 0, "step {step}: differ at {at:?}");
        worst = worst.max(differ);
    }
    finish(ctx);
}

/// Random triangles with w in [0.1, 4] (perspective: the divide, then snapping) and
/// triangles crossing the near plane (w < NEAR at a vertex) and running off the sides.
#[test]
fn random_projected_and_clipped_triangles_match_the_device() {
    let ctx = context();
    let mut seed = 99;
    let mut total = (0, 0);
    for (name, near_cut, wide) in [("projected", false, 1.0), ("cut by the near plane", true, 1.0), ("off the sides", false, 3.0)] {
        let mut cases = (0, 0);
        let mut mismatches = Vec::new();
        for _ in 0..60 {
            let tri: [[f32; 3]; 3] = std::array::from_fn(|k| {
                let w = if near_cut && k == 0 { 0.02 + 0.06 * rng(&mut seed) } else { 0.1 + 3.9 * rng(&mut seed) };
                [(rng(&mut seed) * 2.0 - 1.0) * wide * w, (rng(&mut seed) * 2.0 - 1.0) * wide * w, w]
            });
            let (covered, differ, at) = compare(name, &ctx, &[tri]);
            cases.0 += covered;
            cases.1 += differ;
            if differ > 0 {
                mismatches.push((tri, at));
            }
        }
        println!(
            "{name}: {} of {} covered pixels match ({:.4}%), {} triangles with a difference",
            cases.0 - cases.1,
            cases.0,
            100.0 * (cases.0 - cases.1) as f64 / cases.0.max(1) as f64,
            mismatches.len()
        );
        for (tri, at) in mismatches.iter().take(3) {
            println!("  {tri:?}: {at:?}");
        }
        total.0 += cases.0;
        total.1 += cases.1;
    }
    // Measured on lavapipe: every pixel matches (56,281 covered). Another driver may round a
    // vertex at a boundary of the 1/256 grid the other way (f32 against f64 positions), or
    // use a guard band; there a few pixels in ten thousand are allowed, and printed above.
    let exact = ctx.info().name.contains("llvmpipe");
    if exact {
        assert_eq!(total.1, 0, "{} of {} pixels differ from lavapipe", total.1, total.0);
    } else {
        assert!(total.1 * 10_000 <= total.0 * 3, "{} of {} pixels differ", total.1, total.0);
    }
    finish(ctx);
}

/// MSAA: with 4 samples a pixel (the standard positions), the device's resolved value of a
/// white triangle on black is the covered fraction; the reference counts its samples.
#[test]
fn four_sample_coverage_matches_the_device() {
    let ctx = context();
    let mut seed = 3;
    let (mut pixels, mut differ) = (0, 0);
    for _ in 0..40 {
        let tri: [[f32; 3]; 3] = std::array::from_fn(|_| {
            let w = 0.1 + 3.9 * rng(&mut seed);
            [(rng(&mut seed) * 2.0 - 1.0) * w, (rng(&mut seed) * 2.0 - 1.0) * w, w]
        });
        let vertices: Vec<Vertex> = tri.iter().map(|p| Vertex { position: *p, color: [1.0, 1.0, 1.0], uv: [0.0; 2] }).collect();
        let device: Vec<u32> = device_image(&ctx, 4, &vertices, None).pixels().map(|p| (p.0[0] * 4.0).round() as u32).collect();
        let mut t = Target::new(W, H, 4, DepthCompare::Greater);
        t.draw(
            tri.map(|p| ClipVertex { position: DVec4::new(p[0] as f64, p[1] as f64, NEAR as f64, p[2] as f64), attribute: DVec3::ZERO }),
            1,
            Cull::None,
        );
        for (i, d) in device.iter().enumerate() {
            let ours = t.id[4 * i..4 * i + 4].iter().filter(|id| **id != 0).count() as u32;
            if *d != 0 || ours != 0 {
                pixels += 1;
                differ += (*d != ours) as usize;
            }
        }
    }
    println!("4x MSAA: {} of {pixels} touched pixels have the same covered-sample count", pixels - differ);
    if ctx.info().name.contains("llvmpipe") {
        assert_eq!(differ, 0, "{differ} of {pixels} pixels differ");
    }
    finish(ctx);
}

/// Lines in the device's Bresenham mode (VK_EXT_line_rasterization) against the reference's
/// diamond-exit rule: random segments, each drawn alone, every pixel compared.
#[test]
fn bresenham_lines_match_the_diamond_exit_rule() {
    use ashlar::reference::lines::diamond_exit;
    let ctx = context();
    if !ctx.info().line_modes.bresenham {
        println!("no Bresenham lines on {}", ctx.info().name);
        return finish(ctx);
    }
    let mut seed = 17;
    let (mut pixels, mut differ, mut lines_off, mut worst_tie) = (0, 0, 0, 0.0f64);
    for _ in 0..200 {
        let a = glam::DVec2::new(rng(&mut seed) as f64 * W as f64, rng(&mut seed) as f64 * H as f64);
        let b = glam::DVec2::new(rng(&mut seed) as f64 * W as f64, rng(&mut seed) as f64 * H as f64);
        // Framebuffer to NDC at w = 1 (f32 on the device: the same numbers both sides).
        let ndc = |p: glam::DVec2| [(p.x / W as f64 * 2.0 - 1.0) as f32, (p.y / H as f64 * 2.0 - 1.0) as f32, 1.0];
        let (na, nb) = (ndc(a), ndc(b));
        let back = |n: [f32; 3]| glam::DVec2::new((n[0] as f64 + 1.0) / 2.0 * W as f64, (n[1] as f64 + 1.0) / 2.0 * H as f64);
        let vertices = [na, nb].map(|p| Vertex { position: p, color: [1.0; 3], uv: [0.0; 2] });
        let bresenham = Some(Some(ash::vk::LineRasterizationModeEXT::BRESENHAM));
        let device: Vec<bool> = device_image(&ctx, 1, &vertices, bresenham).pixels().map(|p| p.0[0] > 0.5).collect();
        let mut ours = vec![false; (W * H) as usize];
        for p in diamond_exit(back(na), back(nb), LINE_BITS, W, H) {
            ours[(p.y as u32 * W + p.x as u32) as usize] = true;
        }
        let d = device.iter().zip(&ours).filter(|(x, y)| x != y).count();
        pixels += device.iter().zip(&ours).filter(|(x, y)| **x || **y).count();
        differ += d;
        lines_off += (d > 0) as usize;
        // Every difference must be a tie: the line passing within 2e-3 px of a corner of
        // that pixel's diamond, where the two neighbouring diamonds meet.
        let (pa, pb) = (back(na), back(nb));
        let to_segment = |q: glam::DVec2| {
            let t = ((q - pa).dot(pb - pa) / (pb - pa).length_squared().max(1e-30)).clamp(0.0, 1.0);
            (q - (pa + (pb - pa) * t)).length()
        };
        for i in (0..(W * H) as usize).filter(|&i| device[i] != ours[i]) {
            let c = glam::DVec2::new((i as u32 % W) as f64 + 0.5, (i as u32 / W) as f64 + 0.5);
            let corner = [(0.5, 0.0), (-0.5, 0.0), (0.0, 0.5), (0.0, -0.5)]
                .iter()
                .map(|(x, y)| to_segment(c + glam::DVec2::new(*x, *y)))
                .fold(f64::INFINITY, f64::min);
            worst_tie = worst_tie.max(corner);
            assert!(corner < 2e-3, "{pa} -> {pb}: pixel {c} differs {corner} px from its diamond's corners: not a tie");
        }
    }
    println!(
        "Bresenham lines: {} of {pixels} drawn pixels match, {lines_off} of 200 lines differ somewhere, each a tie within {worst_tie:.1e} px of a diamond corner",
        pixels - differ
    );
    assert!(pixels > 1000 && differ * 100 <= pixels, "{differ} of {pixels}");
    finish(ctx);
}

/// A scene's opaque surfaces (flat, unlit and Phong) by the device and by the reference
/// (`ashlar_harness::reference_raster`): spheres, cubes, a mirrored instance, a double-sided quad,
/// Newell's teapot cut on the CPU, a torus, under perspective (reverse-Z and conventional,
/// finite far), orthographic and near-plane-cutting cameras; a transparent ball left out.
#[test]
fn a_scenes_flat_and_unlit_parts_match_the_device() {
    use ashlar::scene::*;
    use ashlar_harness::reference_raster;
    let ctx = context();
    let mut desc = SceneDesc {
        output: OutputDesc { width: 160, height: 120, ..Default::default() },
        camera: CameraDesc { eye: [1.5, 2.0, 7.0], target: [0.0, 0.5, 0.0], ..Default::default() },
        ..Default::default()
    };
    desc.materials.insert("flat".into(), material(ShadingModel::Flat, [0.8, 0.3, 0.2]));
    desc.materials.insert("unlit".into(), material(ShadingModel::Unlit, [0.2, 0.8, 0.3]));
    desc.materials.insert("both".into(), MaterialDesc { double_sided: true, ..material(ShadingModel::Unlit, [0.9; 3]) });
    desc.materials.insert("lit".into(), material(ShadingModel::Phong, [0.5; 3]));
    desc.materials.insert("glass".into(), MaterialDesc { opacity: 0.5, ..material(ShadingModel::Phong, [0.5; 3]) });
    let mirror = TransformDesc { translate: [-2.0, 0.5, 0.5], scale: ScaleDesc::PerAxis([-0.6, 0.6, 0.6]), ..Default::default() };
    desc.objects = vec![
        primitive(Primitive::Sphere, "flat", at([0.0, 0.8, 0.0], 0.9)),
        primitive(Primitive::Cube, "unlit", at([1.6, 0.4, -0.5], 0.4)),
        primitive(Primitive::Cone, "flat", mirror),
        primitive(
            Primitive::Plane,
            "both",
            TransformDesc { translate: [0.0, -0.2, 0.0], scale: ScaleDesc::Uniform(3.0), ..Default::default() },
        ),
        ObjectDesc {
            mesh: MeshDesc { patches: Some("teapot.bpt".into()), patch_level: 6, ..Default::default() },
            material: "flat".into(),
            transform: TransformDesc { translate: [0.3, 0.5, 1.8], scale: ScaleDesc::Uniform(0.25), ..Default::default() },
            ..Default::default()
        },
        primitive(Primitive::Torus, "lit", at([-1.0, 1.8, -1.0], 0.5)),
        primitive(Primitive::Sphere, "glass", at([1.0, 1.8, 1.0], 0.3)),
    ];
    let cameras = [
        desc.camera.clone(),
        CameraDesc { depth: DepthMapping::Conventional, far: Some(40.0), ..desc.camera.clone() },
        CameraDesc { projection: Projection::Orthographic, height: Some(5.0), far: Some(30.0), ..desc.camera.clone() },
        // Close enough that the sphere and the plane cross the near plane.
        CameraDesc { eye: [0.3, 0.7, 1.0], target: [0.0, 0.5, 0.0], near: 0.2, ..desc.camera.clone() },
    ];
    for cam in cameras {
        desc.camera = cam.clone();
        let scene = Scene::from_desc(&desc, &assets(), "reference scene").unwrap();
        let a = reference_raster::compare(&ctx, &scene).unwrap();
        println!("{:?} {:?}: {a}", cam.projection, cam.depth);
        assert_eq!(a.objects, 6, "{a}");
        assert_eq!(a.left_out, vec!["objects[6] (transparent)".to_string()], "{a}");
        assert!(a.covered > 4000, "{a}");
        assert_eq!(a.unexplained, 0, "{a}: {:?}", a.unexplained_pixels);
        assert!(a.max_depth_difference < 1e-5, "{a}");
    }
    finish(ctx);
}
