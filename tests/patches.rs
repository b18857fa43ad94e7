//! Newell's teapot from its Bezier patches (`mesh.patches`), evaluated on the CPU: it loads,
//! renders lit by every integrator that draws meshes, more finely with a higher level, and
//! a bad patch file is an error naming the key, the file and the line.

mod common;

use ashlar::render::{DisplacementPath, RenderOptions, RenderStats};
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

fn render_path(desc: &SceneDesc, path: DisplacementPath) -> (image::RgbaImage, RenderStats) {
    let (px, stats) = render_desc_with(desc, &RenderOptions { displacement: path, ..Default::default() });
    (ldr(px), stats)
}

fn lit_teapot(level: u32, file: &str) -> SceneDesc {
    let mut d = teapot(level, Integrator::Raster);
    d.objects[0].mesh.patches = Some(file.into());
    d.output = OutputDesc { width: 160, height: 120, msaa: 4, ..Default::default() };
    // The teacup is y-up, 2 wide; the teaspoon lies along y, 1.2 long and thin in z.
    let (eye, target, up) = match file {
        "teacup.bpt" => ([0.0, 2.4, -2.6], [0.0, 0.35, 0.0], [0.0, 1.0, 0.0]),
        "teaspoon.bpt" => ([0.6, -0.7, 1.9], [0.0, -0.4, 0.0], [0.0, 1.0, 0.0]),
        _ => ([0.0, -7.0, 2.5], [0.0, 0.0, 1.2], [0.0, 0.0, 1.0]),
    };
    d.camera = CameraDesc { eye, target, up, fov_y: 40.0, ..Default::default() };
    if file != "teapot.bpt" {
        d.lights[0].direction = [-0.3, -0.6, 0.6];
    }
    d.lights.push(LightDesc { kind: LightKind::Directional, direction: [0.4, 0.5, -0.3], color: [0.3; 3], ..Default::default() });
    d.lights.push(LightDesc { kind: LightKind::Ambient, color: [0.15; 3], ..Default::default() });
    d
}

/// The GPU path (patch.tesc / patch.tese) and its CPU twin at the same level: the same
/// surface, cut into the same grid (the tessellator's quads split along the other diagonal
/// in places), so the pictures agree closely; both far from a coarser level.
#[test]
fn gpu_and_cpu_patches_agree() {
    let dir = out_dir().join("patches");
    std::fs::create_dir_all(&dir).unwrap();
    for file in ["teapot.bpt", "teacup.bpt", "teaspoon.bpt"] {
        let (gpu, gs) = render_path(&lit_teapot(16, file), DisplacementPath::Auto);
        let (cpu, cs) = render_path(&lit_teapot(16, file), DisplacementPath::Cpu);
        let (coarse, _) = render_path(&lit_teapot(2, file), DisplacementPath::Auto);
        assert!(gs.pipelines.iter().any(|p| p.contains("patch.vert + patch.tesc + patch.tese")), "{:?}", gs.pipelines);
        assert!(cs.pipelines.iter().all(|p| !p.contains("patch.")), "{:?}", cs.pipelines);
        gpu.save(dir.join(format!("{file}-gpu.png"))).unwrap();
        cpu.save(dir.join(format!("{file}-cpu.png"))).unwrap();
        let m = ashlar_harness::metrics::measure(&gpu, &cpu).unwrap();
        let unlike = ashlar_harness::metrics::measure(&coarse, &cpu).unwrap();
        println!(
            "{file}: GPU vs CPU level 16 mean FLIP {:.4}, level 2 vs CPU {:.4}; GPU stats {:?}",
            m.flip_mean, unlike.flip_mean, gs.bezier_patches
        );
        // Measured on lavapipe: 0.0014 / 0.0014 / 0.0004 (against 0.154 / 0.121 / 0.013 for
        // level 2: the teaspoon is thin and nearly flat, so the coarse level is close too).
        assert!(m.flip_mean < 0.005 && m.flip_mean * 4.0 < unlike.flip_mean, "{file}: {m:?} vs {unlike:?}");
        assert_golden(&format!("patches-{}", file.trim_end_matches(".bpt")), &gpu);
    }
}

fn silhouette_scene(eye: [f64; 3], tessellation: TessellationDesc, level: u32) -> SceneDesc {
    let mut d = teapot(level, Integrator::Raster);
    d.output = OutputDesc { width: 128, height: 96, ..Default::default() };
    d.materials.insert("m".into(), material(ShadingModel::Unlit, [1.0; 3]));
    d.camera = CameraDesc { eye, target: [0.2, 0.0, 1.4], up: [0.0, 0.0, 1.0], fov_y: 40.0, ..Default::default() };
    d.tessellation = tessellation;
    d
}

fn covered(img: &image::RgbaImage) -> Vec<bool> {
    img.pixels().map(|p| p.0[0] > 127).collect()
}

/// No cracks: from 8 views around and above (up to 30 degrees), with adaptive levels (so neighbouring patches
/// get different levels), every pixel well inside the silhouette of a dense CPU reference
/// (level 64; all 5 x 5 neighbours covered) is covered on the GPU too: a gap between
/// patches would show the black background there.
#[test]
fn adaptive_patches_leave_no_cracks() {
    // Levels differ between patches and edges (flat rows get 1, the knob's and spout's more).
    let adaptive = TessellationDesc { target_px: Some(0.1), ..Default::default() };
    let (w, h) = (128usize, 96usize);
    let mut levels_differ = false;
    for k in 0..8 {
        let a = k as f64 * std::f64::consts::TAU / 8.0 + 0.3;
        // From the side and up to 30 degrees above. From higher, the gap between the lid and
        // the rim (open edges of different patches, under a pixel wide here) opens at coarse
        // levels whatever the rule: uniform level 16 leaves one pixel of it open, on the GPU
        // and the CPU alike, where no two levels differ. That is the surface's own gap, not
        // a crack.
        let eye = [7.0 * a.sin(), -7.0 * a.cos(), 1.0 + 3.0 * (k % 2) as f64];
        let (gpu, stats) = render_path(&silhouette_scene(eye, adaptive.clone(), 8), DisplacementPath::Auto);
        let (dense, _) = render_path(&silhouette_scene(eye, TessellationDesc::default(), 64), DisplacementPath::Cpu);
        let (g, r) = (covered(&gpu), covered(&dense));
        let interior = |x: usize, y: usize| {
            (y.saturating_sub(2)..(y + 3).min(h)).all(|yy| (x.saturating_sub(2)..(x + 3).min(w)).all(|xx| r[yy * w + xx]))
        };
        let holes: Vec<(usize, usize)> =
            (0..h).flat_map(|y| (0..w).map(move |x| (x, y))).filter(|&(x, y)| interior(x, y) && !g[y * w + x]).collect();
        let area = r.iter().filter(|c| **c).count();
        let [drawn, _, tris] = stats.bezier_patches;
        levels_differ |= tris != drawn * 2 * 64 && tris % (drawn * 2) != 0;
        println!("view {k}: {area} px covered, {tris} triangles from {drawn} patches, {} holes", holes.len());
        if !holes.is_empty() {
            gpu.save(out_dir().join(format!("patches/crack-{k}.png"))).unwrap();
        }
        assert!(holes.is_empty(), "view {k}: uncovered at {:?}", &holes[..holes.len().min(10)]);
    }
    assert!(levels_differ, "adaptive levels should differ between patches");
}

/// Frustum culling of patches drops only what is out of view (the picture is the same, bit
/// for bit) and adaptive levels follow distance: the same teapot twice as far away gets far
/// fewer triangles.
#[test]
fn patch_culling_and_adaptive_levels_follow_the_view() {
    let adaptive = TessellationDesc { target_px: Some(0.1), ..Default::default() };
    // Close to the spout: most patches are out of view.
    let mut close = silhouette_scene([4.5, -1.8, 2.0], adaptive.clone(), 8);
    close.camera.target = [3.2, 0.0, 2.2];
    let (culled_img, culled) = render_path(&close, DisplacementPath::Auto);
    close.tessellation.cull = false;
    let (all_img, all) = render_path(&close, DisplacementPath::Auto);
    println!("close up: culled {:?}, without culling {:?}", culled.bezier_patches, all.bezier_patches);
    assert!(culled.bezier_patches[1] > 10 && all.bezier_patches[1] == 0, "{:?} {:?}", culled.bezier_patches, all.bezier_patches);
    assert_eq!(culled_img.as_raw(), all_img.as_raw(), "culling changed the picture");

    let near = render_path(&silhouette_scene([0.0, -7.0, 2.5], adaptive.clone(), 8), DisplacementPath::Auto).1.bezier_patches;
    let far = render_path(&silhouette_scene([0.0, -14.0, 5.0], adaptive, 8), DisplacementPath::Auto).1.bezier_patches;
    println!("adaptive at 7: {near:?}, at 14: {far:?}");
    assert_eq!((near[0], far[0]), (32, 32));
    // Half the size on screen: the level goes as the square root of the size, so about half
    // the triangles (less where levels are already 1).
    assert!(far[2] as f64 * 1.5 < near[2] as f64, "{near:?} {far:?}");
}

/// Patches take part in the rest: a checker texture on (u, v), a shadow-casting light and a
/// floor that the teapot's shadow falls on (the shadow pass draws the CPU's mesh), the same
/// by both paths.
#[test]
fn gpu_patches_take_textures_and_shadows() {
    let mut d = lit_teapot(16, "teapot.bpt");
    let m = d.materials.get_mut("m").unwrap();
    m.diffuse_map = Some(TextureDesc { file: "checker.png".into(), ..Default::default() });
    d.materials.insert("floor".into(), material(ShadingModel::Lambert, [0.6; 3]));
    d.lights[0].shadow = true;
    d.lights[0].direction = [-0.3, 0.5, -0.8];
    d.objects.push(ObjectDesc {
        mesh: MeshDesc { primitive: Some(Primitive::Plane), ..Default::default() },
        material: "floor".into(),
        transform: TransformDesc {
            rotate: Some(RotationDesc { euler: Some([90.0, 0.0, 0.0]), ..Default::default() }),
            scale: ScaleDesc::Uniform(12.0),
            ..Default::default()
        },
        ..Default::default()
    });
    let (gpu, gs) = render_path(&d, DisplacementPath::Auto);
    let (cpu, _) = render_path(&d, DisplacementPath::Cpu);
    gpu.save(out_dir().join("patches/textured-shadowed-gpu.png")).unwrap();
    let m = ashlar_harness::metrics::measure(&gpu, &cpu).unwrap();
    println!("textured, shadowed: GPU vs CPU mean FLIP {:.4}; {:?}", m.flip_mean, gs.pipelines);
    assert!(gs.pipelines.iter().any(|p| p.contains("diffuse_map+patches")), "{:?}", gs.pipelines);
    assert!(m.flip_mean < 0.01, "{m:?}");
}
