use super::*;
use crate::scene::*;
use std::path::Path;

fn material(model: ShadingModel, opacity: f32) -> MaterialDesc {
    MaterialDesc { model, opacity, ..Default::default() }
}

fn plan(desc: &SceneDesc) -> FramePlan {
    let assets = Path::new(env!("CARGO_MANIFEST_DIR")).join("assets");
    FramePlan::new(&Scene::from_desc(desc, &assets, "plan test").unwrap_or_else(|e| panic!("{e}")))
}

fn sphere(material: &str) -> ObjectDesc {
    ObjectDesc {
        mesh: MeshDesc { primitive: Some(Primitive::Sphere), ..Default::default() },
        material: material.into(),
        ..Default::default()
    }
}

/// An unlit scene plans one pass and a readback: no shadow map, no lights, whatever
/// lights the scene lists.
#[test]
fn an_unlit_scene_plans_no_shadow_or_light_work() {
    let desc = SceneDesc {
        materials: [("m".to_string(), material(ShadingModel::Unlit, 1.0))].into(),
        lights: vec![LightDesc { kind: LightKind::Directional, shadow: true, ..Default::default() }],
        objects: vec![sphere("m")],
        ..Default::default()
    };
    let p = plan(&desc);
    assert_eq!(p.passes, vec![PassKind::Opaque, PassKind::Readback]);
    assert!(!p.needs_lights && p.shadow_lights.is_empty());
}

/// Every kind of pass, in recording order: compute first, shadow maps, then the target's
/// scope (opaque, alpha-tested billboards, skybox, transparent, blended billboards,
/// particles), then resolve, downsample, readback and encoding.
#[test]
fn a_scene_with_everything_plans_every_pass_in_order() {
    let board = |alpha| BillboardsDesc { texture: "tree.png".into(), alpha, positions: vec![[0.0, 0.0, -3.0]], ..Default::default() };
    let emitter = |blend| ParticlesDesc { blend, rate: 10.0, ..Default::default() };
    let desc = SceneDesc {
        output: OutputDesc { msaa: 4, supersampling: 2, tonemap: Tonemap::Aces, ..Default::default() },
        materials: [
            ("solid".to_string(), material(ShadingModel::Lambert, 1.0)),
            ("glass".to_string(), material(ShadingModel::Lambert, 0.5)),
        ]
        .into(),
        lights: vec![
            LightDesc { kind: LightKind::Spot, shadow: true, position: [0.0, 3.0, 0.0], direction: [0.0, -1.0, 0.0], ..Default::default() },
            LightDesc { kind: LightKind::Directional, shadow: true, ..Default::default() },
            LightDesc { kind: LightKind::Point, ..Default::default() },
        ],
        environment: Some(EnvironmentDesc { size: 8, skybox: true, ..Default::default() }),
        objects: vec![sphere("solid"), sphere("glass")],
        billboards: vec![board(AlphaMode::Blend), board(AlphaMode::Test)],
        particles: vec![emitter(ParticleBlend::Additive), emitter(ParticleBlend::Alpha)],
        ..Default::default()
    };
    let p = plan(&desc);
    use PassKind::*;
    let expected = vec![
        ParticleSimulation,
        ParticleSort,
        ShadowMap(0),
        ShadowMap(1),
        Opaque,
        BillboardsAlphaTested,
        Skybox,
        Transparent,
        BillboardsBlended,
        ParticlesAlpha,
        ParticlesAdditive,
        Resolve(4),
        Downsample(2),
        Readback,
        Encode(Tonemap::Aces),
    ];
    assert_eq!(p.passes, expected);
    // The light buffer is grouped: the shadowed directional light first (layer 0), then
    // the point light, then the shadowed spot (layer 1); scene order was spot, sun, point.
    assert_eq!(p.light_order, vec![1, 2, 0]);
    assert_eq!(p.shadow_lights, vec![1, 0]);
    let g = p.light_groups;
    assert_eq!((g.directional_shadowed, g.directional, g.point, g.spot_shadowed, g.spot), (1, 0, 1, 1, 0));
    let scopes: Vec<Scope> = p.passes.iter().map(|k| k.scope()).collect();
    assert!(scopes.windows(2).all(|w| w[0] as u8 <= w[1] as u8), "scopes never go back: {scopes:?}");
}
