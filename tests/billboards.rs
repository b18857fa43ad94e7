//! Billboards: where they land, how they face, alpha testing and blending, many of them.

mod common;

use std::path::PathBuf;

use ashlar::scene::*;
use common::*;

fn data(n: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/data").join(n)
}

fn board(texture: &str, facing: BillboardFacing, alpha: AlphaMode, at: [f64; 3], color: [f32; 3]) -> BillboardsDesc {
    BillboardsDesc { texture: data(texture), facing, alpha, size: [2.0, 2.0], positions: vec![at], color, ..Default::default() }
}

/// Orthographic, 8 units tall and wide, looking down -z from (0, 0, 10).
fn scene(billboards: Vec<BillboardsDesc>, objects: Vec<ObjectDesc>) -> SceneDesc {
    SceneDesc {
        output: OutputDesc { width: 64, height: 64, format: OutputFormat::Hdr, background: vec![0.0, 0.0, 0.0, 1.0], ..Default::default() },
        camera: CameraDesc {
            projection: Projection::Orthographic,
            eye: [0.0, 0.0, 10.0],
            height: Some(8.0),
            far: Some(50.0),
            ..Default::default()
        },
        materials: [("red".to_string(), material(ShadingModel::Unlit, [1.0, 0.0, 0.0]))].into(),
        billboards,
        objects,
        ..Default::default()
    }
}

/// Pixel rows and columns covered by non-black pixels.
fn extent(img: &image::Rgba32FImage) -> (u32, u32, u32, u32) {
    let lit: Vec<(u32, u32)> = img.enumerate_pixels().filter(|(_, _, p)| p.0[0] + p.0[1] + p.0[2] > 0.1).map(|(x, y, _)| (x, y)).collect();
    let xs = lit.iter().map(|p| p.0);
    let ys = lit.iter().map(|p| p.1);
    (xs.clone().min().unwrap_or(0), xs.max().unwrap_or(0), ys.clone().min().unwrap_or(0), ys.max().unwrap_or(0))
}

#[test]
fn billboards_land_where_placed_and_face_as_asked() {
    // 2x2 units at 8 pixels a unit: a view-facing board centred on (1, 0, 0) spans x in
    // [0, 2] (pixels 32..48) and y in [-1, 1] (rows 24..40).
    let view = scene(vec![board("half-opaque.png", BillboardFacing::View, AlphaMode::Blend, [1.0, 0.0, 0.0], [1.0; 3])], vec![]);
    let (px, stats) = render_desc(&view);
    assert!(stats.pipelines.iter().any(|p| p.starts_with("billboards+blend")) && stats.pipelines.len() == 1, "{:?}", stats.pipelines);
    assert_eq!(extent(&hdr(px)), (32, 47, 24, 39));
    // An upright board stands on its position: (1, 0, 0) is its bottom centre.
    let axis = scene(vec![board("half-opaque.png", BillboardFacing::Axis, AlphaMode::Blend, [1.0, 0.0, 0.0], [1.0; 3])], vec![]);
    assert_eq!(extent(&hdr(render_desc(&axis).0)), (32, 47, 16, 31));
}

#[test]
fn alpha_testing_cuts_the_sprite_and_blending_sorts_back_to_front() {
    // Left half opaque, right half clear, in front of a red quad: the clear half shows the
    // red behind (nothing written there, not even depth).
    let red_wall = primitive(
        Primitive::Plane,
        "red",
        TransformDesc {
            translate: [0.0, 0.0, -5.0],
            rotate: Some(RotationDesc { euler: Some([90.0, 0.0, 0.0]), ..Default::default() }),
            scale: ScaleDesc::Uniform(4.0),
            ..Default::default()
        },
    );
    let s = scene(vec![board("half-alpha.png", BillboardFacing::View, AlphaMode::Test, [0.0; 3], [1.0; 3])], vec![red_wall]);
    let img = hdr(render_desc(&s).0);
    assert_eq!(img.get_pixel(28, 32).0[..3], [1.0, 1.0, 1.0], "the opaque half");
    assert_eq!(img.get_pixel(36, 32).0[..3], [1.0, 0.0, 0.0], "the clear half shows the wall");
    // Blended boards are sorted back to front each frame: listed near to far, prepared far
    // to near from the camera's position.
    let near_first = BillboardsDesc {
        positions: vec![[0.0, 0.0, 5.0], [0.0, 0.0, 0.0], [0.0, 0.0, -5.0]],
        ..board("half-opaque.png", BillboardFacing::View, AlphaMode::Blend, [0.0; 3], [1.0; 3])
    };
    let s = Scene::from_desc(&scene(vec![near_first], vec![]), &assets(), "sort").unwrap();
    let plan = ashlar::render::plan::FramePlan::new(&s);
    let p = ashlar::render::frame::prepare(&s, &plan, &[]);
    let z: Vec<f32> = p.billboards[0].iter().map(|q| q[2]).collect();
    assert_eq!(z, [-15.0, -10.0, -5.0], "camera-relative, farthest first");
}

#[test]
fn a_hundred_thousand_billboards_render_and_bad_input_is_an_error() {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("scenes/billboards.toml");
    let mut desc = load::read_scene_file(&path).unwrap();
    desc.output.width = 320;
    desc.output.height = 180;
    let scene = Scene::from_desc(&desc, path.parent().unwrap(), "billboards").unwrap();
    assert_eq!(scene.billboards[0].positions.len(), 100_000);
    let ctx = context();
    let mut r = ashlar::render::SceneRenderer::new(&ctx, &scene).unwrap();
    let img = ldr(r.render(&scene).unwrap());
    let green = img.pixels().filter(|p| p.0[1] as i32 > p.0[0] as i32 + 40 && p.0[1] as i32 > p.0[2] as i32 + 40).count();
    assert!(green > 5000, "the forest must show: {green} green pixels");
    drop(r);
    finish(ctx);

    let err = |b: BillboardsDesc| Scene::from_desc(&scene_with(b), &assets(), "t.toml").err().map(|e| e.to_string()).unwrap_or_default();
    let base = board("half-alpha.png", BillboardFacing::View, AlphaMode::Test, [0.0; 3], [1.0; 3]);
    assert!(err(BillboardsDesc { texture: data("nope.png"), ..base.clone() }).contains("billboards[0].texture"));
    assert!(err(BillboardsDesc { positions: vec![], ..base.clone() }).contains("billboards[0].positions"));
    assert!(err(BillboardsDesc { positions: vec![[f64::NAN, 0.0, 0.0]], ..base.clone() }).contains("billboards[0].positions[0]"));
    assert!(err(BillboardsDesc { size: [0.0, 1.0], ..base }).contains("billboards[0].size"));
}

fn scene_with(b: BillboardsDesc) -> SceneDesc {
    scene(vec![b], vec![])
}
