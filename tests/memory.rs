//! Out of device memory: a context made with a memory limit (`ContextOptions::memory_limit`,
//! standing in for a full GPU, which cannot be provoked safely on a shared machine) refuses
//! what does not fit with `Error::OutOfDeviceMemory`, naming what asked; nothing leaks, and
//! the renderers that fit go on rendering the same pictures, both when a new renderer does
//! not fit and when a running one needs more memory mid-run.

mod common;

use ashlar::render::{render_sequence, SceneRenderer, SequenceOptions};
use ashlar::scene::Scene;
use ashlar::{Context, ContextOptions, Error, Failure};
use ashlar_harness::run::{run_suite, RunOptions, Status};
use ashlar_harness::suite::Suite;
use common::*;

fn scene(name: &str, width: u32, height: u32) -> Scene {
    scene_at(name, width, height, 1.0)
}

/// The scene with its eye moved along the view to `distance` times as far from the target.
fn scene_at(name: &str, width: u32, height: u32, distance: f64) -> Scene {
    let base = std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("scenes");
    let mut desc = scene_file(name, width, height);
    let c = &mut desc.camera;
    c.eye = std::array::from_fn(|i| c.target[i] + (c.eye[i] - c.target[i]) * distance);
    Scene::from_desc(&desc, &base, name).unwrap_or_else(|e| panic!("{e}"))
}

fn limited(bytes: u64) -> Context {
    Context::new(&ContextOptions::default().with_validation(true).with_memory_limit(bytes)).expect("a Vulkan device")
}

fn in_use(ctx: &Context) -> u64 {
    ctx.device_memory().allocated_bytes
}

fn expect_out_of_memory(e: Error, what: &str) {
    let text = e.to_string();
    assert!(matches!(e, Error::OutOfDeviceMemory { .. }), "expected out of device memory, got: {text}");
    assert!(text.contains(what) && text.contains("limit"), "the message names neither {what:?} nor the limit: {text}");
    assert_eq!(e.failure(), Failure::Device, "out of memory is worth a retry elsewhere: {text}");
}

#[test]
fn a_scene_beyond_the_limit_fails_clearly_and_the_context_goes_on() {
    let ctx = limited(96 << 20);
    let small = scene("shadows.toml", 64, 48);
    // 4096 x 4096 with 4x MSAA: 256 MiB of colour samples alone.
    let big = scene("shadows.toml", 4096, 4096);
    let mut renderer = SceneRenderer::new(&ctx, &small).unwrap();
    let first = ldr(renderer.render(&small).unwrap());
    let held = in_use(&ctx);
    assert!(held > 0 && held < 96 << 20);

    for _ in 0..2 {
        let e = SceneRenderer::new(&ctx, &big).err().expect("a 4096x4096 MSAA target within 96 MiB");
        expect_out_of_memory(e, "target");
        assert_eq!(in_use(&ctx), held, "the refused renderer left memory behind");
    }
    // The renderer made before goes on, and a new one fits as the first did.
    assert_eq!(ldr(renderer.render(&small).unwrap()), first);
    let mut again = SceneRenderer::new(&ctx, &small).unwrap();
    assert_eq!(ldr(again.render(&small).unwrap()), first);
    drop((renderer, again));
    assert_eq!(in_use(&ctx), 0, "memory held after every renderer is gone");
    finish(ctx);
}

/// Lines are flattened every frame for that frame's camera, so a camera that comes close
/// needs a bigger vertex buffer mid-run. Under a limit just above what the far frames
/// need, the near frame fails, and the far frames go on as before.
#[test]
fn a_frame_that_needs_more_memory_mid_run_fails_and_the_renderer_goes_on() {
    let far = scene_at("curves.toml", 160, 90, 40.0);
    let near = scene_at("curves.toml", 160, 90, 0.5);

    let ctx = limited(64 << 20);
    let mut r = SceneRenderer::new(&ctx, &far).unwrap();
    let first = ldr(r.render(&far).unwrap());
    // Just above what the far frames hold.
    let measured = in_use(&ctx);
    ctx.set_memory_limit(Some(measured + 1024));
    assert_eq!(in_use(&ctx), measured);
    for _ in 0..2 {
        expect_out_of_memory(r.render(&near).expect_err("the near frame within the limit"), "line vertices");
        assert_eq!(in_use(&ctx), measured);
        assert_eq!(ldr(r.render(&far).unwrap()), first, "the far frame changed after a failed frame");
    }
    // Once the memory is there, the near frame renders, and the far one after it is the same.
    ctx.set_memory_limit(None);
    let close = ldr(r.render(&near).unwrap());
    assert!(in_use(&ctx) > measured && close != first);
    assert_eq!(ldr(r.render(&far).unwrap()), first);
    drop(r);
    finish(ctx);
}

/// More frames in flight than fit: refused, and the renderer renders on with what it had.
#[test]
fn more_frames_in_flight_than_fit_are_refused() {
    let small = scene("shadows.toml", 256, 192);
    let ctx = limited(64 << 20);
    let mut r = SceneRenderer::new(&ctx, &small).unwrap();
    let first = ldr(r.render(&small).unwrap());
    ctx.set_memory_limit(Some(in_use(&ctx) + 4096));
    expect_out_of_memory(r.set_frames_in_flight(4).expect_err("four frame slots within the limit"), "limit");
    assert_eq!(ldr(r.render(&small).unwrap()), first);
    // With the limit lifted the slots are made and the frames are the same.
    ctx.set_memory_limit(None);
    r.set_frames_in_flight(4).unwrap();
    assert_eq!(ldr(r.render(&small).unwrap()), first);
    drop(r);
    finish(ctx);
}

/// The target's images are the frame graph's transients: the supersampling level, used
/// only after the rendering scope, shares bytes with its attachments, and a graph rebuilt
/// for more frames in flight takes the same memory for them (not made anew while the old
/// graph still holds its own), so that each slot adds its readback and host copies, not
/// another set of attachments. The pictures stay the same.
#[test]
fn more_frames_in_flight_share_the_targets_images() {
    let ctx = limited(1 << 30);
    let base = std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("scenes");
    let mut desc = scene_file("shadows.toml", 256, 192);
    (desc.output.msaa, desc.output.supersampling) = (4, 2);
    let s = Scene::from_desc(&desc, &base, "shadows.toml").unwrap();
    let mut r = SceneRenderer::new(&ctx, &s).unwrap();
    let first = ldr(r.render(&s).unwrap());
    let stats = r.stats().clone();
    let images: u64 =
        stats.resources.iter().filter(|(n, _)| n.starts_with("target ") && !n.starts_with("target readback")).map(|r| r.1).sum();
    // Colour and depth at 512x384 with 4 samples, the resolve image, the level at 256x192.
    assert!(images >= 512 * 384 * 4 * 9 + 256 * 192 * 4, "{:?}", stats.resources);
    let (alone, held) = stats.transient_memory;
    assert!(held + 256 * 192 * 4 <= alone, "the level shares the attachments' bytes: {:?}", stats.graph);
    // Within a quarter of the images' bytes more: the old graph holds its transients until
    // the new one is made, so new ones would not fit.
    let before = in_use(&ctx);
    ctx.set_memory_limit(Some(before + images / 4));
    r.set_frames_in_flight(3).expect("two more frame slots without another set of attachments");
    ctx.set_memory_limit(None);
    let grown = in_use(&ctx) - before;
    assert!(grown < images / 4, "two more slots took {grown} bytes; the target's images are {images}");
    // Frames on all three slots at once, over the one set of attachments.
    let mut s = s;
    let frames = std::sync::Mutex::new(Vec::new());
    let options = SequenceOptions { workers: 2, depth: 3, in_flight: 3 };
    render_sequence(
        &mut r,
        &mut s,
        6,
        options,
        |_, _| Ok(()),
        |_, px| {
            frames.lock().unwrap().push(ldr(px.clone()));
            Ok(())
        },
    )
    .unwrap();
    let frames = frames.into_inner().unwrap();
    assert_eq!(frames.len(), 6);
    assert!(frames.iter().all(|f| *f == first), "a frame differs from the first with three slots in flight");
    drop(r);
    assert_eq!(in_use(&ctx), 0);
    finish(ctx);
}

/// In the harness the scene that does not fit is an error of kind `device` (exit code 3, a
/// retry elsewhere may pass), and the scenes after it render.
#[test]
fn the_harness_reports_the_scene_that_does_not_fit_and_renders_the_rest() {
    let dir = out_dir().join("memory-harness");
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let root = std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    let mut big = scene_file("shadows.toml", 4096, 4096);
    big.output.msaa = 4;
    let big_path = dir.join("big.json");
    std::fs::write(&big_path, serde_json::to_string(&big).unwrap()).unwrap();
    let body = format!(
        "[[scenes]]\nname = \"big\"\nscene = \"{}\"\ngolden = \"{}\"\n\
         [[scenes]]\nname = \"shadows\"\nscene = \"{}\"\ngolden = \"{}\"\n",
        big_path.display(),
        root.join("tests/golden/suite/shadows.png").display(),
        root.join("scenes/shadows.toml").display(),
        root.join("tests/golden/suite/shadows.png").display(),
    );
    std::fs::write(dir.join("suite.toml"), body).unwrap();
    let suite = Suite::load(&dir.join("suite.toml")).unwrap();
    let ctx = limited(160 << 20);
    let report = run_suite(&ctx, &suite, &dir.join("report"), RunOptions::default()).unwrap();
    let (b, s) = (&report.results[0], &report.results[1]);
    assert_eq!(b.status, Status::Error, "{}", b.message);
    assert_eq!(b.failure, Some(Failure::Device));
    assert!(b.message.contains("out of device memory"), "{}", b.message);
    assert_eq!(s.status, Status::Pass, "the scene after the one that did not fit: {}", s.message);
    assert_eq!(report.exit_code(), 3);
    finish(ctx);
}
