//! Every forward pipeline a scene can ask for builds: each combination of shading model,
//! maps, procedural texture, environment mapping and displacement that the scene loader
//! accepts, with shadows and without, tessellated and displaced on the CPU, through the same
//! function the renderer uses. Shader interfaces are checked against what Rust binds as each
//! is built, so a variant that no test scene happens to draw cannot rot unseen.

mod common;

use std::collections::BTreeSet;

use ashlar::render::passes::forward;
use ashlar::render::passes::DrawTarget;
use ashlar::render::plan::{FramePlan, PipelineKey};
use ashlar::scene::*;
use common::*;

fn texture(file: &str) -> Option<TextureDesc> {
    Some(TextureDesc { file: file.into(), ..Default::default() })
}

/// A one-object scene whose material has these features, if the loader accepts it.
fn scene(model: ShadingModel, maps: u32, procedural: bool, environment: bool, displaced: bool, shadows: bool) -> Option<Scene> {
    let m = MaterialDesc {
        model,
        diffuse_map: if maps & 1 != 0 { texture("checker.png") } else { None },
        normal_map: if maps & 2 != 0 { texture("bumps.png") } else { None },
        bump_map: if maps & 4 != 0 { texture("bumps.png") } else { None },
        procedural: procedural.then(ProceduralDesc::default),
        environment: if environment { EnvironmentMode::Fresnel } else { EnvironmentMode::None },
        displacement_map: if displaced { texture("bumps.png") } else { None },
        ..Default::default()
    };
    let desc = SceneDesc {
        output: OutputDesc { width: 8, height: 8, ..Default::default() },
        materials: [("m".to_string(), m)].into(),
        lights: vec![LightDesc { kind: LightKind::Directional, shadow: shadows, ..Default::default() }],
        environment: environment.then(|| EnvironmentDesc { size: 8, ..Default::default() }),
        objects: vec![primitive(Primitive::Sphere, "m", at([0.0, 0.0, -3.0], 1.0))],
        ..Default::default()
    };
    // Refusals seen: a normal map with displacement, environment mapping or maps on
    // Gouraud or unlit, and a procedural texture on Gouraud.
    Scene::from_desc(&desc, &assets(), "pipelines").ok()
}

#[test]
fn every_reachable_forward_pipeline_builds() {
    let ctx = context();
    let mut built = BTreeSet::new();
    let (mut keys, mut refused) = (BTreeSet::new(), 0);
    for model in ShadingModel::ALL {
        for maps in 0..8 {
            for procedural in [false, true] {
                for environment in [false, true] {
                    for displaced in [false, true] {
                        for shadows in [false, true] {
                            let Some(scene) = scene(model, maps, procedural, environment, displaced, shadows) else {
                                refused += 1;
                                continue;
                            };
                            let plan = FramePlan::new(&scene);
                            let key: PipelineKey = plan.pipelines[0];
                            keys.insert(key);
                            for tessellate in [false, true] {
                                // Keys that differ only in the model's specialization constant or in
                                // fixed-function state share shaders and bindings: one of each shape
                                // is built (the model is specialized when lavapipe first draws).
                                let (stages, bindings) = (key.stages(plan.shadows(), tessellate), key.bindings(plan.shadows(), tessellate));
                                if !built.insert(format!("{} {bindings:?} {}", stages.names(), key.tangents())) {
                                    continue;
                                }
                                let target =
                                    DrawTarget { color: plan.target.format.vk(), depth: plan.depth_format(), samples: 1, reverse_z: true };
                                forward::pipeline(&ctx, &plan, &key, &target, tessellate).unwrap_or_else(|e| {
                                    panic!("{} (shadows {}, tessellate {tessellate}): {e}", key.name(), plan.shadows())
                                });
                            }
                        }
                    }
                }
            }
        }
    }
    // Blending and culling are fixed-function state: both ways, for one key.
    let scene = scene(ShadingModel::BlinnPhong, 1, false, false, false, true).unwrap();
    let plan = FramePlan::new(&scene);
    for (blend, double_sided) in [(true, true), (true, false), (false, true)] {
        let key = PipelineKey { blend, double_sided, ..plan.pipelines[0] };
        let target = DrawTarget { color: plan.target.format.vk(), depth: plan.depth_format(), samples: 4, reverse_z: false };
        forward::pipeline(&ctx, &plan, &key, &target, true).unwrap_or_else(|e| panic!("{}: {e}", key.name()));
    }
    println!("{} material keys reachable, {refused} combinations refused by the loader, {} shader shapes built", keys.len(), built.len());
    assert!(keys.len() >= 9 * 8, "most combinations load: {} keys", keys.len());
    finish(ctx);
}
