//! Environment mapping and the skybox, against the cube map's own values.

mod common;

use std::path::PathBuf;

use ashlar::scene::*;
use common::*;

fn cube_faces() -> [PathBuf; 6] {
    let d = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/data/cube");
    ["px", "nx", "py", "ny", "pz", "nz"].map(|n| d.join(format!("{n}.png")))
}

/// A camera at the origin looking along `dir`, a tiny object far behind it (scenes need
/// one), a skybox of six flat-coloured faces.
fn sky_scene(dir: [f64; 3], depth: DepthMapping) -> SceneDesc {
    SceneDesc {
        output: OutputDesc { width: 16, height: 16, format: OutputFormat::Hdr, ..Default::default() },
        camera: CameraDesc {
            eye: [0.0; 3],
            target: dir,
            up: if dir[1] != 0.0 { [0.0, 0.0, -1.0] } else { [0.0, 1.0, 0.0] },
            far: Some(100.0),
            fov_y: 30.0,
            depth,
            ..Default::default()
        },
        materials: [("m".to_string(), material(ShadingModel::Unlit, [1.0; 3]))].into(),
        lights: vec![],
        objects: vec![primitive(Primitive::Cube, "m", at([0.0, 0.0, 0.0], 0.001))],
        environment: Some(EnvironmentDesc { faces: Some(cube_faces()), ..Default::default() }),
        ..Default::default()
    }
}

#[test]
fn the_skybox_shows_the_face_the_camera_looks_at_in_both_depth_mappings() {
    // Face colours as written, decoded to linear: +x red, -x cyan, +y green, -y magenta,
    // +z blue, -z yellow.
    let cases = [
        ([1.0, 0.0, 0.0], [1.0, 0.0, 0.0]),
        ([0.0, 0.0, -1.0], [1.0, 1.0, 0.0]),
        ([0.0, 1.0, 0.0], [0.0, 1.0, 0.0]),
        ([0.0, 0.0, 1.0], [0.0, 0.0, 1.0]),
    ];
    for depth in [DepthMapping::ReverseZ, DepthMapping::Conventional] {
        for (dir, rgb) in cases {
            let (px, stats) = render_desc(&sky_scene(dir, depth));
            assert!(stats.passes.contains(&"skybox".to_string()), "{:?}", stats.passes);
            let p = hdr(px).get_pixel(8, 8).0;
            for c in 0..3 {
                assert!((p[c] - rgb[c]).abs() < 1e-3, "{depth:?} looking along {dir:?}: {p:?}, want {rgb:?}");
            }
        }
    }
}

fn ball(m: MaterialDesc, faces: bool) -> image::Rgba32FImage {
    let desc = SceneDesc {
        output: OutputDesc { width: 33, height: 33, format: OutputFormat::Hdr, ..Default::default() },
        camera: CameraDesc { projection: Projection::Orthographic, height: Some(2.5), far: Some(10.0), ..Default::default() },
        materials: [("m".to_string(), m)].into(),
        lights: vec![],
        objects: vec![primitive(Primitive::Sphere, "m", at([0.0; 3], 1.0))],
        environment: Some(EnvironmentDesc { faces: faces.then(cube_faces), ..Default::default() }),
        ..Default::default()
    };
    hdr(render_desc(&desc).0)
}

#[test]
fn a_mirror_reflects_and_index_1_glass_is_invisible() {
    let mirror = MaterialDesc {
        model: ShadingModel::Phong,
        diffuse: [0.0; 3],
        specular: [1.0; 3],
        environment: EnvironmentMode::Reflect,
        ..Default::default()
    };
    let img = ball(mirror, true);
    // Straight on, the mirror sends the view back to the eye: +z, blue.
    let c = img.get_pixel(16, 16).0;
    assert!(c[2] > 0.99 && c[0] < 0.01 && c[1] < 0.01, "{c:?}");
    // Near the top, the normal tilts up: the reflection looks up, at +y (green).
    let top = img.get_pixel(16, 5).0;
    assert!(top[1] > 0.99 && top[2] < 0.01, "{top:?}");
    // Glass of index 1 bends nothing and, head on, reflects nothing: it shows what is behind.
    let clear = MaterialDesc {
        model: ShadingModel::Phong,
        diffuse: [1.0; 3],
        specular: [0.0; 3],
        environment: EnvironmentMode::Fresnel,
        ior: 1.0,
        ..Default::default()
    };
    let c = ball(clear, true).get_pixel(16, 16).0;
    assert!(c[0] > 0.99 && c[1] > 0.99 && c[2] < 0.01, "sees -z (yellow) through it: {c:?}");
}

#[test]
fn the_environment_costs_nothing_where_unused_and_bad_input_is_an_error() {
    let (_, s) = render_desc(&SceneDesc {
        output: OutputDesc { width: 16, height: 16, ..Default::default() },
        materials: [("m".to_string(), material(ShadingModel::BlinnPhong, [1.0; 3]))].into(),
        lights: vec![LightDesc::default()],
        objects: vec![primitive(Primitive::Sphere, "m", at([0.0; 3], 1.0))],
        ..Default::default()
    });
    assert!(!s.resources.iter().any(|(n, _)| n.contains("environment")) && !s.passes.contains(&"skybox".to_string()));
    // A reflective material without an environment gets the procedural sky, and no skybox.
    let mirror = MaterialDesc { environment: EnvironmentMode::Reflect, ..Default::default() };
    let desc = SceneDesc {
        output: OutputDesc { width: 16, height: 16, ..Default::default() },
        materials: [("m".to_string(), mirror)].into(),
        objects: vec![primitive(Primitive::Sphere, "m", at([0.0; 3], 1.0))],
        ..Default::default()
    };
    let (_, s) = render_desc(&desc);
    assert!(s.resources.iter().any(|(n, _)| n.contains("environment cube 256x256")) && !s.passes.contains(&"skybox".to_string()));

    let err = |d: SceneDesc| Scene::from_desc(&d, &assets(), "t.toml").err().map(|e| e.to_string()).unwrap_or_default();
    let mut faces = cube_faces();
    faces[3] = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/data/cube/small.png");
    let e = err(SceneDesc {
        environment: Some(EnvironmentDesc { faces: Some(faces), ..Default::default() }),
        ..sky_scene([0.0, 0.0, -1.0], DepthMapping::ReverseZ)
    });
    assert!(e.contains("environment.faces") && e.contains("small.png") && e.contains("8x8"), "{e}");
    let e = err(SceneDesc {
        environment: Some(EnvironmentDesc { faces: Some(cube_faces()), equirect: Some("x.hdr".into()), ..Default::default() }),
        ..sky_scene([0.0, 0.0, -1.0], DepthMapping::ReverseZ)
    });
    assert!(e.contains("faces or equirect"), "{e}");
    let unlit = MaterialDesc { model: ShadingModel::Unlit, environment: EnvironmentMode::Reflect, ..Default::default() };
    assert!(err(SceneDesc { materials: [("m".to_string(), unlit)].into(), ..desc.clone() }).contains("materials.m.environment"));
}

#[test]
fn the_environment_scene_matches_its_golden() {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("scenes/environment.toml");
    let mut desc = load::read_scene_file(&path).unwrap();
    desc.output.width = 320;
    desc.output.height = 160;
    desc.environment.as_mut().unwrap().size = 64;
    let (px, _) = render_desc(&desc);
    assert_golden("environment", &ldr(px));
}
