//! Shading models and lights on real models, against goldens and closed forms.

mod common;

use ashlar::scene::*;
use common::*;

fn lights() -> Vec<LightDesc> {
    vec![
        LightDesc { kind: LightKind::Ambient, color: [0.08, 0.08, 0.1], ..Default::default() },
        LightDesc { kind: LightKind::Directional, direction: [-0.4, -0.7, -0.6], intensity: 1.0, ..Default::default() },
        LightDesc {
            kind: LightKind::Point,
            position: [1.5, 1.2, 1.5],
            color: [0.4, 0.5, 0.9],
            attenuation: [1.0, 0.0, 0.4],
            ..Default::default()
        },
    ]
}

fn bunny_scene(m: MaterialDesc, lights: Vec<LightDesc>) -> SceneDesc {
    SceneDesc {
        output: OutputDesc { width: 200, height: 150, msaa: 4, background: vec![0.02, 0.02, 0.03], ..Default::default() },
        camera: CameraDesc { eye: [0.0, 0.65, 1.75], target: [0.0, 0.33, 0.0], fov_y: 40.0, ..Default::default() },
        materials: [("m".to_string(), m)].into(),
        lights,
        objects: vec![obj("stanford-bunny.obj", "m", at([0.15, -0.33, 0.0], 6.0))],
        ..Default::default()
    }
}

/// Spot the cow, which faces -z, seen from its front left.
fn spot_scene(m: MaterialDesc, lights: Vec<LightDesc>) -> SceneDesc {
    SceneDesc {
        output: OutputDesc { width: 200, height: 150, msaa: 4, background: vec![0.02, 0.02, 0.03], ..Default::default() },
        camera: CameraDesc { eye: [2.4, 0.8, -2.4], target: [0.0, 0.1, 0.2], fov_y: 38.0, ..Default::default() },
        materials: [("m".to_string(), m)].into(),
        lights,
        objects: vec![obj("spot/spot_triangulated.obj", "m", at([0.0; 3], 1.0))],
        ..Default::default()
    }
}

#[test]
fn every_shading_model_matches_its_golden_on_the_bunny() {
    for model in ShadingModel::ALL {
        let mut m = material(model, [0.8, 0.5, 0.35]);
        m.specular = [0.5, 0.5, 0.5];
        m.shininess = 40.0;
        m.roughness = Some(0.35);
        m.alpha_x = 0.08;
        m.alpha_y = 0.4;
        m.wrap = 0.6;
        let (px, stats) = render_desc(&bunny_scene(m, lights()));
        assert_eq!(stats.pipelines.len(), 1, "{model:?}: only its own pipeline: {:?}", stats.pipelines);
        assert!(stats.pipelines[0].starts_with(model.name()), "{:?}", stats.pipelines);
        assert_golden(&format!("model-{}", model.name()), &ldr(px));
    }
}

#[test]
fn every_light_kind_matches_its_golden() {
    let kinds = [
        ("ambient", LightDesc { kind: LightKind::Ambient, color: [0.4, 0.4, 0.4], ..Default::default() }),
        ("directional", LightDesc { kind: LightKind::Directional, direction: [-0.6, -0.5, 0.6], ..Default::default() }),
        ("point", LightDesc { kind: LightKind::Point, position: [0.9, 0.9, -1.0], attenuation: [0.3, 0.0, 1.0], ..Default::default() }),
        (
            "spot",
            LightDesc {
                kind: LightKind::Spot,
                position: [0.6, 2.0, -1.2],
                direction: [-0.3, -1.0, 0.6],
                inner_angle: 8.0,
                outer_angle: 16.0,
                exponent: 2.0,
                intensity: 1.0,
                ..Default::default()
            },
        ),
    ];
    for (name, light) in kinds {
        let m = material(ShadingModel::BlinnPhong, [0.8, 0.8, 0.8]);
        let (px, _) = render_desc(&spot_scene(m, vec![light]));
        assert_golden(&format!("light-{name}"), &ldr(px));
    }
}

#[test]
fn lambert_sphere_matches_the_closed_form() {
    // Orthographic, a unit sphere, light straight from the viewer's upper left.
    let l = glam::DVec3::new(-0.3, 0.4, 1.0).normalize();
    let kd = 0.7f32;
    let n = 256u32;
    let desc = SceneDesc {
        output: OutputDesc { width: n, height: n, format: OutputFormat::Hdr, ..Default::default() },
        camera: CameraDesc { projection: Projection::Orthographic, height: Some(2.2), far: Some(10.0), ..Default::default() },
        materials: [("m".to_string(), material(ShadingModel::Lambert, [kd; 3]))].into(),
        lights: vec![LightDesc { kind: LightKind::Directional, direction: (-l).to_array(), ..Default::default() }],
        objects: vec![ObjectDesc {
            mesh: MeshDesc { primitive: Some(Primitive::Sphere), segments: 256, rings: 128, ..Default::default() },
            material: "m".into(),
            ..Default::default()
        }],
        ..Default::default()
    };
    let img = hdr(render_desc(&desc).0);
    let (mut max_err, mut sum, mut count) = (0f64, 0f64, 0u32);
    for y in 0..n {
        for x in 0..n {
            // Pixel centre to view coordinates: 2.2 units across, y up.
            let px = ((x as f64 + 0.5) / n as f64 - 0.5) * 2.2;
            let py = (0.5 - (y as f64 + 0.5) / n as f64) * 2.2;
            let r2 = px * px + py * py;
            // Stay off the silhouette, where the tessellated outline differs from the sphere.
            if r2 > 0.95 * 0.95 {
                continue;
            }
            let normal = glam::DVec3::new(px, py, (1.0 - r2).sqrt());
            let expected = kd as f64 * normal.dot(l).max(0.0);
            let got = img.get_pixel(x, y).0[0] as f64;
            let err = (got - expected).abs();
            max_err = max_err.max(err);
            sum += err;
            count += 1;
        }
    }
    let mean = sum / count as f64;
    println!("Lambert sphere vs kd max(0, n.l): {count} pixels, mean abs error {mean:.2e}, max {max_err:.2e}");
    // Measured on lavapipe: mean 4.0e-5, max 2.7e-4 (the 256x128 tessellation).
    assert!(mean < 2e-4 && max_err < 1e-3, "mean {mean}, max {max_err}");
}

/// A coarse quad (four vertices) with a point light right above its centre: Phong puts the
/// highlight in the middle, Gouraud only interpolates the dark corner colours.
#[test]
fn gouraud_misses_a_highlight_between_vertices_that_phong_shows() {
    let render = |model| {
        let mut m = material(model, [0.2, 0.2, 0.2]);
        m.specular = [1.0, 1.0, 1.0];
        m.shininess = 60.0;
        let desc = SceneDesc {
            output: OutputDesc { width: 64, height: 64, format: OutputFormat::Hdr, ..Default::default() },
            camera: CameraDesc { eye: [0.0, 3.0, 0.0], target: [0.0, 0.0, 0.0], up: [0.0, 0.0, -1.0], ..Default::default() },
            materials: [("m".to_string(), m)].into(),
            lights: vec![LightDesc { kind: LightKind::Point, position: [0.0, 3.0, 0.0], ..Default::default() }],
            objects: vec![primitive(Primitive::Plane, "m", at([0.0; 3], 1.0))],
            ..Default::default()
        };
        hdr(render_desc(&desc).0)
    };
    let (phong, gouraud) = (render(ShadingModel::Phong), render(ShadingModel::Gouraud));
    let centre = |img: &image::Rgba32FImage| img.get_pixel(32, 32).0[0];
    println!("centre: phong {}, gouraud {}", centre(&phong), centre(&gouraud));
    assert!(centre(&phong) > 1.0, "Phong shows the highlight at the centre: {}", centre(&phong));
    assert!(centre(&gouraud) < 0.4, "Gouraud has no highlight between vertices: {}", centre(&gouraud));
}

#[test]
fn many_lights_live_in_a_buffer_and_each_one_counts() {
    // 24 dim point lights in a ring; the last one alone is red and sits right in front of
    // the sphere, so it must show if the shader reads past the first 16.
    let mut lights: Vec<LightDesc> = (0..23)
        .map(|i| {
            let a = i as f64 / 23.0 * std::f64::consts::TAU;
            LightDesc {
                kind: LightKind::Point,
                position: [3.0 * a.cos(), 3.0 * a.sin(), 1.0],
                color: [0.0, 0.03, 0.03],
                ..Default::default()
            }
        })
        .collect();
    let render = |lights: Vec<LightDesc>| {
        let desc = SceneDesc {
            output: OutputDesc { width: 32, height: 32, format: OutputFormat::Hdr, ..Default::default() },
            materials: [("m".to_string(), material(ShadingModel::Lambert, [1.0; 3]))].into(),
            lights,
            objects: vec![primitive(Primitive::Sphere, "m", at([0.0; 3], 1.0))],
            ..Default::default()
        };
        hdr(render_desc(&desc).0).get_pixel(16, 16).0
    };
    let without = render(lights.clone());
    lights.push(LightDesc { kind: LightKind::Point, position: [0.0, 0.0, 3.0], color: [1.0, 0.0, 0.0], ..Default::default() });
    let with = render(lights);
    assert!(without[0] < 1e-6 && with[0] > 0.5, "light 24 must light the sphere red: {without:?} -> {with:?}");
    assert!((with[1] - without[1]).abs() < 1e-5, "the other 23 lights are unchanged");
}

#[test]
fn fresnel_schlick_brightens_specular_at_grazing_angles() {
    // A plane seen at a grazing angle with the light mirrored: Schlick's factor rises
    // towards 1 there, so with a dark specular colour the highlight gets much brighter.
    let render = |fresnel| {
        let mut m = material(ShadingModel::BlinnPhong, [0.0; 3]);
        m.specular = [0.04; 3];
        m.shininess = 20.0;
        m.fresnel = fresnel;
        let desc = SceneDesc {
            output: OutputDesc { width: 32, height: 32, format: OutputFormat::Hdr, ..Default::default() },
            camera: CameraDesc { eye: [0.0, 0.3, 5.0], target: [0.0, 0.0, 0.0], ..Default::default() },
            materials: [("m".to_string(), m)].into(),
            lights: vec![LightDesc { kind: LightKind::Directional, direction: [0.0, -0.3, 5.0], ..Default::default() }],
            objects: vec![primitive(Primitive::Plane, "m", at([0.0; 3], 10.0))],
            ..Default::default()
        };
        hdr(render_desc(&desc).0).get_pixel(16, 20).0[0]
    };
    let (plain, schlick) = (render(false), render(true));
    println!("grazing highlight: plain {plain}, with Fresnel-Schlick {schlick}");
    assert!(plain > 0.0 && schlick > 5.0 * plain, "{plain} -> {schlick}");
}

/// What each lane of a material's GPU record means: every field of two materials (one with
/// everything set to values no other field has, one all defaults) goes through the Rust
/// packer and the shaders' `unpack_material` (`material_check.comp`) and comes back under its
/// own name. The expectations are read from the material, not from the packer.
#[test]
fn a_material_means_the_same_packed_and_unpacked() {
    use ashlar::render::material_record::{unpacked_on_gpu, MaterialRecord};
    let map = |scale, mag_filter| Some(TextureDesc { scale, mag_filter, ..Default::default() });
    let full = MaterialDesc {
        diffuse: [0.11, 0.12, 0.13],
        opacity: 0.14,
        specular: [0.21, 0.22, 0.23],
        shininess: 24.0,
        metallic: 0.34,
        emissive: [0.41, 0.42, 0.43],
        emissive_strength: 3.0,
        wrap: 0.51,
        alpha_x: 0.52,
        alpha_y: 0.53,
        fresnel: true,
        double_sided: true,
        diffuse_map: map([1.5, 2.5], FilterMode::Nearest),
        normal_map: map([3.5, 4.5], FilterMode::Nearest),
        bump_map: map([5.5, 6.5], FilterMode::Nearest),
        bump_scale: 0.61,
        normal_scale: 0.62,
        procedural: Some(ProceduralDesc {
            kind: procedural::ProceduralKind::Wood,
            scale: 7.5,
            octaves: 5,
            turbulence: 0.71,
            colors: [[0.72, 0.73, 0.74], [0.75, 0.76, 0.77]],
        }),
        environment: EnvironmentMode::Fresnel,
        ior: 1.33,
        displacement_map: map([8.5, 9.5], FilterMode::Linear),
        displacement_scale: 0.81,
        displacement_midlevel: 0.82,
        tessellation: 13,
        ..Default::default()
    };
    let materials = [
        Material { name: "full".into(), desc: full, ambient: [0.31, 0.32, 0.33], roughness: 0.44, maps: [None, None, None, None] },
        Material {
            name: "default".into(),
            desc: MaterialDesc::default(),
            ambient: [0.0; 3],
            roughness: 0.5,
            maps: [None, None, None, None],
        },
    ];
    let records: Vec<MaterialRecord> = materials.iter().map(MaterialRecord::pack).collect();
    let ctx = common::context();
    let unpacked = unpacked_on_gpu(&ctx, &records).unwrap_or_else(|e| panic!("{e}"));
    for (m, got) in materials.iter().zip(&unpacked) {
        let d = &m.desc;
        let uv = |t: &Option<TextureDesc>| t.as_ref().map_or(vec![1.0, 1.0], |t| t.scale.to_vec());
        let bit = |b: bool| vec![b as u32 as f32];
        let p = d.procedural.as_ref();
        // In Material's order (material.glsl), bools as 0 or 1.
        let expected: Vec<(&str, Vec<f32>)> = vec![
            ("diffuse", d.diffuse.to_vec()),
            ("opacity", vec![d.opacity]),
            ("specular", d.specular.to_vec()),
            ("shininess", vec![d.shininess]),
            ("ambient", m.ambient.to_vec()),
            ("metallic", vec![d.metallic]),
            ("emission", d.emissive.iter().map(|e| e * d.emissive_strength).collect()),
            ("roughness", vec![m.roughness]),
            ("ward_alpha", vec![d.alpha_x, d.alpha_y]),
            ("wrap", vec![d.wrap]),
            ("fresnel", bit(d.fresnel)),
            ("double_sided", bit(d.double_sided)),
            ("diffuse_uv", uv(&d.diffuse_map)),
            ("normal_uv", uv(&d.normal_map)),
            ("bump_uv", uv(&d.bump_map)),
            ("bump_scale", vec![d.bump_scale]),
            ("normal_scale", vec![d.normal_scale]),
            ("pattern", vec![p.map_or(0.0, |p| p.kind.id() as f32)]),
            ("pattern_a", p.map_or(vec![0.0; 3], |p| p.colors[0].to_vec())),
            ("pattern_b", p.map_or(vec![0.0; 3], |p| p.colors[1].to_vec())),
            ("pattern_scale", vec![p.map_or(0.0, |p| p.scale)]),
            ("pattern_octaves", vec![p.map_or(0.0, |p| p.octaves as f32)]),
            ("pattern_turbulence", vec![p.map_or(0.0, |p| p.turbulence)]),
            ("environment", vec![d.environment.id() as f32]),
            ("ior", vec![d.ior]),
            ("displacement_uv", uv(&d.displacement_map)),
            ("displacement_linear", bit(d.displacement_map.as_ref().is_some_and(|t| t.mag_filter == FilterMode::Linear))),
            ("displacement_scale", vec![d.displacement_scale]),
            ("displacement_midlevel", vec![d.displacement_midlevel]),
            ("tessellation", vec![d.tessellation as f32]),
        ];
        if m.name == "full" {
            // No two values alike (bools aside), so that no swap of two lanes can pass.
            let mut values: Vec<f32> = expected.iter().filter(|(_, v)| v.len() > 1 || v[0] != 1.0).flat_map(|(_, v)| v.clone()).collect();
            let n = values.len();
            values.sort_by(f32::total_cmp);
            values.dedup();
            assert_eq!(values.len(), n, "the full material's values are distinct");
        }
        let mut at = 0;
        for (name, want) in &expected {
            let have = &got[at..at + want.len()];
            assert_eq!(have, want.as_slice(), "{}: {name}", m.name);
            at += want.len();
        }
        assert!(got[at..].iter().all(|v| *v == 0.0), "{}: the check shader wrote {} floats, the list names {at}", m.name, got.len());
    }
    common::finish(ctx);
}
