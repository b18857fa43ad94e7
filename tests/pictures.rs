//! The first pictures, rendered on the real device with validation on: goldens, and checks
//! that culling, depth, MSAA, readback formats and re-rendering really work.

mod common;

use ashlar::demo::{texels, Cube, CubeOptions, TexturedQuad, Triangle, FACE_COLORS};
use ashlar::gpu::{ColorFormat, CullMode};
use ashlar::output::Pixels;
use ashlar::render::{Renderer, TargetDesc};
use common::{assert_golden, context, count_color, finish};

const W: u32 = 320;
const H: u32 = 240;
const BACKGROUND: [f32; 4] = [0.0, 0.0, 0.0, 1.0];
/// Pixels on the cube's silhouette that may change hands between faces (of 76,800).
const SILHOUETTE_PIXELS: usize = 8;

#[test]
fn triangle_matches_golden() {
    let ctx = context();
    let desc = TargetDesc::new(W, H);
    let mut r = Renderer::new(&ctx, desc).unwrap();
    let tri = Triangle::new(&ctx, &desc).unwrap();
    r.render(&[&tri]).unwrap();
    let img = r.rgba8().unwrap();
    // The vertex colours land where the shader puts them: red at the top, blue bottom left.
    let near_top = img.get_pixel(W / 2, (H as f32 * 0.22) as u32 + 2).0;
    assert!(near_top[0] > 200 && near_top[2] < 60, "top vertex should be red, got {near_top:?}");
    assert_golden("triangle", &img);
    drop((tri, r));
    finish(ctx);
}

#[test]
fn cube_msaa4_matches_golden() {
    let ctx = context();
    let desc = TargetDesc::new(W, H).samples(4);
    let mut r = Renderer::new(&ctx, desc).unwrap();
    let cube = Cube::new(&ctx, &desc, CubeOptions::default()).unwrap();
    r.render(&[&cube]).unwrap();
    assert_golden("cube-msaa4", &r.rgba8().unwrap());
    drop((cube, r));
    finish(ctx);
}

#[test]
fn textured_quad_samples_every_texel() {
    let ctx = context();
    let desc = TargetDesc::new(64, 64);
    let mut r = Renderer::new(&ctx, desc).unwrap();
    let quad = TexturedQuad::new(&ctx, &desc).unwrap();
    r.render(&[&quad]).unwrap();
    let img = r.rgba8().unwrap();
    // Each texel covers 16x16 pixels; its centre must carry the texel's colour (sRGB in,
    // linear in the shader, sRGB out: a round trip within one level).
    for (i, t) in texels().iter().enumerate() {
        let (x, y) = ((i as u32 % 4) * 16 + 8, (i as u32 / 4) * 16 + 8);
        let p = img.get_pixel(x, y).0;
        for c in 0..4 {
            assert!(p[c].abs_diff(t[c]) <= 1, "texel {i} at ({x},{y}): got {p:?}, texture has {t:?}");
        }
    }
    assert_golden("textured-quad", &img);
    drop((quad, r));
    finish(ctx);
}

/// Renders the cube without MSAA (so every covered pixel is exactly one face colour) and
/// counts the pixels of each face colour.
fn face_pixels(ctx: &ashlar::Context, cull: CullMode, depth_test: bool) -> ([usize; 6], [bool; 6]) {
    let desc = TargetDesc::new(W, H);
    let mut r = Renderer::new(ctx, desc).unwrap();
    r.clear = BACKGROUND;
    let cube = Cube::new(ctx, &desc, CubeOptions { cull, depth_test, ..Default::default() }).unwrap();
    r.render(&[&cube]).unwrap();
    let img = r.rgba8().unwrap();
    (FACE_COLORS.map(|c| count_color(&img, c)), cube.front_faces())
}

#[test]
fn back_faces_are_culled_and_the_near_face_wins() {
    let ctx = context();
    let (reference, front) = face_pixels(&ctx, CullMode::Back, true);
    assert_eq!(front.iter().filter(|f| **f).count(), 3, "the default view shows three faces");
    for (face, (&n, &is_front)) in reference.iter().zip(&front).enumerate() {
        if is_front {
            assert!(n > 1000, "front face {face} should cover many pixels, has {n}");
        } else {
            assert_eq!(n, 0, "back face {face} must not be visible");
        }
    }

    // Culling alone (no depth test): the back faces, drawn after the front ones, are
    // dropped before they can overwrite anything.
    let (culled_only, _) = face_pixels(&ctx, CullMode::Back, false);
    assert_eq!(culled_only, reference, "culling without depth test must give the same picture");

    // Depth alone (no culling): back faces are rasterized but lose the depth test. Only a
    // pixel whose centre lies exactly on a silhouette edge may go to a back face (the
    // rasterization rule treats the edge's two windings differently): a few pixels at most.
    let (depth_only, _) = face_pixels(&ctx, CullMode::None, true);
    for face in 0..6 {
        let d = depth_only[face].abs_diff(reference[face]);
        assert!(d <= SILHOUETTE_PIXELS, "face {face}: {} vs {} with culling ({depth_only:?})", depth_only[face], reference[face]);
    }

    // Neither: the last-drawn back face (-Z, yellow) paints over the front. This shows the
    // two checks above could fail.
    let (neither, _) = face_pixels(&ctx, CullMode::None, false);
    let back_visible: usize = neither.iter().zip(&front).filter(|(_, f)| !**f).map(|(n, _)| *n).sum();
    assert!(back_visible > 1000, "without culling or depth test back faces must show: {neither:?}");

    // Culling the front faces leaves exactly the back faces.
    let (front_culled, _) = face_pixels(&ctx, CullMode::Front, true);
    for (face, (&n, &is_front)) in front_culled.iter().zip(&front).enumerate() {
        assert_eq!(n == 0, is_front, "with front-face culling face {face} has {n} pixels");
    }
    finish(ctx);
}

#[test]
fn msaa_resolves_edges_to_blends() {
    let ctx = context();
    let mixed = |samples| {
        let desc = TargetDesc::new(W, H).samples(samples);
        let mut r = Renderer::new(&ctx, desc).unwrap();
        r.clear = BACKGROUND;
        let cube = Cube::new(&ctx, &desc, CubeOptions::default()).unwrap();
        r.render(&[&cube]).unwrap();
        let img = r.rgba8().unwrap();
        let pure: Vec<[u8; 3]> = FACE_COLORS.iter().copied().chain([[0, 0, 0]]).collect();
        img.pixels().filter(|p| !pure.iter().any(|c| p.0[..3] == *c)).count()
    };
    let (one, four) = (mixed(1), mixed(4));
    assert_eq!(one, 0, "without MSAA every pixel is a face colour or the background");
    assert!(four > 200, "4x MSAA must blend edge pixels, found {four}");
    finish(ctx);
}

#[test]
fn rendering_again_reuses_everything_and_is_deterministic() {
    let ctx = context();
    let desc = TargetDesc::new(W, H).samples(4);
    let mut r = Renderer::new(&ctx, desc).unwrap();
    let mut cube = Cube::new(&ctx, &desc, CubeOptions::default()).unwrap();
    r.render(&[&cube]).unwrap();
    let first = r.rgba8().unwrap();
    cube.set_rotation(80.0, -30.0).unwrap();
    r.render(&[&cube]).unwrap();
    let turned = r.rgba8().unwrap();
    assert_ne!(first, turned, "a new rotation must change the picture");
    cube.set_rotation(35.0, 25.0).unwrap();
    r.render(&[&cube]).unwrap();
    assert!(first == r.rgba8().unwrap(), "the same frame rendered twice must be bit-identical");
    drop((cube, r));
    finish(ctx);
}

#[test]
fn float_targets_read_back_linear_values_and_save_exr() {
    let ctx = context();
    let mut blue_pixels = Vec::new();
    for format in [ColorFormat::Rgba16F, ColorFormat::Rgba32F] {
        let desc = TargetDesc::new(W, H).format(format);
        let mut r = Renderer::new(&ctx, desc).unwrap();
        r.clear = [0.25, 0.5, 2.0, 1.0];
        let cube = Cube::new(&ctx, &desc, CubeOptions::default()).unwrap();
        r.render(&[&cube]).unwrap();
        let img = r.rgba32f().unwrap();
        // The clear colour is linear and unclamped in a float target.
        assert_eq!(img.get_pixel(0, 0).0, [0.25, 0.5, 2.0, 1.0], "{format:?}");
        // Interpolating a constant vertex colour gives 1 minus an ulp or so, not exactly 1;
        // half floats are spaced 2^-11 (4.9e-4) just below 1, so allow two such steps.
        let near = |p: &image::Rgba<f32>, q: [f32; 4]| p.0.iter().zip(q).all(|(a, b)| (a - b).abs() < 1e-3);
        let blue = img.pixels().filter(|p| near(p, [0.0, 0.0, 1.0, 1.0])).count();
        assert!(blue > 1000, "{format:?}: the +Z face should be pure linear blue");
        blue_pixels.push(blue);

        let path = common::out_dir().join(format!("cube-{format:?}.exr"));
        std::fs::create_dir_all(common::out_dir()).unwrap();
        r.pixels().unwrap().save(&path).unwrap();
        let back = image::open(&path).unwrap().to_rgba32f();
        assert_eq!(back, img, "{format:?}: EXR must round-trip the float pixels");
        drop((cube, r));
    }
    // The same frame into an 8-bit sRGB target covers the same pixels with the same face,
    // and asking it for float pixels is an error, not a silent conversion.
    let desc = TargetDesc::new(W, H);
    let mut r = Renderer::new(&ctx, desc).unwrap();
    let cube = Cube::new(&ctx, &desc, CubeOptions::default()).unwrap();
    r.render(&[&cube]).unwrap();
    let Pixels::Ldr(ldr) = r.pixels().unwrap() else { panic!("an sRGB target gives 8-bit pixels") };
    assert_eq!(count_color(&ldr, [0, 0, 255]), blue_pixels[0]);
    assert_eq!(blue_pixels[0], blue_pixels[1]);
    let err = r.rgba32f().unwrap_err().to_string();
    assert!(err.contains("float image was asked of a Rgba8Srgb target"), "{err}");
    drop((cube, r));
    finish(ctx);
}
