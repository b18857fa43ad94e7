//! Progressive path tracing on the Cornell box: samples added to a finished frame, each
//! picture's own error estimate against its true error (from a converged reference), and
//! adaptive sampling against uniform sampling for the same target.

mod common;

use ashlar::gi::PictureError;
use ashlar::render::SceneRenderer;
use ashlar::scene::render_settings::REL_MSE_EPSILON;
use ashlar::scene::*;
use common::*;

fn cornell(size: u32, spp: u32) -> SceneDesc {
    let mut d = scene_file("cornell-box.toml", size, size);
    d.output.format = OutputFormat::Hdr;
    d.render.samples_per_pixel = spp;
    d.render.max_depth = 6;
    d
}

fn luminance(p: &image::Rgba<f32>) -> f64 {
    0.2126 * p.0[0] as f64 + 0.7152 * p.0[1] as f64 + 0.0722 * p.0[2] as f64
}

/// The true relative MSE of `img` against `reference`, on luminance with the estimate's eps.
fn rel_mse(img: &image::Rgba32FImage, reference: &image::Rgba32FImage) -> f64 {
    let n = img.pixels().count() as f64;
    img.pixels()
        .zip(reference.pixels())
        .map(|(a, r)| {
            let (a, r) = (luminance(a), luminance(r));
            (a - r).powi(2) / (r * r + REL_MSE_EPSILON)
        })
        .sum::<f64>()
        / n
}

/// Renders `d` with `extra` samples added in steps after the first frame; the pictures and
/// the last error estimate.
fn progressive(d: &SceneDesc, steps: &[u32]) -> (Vec<image::Rgba32FImage>, PictureError) {
    let scene = Scene::from_desc(d, &assets(), "cornell-box.toml").unwrap_or_else(|e| panic!("{e}"));
    let ctx = context();
    let mut r = SceneRenderer::new(&ctx, &scene).unwrap();
    let mut out = vec![hdr(r.render(&scene).unwrap())];
    for &s in steps {
        out.push(hdr(r.render_more(&scene, s).unwrap()));
    }
    let e = r.stats().trace.as_ref().unwrap().error;
    drop(r);
    finish(ctx);
    (out, e)
}

/// More samples continue the same frame: 32 + 32 + 64 samples are the same bits however the
/// image is tiled, the counts add up, and the estimated error falls as 1 / samples.
#[test]
fn samples_added_to_a_frame_continue_it() {
    let base = cornell(24, 32);
    let (a, e) = progressive(&base, &[32, 64]);
    let mut tiled = base.clone();
    tiled.render.tile = Some(8);
    let (b, e_tiled) = progressive(&tiled, &[32, 64]);
    assert!(a.iter().zip(&b).all(|(x, y)| x.as_raw() == y.as_raw()), "the same bits with tiles of 8");
    assert_eq!(e, e_tiled);
    assert_eq!((e.min_samples, e.max_samples), (128, 128));
    let (_, e8) = progressive(&base, &[]);
    let ratio = e.rel_mse / e8.rel_mse;
    println!("estimated relMSE: 32 samples {:.3e}, 128 samples {:.3e} (ratio {ratio:.3}, 1/4 expected)", e8.rel_mse, e.rel_mse);
    assert!((0.15..0.4).contains(&ratio), "{ratio}");
    // The pictures approach each other: 128 samples differ less from 64 than 64 from 32.
    assert!(rel_mse(&a[2], &a[1]) < rel_mse(&a[1], &a[0]));
}

/// The picture's own estimate of its relative MSE is close to its true error against a
/// converged reference (4096 samples, its own error 1/128 of the 32-sample picture's), and
/// adaptive sampling (`render.target_error`) meets a target with samples that, spent
/// uniformly, leave the picture short of it: it gets there sooner.
#[test]
fn the_error_estimate_is_honest_and_adaptive_sampling_needs_fewer_samples() {
    let size = 24;
    let (refs, e_ref) = progressive(&cornell(size, 64), &[4032]);
    let reference = &refs[1];
    assert_eq!(e_ref.mean_samples, 4096.0);

    let (low, e16) = progressive(&cornell(size, 32), &[]);
    let truth = rel_mse(&low[0], reference);
    println!("32 samples: estimated relMSE {:.3e}, true {truth:.3e} (ratio {:.3})", e16.rel_mse, e16.rel_mse / truth);
    assert!((0.6..1.6).contains(&(e16.rel_mse / truth)), "estimate {} against {truth}", e16.rel_mse);

    let target = 2e-3;
    let mut adaptive = cornell(size, 32);
    adaptive.render.target_error = Some(target);
    let (ada, e_ada) = progressive(&adaptive, &[]);
    let ada_truth = rel_mse(&ada[0], reference);
    // Uniform sampling with the same samples in all.
    let budget = e_ada.mean_samples.round() as u32;
    let (uni, e_uni) = progressive(&cornell(size, 32), &[budget - 32]);
    let uni_truth = rel_mse(&uni[1], reference);
    println!(
        "target {target:.0e}: adaptive mean {:.1} samples per pixel (least {}, most {}), true relMSE {ada_truth:.3e} \
         (estimate {:.3e}); uniform {budget}: true relMSE {uni_truth:.3e} (estimate {:.3e})",
        e_ada.mean_samples, e_ada.min_samples, e_ada.max_samples, e_ada.rel_mse, e_uni.rel_mse
    );
    assert!(e_ada.rel_mse <= target, "adaptive sampling stopped at the target by its estimate");
    assert!(ada_truth < target, "and in truth");
    assert!(uni_truth > target, "uniform sampling with as many samples has not reached it");
    assert!(uni_truth > 1.5 * ada_truth, "adaptive sampling spent the same samples better");
    assert!(e_ada.max_samples > 4 * e_ada.min_samples, "it spent them unevenly");
}

#[test]
fn adding_samples_to_a_rasterized_frame_is_an_error() {
    let mut d = cornell(8, 1);
    d.render.integrator = Integrator::Raster;
    let scene = Scene::from_desc(&d, &assets(), "cornell-box.toml").unwrap();
    let ctx = context();
    let mut r = SceneRenderer::new(&ctx, &scene).unwrap();
    r.render(&scene).unwrap();
    let e = r.render_more(&scene, 4).unwrap_err().to_string();
    assert!(e.contains("render.integrator"), "{e}");
    drop(r);
    finish(ctx);
}

#[test]
fn bad_adaptive_settings_name_the_key() {
    let err = |d: SceneDesc| Scene::from_desc(&d, &assets(), "t.toml").err().map(|e| e.to_string()).unwrap_or_default();
    for bad in [0.0, -1.0, f64::NAN, f64::INFINITY] {
        let mut d = cornell(8, 4);
        d.render.target_error = Some(bad);
        assert!(err(d).contains("render.target_error"), "{bad}");
    }
    let mut d = cornell(8, 64);
    d.render.target_error = Some(1e-2);
    d.render.max_samples_per_pixel = 16;
    assert!(err(d).contains("render.max_samples_per_pixel"));
    let mut d = cornell(8, 0);
    d.render.samples_per_pixel = 0;
    assert!(err(d).contains("render.samples_per_pixel"));
}
