//! Per-frame work on the CPU, pure: placement made camera-relative in f64 before it becomes
//! f32, frustum culling, draw lists (opaque grouped, transparent sorted back to front),
//! light data and shadow matrices. No GPU calls here.

use glam::{DMat4, DVec3, Mat4};

use super::frustum::Frustum;
use super::gpu_types::*;
use super::plan::FramePlan;
use super::shadow_fit::{self, PlacedBox};
use crate::scene::{LightKind, Scene};

/// One instanced draw of a mesh with a pipeline.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Draw {
    /// The object drawn (the renderer may swap its mesh for a displaced one).
    pub object: usize,
    pub pipeline: usize,
    pub mesh: usize,
    /// For per-material bindings (texture maps).
    pub material: usize,
    pub first_instance: u32,
    pub instance_count: u32,
    /// For tessellated draws, the triangles each patch may become (else 0): the draw is
    /// split so that no single draw generates too many.
    pub patch_triangles: u32,
    /// The instances' transforms mirror (negative determinant): clockwise is front-facing.
    pub mirrored: bool,
}

#[derive(Debug, Clone, Default)]
pub struct Prepared {
    pub frame: Option<FrameData>,
    pub instances: Vec<InstanceData>,
    pub opaque: Vec<Draw>,
    pub transparent: Vec<Draw>,
    /// Every opaque instance, culled or not: what shadow maps see.
    pub shadow_casters: Vec<Draw>,
    pub lights: Vec<LightData>,
    pub shadow_matrices: Vec<Mat4>,
    /// Per shadow map, texels per unit length at distance 1 (spot) or per world unit
    /// (directional): see `shadow_fit`.
    pub shadow_texels_per_unit: Vec<f64>,
    /// Each billboard group's camera-relative positions (blended groups back to front).
    pub billboards: Vec<Vec<[f32; 4]>>,
    pub instances_drawn: usize,
    pub instances_culled: usize,
    /// Bicubic patches tessellated on the GPU: drawn, culled, triangles made (by the
    /// tessellation control shader's rule, mirrored on the CPU).
    pub patches: [u64; 3],
    /// Portal culling's walk, in a scene with cells and `render.portal_culling` on.
    pub portals: Option<super::portals::PortalStats>,
}

fn max_scale(m: &DMat4) -> f64 {
    m.x_axis.truncate().length().max(m.y_axis.truncate().length()).max(m.z_axis.truncate().length())
}

/// Whether a transform mirrors (negative determinant), reversing triangle winding.
pub fn mirrors(m: &DMat4) -> bool {
    glam::DMat3::from_mat4(*m).determinant() < 0.0
}

/// The GPU's instance: the rows of the 3x4 placement (the shader derives the normal matrix).
/// `level`: the uniform tessellation level of a patch mesh (else unused).
fn instance(model_rel: DMat4, material: usize, level: u32) -> InstanceData {
    let t = model_rel.transpose().as_mat4();
    InstanceData { rows: [t.x_axis.to_array(), t.y_axis.to_array(), t.z_axis.to_array()], info: [material as u32, level, 0, 0] }
}

/// The uniform tessellation level of an object's patch mesh (0 for any other mesh).
fn patch_level(scene: &Scene, o: &crate::scene::Object) -> u32 {
    scene.meshes[o.mesh].patches.as_ref().map_or(0, |n| n.level)
}

/// The sphere around every instance, camera-relative.
fn scene_sphere(scene: &Scene, to_rel: &DMat4) -> (DVec3, f64) {
    let (mut lo, mut hi) = (DVec3::splat(f64::MAX), DVec3::splat(f64::MIN));
    let mut spheres = Vec::new();
    for o in &scene.objects {
        let b = scene.bounds[o.mesh];
        for t in &o.transforms {
            let m = *to_rel * *t;
            let c = m.transform_point3(b.center.as_dvec3());
            let r = (b.radius + scene.materials[o.material].displacement_reach()) as f64 * max_scale(&m);
            lo = lo.min(c - r);
            hi = hi.max(c + r);
            spheres.push((c, r));
        }
    }
    let c = (lo + hi) * 0.5;
    let r = spheres.iter().map(|(s, r)| s.distance(c) + r).fold(1e-6, f64::max);
    (c, r)
}

/// Everything the GPU needs for one frame. `pipeline_of` maps object index to the index of
/// its forward pipeline in `plan.pipelines`.
pub fn prepare(scene: &Scene, plan: &FramePlan, pipeline_of: &[usize]) -> Prepared {
    let cam = &scene.camera;
    let aspect = plan.target.width as f64 / plan.target.height as f64;
    let to_rel = DMat4::from_translation(-cam.eye);
    let view = cam.view_relative();
    let frustum = Frustum::new(cam, aspect);
    let mut p = Prepared::default();
    let visibility = (!scene.cells.is_empty() && scene.render.portal_culling).then(|| super::portals::walk(&scene.cells, cam, &frustum));

    let mut transparent = Vec::new();
    // With shadows: what the camera sees (receivers) and, below, every opaque instance (casters).
    let shadows = plan.shadows();
    let mut receivers = Vec::new();
    let mut casters = Vec::new();
    let mut left_out = 0;
    for (oi, o) in scene.objects.iter().enumerate() {
        let b = scene.bounds[o.mesh];
        let level = patch_level(scene, o);
        let blend = plan.pipelines[pipeline_of[oi]].blend;
        let pad = scene.materials[o.material].displacement_reach();
        // Mirrored instances go in a draw of their own, with the front face flipped.
        let mut mirrored_instances = Vec::new();
        let first = p.instances.len() as u32;
        for t in &o.transforms {
            let model_rel = to_rel * *t;
            let center_rel = model_rel.transform_point3(b.center.as_dvec3());
            let center = view.transform_point3(center_rel);
            let reach = scene.materials[o.material].displacement_reach();
            let radius = (b.radius + reach) as f64 * max_scale(&model_rel);
            if !frustum.sees(center, radius) {
                p.instances_culled += 1;
                continue;
            }
            // Shadow maps are fitted to what the frustum passes, portals or not, so that
            // portal culling changes no pixel.
            if shadows {
                receivers.push(PlacedBox { model: model_rel, bounds: b, pad });
            }
            if visibility.as_ref().is_some_and(|v| !v.sees(&scene.cells, oi, center, radius)) {
                left_out += 1;
                continue;
            }
            p.instances_drawn += 1;
            let mirrored = mirrors(&model_rel);
            if blend {
                transparent.push((cam.sort_distance(center_rel), oi, mirrored, instance(model_rel, o.material, level)));
            } else if mirrored {
                mirrored_instances.push(instance(model_rel, o.material, level));
            } else {
                p.instances.push(instance(model_rel, o.material, level));
            }
        }
        let plain = p.instances.len() as u32 - first;
        let flipped = mirrored_instances.len() as u32;
        p.instances.append(&mut mirrored_instances);
        for (first_instance, instance_count, mirrored) in [(first, plain, false), (first + plain, flipped, true)] {
            if instance_count > 0 {
                p.opaque.push(Draw {
                    object: oi,
                    pipeline: pipeline_of[oi],
                    mesh: o.mesh,
                    material: o.material,
                    first_instance,
                    instance_count,
                    patch_triangles: 0,
                    mirrored,
                });
            }
        }
    }
    p.portals = visibility.map(|v| super::portals::PortalStats { instances_left_out: left_out, ..v.stats });
    // The painter's algorithm: farthest first, by each centre's distance from the viewer.
    transparent.sort_by(|a, b| b.0.total_cmp(&a.0));
    for (_, oi, mirrored, inst) in transparent {
        let first = p.instances.len() as u32;
        p.instances.push(inst);
        let o = &scene.objects[oi];
        p.transparent.push(Draw {
            object: oi,
            pipeline: pipeline_of[oi],
            mesh: o.mesh,
            material: o.material,
            first_instance: first,
            instance_count: 1,
            patch_triangles: 0,
            mirrored,
        });
    }

    if shadows {
        for (oi, o) in scene.objects.iter().enumerate() {
            if plan.pipelines[pipeline_of[oi]].blend {
                continue;
            }
            let first = p.instances.len() as u32;
            let level = patch_level(scene, o);
            p.instances.extend(o.transforms.iter().map(|t| instance(to_rel * *t, o.material, level)));
            let (bounds, pad) = (scene.bounds[o.mesh], scene.materials[o.material].displacement_reach());
            casters.extend(o.transforms.iter().map(|t| PlacedBox { model: to_rel * *t, bounds, pad }));
            p.shadow_casters.push(Draw {
                object: oi,
                pipeline: 0,
                mesh: o.mesh,
                material: o.material,
                first_instance: first,
                instance_count: o.transforms.len() as u32,
                patch_triangles: 0,
                // Casters draw both faces: winding does not matter.
                mirrored: false,
            });
        }
        let (c, r) = scene_sphere(scene, &to_rel);
        for &li in &plan.shadow_lights {
            let l = &scene.lights[li];
            let rot = shadow_fit::light_rotation(l.direction);
            let n = plan.shadow_resolution;
            let fit = match l.kind {
                LightKind::Spot => shadow_fit::spot(rot, l.position - cam.eye, l.outer_angle_degrees, &receivers, &casters, n),
                _ => shadow_fit::directional(rot, c, r, &receivers, &casters, n),
            };
            p.shadow_matrices.push(fit.matrix);
            p.shadow_texels_per_unit.push(fit.texels_per_unit);
        }
    }

    for b in &scene.billboards {
        let mut rel: Vec<DVec3> = b.positions.iter().map(|p| *p - cam.eye).collect();
        if b.alpha == crate::scene::AlphaMode::Blend {
            rel.sort_by(|a, b| cam.sort_distance(*b).total_cmp(&cam.sort_distance(*a)));
        }
        let rel: Vec<[f32; 4]> = rel.iter().map(|p| p.as_vec3().extend(1.0).to_array()).collect();
        p.billboards.push(rel);
    }

    let (frame, lights) = frame_and_lights(scene, plan);
    p.frame = Some(frame);
    p.lights = lights;
    p
}

/// The frame uniforms (view, projection, ambient light, camera) and the light buffer in the
/// plan's order, camera-relative: what rasterized and ray-traced frames share.
pub fn frame_and_lights(scene: &Scene, plan: &FramePlan) -> (FrameData, Vec<LightData>) {
    let cam = &scene.camera;
    let aspect = plan.target.width as f64 / plan.target.height as f64;
    let view = cam.view_relative();
    let proj = cam.projection_matrix(aspect);
    let mut lights = Vec::new();
    let mut ambient = [0.0f32; 3];
    for l in scene.lights.iter().filter(|l| l.kind == LightKind::Ambient) {
        (0..3).for_each(|i| ambient[i] += l.radiance[i]);
    }
    // In the plan's order: the shaders know each group's kind and size (`LightGroups`).
    for &li in &plan.light_order {
        let l = &scene.lights[li];
        let kind = match l.kind {
            LightKind::Directional => LIGHT_DIRECTIONAL,
            LightKind::Point => LIGHT_POINT,
            _ => LIGHT_SPOT,
        };
        let pos = (l.position - cam.eye).as_vec3();
        let dir = l.direction.as_vec3();
        let layer = plan.shadow_lights.iter().position(|i| *i == li).map_or(-1.0, |i| i as f32);
        lights.push(LightData {
            position_kind: [pos.x, pos.y, pos.z, kind],
            direction_shadow: [dir.x, dir.y, dir.z, layer],
            // A zero-width spot lights nothing; rounding must not let it light the axis.
            color: if l.lights_nothing() { [0.0; 4] } else { [l.radiance[0], l.radiance[1], l.radiance[2], 0.0] },
            attenuation: [l.attenuation[0], l.attenuation[1], l.attenuation[2], l.exponent],
            cone: [l.cos_inner, l.cos_outer, 0.0, 0.0],
        });
    }
    let (view32, proj32) = (view.as_mat4(), proj);
    let frame = FrameData {
        view: view32.to_cols_array(),
        proj: proj32.to_cols_array(),
        view_proj: (proj32 * view32).to_cols_array(),
        ambient: [ambient[0], ambient[1], ambient[2], 0.0],
        camera: cam.ortho_axis().map_or([0.0; 4], |a| a.as_vec3().extend(1.0).to_array()),
        tessellation: [
            scene.tessellation.target_px.unwrap_or(0.0) as f32,
            scene.tessellation.max_level as f32,
            plan.target.width as f32,
            plan.target.height as f32,
        ],
        tessellation_flags: [if scene.tessellation.cull { 1.0 } else { 0.0 }, 0.0, 0.0, 0.0],
    };
    (frame, lights)
}
