//! Newell's teapot from its Bezier patches (`mesh.patches`), evaluated on the CPU: it loads,
//! renders lit by every integrator that draws meshes, more finely with a higher level, and
//! a bad patch file is an error naming the key, the file and the line.

mod common;

use ashlar::scene::*;
use common::*;

fn teapot(level: u32, integrator: Integrator) -> SceneDesc {
    SceneDesc {
        output: OutputDesc { width: 64, height: 48, ..Default::default() },
        // The teaset is z-up: the camera looks at it from the side with +z up.
        camera: CameraDesc { eye: [0.0, -7.0, 2.5], target: [0.0, 0.0, 1.2], up: [0.0, 0.0, 1.0], fov_y: 40.0, ..Default::default() },
        materials: [("m".to_string(), material(ShadingModel::BlinnPhong, [0.8, 0.6, 0.3]))].into(),
        lights: vec![LightDesc { kind: LightKind::Directional, direction: [-0.3, 0.8, -0.6], ..Default::default() }],
        objects: vec![ObjectDesc {
            mesh: MeshDesc { patches: Some("teapot.bpt".into()), patch_level: level, ..Default::default() },
            material: "m".into(),
            ..Default::default()
        }],
        render: RenderDesc { integrator, ..Default::default() },
        ..Default::default()
    }
}

#[test]
fn the_teapot_renders_from_its_patches() {
    for integrator in [Integrator::Raster, Integrator::Whitted] {
        let (px, stats) = render_desc(&teapot(8, integrator));
        let img = ldr(px);
        let lit = img.pixels().filter(|p| p.0[0] > 40).count();
        println!("{integrator:?}: {lit} lit pixels of {}", img.pixels().count());
        assert!(lit > 300, "{integrator:?}: the teapot covers the middle of the frame ({lit} lit pixels)");
        if integrator == Integrator::Raster {
            // 32 patches of 8 x 8 quads, less the triangles collapsed at degenerate corners.
            assert!(stats.triangles_drawn > 3500 && stats.triangles_drawn <= 32 * 128, "{}", stats.triangles_drawn);
        }
    }
    let (_, coarse) = render_desc(&teapot(2, Integrator::Raster));
    assert!(coarse.triangles_drawn * 10 < render_desc(&teapot(8, Integrator::Raster)).1.triangles_drawn);
}

#[test]
fn bad_patch_files_name_the_key_file_and_line() {
    let dir = out_dir().join("patches");
    std::fs::create_dir_all(&dir).unwrap();
    let bad = dir.join("bad.bpt");
    std::fs::write(&bad, "1\n1,2,3,4,5,6,7,8,9,10,11,12,13,14,15,99\n16\n".to_string() + &"0,0,0\n".repeat(16)).unwrap();
    let err = |d: SceneDesc| Scene::from_desc(&d, &assets(), "t.toml").err().map(|e| e.to_string()).unwrap_or_default();
    let mut d = teapot(8, Integrator::Raster);
    d.objects[0].mesh.patches = Some(bad.clone());
    let e = err(d);
    assert!(e.contains("objects[0].mesh.patches") && e.contains("bad.bpt") && e.contains("line 2") && e.contains("99"), "{e}");
    let mut d = teapot(8, Integrator::Raster);
    d.objects[0].mesh.patches = Some("missing.bpt".into());
    assert!(err(d).contains("missing.bpt"));
    let mut d = teapot(0, Integrator::Raster);
    d.objects[0].mesh.patch_level = 0;
    assert!(err(d).contains("objects[0].mesh.patch_level"));
}
