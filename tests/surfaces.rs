//! Explicit (height field) and implicit (surface nets) surfaces as mesh sources: they load,
//! render lit, and bad settings are errors naming the key.

mod common;

use ashlar::scene::height_field::{HeightFieldDesc, HeightFunction};
use ashlar::scene::implicit::{ImplicitDesc, ImplicitFunction};
use ashlar::scene::*;
use common::*;

fn scene(mesh: MeshDesc) -> SceneDesc {
    SceneDesc {
        output: OutputDesc { width: 96, height: 72, ..Default::default() },
        camera: CameraDesc { eye: [0.0, 2.2, 3.2], target: [0.0, 0.0, 0.0], fov_y: 40.0, ..Default::default() },
        materials: [("m".to_string(), material(ShadingModel::BlinnPhong, [0.7, 0.7, 0.9]))].into(),
        lights: vec![LightDesc { kind: LightKind::Directional, direction: [-0.4, -1.0, -0.3], ..Default::default() }],
        objects: vec![ObjectDesc { mesh, material: "m".into(), ..Default::default() }],
        ..Default::default()
    }
}

#[test]
fn height_fields_and_implicit_surfaces_render() {
    let blobs = ImplicitDesc {
        function: ImplicitFunction::Metaballs,
        balls: vec![[-0.5, 0.0, 0.0, 0.5], [0.5, 0.1, 0.0, 0.45], [0.0, 0.6, 0.2, 0.35]],
        ..Default::default()
    };
    let field = HeightFieldDesc { function: Some(HeightFunction::Waves), ..Default::default() };
    let image = HeightFieldDesc { image: Some("bumps.png".into()), height: 0.3, resolution: Some([64, 32]), ..Default::default() };
    for (name, mesh) in [
        ("metaballs", MeshDesc { implicit: Some(blobs), ..Default::default() }),
        ("waves", MeshDesc { height_field: Some(field), ..Default::default() }),
        ("image", MeshDesc { height_field: Some(image), ..Default::default() }),
    ] {
        let (px, stats) = render_desc(&scene(mesh));
        let img = ldr(px);
        let lit = img.pixels().filter(|p| p.0[2] > 40).count();
        println!("{name}: {} triangles, {lit} lit pixels", stats.triangles_drawn);
        assert!(lit > 1000 && stats.triangles_drawn > 1000, "{name}: {lit}");
    }
}

#[test]
fn bad_surfaces_name_the_key() {
    let err = |m: MeshDesc| Scene::from_desc(&scene(m), &assets(), "t.toml").err().map(|e| e.to_string()).unwrap_or_default();
    let e = err(MeshDesc { implicit: Some(ImplicitDesc { resolution: 1000, ..Default::default() }), ..Default::default() });
    assert!(e.contains("objects[0].mesh.implicit.resolution"), "{e}");
    let e = err(MeshDesc {
        height_field: Some(HeightFieldDesc { image: Some("missing.png".into()), ..Default::default() }),
        ..Default::default()
    });
    assert!(e.contains("objects[0].mesh.height_field.image") && e.contains("missing.png"), "{e}");
    let both = MeshDesc { implicit: Some(ImplicitDesc::default()), primitive: Some(Primitive::Cube), ..Default::default() };
    assert!(err(both).contains("exactly one"));
}
