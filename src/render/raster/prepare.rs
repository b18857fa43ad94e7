//! A rasterized frame's CPU work and its recording: what the frame is derived from (reused
//! when nothing moved), `frame::prepare` with the meshes and patch budgets each draw uses,
//! and the walk of the frame graph that records every pass into the slot's command buffer.

use std::time::Instant;

use glam::Mat4;

use super::Rasterizer;
use crate::error::{Error, Result};
use crate::render::frame::{self, Draw};
use crate::render::gpu_types::{FrameData, InstanceData};
use crate::render::graph::Split;
use crate::render::passes::Geometry;
use crate::render::patch_levels::{self, LevelRule};
use crate::render::plan::PassKind;
use crate::render::raster_graph::{self, Node};
use crate::scene::{ParticleBlend, Scene};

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
    /// walking the plan's passes, and submits it.
    pub(super) fn record_and_submit(&mut self, scene: &Scene, slot: usize, p: &frame::Prepared, copy: bool) -> Result<()> {
        let t = Instant::now();
        let bg = &scene.output.background;
        let clear = [bg[0], bg[1], bg[2], bg.get(3).copied().unwrap_or(1.0)];
        let depth_clear = if self.reverse_z { 0.0 } else { 1.0 };
        if let Some(ps) = &mut self.particles {
            ps.set_view(scene.camera.eye, scene.camera.ortho_axis());
        }
        let geo = Geometry { instances: Some(&self.gpu.instances), ..self.gpu.geometry.view() };
        if let Some(l) = &mut self.lines {
            self.stats.line_segments = l.prepare(scene, slot)?;
            if let (Some(h), Some(raw)) = (self.graph.line_vertices, l.vertex_buffer(slot)) {
                self.graph.graph.set_buffer_version(h, slot, raw);
            }
        }
        let lines = self.lines.as_ref();
        let wireframe = self.wireframe.as_ref();
        // Displaced surfaces are outlined by nothing: their triangles are made on the GPU.
        let outlined: Vec<Draw> = if wireframe.is_some() {
            p.opaque.iter().filter(|d| !(self.tessellate && self.plan.pipelines[d.pipeline].displaced)).copied().collect()
        } else {
            Vec::new()
        };
        let (target, forward, shadows, skybox) = (&self.target, &self.forward, &self.shadows, &self.skybox);
        let billboards = self.billboards.as_ref();
        let particles = &mut self.particles;
        let graph = &mut self.graph.graph;
        let exposure = self.graph.exposure.as_ref();
        let missing = |pass: PassKind| Error::invalid(format!("pass {}", pass.name()), "the plan names it but it was not built");
        let (commands, copies) = self.slots[slot].parts();
        let steps = particles.as_ref().map_or(0, |p| p.steps_due());
        let sort_steps = particles.as_ref().map(|p| p.sort_steps()).unwrap_or_default();
        commands.submit(|dev, cmd| {
            let mut sort_at = 0;
            graph.record(dev, cmd, slot, |step, dev, cmd| {
                let pass = match raster_graph::record_shared(step, (target, exposure), dev, cmd, (clear, depth_clear), slot)? {
                    None => return Ok(Split::Done),
                    Some(Node::Copies) => {
                        if copy {
                            copies.record(dev, cmd);
                        }
                        return Ok(Split::Done);
                    }
                    Some(Node::Pass(pass)) => pass,
                    Some(node) => return Err(Error::invalid(format!("frame graph node {node:?}"), "is not the rasterizer's")),
                };
                match pass {
                    PassKind::ParticleSimulation => {
                        return Ok(particles.as_mut().ok_or_else(|| missing(pass))?.record_simulation(dev, cmd))
                    }
                    PassKind::ParticleSort => {
                        return Ok(particles.as_ref().ok_or_else(|| missing(pass))?.record_sort(dev, cmd, &sort_steps, &mut sort_at))
                    }
                    PassKind::ShadowMap(layer) => {
                        let s = shadows.as_ref().ok_or_else(|| missing(pass))?;
                        let m = p.shadow_matrices.get(layer).ok_or_else(|| missing(pass))?;
                        s.record_layer(dev, cmd, &geo, layer, m, &p.shadow_casters);
                    }
                    PassKind::Opaque => forward.record(dev, cmd, &geo, &p.opaque),
                    PassKind::Lines => lines.ok_or_else(|| missing(pass))?.record(dev, cmd, slot),
                    PassKind::Wireframe => wireframe.ok_or_else(|| missing(pass))?.record(dev, cmd, &geo, &outlined),
                    PassKind::BillboardsAlphaTested => billboards.ok_or_else(|| missing(pass))?.record(dev, cmd, false),
                    PassKind::Skybox => skybox.as_ref().ok_or_else(|| missing(pass))?.record(dev, cmd),
                    PassKind::Transparent => forward.record(dev, cmd, &geo, &p.transparent),
                    PassKind::BillboardsBlended => billboards.ok_or_else(|| missing(pass))?.record(dev, cmd, true),
                    PassKind::ParticlesAlpha => {
                        particles.as_ref().ok_or_else(|| missing(pass))?.record_draws(dev, cmd, ParticleBlend::Alpha)
                    }
                    PassKind::ParticlesAdditive => {
                        particles.as_ref().ok_or_else(|| missing(pass))?.record_draws(dev, cmd, ParticleBlend::Additive)
                    }
                    PassKind::RayTrace(..) | PassKind::RadiositySolve | PassKind::RadiosityDisplay => return Err(missing(pass)),
                    // The resolve is the end of the rendering scope; the rest are the graph's
                    // own nodes, and encoding runs after the fence.
                    PassKind::Resolve(_) | PassKind::Downsample(_) | PassKind::Readback | PassKind::AutoExposure | PassKind::Encode(_) => {}
                }
                Ok(Split::Done)
            })
        })?;
        self.stats.barriers_per_frame = self.graph.graph.barriers_last();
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
