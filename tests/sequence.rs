//! Sequences of frames with the sink on worker threads and frames in flight: the same
//! pictures as one by one (so no frame reads another's camera, instances or lights), buffers
//! reused, and the first error stops the sequence without undoing earlier frames.

mod common;

use std::collections::BTreeMap;
use std::sync::Mutex;

use ashlar::output::Pixels;
use ashlar::render::{render_sequence, SceneRenderer, SequenceOptions};
use ashlar::scene::*;
use common::*;

fn orbit(i: usize) -> CameraDesc {
    let a = i as f64 * 0.7;
    CameraDesc { eye: [3.0 * a.sin(), 1.5, 3.0 * a.cos()], target: [0.0, 0.3, 0.0], fov_y: 45.0, ..Default::default() }
}

fn desc() -> SceneDesc {
    SceneDesc {
        output: OutputDesc { width: 64, height: 48, ..Default::default() },
        materials: [("m".to_string(), material(ShadingModel::BlinnPhong, [0.7, 0.5, 0.3]))].into(),
        lights: vec![LightDesc { kind: LightKind::Directional, direction: [-0.3, -1.0, -0.4], shadow: true, ..Default::default() }],
        objects: vec![
            primitive(Primitive::Plane, "m", at([0.0, 0.0, 0.0], 4.0)),
            primitive(Primitive::Cube, "m", at([0.0, 0.5, 0.0], 0.5)),
        ],
        ..Default::default()
    }
}

#[test]
fn a_sequence_gives_the_frames_one_by_one_rendering_gives_reusing_its_buffers() {
    let ctx = context();
    let mut scene = Scene::from_desc(&desc(), &assets(), "sequence").unwrap();
    let mut one_by_one = Vec::new();
    {
        let mut r = SceneRenderer::new(&ctx, &scene).unwrap();
        for i in 0..7 {
            scene.set_camera(&orbit(i)).unwrap();
            one_by_one.push(r.render(&scene).unwrap());
        }
    }
    let options = [
        SequenceOptions { workers: 0, depth: 1, in_flight: 1 },
        SequenceOptions { workers: 1, depth: 1, in_flight: 1 },
        SequenceOptions { workers: 2, depth: 2, in_flight: 2 },
        SequenceOptions { workers: 2, depth: 3, in_flight: 3 },
        SequenceOptions::default(),
    ];
    for options in options {
        let got = Mutex::new(BTreeMap::new());
        let buffers = Mutex::new(std::collections::HashSet::new());
        let mut r = SceneRenderer::new(&ctx, &scene).unwrap();
        let stats = render_sequence(
            &mut r,
            &mut scene,
            7,
            options,
            |i, s| s.set_camera(&orbit(i)),
            |i, px| {
                let Pixels::Ldr(img) = px else { panic!("8-bit output") };
                buffers.lock().unwrap().insert(img.as_ptr() as usize);
                got.lock().unwrap().insert(i, px.clone());
                Ok(())
            },
        )
        .unwrap();
        let got = got.into_inner().unwrap();
        assert_eq!(stats.frames, 7);
        assert_eq!(got.len(), 7, "{options:?}: every frame reached the sink");
        for (i, px) in &got {
            assert_eq!(px, &one_by_one[*i], "{options:?}: frame {i} is the picture rendered alone");
        }
        let distinct = buffers.into_inner().unwrap().len();
        assert!(distinct <= options.depth.max(1), "{options:?}: {distinct} pixel buffers for 7 frames");
        println!("{options:?}: {:.1} frames/s, {distinct} buffers", stats.frames_per_second());
    }
    finish(ctx);
}

#[test]
fn the_first_error_stops_the_sequence_and_keeps_what_was_done() {
    let ctx = context();
    let mut scene = Scene::from_desc(&desc(), &assets(), "sequence").unwrap();
    let mut r = SceneRenderer::new(&ctx, &scene).unwrap();
    let done = Mutex::new(Vec::new());
    let err = render_sequence(
        &mut r,
        &mut scene,
        20,
        SequenceOptions { workers: 1, depth: 1, in_flight: 2 },
        |i, s| s.set_camera(&orbit(i)),
        |i, _| {
            if i == 3 {
                return Err(ashlar::Error::InvalidArgument { what: format!("frame {i}"), problem: "the disk is full".into() });
            }
            done.lock().unwrap().push(i);
            Ok(())
        },
    )
    .expect_err("the sink's error comes back");
    assert!(err.to_string().contains("frame 3") && err.to_string().contains("disk is full"), "{err}");
    let done = done.into_inner().unwrap();
    assert_eq!(&done[..3], &[0, 1, 2], "earlier frames were handed over in order");
    assert!(done.len() < 19, "the sequence stopped soon after the error ({} frames)", done.len());

    // A bad update (a NaN camera) is an error naming the camera, and nothing panics.
    let err = render_sequence(
        &mut r,
        &mut scene,
        5,
        SequenceOptions::default(),
        |i, s| s.set_camera(&CameraDesc { eye: [f64::NAN, 0.0, i as f64], ..Default::default() }),
        |_, _| Ok(()),
    )
    .expect_err("a NaN eye is refused");
    assert!(err.to_string().contains("camera"), "{err}");
    // Nothing was left in flight: the renderer renders again.
    scene.set_camera(&orbit(0)).unwrap();
    r.render(&scene).expect("the renderer works after a failed sequence");
    drop(r);
    finish(ctx);
}

/// Frames `cameras` of `scene` rendered with frames in flight (and workers), against the same
/// frames each rendered alone by a renderer of its own: byte for byte. Every per-frame
/// resource the host writes must belong to a frame slot, or a frame in flight reads the next
/// frame's data (the validation layer cannot see such a race, only the pictures can).
fn in_flight_equals_alone(ctx: &ashlar::Context, scene: &mut Scene, options: &ashlar::render::RenderOptions, frames: usize, what: &str) {
    let camera = |i: usize| {
        let a = (i as f64 - 2.0) * 0.35;
        CameraDesc { eye: [5.0 * a.sin(), 1.6 + 0.1 * i as f64, 5.0 * a.cos()], target: [0.0, 0.4, 0.0], fov_y: 50.0, ..Default::default() }
    };
    let mut alone = Vec::new();
    for i in 0..frames {
        scene.set_camera(&camera(i)).unwrap();
        let mut r = SceneRenderer::with_options(ctx, scene, options).unwrap_or_else(|e| panic!("{what}: {e}"));
        alone.push(r.render(scene).unwrap());
    }
    for in_flight in [2, 3] {
        let mut r = SceneRenderer::with_options(ctx, scene, options).unwrap();
        let got = Mutex::new(BTreeMap::new());
        render_sequence(
            &mut r,
            scene,
            frames,
            SequenceOptions { workers: 2, depth: 3, in_flight },
            |i, s| s.set_camera(&camera(i)),
            |i, px| {
                got.lock().unwrap().insert(i, px.clone());
                Ok(())
            },
        )
        .unwrap_or_else(|e| panic!("{what}: {e}"));
        let got = got.into_inner().unwrap();
        assert_eq!(got.len(), frames);
        for (i, px) in &got {
            if px != &alone[*i] {
                let (a, b) = (ldr(px.clone()), ldr(alone[*i].clone()));
                let differ = a.pixels().zip(b.pixels()).filter(|(p, q)| p != q).count();
                panic!("{what}, {in_flight} in flight: frame {i} differs from the frame rendered alone in {differ} pixels");
            }
        }
        println!("{what}: {frames} frames with {in_flight} in flight equal the frames rendered alone");
    }
}

/// One scene with every rasterizer pass kind (forward, shadows, lines, ribbons and tubes,
/// billboards, particles, skybox, portals, patches, and the wireframe overlay), again with
/// auto exposure, and a Whitted and a path-traced scene: seven frames in flight are the
/// frames rendered alone.
#[test]
fn every_pass_kind_in_flight_draws_each_frame_as_it_draws_alone() {
    let ctx = context();
    let path = std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/data/all-passes.toml");
    let desc = ashlar::scene::load::read_scene_file(&path).unwrap();
    let mut scene = Scene::from_desc(&desc, path.parent().unwrap(), "all-passes").unwrap_or_else(|e| panic!("{e}"));
    let wire = ashlar::render::passes::wireframe::Wireframe { color: [0.1, 0.9, 0.2], ..Default::default() };
    let options = ashlar::render::RenderOptions { wireframe: Some(wire), ..Default::default() };
    {
        let r = SceneRenderer::with_options(&ctx, &scene, &options).unwrap();
        let passes = r.stats().passes.join(" ");
        for pass in ["shadow", "opaque", "skybox", "lines", "wireframe", "billboards", "particle"] {
            assert!(passes.contains(pass), "the scene draws a {pass} pass: {passes}");
        }
        let pipelines = r.stats().pipelines.join(" ");
        assert!(pipelines.contains("patch"), "bicubic patches on the GPU: {pipelines}");
    }
    in_flight_equals_alone(&ctx, &mut scene, &options, 7, "every raster pass");
    // Auto exposure: a result per frame slot, the graph's one histogram shared by them all.
    let mut exposed = desc.clone();
    (exposed.output.auto_exposure, exposed.output.tonemap) = (true, Tonemap::Aces);
    let mut exposed = Scene::from_desc(&exposed, path.parent().unwrap(), "all-passes").unwrap_or_else(|e| panic!("{e}"));
    in_flight_equals_alone(&ctx, &mut exposed, &options, 7, "every raster pass, auto exposure");
    for integrator in [Integrator::Whitted, Integrator::Path] {
        let mut d = desc_traced();
        d.render = RenderDesc { integrator, samples_per_pixel: 4, max_depth: 3, ..Default::default() };
        let mut scene = Scene::from_desc(&d, &assets(), "traced").unwrap();
        in_flight_equals_alone(&ctx, &mut scene, &Default::default(), 6, &format!("{integrator:?}"));
    }
    finish(ctx);
}

fn desc_traced() -> SceneDesc {
    let mut d = desc();
    d.output.width = 32;
    d.output.height = 24;
    d
}
