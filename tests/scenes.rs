//! Scenes as a user meets them: files, the library API, bad input, what gets built.

mod common;

use std::path::Path;

use ashlar::render::SceneRenderer;
use ashlar::scene::*;
use common::*;

fn simple(model: ShadingModel) -> SceneDesc {
    SceneDesc {
        output: OutputDesc { width: 96, height: 72, ..Default::default() },
        materials: [("m".to_string(), material(model, [0.8, 0.3, 0.2]))].into(),
        lights: vec![LightDesc { kind: LightKind::Directional, direction: [-0.3, -0.5, -1.0], ..Default::default() }],
        objects: vec![primitive(
            Primitive::Torus,
            "m",
            TransformDesc {
                rotate: Some(RotationDesc { axis: Some([1.0, 0.0, 0.0]), angle: Some(60.0), ..Default::default() }),
                scale: ScaleDesc::Uniform(1.4),
                ..Default::default()
            },
        )],
        ..Default::default()
    }
}

fn scene_error(desc: &SceneDesc) -> String {
    match Scene::from_desc(desc, &assets(), "test.toml") {
        Ok(_) => panic!("the scene should be rejected"),
        Err(e) => e.to_string(),
    }
}

fn expect(desc: &SceneDesc, key: &str, problem: &str) {
    let e = scene_error(desc);
    assert!(e.starts_with("test.toml: ") && e.contains(key) && e.contains(problem), "got: {e}\nwanted key {key:?} and {problem:?}");
}

#[test]
fn bad_scenes_are_errors_naming_the_input() {
    let base = simple(ShadingModel::BlinnPhong);
    let with_object = |o: ObjectDesc| SceneDesc { objects: vec![o], ..base.clone() };
    let with_obj = |file: &str| with_object(obj(file, "m", TransformDesc::default()));
    expect(&with_obj("no-such-file.obj"), "objects[0].mesh.obj", "does not exist");
    expect(&with_obj("../tests/data/malformed.obj"), "objects[0].mesh.obj", "malformed.obj");
    expect(&with_obj("../tests/data/index-out-of-range.obj"), "objects[0].mesh.obj", "index-out-of-range.obj");
    expect(&with_obj("../tests/data/empty.obj"), "objects[0].mesh.obj", "empty");
    expect(&with_obj("../tests/data/zero-normal.obj"), "objects[0].mesh.obj", "zero-length or non-finite normal");
    expect(&with_obj("../tests/data/nan.obj"), "objects[0].mesh.obj", "nan.obj");
    expect(&with_object(primitive(Primitive::Cube, "rd", TransformDesc::default())), "objects[0].material", "no material named \"rd\"");
    expect(&with_object(primitive(Primitive::Cube, "m", at([f64::NAN, 0.0, 0.0], 1.0))), "objects[0].transform", "NaN");
    expect(&with_object(primitive(Primitive::Cube, "m", at([0.0; 3], 0.0))), "objects[0].transform", "singular");
    let both = ObjectDesc {
        mesh: MeshDesc { obj: Some("a.obj".into()), primitive: Some(Primitive::Cube), ..Default::default() },
        ..with_object(primitive(Primitive::Cube, "m", Default::default())).objects[0].clone()
    };
    expect(&with_object(both), "objects[0].mesh", "exactly one");

    let out = |o: OutputDesc| SceneDesc { output: o, ..base.clone() };
    expect(&out(OutputDesc { width: 0, ..Default::default() }), "output", "at least 1");
    expect(&out(OutputDesc { supersampling: 3, ..Default::default() }), "output.supersampling", "3 is not");
    let cam = |c: CameraDesc| SceneDesc { camera: c, ..base.clone() };
    expect(&cam(CameraDesc { fov_y: 0.0, ..Default::default() }), "camera.fov_y", "not in (0, 180)");
    expect(&cam(CameraDesc { fov_y: 180.0, ..Default::default() }), "camera.fov_y", "not in (0, 180)");
    expect(&cam(CameraDesc { near: 0.0, ..Default::default() }), "camera.near", "positive");
    expect(&cam(CameraDesc { near: 2.0, far: Some(1.0), ..Default::default() }), "camera.far", "beyond near");
    expect(&cam(CameraDesc { up: [0.0; 3], ..Default::default() }), "camera.up", "zero vector");
    let light = |l: LightDesc| SceneDesc { lights: vec![l], ..base.clone() };
    expect(&light(LightDesc { kind: LightKind::Point, shadow: true, ..Default::default() }), "lights[0].shadow", "directional and spot");
    expect(&light(LightDesc { direction: [0.0; 3], ..Default::default() }), "lights[0].direction", "non-zero");
    expect(&light(LightDesc { intensity: f32::NAN, ..Default::default() }), "lights[0].intensity", "in [0, 1e30]");
    expect(&light(LightDesc { intensity: 1e31, ..Default::default() }), "lights[0].intensity", "in [0, 1e30]");
    let mat = |m: MaterialDesc| SceneDesc { materials: [("m".to_string(), m)].into(), ..base.clone() };
    expect(&mat(MaterialDesc { roughness: Some(1.5), ..Default::default() }), "materials.m.roughness", "not in [0, 1]");
    expect(&mat(MaterialDesc { shininess: -1.0, ..Default::default() }), "materials.m.shininess", ">= 0");
}

#[test]
fn scene_files_report_the_key_and_line() {
    let dir = out_dir();
    std::fs::create_dir_all(&dir).unwrap();
    let write = |name: &str, text: &str| {
        let p = dir.join(name);
        std::fs::write(&p, text).unwrap();
        p
    };
    let err = |p: &Path| Scene::load(p).err().map(|e| e.to_string()).unwrap_or_default();
    let p = write("unknown-light.toml", "[[lights]]\nkind = \"laser\"\n");
    let e = err(&p);
    assert!(e.contains("unknown-light.toml: lights[0].kind") && e.contains("laser") && e.contains("line 2"), "{e}");
    let p = write("typo.json", r#"{"objects": [{"mesh": {"primitive": "cube"}, "material": "m", "trnasform": {}}]}"#);
    let e = err(&p);
    assert!(e.contains("typo.json: objects[0].trnasform") && e.contains("unknown field"), "{e}");
    let e = err(Path::new("/nonexistent/scene.toml"));
    assert!(e.contains("/nonexistent/scene.toml") && e.contains("cannot read"), "{e}");
    let p = write("scene.yaml", "");
    assert!(err(&p).contains("use a .toml or .json file"));
}

#[test]
fn the_shipped_scene_file_loads_and_renders() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/showcase.toml");
    let scene = Scene::load(&path).unwrap();
    let ctx = context();
    let mut r = SceneRenderer::new(&ctx, &scene).unwrap();
    let img = ldr(r.render(&scene).unwrap());
    assert_eq!(img.dimensions(), (800, 600));
    drop(r);
    finish(ctx);
}

#[test]
fn sizes_beyond_the_device_and_bad_msaa_are_errors() {
    let ctx = context();
    let limit = ctx.info().max_image_dimension_2d;
    let mut d = simple(ShadingModel::Lambert);
    d.output.width = limit + 1;
    let scene = Scene::from_desc(&d, &assets(), "big").unwrap();
    let e = SceneRenderer::new(&ctx, &scene).err().unwrap().to_string();
    assert!(e.contains(&format!("maxImageDimension2D = {limit}")), "{e}");
    d.output.width = limit / 2 + 1;
    d.output.supersampling = 2;
    let scene = Scene::from_desc(&d, &assets(), "big").unwrap();
    let e = SceneRenderer::new(&ctx, &scene).err().unwrap().to_string();
    assert!(e.contains("maxImageDimension2D"), "supersampling multiplies the size: {e}");
    d.output.width = 64;
    d.output.supersampling = 1;
    d.output.msaa = 3;
    let scene = Scene::from_desc(&d, &assets(), "msaa").unwrap();
    let e = SceneRenderer::new(&ctx, &scene).err().unwrap().to_string();
    assert!(e.contains("3x MSAA is not supported"), "{e}");
    finish(ctx);
}

#[test]
fn only_what_the_scene_uses_is_built() {
    let (_, s) = render_desc(&simple(ShadingModel::Unlit));
    assert_eq!(s.pipelines, vec!["unlit (forward.vert + unlit.frag)"]);
    assert!(!s.resources.iter().any(|(n, _)| n == "lights" || n.contains("shadow")), "{:?}", s.resources);
    assert_eq!(s.passes, vec!["opaque", "readback"]);

    let mut d = simple(ShadingModel::Phong);
    d.materials.insert("glass".into(), MaterialDesc { opacity: 0.4, ..material(ShadingModel::Unlit, [1.0; 3]) });
    d.materials.insert("unused".into(), material(ShadingModel::Ward, [1.0; 3]));
    d.objects.push(primitive(Primitive::Sphere, "glass", at([0.0, 0.0, 1.0], 0.5)));
    d.lights[0].shadow = true;
    d.output.msaa = 4;
    let (_, s) = render_desc(&d);
    assert_eq!(
        s.pipelines,
        vec!["unlit+blend (forward.vert + unlit.frag)", "phong (forward.vert + forward.shadows.frag)", "shadow depth (shadow.vert)"]
    );
    assert_eq!(s.passes, vec!["shadow map 0", "opaque", "transparent (sorted back to front)", "MSAA 4x resolve", "readback"]);
    assert!(s.resources.iter().any(|(n, _)| n == "lights"));
    // The frame graph runs the same passes, after the frame data's copies, and says what
    // each uses: the shadow map written as depth, then sampled by both forward passes.
    let (transients, passes): (Vec<&String>, Vec<&String>) = s.graph.iter().partition(|l| l.starts_with("(transient"));
    let names: Vec<&str> = passes.iter().map(|l| l.split(':').next().unwrap_or("").trim_end_matches(" [target]")).collect();
    assert_eq!(names, ["frame data copies", "shadow map 0", "opaque", "transparent (sorted back to front)", "MSAA 4x resolve", "readback"]);
    // The graph's transients: the target's images, nothing else.
    let made: Vec<&str> = transients.iter().filter_map(|l| l.strip_prefix("(transient) ")?.split(':').next()).collect();
    assert_eq!(made, ["target colour 96x72 Rgba8Srgb x4", "target resolve 96x72 Rgba8Srgb", "target depth 96x72 D32 x4"]);
    assert!(s.graph[1].contains("depth shadow map"), "{}", s.graph[1]);
    assert!(s.graph[2].contains("sampled shadow map") && s.graph[3].contains("sampled shadow map"), "{:?}", s.graph);
    assert!(s.graph[5].contains("transfer_src target resolve"), "{}", s.graph[5]);
    assert!(s.barriers_per_frame > 0);
}

#[test]
fn rendering_again_reuses_everything_and_follows_the_camera() {
    let desc = simple(ShadingModel::BlinnPhong);
    let mut scene = Scene::from_desc(&desc, &assets(), "test").unwrap();
    let ctx = context();
    let mut r = SceneRenderer::new(&ctx, &scene).unwrap();
    let first = ldr(r.render(&scene).unwrap());
    let built = (r.stats().pipelines.clone(), r.stats().resources.clone(), r.stats().upload);
    scene.set_camera(&CameraDesc { eye: [3.0, 2.0, 4.0], ..Default::default() }).unwrap();
    scene
        .set_light(0, &LightDesc { kind: LightKind::Directional, direction: [1.0, -0.2, -0.5], intensity: 0.5, ..Default::default() })
        .unwrap();
    let moved = ldr(r.render(&scene).unwrap());
    assert_ne!(first, moved);
    assert_eq!((r.stats().pipelines.clone(), r.stats().resources.clone(), r.stats().upload), built, "nothing rebuilt");
    scene.set_camera(&desc.camera).unwrap();
    scene.set_light(0, &desc.lights[0]).unwrap();
    assert!(ldr(r.render(&scene).unwrap()) == first, "the same frame twice is bit-identical");
    let e = scene.set_light(0, &LightDesc { shadow: true, ..desc.lights[0].clone() }).unwrap_err().to_string();
    assert!(e.contains("fixed when the scene is loaded"), "{e}");
    // Materials are uploaded once: a scene whose material changed is refused, not drawn stale.
    let mut recoloured = desc.clone();
    recoloured.materials.values_mut().for_each(|m| m.diffuse = [0.1, 0.9, 0.1]);
    let other = Scene::from_desc(&recoloured, &assets(), "test").unwrap();
    let e = r.render(&other).unwrap_err().to_string();
    assert!(e.contains("its materials differ"), "{e}");
    drop(r);
    finish(ctx);
}

#[test]
fn a_scene_far_from_the_origin_renders_like_the_same_scene_at_it() {
    // At 1e7 a float32 position is quantized to 1 unit; placement is f64 and made
    // camera-relative before it becomes f32, so the picture must not change.
    let render_at = |offset: f64| {
        let mut d = simple(ShadingModel::BlinnPhong);
        d.output.width = 128;
        d.output.height = 96;
        d.camera.eye = [offset + 0.3, offset + 0.2, offset + 5.0];
        d.camera.target = [offset, offset, offset];
        let t = &mut d.objects[0].transform;
        t.translate = [offset, offset, offset];
        ldr(render_desc(&d).0)
    };
    let (origin, far) = (render_at(0.0), render_at(1e7));
    let lit = origin.pixels().filter(|p| p.0[0] > 40).count();
    assert!(lit > 1000, "the torus must be in the picture ({lit} lit pixels)");
    let c = ashlar_harness::compare::compare(
        &far,
        &origin,
        ashlar_harness::compare::Tolerance { max_channel_diff: 2, max_different_fraction: 0.0 },
    )
    .unwrap();
    println!("offset 1e7 vs origin: {c}");
    assert!(c.passes(), "{c}");
}

#[test]
fn supersampling_is_a_box_filter_of_the_larger_render() {
    let mut d = simple(ShadingModel::Lambert);
    d.output.format = OutputFormat::Hdr;
    d.output.width = 48;
    d.output.height = 36;
    d.output.supersampling = 4;
    let (px, s) = render_desc(&d);
    assert!(s.passes.iter().any(|p| p.contains("supersampling 4x")), "{:?}", s.passes);
    let small = hdr(px);
    d.output.supersampling = 1;
    d.output.width = 192;
    d.output.height = 144;
    let big = hdr(render_desc(&d).0);
    let mut max = 0f32;
    for (x, y, p) in small.enumerate_pixels() {
        for c in 0..4 {
            let mean: f32 = (0..16).map(|i| big.get_pixel(x * 4 + i % 4, y * 4 + i / 4).0[c]).sum::<f32>() / 16.0;
            max = max.max((p.0[c] - mean).abs());
        }
    }
    assert!(max < 1e-4, "supersampled pixels must be the 4x4 mean of the large render, max error {max}");
}

#[test]
fn every_toml_example_in_the_scene_format_doc_parses() {
    let doc = std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("docs/scene-format.md")).unwrap();
    let blocks: Vec<&str> = doc.split("```toml\n").skip(1).map(|b| b.split("```").next().unwrap_or("")).collect();
    assert!(blocks.len() >= 6, "found {} examples", blocks.len());
    for b in blocks {
        load::parse_toml(b).unwrap_or_else(|(k, p)| panic!("docs/scene-format.md example fails at {k}: {p}\n{b}"));
    }
}
