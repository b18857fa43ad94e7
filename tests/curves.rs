//! `[[curves]]`: every cubic form and NURBS drawn as lines (with control polygons), ribbons
//! and tubes; flattening within the pixel tolerance for the frame's camera; dashes; line
//! rasterization modes; bad curves are errors naming the key.

mod common;

use ashlar::curves::{CurveBasis, CurveDesc, CurveStyle, LineMode};
use ashlar::render::passes::lines;
use ashlar::scene::*;
use common::*;
use glam::DVec3;

const POINTS: [[f64; 3]; 7] =
    [[-1.5, -0.5, 0.0], [-1.0, 0.6, 0.0], [-0.4, -0.6, 0.0], [0.0, 0.2, 0.0], [0.5, 0.7, 0.0], [1.0, -0.4, 0.0], [1.5, 0.4, 0.0]];

fn scene(curves: Vec<CurveDesc>) -> SceneDesc {
    SceneDesc {
        output: OutputDesc { width: 160, height: 96, ..Default::default() },
        camera: CameraDesc { eye: [0.0, 0.0, 4.0], target: [0.0, 0.0, 0.0], fov_y: 40.0, ..Default::default() },
        materials: [("m".to_string(), material(ShadingModel::Lambert, [0.9, 0.5, 0.2]))].into(),
        lights: vec![LightDesc { kind: LightKind::Directional, direction: [0.2, -0.3, -1.0], ..Default::default() }],
        curves,
        ..Default::default()
    }
}

fn curve(basis: CurveBasis, style: CurveStyle) -> CurveDesc {
    let points = if basis == CurveBasis::Hermite { POINTS[..6].to_vec() } else { POINTS.to_vec() };
    CurveDesc { basis, points, style, material: Some("m".into()), ..Default::default() }
}

const FORMS: [CurveBasis; 6] =
    [CurveBasis::Interpolating, CurveBasis::Hermite, CurveBasis::Bezier, CurveBasis::Bspline, CurveBasis::CatmullRom, CurveBasis::Nurbs];

#[test]
fn every_form_draws_as_lines_with_its_control_polygon() {
    for basis in FORMS {
        let mut c = curve(basis, CurveStyle::Line);
        c.show_control = true;
        c.color = [1.0, 1.0, 0.0];
        let (px, stats) = render_desc(&scene(vec![c]));
        let img = ldr(px);
        std::fs::create_dir_all(out_dir().join("curves")).unwrap();
        img.save(out_dir().join(format!("curves/{basis:?}.png"))).unwrap();
        let yellow = img.pixels().filter(|p| p.0[0] > 200 && p.0[1] > 200 && p.0[2] < 50).count();
        let grey = img.pixels().filter(|p| p.0[0] > 60 && p.0[0] < 200 && (p.0[0] as i32 - p.0[2] as i32).abs() < 8).count();
        println!("{basis:?}: {} segments, {yellow} curve pixels, {grey} control pixels", stats.line_segments);
        assert!(stats.passes.iter().any(|p| p.starts_with("lines")), "{:?}", stats.passes);
        assert!(stats.pipelines.iter().any(|p| p.contains("line.vert")), "{:?}", stats.pipelines);
        assert!(yellow > 150 && grey > 100, "{basis:?}: {yellow} curve and {grey} control pixels");
    }
    // A scene without curves builds no line pass.
    let mut plain = scene(vec![]);
    plain.objects.push(primitive(Primitive::Sphere, "m", at([0.0; 3], 0.5)));
    let (_, stats) = render_desc(&plain);
    assert!(stats.passes.iter().all(|p| !p.starts_with("lines")) && stats.line_segments == 0);
}

/// The polyline each frame draws stays within tolerance_px of the curve (dense evaluation,
/// in pixels through the frame's camera), and the segment count follows the tolerance and
/// the distance: a camera twice as far needs fewer.
#[test]
fn lines_stay_within_the_pixel_tolerance_for_the_frames_camera() {
    for basis in FORMS {
        for tol in [1.0, 0.25, 0.05] {
            let mut c = curve(basis, CurveStyle::Line);
            c.tolerance_px = tol;
            let s = Scene::from_desc(&scene(vec![c]), &assets(), "t").unwrap();
            let map = s.camera.pixel_map(160, 96);
            let segs = &lines::segments(&s.curves, &s.camera, 160, 96)[0][0].2;
            // Dense points of the true curve, each against the nearest drawn segment.
            let dense = s.curves[0].polyline(&|p| map(p) * 1e3);
            let dist = |p: glam::DVec2| {
                segs.iter()
                    .map(|(a, b)| {
                        let (a, b) = (map(*a), map(*b));
                        let t = ((p - a).dot(b - a) / (b - a).length_squared().max(1e-30)).clamp(0.0, 1.0);
                        (p - (a + (b - a) * t)).length()
                    })
                    .fold(f64::INFINITY, f64::min)
            };
            let worst = dense.iter().map(|(p, _)| dist(map(*p))).fold(0.0, f64::max);
            assert!(worst <= tol * 1.01, "{basis:?} at {tol}: strays {worst:.4} px");
        }
        let count = |eye: f64| {
            let mut d = scene(vec![curve(basis, CurveStyle::Line)]);
            d.camera.eye = [0.0, 0.0, eye];
            let s = Scene::from_desc(&d, &assets(), "t").unwrap();
            lines::segments(&s.curves, &s.camera, 160, 96)[0][0].2.len()
        };
        let (near, far) = (count(4.0), count(16.0));
        println!("{basis:?}: {near} segments at distance 4, {far} at 16");
        assert!(far < near, "{basis:?}: {near} near, {far} far");
    }
}

#[test]
fn dashes_cut_the_line_in_pixels() {
    let mut c = curve(CurveBasis::CatmullRom, CurveStyle::Line);
    c.points = vec![[-2.0, 0.0, 0.0], [-1.0, 0.0, 0.0], [1.0, 0.0, 0.0], [2.0, 0.0, 0.0]];
    c.dash = Some([6.0, 4.0]);
    let s = Scene::from_desc(&scene(vec![c]), &assets(), "t").unwrap();
    let map = s.camera.pixel_map(160, 96);
    let segs = &lines::segments(&s.curves, &s.camera, 160, 96)[0][0].2;
    let drawn: f64 = segs.iter().map(|(a, b)| map(*a).distance(map(*b))).sum();
    let total = map(DVec3::new(-1.0, 0.0, 0.0)).distance(map(DVec3::new(1.0, 0.0, 0.0)));
    println!("dashed: {drawn:.1} px drawn of {total:.1}");
    assert!((drawn / total - 0.6).abs() < 0.05, "{drawn} of {total}");
}

#[test]
fn ribbons_and_tubes_are_lit_meshes() {
    for style in [CurveStyle::Ribbon, CurveStyle::Tube] {
        let mut c = curve(CurveBasis::Bspline, style);
        c.width = Some(0.15);
        // Coincident control points (a zero tangent) and a stretch seen end-on.
        c.points.insert(3, c.points[3]);
        c.points.push([1.5, 0.4, 2.0]);
        let s = Scene::from_desc(&scene(vec![c.clone()]), &assets(), "t").unwrap();
        let m = &s.meshes[s.objects[0].mesh];
        m.check().unwrap();
        assert!(m.normals.iter().all(|n| (DVec3::from(n.map(f64::from)).length() - 1.0).abs() < 1e-4), "{style:?}");
        let (px, stats) = render_desc(&scene(vec![c]));
        let img = ldr(px);
        let lit = img.pixels().filter(|p| p.0[0] > 60).count();
        println!("{style:?}: {} triangles, {lit} lit pixels", stats.triangles_drawn);
        assert!(lit > 400 && stats.line_segments == 0, "{style:?}: {lit}");
    }
}

#[test]
fn line_modes_render_and_bresenham_is_one_pixel_a_column() {
    for mode in [LineMode::Default, LineMode::Rectangular, LineMode::Bresenham, LineMode::Smooth] {
        let mut c = curve(CurveBasis::Bezier, CurveStyle::Line);
        // A shallow straight line (slope 0.25 on screen): Bresenham lights one pixel in each column.
        c.points = vec![[-1.2, -0.2, 0.0], [-0.4, 0.0, 0.0], [0.4, 0.2, 0.0], [1.2, 0.4, 0.0]];
        c.line_mode = mode;
        c.width = Some(1.0);
        let (px, stats) = render_desc(&scene(vec![c]));
        let img = ldr(px);
        assert!(stats.pipelines.iter().any(|p| p.contains(&format!("lines ({mode:?})").to_lowercase())), "{:?}", stats.pipelines);
        let columns: Vec<usize> = (0..160).map(|x| (0..96).filter(|&y| img.get_pixel(x, y).0[0] > 127).count()).collect();
        let lit: Vec<&usize> = columns.iter().filter(|c| **c > 0).collect();
        println!("{mode:?}: {} columns lit, at most {} pixels a column", lit.len(), columns.iter().max().unwrap());
        assert!(lit.len() > 60, "{mode:?}");
        if mode == LineMode::Bresenham {
            assert!(lit.iter().all(|c| **c == 1), "{columns:?}");
        }
    }
}

#[test]
fn bad_curves_name_the_key() {
    let err = |c: CurveDesc| Scene::from_desc(&scene(vec![c]), &assets(), "t.toml").err().map(|e| e.to_string()).unwrap_or_default();
    let mut c = curve(CurveBasis::Bezier, CurveStyle::Line);
    c.points.pop();
    assert!(err(c).contains("curves[0].points"), "bezier count");
    let mut c = curve(CurveBasis::Nurbs, CurveStyle::Line);
    c.weights = vec![1.0, 1.0, 0.0, 1.0, 1.0, 1.0, 1.0];
    assert!(err(c).contains("weight 2"));
    let mut c = curve(CurveBasis::Nurbs, CurveStyle::Line);
    c.knots = vec![0.0, 0.0, 0.0, 0.0, 0.5, 0.3, 1.0, 1.0, 1.0, 1.0, 1.0];
    assert!(err(c).contains("non-decreasing"));
    let mut c = curve(CurveBasis::CatmullRom, CurveStyle::Line);
    c.points = vec![[0.0; 3]; 3];
    assert!(err(c).contains("at least 4"));
    let mut c = curve(CurveBasis::CatmullRom, CurveStyle::Tube);
    c.material = Some("nope".into());
    assert!(err(c).contains("curves[0].material"));
    let mut c = curve(CurveBasis::CatmullRom, CurveStyle::Line);
    c.points[2][1] = f64::NAN;
    assert!(err(c).contains("point 2 is not finite"));
    let mut c = curve(CurveBasis::CatmullRom, CurveStyle::Line);
    c.tolerance_px = 0.0;
    assert!(err(c).contains("tolerance_px"));
    let mut d = scene(vec![curve(CurveBasis::CatmullRom, CurveStyle::Line)]);
    d.render.integrator = Integrator::Whitted;
    let e = Scene::from_desc(&d, &assets(), "t.toml").err().unwrap().to_string();
    assert!(e.contains("curves[0].style") && e.contains("rasterizer only"), "{e}");
    let toml = "[[curves]]\nbasis = \"spiral\"\npoints = [[0,0,0]]\n";
    let (k, e) = ashlar::scene::load::parse_toml(toml).err().unwrap();
    assert!(e.contains("spiral") && k.contains("curves"), "{k}: {e}");
}

/// Far from the origin (everything moved by 10^6): lines are made camera-relative in f64,
/// so the picture is the one at the origin.
#[test]
fn lines_far_from_the_origin_draw_as_at_the_origin() {
    let near = scene(vec![curve(CurveBasis::CatmullRom, CurveStyle::Line)]);
    let mut far = near.clone();
    let off = [1e6, -2e6, 3e6];
    for p in &mut far.curves[0].points {
        (0..3).for_each(|i| p[i] += off[i]);
    }
    (0..3).for_each(|i| {
        far.camera.eye[i] += off[i];
        far.camera.target[i] += off[i];
    });
    let (a, b) = (ldr(render_desc(&near).0), ldr(render_desc(&far).0));
    let differ = a.pixels().zip(b.pixels()).filter(|(p, q)| p.0 != q.0).count();
    println!("{differ} pixels differ");
    assert!(differ <= 4, "{differ} pixels differ");
}
