//! The forward pass: one pipeline per `PipelineKey` the plan names, each specialized for the
//! scene (shading model, light groups, tessellation level), and each drawn material's maps.
//! It records twice a frame: the opaque draws, then the transparent ones back to front.

use ash::vk;

use super::draws::{self, DrawTarget, Geometry};
use super::draws::{Raster, RasterFrame};
use super::shadow::ShadowPass;
use super::Build;
use super::{Bindings, Inputs};
use crate::error::{Error, Result};
use crate::gpu::barrier::{ImageAccess, Shaders};
use crate::gpu::descriptor::{DescriptorSets, Resource};
use crate::gpu::shader::Binding;
use crate::gpu::{Blend, CullMode, GraphicsDesc, Image, Pipeline, Tessellation};
use crate::render::frame::Draw;
use crate::render::frame_graph::{find, unknown_step, Declare, FramePass, Rec};
use crate::render::gpu_types::{with_instances, with_tangents, MeshVertex};
use crate::render::graph::Split;
use crate::render::materials::{self, MaterialMaps};
use crate::render::plan::PassKind;
use crate::render::plan::{FramePlan, PipelineKey};
use crate::Context;

struct Forward {
    sets: DescriptorSets,
    pipeline: Pipeline,
}

/// Field order is drop order: descriptor sets before the pipelines' layouts.
pub struct ForwardPass {
    material_maps: Vec<Option<MaterialMaps>>,
    pipelines: Vec<Forward>,
}

/// Builds the forward pipeline for `key` as a renderer of `plan` would; returns it and the
/// line the statistics print for it.
pub fn pipeline(ctx: &Context, plan: &FramePlan, key: &PipelineKey, target: &DrawTarget, tessellate: bool) -> Result<(Pipeline, String)> {
    let shadows = plan.shadows();
    let tess = key.tessellated(tessellate);
    let stages = key.stages(shadows, tessellate);
    let bindings = key.bindings(shadows, tessellate);
    let name = key.name();
    let base = if key.tangents() { with_tangents(MeshVertex::layout()) } else { MeshVertex::layout() };
    // The tessellated path reads instances from the storage buffer, per patch; bicubic
    // control points are positions only.
    let layout = match (tess, key.patches) {
        (true, true) => MeshVertex::position_layout(),
        (true, false) => base,
        (false, _) => with_instances(base),
    };
    let mut specialization = vec![(0, key.model.id())];
    if tess && key.displaced {
        specialization.push((1, ctx.info().max_tessellation_level.min(crate::scene::displace::MAX_LEVEL)));
    }
    specialization.extend(plan.light_groups.specialization());
    let pipeline = Pipeline::graphics(
        ctx.device(),
        &GraphicsDesc {
            fragment: Some(stages.fragment),
            vertex_layout: layout,
            color_format: Some(target.color),
            depth_format: Some(target.depth),
            samples: target.samples,
            cull: if key.double_sided || key.wireframe { CullMode::None } else { CullMode::Back },
            wireframe: key.wireframe,
            depth: target.depth_test(!key.blend),
            blend: if key.blend { Blend::Alpha } else { Blend::Off },
            bindings: &bindings,
            specialization: &specialization,
            tessellation: stages.tessellation.map(|(control, evaluation)| Tessellation {
                control,
                evaluation,
                control_points: if key.patches { 16 } else { 3 },
            }),
            ..GraphicsDesc::new(&name, stages.vertex)
        },
    )?;
    let how = if key.displaced && !tess { ", displaced on the CPU" } else { "" };
    Ok((pipeline, format!("{name} ({}{how})", stages.names())))
}

impl ForwardPass {
    pub fn new(b: &mut Build<'_>, textures: &[Option<Image>]) -> Result<ForwardPass> {
        let (ctx, scene, plan, target, tessellate) = (b.ctx, b.scene, b.plan, &b.target, b.tessellate);
        let stats = &mut *b.stats;
        let mut pipelines = Vec::new();
        for key in &plan.pipelines {
            let (pipeline, line) = pipeline(ctx, plan, key, target, tessellate)?;
            stats.pipelines.push(line);
            pipelines.push(Forward { sets: pipeline.set0(&key.name())?, pipeline });
        }
        let layouts: Vec<_> = pipelines.iter().map(|f| &f.pipeline).collect();
        let used = materials::used(scene);
        let material_maps = materials::material_maps(ctx, scene, plan, &layouts, &used, textures, tessellate)?;
        Ok(ForwardPass { material_maps, pipelines })
    }

    /// Points every pipeline's set 0 at the scene's resources; each layout has only what its
    /// shaders use, and a binding nothing provides is an error.
    pub fn write_sets<'a>(&self, resource: impl Fn(&Binding) -> Option<Resource<'a>>) -> Result<()> {
        for f in &self.pipelines {
            let Some(layout) = f.pipeline.set_layouts.first() else { continue };
            let mut writes = Vec::new();
            for b in &layout.bindings {
                let r =
                    resource(b).ok_or_else(|| Error::LayoutMismatch(format!("nothing to bind at set {} binding {}", b.set, b.binding)))?;
                writes.push((b.binding, r));
            }
            f.sets.write(0, &writes)?;
        }
        Ok(())
    }

    /// Records `list` (the opaque or the transparent draws), binding a pipeline only when it
    /// changes and a material's maps (set 1) when it has them.
    pub fn record(&self, dev: &ash::Device, cmd: vk::CommandBuffer, geo: &Geometry<'_>, list: &[Draw]) {
        let pipelines: Vec<_> = self.pipelines.iter().map(|f| (&f.pipeline, &f.sets)).collect();
        let material_sets: Vec<_> = self.material_maps.iter().map(|m| m.as_ref().map(|m| &m.sets)).collect();
        draws::record_draws(dev, cmd, geo, &pipelines, &material_sets, list);
    }
}

/// The forward pass, always.
pub(crate) fn make(b: &mut Build<'_>, i: &Inputs<'_>) -> Result<Option<Box<dyn FramePass<Raster>>>> {
    Ok(super::boxed(Some(ForwardPass::new(b, &i.gpu.textures)?)))
}

/// The opaque draws (step 0) and the transparent ones (step 1), into the target, sampling
/// the shadow map where there is one.
impl FramePass<Raster> for ForwardPass {
    fn draws(&self, kind: PassKind) -> bool {
        matches!(kind, PassKind::Opaque | PassKind::Transparent)
    }

    /// On the scene's resources and the shadow pass's map.
    fn connect(&self, s: &Bindings<'_>) -> Result<()> {
        let shadows = find::<ShadowPass, Raster>(s.passes).map(|p| (&p.map, &p.sampler, &p.matrices));
        self.write_sets(|bind| s.gpu.resource(bind, shadows))
    }

    fn declare(&mut self, kind: PassKind, d: &mut Declare<'_>) -> Result<()> {
        let shadow_map = d.shared.shadow_map;
        d.draw_in_target((kind == PassKind::Transparent) as u32, kind.name(), |u| {
            if let Some(m) = shadow_map {
                u.image(m, ImageAccess::Sampled(Shaders::Fragment));
            }
        });
        Ok(())
    }

    fn record(&mut self, step: u32, r: &Rec<'_>, f: &mut RasterFrame<'_>) -> Result<Split> {
        let list = match step {
            0 => &f.prepared.opaque,
            1 => &f.prepared.transparent,
            _ => return Err(unknown_step("forward", step)),
        };
        ForwardPass::record(self, r.dev, r.cmd, &f.geo, list);
        Ok(Split::Done)
    }
}
