//! Auto exposure (`output.auto_exposure`), the frame graph pass every integrator ends with:
//! the exposure the GPU measured against the CPU twin of its shaders on the same float
//! pixels (rasterized and path traced), against a closed form on a uniform grey, a picture
//! that does not change when every light is made four times brighter, and nothing of it
//! built for a scene that does not ask.

mod common;

use ashlar::output::encode;
use ashlar::render::passes::exposure::{from_histogram, histogram, AutoExposure};
use ashlar::scene::{Integrator, OutputFormat, RadiosityDesc, SceneDesc, Tonemap};
use common::*;

fn auto(mut desc: SceneDesc, tonemap: Tonemap) -> SceneDesc {
    desc.output.auto_exposure = true;
    desc.output.tonemap = tonemap;
    desc
}

/// The same frame as float pixels, with no exposure pass.
fn float_pixels(desc: &SceneDesc) -> image::Rgba32FImage {
    let mut d = desc.clone();
    (d.output.format, d.output.auto_exposure) = (OutputFormat::Hdr, false);
    let (px, stats) = render_desc(&d);
    assert_eq!(stats.auto_exposure, None);
    hdr(px)
}

/// The GPU's exposure is the twin's on the same pixels (up to a pixel or so in a thousand
/// landing in the next bin where GPU and CPU log2 differ in the last bit), and the picture
/// is those pixels tone mapped with it.
fn matches_the_twin(desc: &SceneDesc, what: &str) -> AutoExposure {
    let (px, stats) = render_desc(desc);
    let gpu = stats.auto_exposure.unwrap_or_else(|| panic!("{what}: no auto exposure in the stats"));
    let floats = float_pixels(desc);
    let twin = from_histogram(&histogram(floats.as_raw()));
    assert_eq!(gpu.counted, twin.counted, "{what}");
    // A pixel one bin over moves the mean by 1/8 EV over the count: one in a thousand is
    // 1.25e-4 EV, 2^1.25e-4 - 1 = 8.7e-5 in exposure.
    assert!((gpu.mean_ev - twin.mean_ev).abs() <= 1.25e-4, "{what}: GPU {gpu:?}, CPU {twin:?}");
    assert!((gpu.exposure / twin.exposure - 1.0).abs() <= 8.7e-5, "{what}: GPU {gpu:?}, CPU {twin:?}");
    let o = &desc.output;
    assert_eq!(ldr(px), encode(&floats, o.tonemap, o.exposure * gpu.exposure, o.encoding), "{what}: the picture");
    gpu
}

#[test]
fn the_gpu_exposure_is_the_cpu_twins_for_every_integrator() {
    let raster = matches_the_twin(&auto(scene_file("showcase.toml", 200, 150), Tonemap::Aces), "rasterized");
    assert!(raster.counted == 200 * 150 && raster.exposure > 0.0, "{raster:?}");
    let mut path = auto(scene_file("cornell-box.toml", 48, 48), Tonemap::Reinhard);
    path.render.samples_per_pixel = 4;
    let traced = matches_the_twin(&path, "path traced");
    // The box's black background is not counted; its walls are.
    assert!(traced.counted > 48 * 48 / 2 && traced.counted <= 48 * 48, "{traced:?}");
    let whitted = matches_the_twin(&auto(scene_file("whitted.toml", 64, 48), Tonemap::Aces), "Whitted");
    assert!(whitted.counted > 0, "{whitted:?}");
    let mut radiosity = path.clone();
    radiosity.render.integrator = Integrator::Radiosity;
    radiosity.radiosity = RadiosityDesc { max_patch_area: Some(20_000.0), tolerance: 1e-2, ..Default::default() };
    let solved = matches_the_twin(&radiosity, "radiosity");
    assert!(solved.counted > 48 * 48 / 2, "{solved:?}");
}

/// A picture of the background alone (the one object is behind the eye), a grey of 0.3: every pixel in the bin of log2 0.3,
/// the exposure maps that bin's centre to 0.18.
#[test]
fn a_uniform_grey_gets_the_exposure_of_its_bin() {
    let mut desc = auto(scene_file("showcase.toml", 64, 48), Tonemap::None);
    // One object, behind the eye (a scene must have something to draw).
    desc.objects.truncate(1);
    desc.objects[0].transform = at([0.0, 0.0, 50.0], 1.0);
    desc.output.background = vec![0.3, 0.3, 0.3, 1.0];
    let (px, stats) = render_desc(&desc);
    let a = stats.auto_exposure.expect("auto exposure");
    let bin = ((0.3f64.log2() + 16.0) * 8.0 + 0.5).floor();
    let centre = bin / 8.0 - 16.0;
    assert_eq!(a.counted, 64 * 48);
    assert!((a.mean_ev as f64 - centre).abs() < 1e-5, "{a:?}, bin centre {centre}");
    let exposure = 0.18 / centre.exp2();
    assert!((a.exposure as f64 / exposure - 1.0).abs() < 1e-5, "{a:?}, {exposure}");
    let want = (ashlar::output::linear_to_srgb((0.3 * exposure) as f32) * 255.0).round() as i32;
    let got = ldr(px).get_pixel(10, 10).0;
    assert!((got[0] as i32 - want).abs() <= 1, "{got:?} against {want}");
}

/// Every light, the ambient one and the background four times brighter: the float pixels
/// are exactly four times as large (a power of two), the histogram moves 16 bins, and the
/// auto-exposed picture stays the same. Without auto exposure it does not.
#[test]
fn four_times_the_light_leaves_an_auto_exposed_picture_unchanged() {
    let base = auto(scene_file("showcase.toml", 160, 120), Tonemap::Aces);
    let mut bright = base.clone();
    bright.lights.iter_mut().for_each(|l| l.intensity *= 4.0);
    bright.output.background.iter_mut().take(3).for_each(|c| *c *= 4.0);
    let (a, sa) = render_desc(&base);
    let (b, sb) = render_desc(&bright);
    let (ea, eb) = (sa.auto_exposure.unwrap(), sb.auto_exposure.unwrap());
    // Every count 16 bins over: the means differ by 2 EV up to the rounding of the f32 sums
    // of count x centre (19,200 pixels at up to 16 EV: 1e-4 EV at most, 7e-5 in exposure).
    assert!((eb.mean_ev - ea.mean_ev - 2.0).abs() < 1e-4, "{ea:?} {eb:?}");
    assert!((ea.exposure / eb.exposure / 4.0 - 1.0).abs() < 1e-4, "{ea:?} {eb:?}");
    let (a, b) = (ldr(a), ldr(b));
    let differ = a.pixels().zip(b.pixels()).filter(|(p, q)| p != q).count();
    let most = a.pixels().zip(b.pixels()).flat_map(|(p, q)| (0..3).map(move |c| (p[c] as i32 - q[c] as i32).abs())).max();
    assert!(differ <= a.len() / 4 / 1000 && most <= Some(1), "{differ} pixels differ, by up to {most:?}");
    // The same two scenes at a fixed exposure are different pictures.
    let fixed = |mut d: SceneDesc| {
        d.output.auto_exposure = false;
        ldr(render_desc(&d).0)
    };
    let (fa, fb) = (fixed(base), fixed(bright));
    assert!(fa.pixels().zip(fb.pixels()).filter(|(p, q)| p != q).count() > fa.len() / 4 / 2);
}

/// A scene that does not ask builds none of it; one with float output measures nothing
/// (its pixels are not tone mapped).
#[test]
fn nothing_of_it_is_built_where_it_is_not_asked_for() {
    let (_, plain) = render_desc(&scene_file("showcase.toml", 64, 48));
    assert!(plain.auto_exposure.is_none());
    assert!(!plain.graph.iter().any(|l| l.contains("exposure")), "{:?}", plain.graph);
    // Without it the graph's transients are the target's images alone.
    let target: u64 = plain.resources.iter().filter(|(n, _)| n.starts_with("target ") && !n.contains("readback")).map(|r| r.1).sum();
    assert_eq!(plain.transient_memory.0, target, "{:?}", plain.resources);
    let mut hdr_out = auto(scene_file("showcase.toml", 64, 48), Tonemap::Aces);
    hdr_out.output.format = OutputFormat::Hdr;
    let (_, stats) = render_desc(&hdr_out);
    assert!(stats.auto_exposure.is_none() && !stats.passes.iter().any(|p| p.contains("exposure")), "{:?}", stats.passes);
    let (_, stats) = render_desc(&auto(scene_file("showcase.toml", 64, 48), Tonemap::Aces));
    let target: u64 = stats.resources.iter().filter(|(n, _)| n.starts_with("target ") && !n.contains("readback")).map(|r| r.1).sum();
    assert_eq!(stats.transient_memory.0, target + 256 * 4, "the histogram, its one transient beside the target's images");
    assert!(stats.graph.iter().any(|l| l.starts_with("(transient) auto exposure histogram")), "{:?}", stats.graph);
}
