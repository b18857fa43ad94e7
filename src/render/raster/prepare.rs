//! A rasterized frame's CPU work and its recording: what the frame is derived from (reused
//! when nothing moved), `frame::prepare` with the meshes and patch budgets each draw uses,
//! and the walk of the frame graph that records every pass into the slot's command buffer.

use std::time::Instant;

use glam::Mat4;

use super::Rasterizer;
use crate::error::Result;
use crate::render::frame::{self, Draw};
use crate::render::frame_graph::{Around, Rec};
use crate::render::gpu_types::{FrameData, InstanceData};
use crate::render::passes::draws::RasterFrame;
use crate::render::passes::lines::LinePass;
use crate::render::passes::particles::ParticleSystems;
use crate::render::passes::Geometry;
use crate::render::patch_levels::{self, LevelRule};
use crate::scene::Scene;

/// What a frame's CPU work (`frame::prepare`) is derived from, beyond what the renderer was
/// made for: when none of it changed, the last frame's data is reused as it is, and neither
/// the frame slots' host copies nor the bound buffers are written again.
#[derive(Debug, Clone, PartialEq)]
pub(super) struct FrameInputs {
    camera: crate::scene::Camera,
    lights: Vec<crate::scene::Light>,
    transforms: Vec<glam::DMat4>,
    billboards: Vec<glam::DVec3>,
    tessellation: crate::scene::TessellationDesc,
    portal_culling: bool,
}

impl FrameInputs {
    pub(super) fn of(scene: &Scene) -> FrameInputs {
        FrameInputs {
            camera: scene.camera.clone(),
            lights: scene.lights.clone(),
            transforms: scene.objects.iter().flat_map(|o| o.transforms.iter().copied()).collect(),
            billboards: scene.billboards.iter().flat_map(|b| b.positions.iter().copied()).collect(),
            tessellation: scene.tessellation.clone(),
            portal_culling: scene.render.portal_culling,
        }
    }

    /// Takes `scene`'s inputs, reusing this copy's memory (the camera moves every frame of
    /// an orbit: no new allocation each time).
    pub(super) fn refresh(&mut self, scene: &Scene) {
        self.camera = scene.camera.clone();
        self.lights.clone_from(&scene.lights);
        self.transforms.clear();
        self.transforms.extend(scene.objects.iter().flat_map(|o| o.transforms.iter().copied()));
        self.billboards.clear();
        self.billboards.extend(scene.billboards.iter().flat_map(|b| b.positions.iter().copied()));
        self.tessellation.clone_from(&scene.tessellation);
        self.portal_culling = scene.render.portal_culling;
    }

    /// Whether `scene` gives these inputs (compared in place, without copying it).
    pub(super) fn same_as(&self, scene: &Scene) -> bool {
        self.camera == scene.camera
            && self.tessellation == scene.tessellation
            && self.portal_culling == scene.render.portal_culling
            && self.lights == scene.lights
            && self.transforms.iter().eq(scene.objects.iter().flat_map(|o| o.transforms.iter()))
            && self.billboards.iter().eq(scene.billboards.iter().flat_map(|b| b.positions.iter()))
    }
}

impl Rasterizer {
    /// How patch.tesc cuts patches this frame: the scene's settings within the device's limit.
    fn level_rule(&self, scene: &Scene) -> LevelRule {
        let t = &scene.tessellation;
        LevelRule {
            target_px: t.target_px.map(|x| x as f32),
            max_level: t.max_level.min(self.ctx.info().max_tessellation_level).max(1) as f32,
            viewport: glam::Vec2::new(scene.output.width as f32, scene.output.height as f32),
            cull: t.cull,
        }
    }

    /// The most triangles one of `object`'s patches may become this frame (draws are split
    /// so that none makes too many).
    fn patch_triangles(&self, scene: &Scene, object: usize) -> u32 {
        let rule = self.level_rule(scene);
        let net = scene.meshes[scene.objects[object].mesh].patches.as_ref();
        let n = if rule.target_px.is_some() { rule.max_level as u64 } else { net.map_or(1, |n| n.level as u64).min(rule.max_level as u64) };
        (2 * n * n + 4 * n) as u32
    }

    /// Adds a patch draw's patches drawn, culled and triangles made to `counts`.
    fn count_patches(&self, scene: &Scene, counts: &mut [u64; 3], frame: &Option<FrameData>, instances: &[InstanceData], d: &Draw) {
        let (Some(f), Some(net)) = (frame, scene.meshes[scene.objects[d.object].mesh].patches.as_ref()) else { return };
        let view_proj = Mat4::from_cols_array(&f.view_proj);
        let rule = self.level_rule(scene);
        for inst in &instances[d.first_instance as usize..(d.first_instance + d.instance_count) as usize] {
            let r = inst.rows;
            let model = Mat4::from_cols_array_2d(&[r[0], r[1], r[2], [0.0, 0.0, 0.0, 1.0]]).transpose();
            let (drawn, culled, tris) = patch_levels::count(&net.points, view_proj * model, net.level, &rule);
            counts[0] += drawn;
            counts[1] += culled;
            counts[2] += tris;
        }
    }

    /// This frame's CPU work: `frame::prepare`, then the meshes each draw really uses.
    pub(super) fn prepare(&self, scene: &Scene) -> frame::Prepared {
        let mut p = frame::prepare(scene, &self.plan, &self.pipeline_of);
        if let Some(f) = &mut p.frame {
            f.tessellation[1] = self.level_rule(scene).max_level;
        }
        let geometry = &self.gpu.geometry;
        for d in p.opaque.iter_mut().chain(&mut p.transparent) {
            d.mesh = geometry.draw_mesh[d.object];
            if self.tessellate && self.plan.pipelines[d.pipeline].patches {
                self.count_patches(scene, &mut p.patches, &p.frame, &p.instances, d);
                d.patch_triangles = self.patch_triangles(scene, d.object);
            } else if self.tessellate && self.plan.pipelines[d.pipeline].displaced {
                let n = scene.materials[d.material].desc.tessellation.min(self.ctx.info().max_tessellation_level) as u64;
                // A triangle patch at level n becomes about 1.5 n^2 triangles (13 at n = 3).
                d.patch_triangles = (3 * n * n / 2 + 3 * n) as u32;
            }
        }
        for d in &mut p.shadow_casters {
            d.mesh = geometry.shadow_mesh[d.object];
            // Tessellated patches cast as the camera's pass cuts them (from their control points).
            if self.tessellate && self.plan.pipelines[self.pipeline_of[d.object]].patches {
                d.mesh = geometry.draw_mesh[d.object];
                d.patch_triangles = self.patch_triangles(scene, d.object);
            }
        }
        p
    }

    /// Records the frame (`copy`: the slot's host copies into the bound buffers first) by
    /// walking the frame graph, and submits it.
    pub(super) fn record_and_submit(&mut self, scene: &Scene, slot: usize, p: &frame::Prepared, copy: bool) -> Result<()> {
        let t = Instant::now();
        let bg = &scene.output.background;
        let clear = [bg[0], bg[1], bg[2], bg.get(3).copied().unwrap_or(1.0)];
        let depth_clear = if self.reverse_z { 0.0 } else { 1.0 };
        if let Some(ps) = self.frame.get_mut::<ParticleSystems>() {
            ps.set_view(scene.camera.eye, scene.camera.ortho_axis());
        }
        let steps = self.frame.get::<ParticleSystems>().map_or(0, |p| p.steps_due());
        if let Some(l) = self.frame.get_mut::<LinePass>() {
            self.stats.line_segments = l.prepare(scene, slot)?;
            let version = l.graph_vertices().zip(l.vertex_buffer(slot));
            if let Some((h, raw)) = version {
                self.frame.graph.set_buffer_version(h, slot, raw);
            }
        }
        let geo = Geometry { instances: Some(&self.gpu.instances), ..self.gpu.geometry.view() };
        let mut lent = RasterFrame { geo, prepared: p, plan: &self.plan, tessellate: self.tessellate };
        let frame = &mut self.frame;
        let (commands, copies) = self.slots[slot].parts();
        let around = Around { target: Some(&self.target), clear, depth_clear, copies: copy.then_some(copies) };
        commands.submit(|dev, cmd| frame.record(&Rec { dev, cmd, slot }, &mut lent, &around))?;
        self.stats.barriers_per_frame = self.frame.graph.barriers_last();
        self.stats.simulation_steps = steps;
        self.stats.render = t.elapsed();
        self.stats.instances_drawn = p.instances_drawn;
        self.stats.shadow_texels_per_unit = p.shadow_texels_per_unit.clone();
        self.stats.instances_culled = p.instances_culled;
        self.stats.portals = p.portals.clone();
        let ranges = &self.gpu.geometry.ranges;
        self.stats.triangles_drawn = p
            .opaque
            .iter()
            .chain(&p.transparent)
            .filter(|d| ranges[d.mesh].patch_size != 16)
            .map(|d| ranges[d.mesh].index_count as u64 / 3 * d.instance_count as u64)
            .sum::<u64>()
            + p.patches[2];
        self.stats.bezier_patches = p.patches;
        self.stats.patches_tessellated = p
            .opaque
            .iter()
            .chain(&p.transparent)
            .filter(|d| d.patch_triangles > 0 && ranges[d.mesh].patch_size == 3)
            .map(|d| self.gpu.geometry.ranges[d.mesh].index_count as u64 / 3 * d.instance_count as u64)
            .sum();
        Ok(())
    }
}
