//! Displacement mapping: silhouettes change (bump mapping's do not), the tessellation and CPU
//! paths agree, what is built, the demo scene's picture, and bad settings.

mod common;

use ashlar::render::{DisplacementPath, RenderOptions, RenderStats, SceneRenderer};
use ashlar::scene::*;
use common::*;

fn bumps() -> TextureDesc {
    TextureDesc { file: assets().join("bumps.png"), ..Default::default() }
}

/// An unlit white sphere on black, seen head-on: its silhouette is the set of lit pixels.
fn sphere(m: MaterialDesc) -> SceneDesc {
    SceneDesc {
        output: OutputDesc { width: 96, height: 96, background: vec![0.0, 0.0, 0.0, 1.0], ..Default::default() },
        camera: CameraDesc { eye: [0.0, 0.0, 4.0], target: [0.0; 3], fov_y: 40.0, ..Default::default() },
        materials: [("m".to_string(), m)].into(),
        objects: vec![ObjectDesc {
            mesh: MeshDesc { primitive: Some(Primitive::Sphere), segments: 48, rings: 24, ..Default::default() },
            material: "m".into(),
            ..Default::default()
        }],
        ..Default::default()
    }
}

fn unlit() -> MaterialDesc {
    material(ShadingModel::Unlit, [1.0; 3])
}

fn render(desc: &SceneDesc, path: DisplacementPath) -> (image::RgbaImage, RenderStats) {
    let (px, stats) = render_desc_with(desc, &RenderOptions { displacement: path, ..Default::default() });
    (ldr(px), stats)
}

fn mask(img: &image::RgbaImage) -> Vec<bool> {
    img.pixels().map(|p| p.0[0] > 127).collect()
}

fn differ(a: &[bool], b: &[bool]) -> usize {
    a.iter().zip(b).filter(|(x, y)| x != y).count()
}

#[test]
fn displacement_changes_the_silhouette_and_bump_mapping_does_not() {
    let plain = mask(&render(&sphere(unlit()), DisplacementPath::Auto).0);
    // Bump mapping tilts normals only: lit, the outline is still the plain sphere's.
    let bump = MaterialDesc { bump_map: Some(bumps()), bump_scale: 0.2, ..material(ShadingModel::Lambert, [1.0; 3]) };
    let mut lit = sphere(bump);
    lit.lights = vec![LightDesc { kind: LightKind::Ambient, color: [1.0; 3], ..Default::default() }];
    let bumped = mask(&render(&lit, DisplacementPath::Auto).0);
    assert_eq!(differ(&plain, &bumped), 0, "a bump map moved the outline");
    let area = plain.iter().filter(|x| **x).count();
    for path in [DisplacementPath::Auto, DisplacementPath::Cpu] {
        let m = MaterialDesc { displacement_map: Some(bumps()), displacement_scale: 0.2, tessellation: 16, ..unlit() };
        let displaced = mask(&render(&sphere(m), path).0);
        let grown = displaced.iter().zip(&plain).filter(|(d, p)| **d && !**p).count();
        println!("{path:?}: plain sphere {area} px, displaced adds {grown} px outside it");
        // Heights in [0, 1] only push outwards: the outline grows at the bumps, and nothing
        // of the plain sphere is lost.
        assert!(grown > area / 50, "{path:?}: only {grown} pixels outside the plain outline");
        assert_eq!(plain.iter().zip(&displaced).filter(|(p, d)| **p && !**d).count(), 0, "{path:?}: lost pixels");
    }
}

#[test]
fn tessellation_and_cpu_subdivision_agree() {
    let ctx = context();
    let has_tessellation = ctx.info().tessellation;
    drop(ctx);
    assert!(has_tessellation, "lavapipe has tessellation shaders; the GPU path must be tested");
    let lit = |level| {
        let m = MaterialDesc {
            displacement_map: Some(bumps()),
            displacement_scale: 0.15,
            tessellation: level,
            ..material(ShadingModel::BlinnPhong, [0.8, 0.5, 0.3])
        };
        let mut d = sphere(m);
        d.output.msaa = 4;
        d.lights = vec![
            LightDesc { kind: LightKind::Ambient, color: [0.1; 3], ..Default::default() },
            LightDesc { kind: LightKind::Directional, direction: [-0.5, -0.6, -1.0], ..Default::default() },
        ];
        d
    };
    // What "agree" is measured against: the same lit sphere without displacement.
    let mut undisplaced = lit(1);
    undisplaced.materials.get_mut("m").unwrap().displacement_map = None;
    let (flat, _) = render(&undisplaced, DisplacementPath::Auto);
    for level in [4, 16, 32] {
        let (gpu, gs) = render(&lit(level), DisplacementPath::Auto);
        let (cpu, cs) = render(&lit(level), DisplacementPath::Cpu);
        assert!(gs.pipelines.iter().any(|p| p.contains("displace.tese")), "{:?}", gs.pipelines);
        assert!(cs.pipelines.iter().all(|p| !p.contains("displace.")), "{:?}", cs.pipelines);
        let m = ashlar_harness::metrics::measure(&gpu, &cpu).unwrap();
        let unlike = ashlar_harness::metrics::measure(&gpu, &flat).unwrap();
        std::fs::create_dir_all(out_dir()).unwrap();
        gpu.save(out_dir().join(format!("displacement-gpu-{level}.png"))).unwrap();
        cpu.save(out_dir().join(format!("displacement-cpu-{level}.png"))).unwrap();
        let outline = differ(&mask(&gpu), &mask(&cpu));
        println!(
            "level {level}: GPU vs CPU mean FLIP {:.4} (vs the undisplaced sphere {:.4}), outline differs at {outline} px",
            m.flip_mean, unlike.flip_mean
        );
        // The tessellator places vertices in rings, the CPU in a grid (measured on lavapipe:
        // FLIP 0.012-0.014 at levels 4-32, 30-34 outline pixels), a twentieth of what the
        // displacement itself changes (0.31).
        assert!(m.flip_mean < 0.02 && m.flip_mean * 15.0 < unlike.flip_mean, "level {level}: {m:?} vs {unlike:?}");
        assert!(outline < 60, "level {level}: outline differs at {outline} px");
    }
}

#[test]
fn only_displaced_materials_build_tessellation_stages() {
    let (_, plain) = render(&sphere(unlit()), DisplacementPath::Auto);
    assert!(plain.pipelines.iter().all(|p| !p.contains("displace")), "{:?}", plain.pipelines);
    assert!(plain.resources.iter().all(|(n, _)| !n.contains("displaced")));

    let m = MaterialDesc { displacement_map: Some(bumps()), ..unlit() };
    let (_, tess) = render(&sphere(m.clone()), DisplacementPath::Auto);
    assert!(tess.pipelines.iter().any(|p| p.contains("displace.vert + displace.tesc + displace.tese")), "{:?}", tess.pipelines);
    // No shadows here, so no CPU mesh either.
    assert!(tess.resources.iter().all(|(n, _)| !n.contains("displaced on the CPU")), "{:?}", tess.resources);
    assert!(tess.resources.iter().any(|(n, _)| n.contains("bumps.png")));
    assert_eq!((tess.patches_tessellated, plain.patches_tessellated), (2208, 0));

    let (_, cpu) = render(&sphere(m), DisplacementPath::Cpu);
    assert!(cpu.pipelines.iter().any(|p| p.contains("displaced on the CPU")), "{:?}", cpu.pipelines);
    assert!(cpu.resources.iter().any(|(n, _)| n.contains("displaced on the CPU, level 16: 565248 triangles")), "{:?}", cpu.resources);
    assert_eq!(cpu.patches_tessellated, 0);
    // The height map is not uploaded when nothing samples it on the GPU.
    assert!(cpu.resources.iter().all(|(n, _)| !n.contains("bumps.png")), "{:?}", cpu.resources);
}

#[test]
fn displacement_combines_with_procedural_textures_and_environment_maps() {
    let m = MaterialDesc {
        displacement_map: Some(bumps()),
        procedural: Some(ProceduralDesc { kind: ashlar::scene::procedural::ProceduralKind::Marble, ..Default::default() }),
        environment: EnvironmentMode::Reflect,
        ..material(ShadingModel::Phong, [0.8; 3])
    };
    let mut d = sphere(m);
    d.lights = vec![LightDesc { kind: LightKind::Directional, direction: [-0.3, -0.5, -1.0], ..Default::default() }];
    for path in [DisplacementPath::Auto, DisplacementPath::Cpu] {
        let (img, stats) = render(&d, path);
        let want = if path == DisplacementPath::Auto {
            "displace.procedural.tese + forward.procedural.env.frag"
        } else {
            "forward.procedural.env.frag"
        };
        assert!(stats.pipelines.iter().any(|p| p.contains(want)), "{path:?}: {:?}", stats.pipelines);
        assert!(mask(&img).iter().filter(|x| **x).count() > 1000, "{path:?}: the sphere must show");
    }
}

#[test]
fn the_displacement_demo_scene() {
    let (px, stats) = render_desc(&scene_file("displacement.toml", 320, 160));
    // The displaced sphere casts its shadow from a CPU-subdivided mesh (the shadow pass has
    // no tessellation stages).
    assert!(stats.resources.iter().any(|(n, _)| n.contains("shadow caster displaced on the CPU")), "{:?}", stats.resources);
    assert_golden("displacement", &ldr(px));
}

#[test]
fn bad_displacement_settings_are_errors_naming_the_key() {
    let with = |m: MaterialDesc| Scene::from_desc(&sphere(m), &assets(), "bad.toml").map(|_| ()).unwrap_err().to_string();
    let e = with(MaterialDesc { displacement_map: Some(bumps()), tessellation: 0, ..unlit() });
    assert!(e.contains("materials.m.tessellation") && e.contains("1..=64"), "{e}");
    let e = with(MaterialDesc { displacement_map: Some(bumps()), tessellation: 65, ..unlit() });
    assert!(e.contains("materials.m.tessellation"), "{e}");
    let e = with(MaterialDesc { displacement_map: Some(bumps()), displacement_scale: f32::NAN, ..unlit() });
    assert!(e.contains("materials.m.displacement_scale"), "{e}");
    let lambert = material(ShadingModel::Lambert, [1.0; 3]);
    let e = with(MaterialDesc { displacement_map: Some(bumps()), normal_map: Some(bumps()), ..lambert });
    assert!(e.contains("materials.m.displacement_map") && e.contains("normal map"), "{e}");
    let e =
        with(MaterialDesc { displacement_map: Some(TextureDesc { file: "no-such-height.png".into(), ..Default::default() }), ..unlit() });
    assert!(e.contains("materials.m.displacement_map.file") && e.contains("no-such-height.png"), "{e}");
    // A mesh without texture coordinates cannot be displaced by a map.
    let mut d = sphere(MaterialDesc { displacement_map: Some(bumps()), ..unlit() });
    d.objects[0].mesh = MeshDesc { obj: Some("stanford-bunny.obj".into()), ..Default::default() };
    let e = Scene::from_desc(&d, &assets(), "bad.toml").map(|_| ()).unwrap_err().to_string();
    assert!(e.contains("displacement_map") && e.contains("texture coordinates"), "{e}");
}

#[test]
fn extreme_displacement_stays_finite() {
    // A sphere's pole triangles have a zero-length edge and UVs that meet in a point; a scale
    // of 1e4 throws the bumps far past the camera. Both paths: every HDR pixel finite.
    for (scale, level) in [(1e4f32, 16), (-1e4, 64), (1e-7, 1)] {
        let m = MaterialDesc {
            displacement_map: Some(bumps()),
            displacement_scale: scale,
            tessellation: level,
            ..material(ShadingModel::BlinnPhong, [0.8; 3])
        };
        let mut d = sphere(m);
        d.output.format = OutputFormat::Hdr;
        d.lights = vec![LightDesc { kind: LightKind::Directional, direction: [-0.3, -0.5, -1.0], ..Default::default() }];
        for path in [DisplacementPath::Auto, DisplacementPath::Cpu] {
            let scene = Scene::from_desc(&d, &assets(), "stiff displacement").unwrap();
            let ctx = context();
            if path == DisplacementPath::Cpu && level == 64 {
                // 2,208 x 64^2 triangles is over the CPU path's limit: an error naming the object.
                let e = SceneRenderer::with_options(&ctx, &scene, &RenderOptions { displacement: path, ..Default::default() })
                    .map(|_| ())
                    .unwrap_err();
                assert!(e.to_string().contains("objects[0]") && e.to_string().contains("at most 8388608"), "{e}");
                finish(ctx);
                continue;
            }
            let mut r = SceneRenderer::with_options(&ctx, &scene, &RenderOptions { displacement: path, ..Default::default() }).unwrap();
            let img = hdr(r.render(&scene).unwrap());
            drop(r);
            finish(ctx);
            assert!(img.pixels().all(|p| p.0.iter().all(|c| c.is_finite())), "scale {scale}, {path:?}: a non-finite pixel");
        }
    }
}
