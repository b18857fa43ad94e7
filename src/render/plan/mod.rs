//! What a scene needs, and nothing else: the pipelines for the material models its objects
//! use, a shadow pass only for shadow-casting lights, blending only for transparent
//! materials, a light buffer only when something is lit.

use ash::vk;

use crate::gpu::ColorFormat;
use crate::render::TargetDesc;
use crate::scene::{Encoding, OutputFormat, Scene, Tonemap};

mod light_groups;
mod pipeline_key;

use light_groups::group_lights;
pub use light_groups::LightGroups;
pub use pipeline_key::{PipelineKey, Stages};

/// How the pixels get from the target to the output.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Post {
    /// The target is 8-bit sRGB: read back as is.
    None,
    /// The target is float: read back as is (HDR output).
    Hdr,
    /// The target is float: tone map and encode to 8 bits on the CPU.
    Encode { tonemap: Tonemap, exposure: f32, encoding: Encoding },
}

/// One pass of a scene frame. The plan lists the passes a scene needs, in recording order;
/// the renderer walks that list, and the statistics print it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PassKind {
    /// Compute: rays traced through the scene's structures (bottom level given), tile by tile.
    RayTrace(crate::scene::Integrator, crate::scene::Acceleration),
    /// On the CPU, once per renderer: radiosity's patches and progressive-refinement solve.
    RadiositySolve,
    /// The solved patches' vertex radiances, Gouraud-interpolated by the rasterizer.
    RadiosityDisplay,
    /// Compute: the particle systems' fixed steps up to the frame shown.
    ParticleSimulation,
    /// Compute: sort keys from the eye and a bitonic sort, for alpha-blended emitters.
    ParticleSort,
    /// A depth-only pass into shadow-map layer `n`.
    ShadowMap(usize),
    /// The forward pass's opaque draws, grouped by pipeline.
    Opaque,
    /// Line curves and control polygons (line lists, flattened each frame).
    Lines,
    /// The wireframe overlay: the opaque triangles' edges (`RenderOptions::wireframe`).
    Wireframe,
    BillboardsAlphaTested,
    Skybox,
    /// The forward pass's transparent draws, back to front.
    Transparent,
    BillboardsBlended,
    ParticlesAlpha,
    ParticlesAdditive,
    /// After the rendering scope: multisample resolve, supersampling blits, the copy out.
    Resolve(u32),
    Downsample(u32),
    Readback,
    /// Compute after the readback: the frame's exposure from its luminance histogram
    /// (`output.auto_exposure`), for the tone map.
    AutoExposure,
    /// On the CPU after the frame: tone map and encode to 8 bits.
    Encode(Tonemap),
}

/// Where a pass records, relative to the target's rendering scope.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Scope {
    /// Before the scope: compute work and passes into their own attachments.
    Before,
    /// Inside it, drawing into the target.
    Target,
    /// After it: the target's own resolve and copies, and CPU work after the fence.
    After,
}

impl PassKind {
    pub fn scope(self) -> Scope {
        use PassKind::*;
        match self {
            RayTrace(..) | RadiositySolve | ParticleSimulation | ParticleSort | ShadowMap(_) => Scope::Before,
            RadiosityDisplay => Scope::Target,
            Opaque
            | Wireframe
            | Lines
            | BillboardsAlphaTested
            | Skybox
            | Transparent
            | BillboardsBlended
            | ParticlesAlpha
            | ParticlesAdditive => Scope::Target,
            Resolve(_) | Downsample(_) | Readback | AutoExposure | Encode(_) => Scope::After,
        }
    }

    /// The name statistics print.
    pub fn name(self) -> String {
        use PassKind::*;
        match self {
            RayTrace(i, a) => format!("ray trace (compute, {}, {})", format!("{i:?}").to_lowercase(), format!("{a:?}").to_lowercase()),
            RadiositySolve => "radiosity solve (CPU, once)".into(),
            RadiosityDisplay => "radiosity display (vertex radiances, Gouraud)".into(),
            ParticleSimulation => "particles simulate (compute)".into(),
            ParticleSort => "particles sort (compute, bitonic)".into(),
            ShadowMap(i) => format!("shadow map {i}"),
            Opaque => "opaque".into(),
            Lines => "lines (curves flattened on the CPU)".into(),
            Wireframe => "wireframe overlay".into(),
            BillboardsAlphaTested => "billboards (alpha-tested)".into(),
            Skybox => "skybox".into(),
            Transparent => "transparent (sorted back to front)".into(),
            BillboardsBlended => "billboards (blended, sorted back to front)".into(),
            ParticlesAlpha => "particles (alpha, sorted back to front)".into(),
            ParticlesAdditive => "particles (additive)".into(),
            Resolve(n) => format!("MSAA {n}x resolve"),
            Downsample(n) => format!("supersampling {n}x downsample (blits)"),
            Readback => "readback".into(),
            AutoExposure => "auto exposure (compute: luminance histogram, then the exposure)".into(),
            Encode(t) => format!("tone map ({t:?}) and encode on the CPU"),
        }
    }
}

/// The passes `scene` needs, in order, given its pipelines and shadow lights.
fn passes(scene: &Scene, shadow_maps: usize, has_transparent: bool, target: &TargetDesc, post: Post) -> Vec<PassKind> {
    use crate::scene::{AlphaMode, ParticleBlend};
    let mut p = Vec::new();
    let emitters = |b: ParticleBlend| scene.particles.iter().any(|e| e.blend == b);
    let billboards = |a: bool| scene.billboards.iter().any(|b| (b.alpha == AlphaMode::Blend) == a);
    if !scene.particles.is_empty() {
        p.push(PassKind::ParticleSimulation);
    }
    if emitters(ParticleBlend::Alpha) {
        p.push(PassKind::ParticleSort);
    }
    p.extend((0..shadow_maps).map(PassKind::ShadowMap));
    p.push(PassKind::Opaque);
    if crate::render::passes::lines::needed(scene) {
        p.push(PassKind::Lines);
    }
    if billboards(false) {
        p.push(PassKind::BillboardsAlphaTested);
    }
    if scene.skybox && scene.environment.is_some() {
        p.push(PassKind::Skybox);
    }
    if has_transparent {
        p.push(PassKind::Transparent);
    }
    if billboards(true) {
        p.push(PassKind::BillboardsBlended);
    }
    if emitters(ParticleBlend::Alpha) {
        p.push(PassKind::ParticlesAlpha);
    }
    if emitters(ParticleBlend::Additive) {
        p.push(PassKind::ParticlesAdditive);
    }
    if target.samples > 1 {
        p.push(PassKind::Resolve(target.samples));
    }
    if target.supersampling > 1 {
        p.push(PassKind::Downsample(target.supersampling));
    }
    p.extend(output_passes(scene, post));
    p
}

/// What every integrator's frame ends with: the readback, the auto exposure when asked for
/// (only where the pixels are tone mapped), the CPU's encoding.
fn output_passes(scene: &Scene, post: Post) -> Vec<PassKind> {
    let mut p = vec![PassKind::Readback];
    if let Post::Encode { tonemap, .. } = post {
        if scene.output.auto_exposure {
            p.push(PassKind::AutoExposure);
        }
        p.push(PassKind::Encode(tonemap));
    }
    p
}

#[derive(Debug, Clone, PartialEq)]
pub struct FramePlan {
    /// Every pass of a frame, in recording order.
    pub passes: Vec<PassKind>,
    pub pipelines: Vec<PipelineKey>,
    /// Indices of the scene's shadow-casting lights, in shadow-map layer order.
    pub shadow_lights: Vec<usize>,
    /// The scene's lights (not ambient) in light-buffer order, grouped as `LightGroups` says.
    pub light_order: Vec<usize>,
    pub light_groups: LightGroups,
    pub shadow_resolution: u32,
    pub needs_lights: bool,
    pub has_transparent: bool,
    pub needs_tangents: bool,
    pub target: TargetDesc,
    pub post: Post,
}

impl FramePlan {
    /// With the wireframe overlay, right after the opaque draws it outlines.
    pub fn with_wireframe(mut self) -> FramePlan {
        if let Some(i) = self.passes.iter().position(|p| *p == PassKind::Opaque) {
            self.passes.insert(i + 1, PassKind::Wireframe);
        }
        self
    }

    /// Without tessellation shaders patch meshes draw the CPU's triangles: their pipelines
    /// are the plain ones.
    pub fn without_gpu_patches(mut self) -> FramePlan {
        self.pipelines.iter_mut().for_each(|k| k.patches = false);
        self.pipelines.sort();
        self.pipelines.dedup();
        self
    }

    pub fn new(scene: &Scene) -> FramePlan {
        if scene.render.ray_traced() {
            return Self::ray_traced(scene);
        }
        if scene.render.integrator == crate::scene::Integrator::Radiosity {
            return Self::radiosity(scene);
        }
        let mut pipelines: Vec<PipelineKey> = scene.objects.iter().map(|o| PipelineKey::of_object(scene, o, true)).collect();
        pipelines.sort();
        pipelines.dedup();
        let needs_lights = pipelines.iter().any(PipelineKey::lit);
        let casts = pipelines.iter().any(|p| !p.blend);
        let shadow_lights: Vec<usize> = if needs_lights && casts {
            scene.lights.iter().enumerate().filter(|(_, l)| l.shadow && !l.lights_nothing()).map(|(i, _)| i).collect()
        } else {
            Vec::new()
        };
        let (light_order, light_groups) = group_lights(scene, &shadow_lights);
        // The shadow-map layers follow the light buffer: shadowed directional lights, then spots.
        let shadow_lights: Vec<usize> = light_order.iter().copied().filter(|i| shadow_lights.contains(i)).collect();
        let shadow_resolution = shadow_lights.iter().map(|i| scene.lights[*i].shadow_resolution).max().unwrap_or(0);
        let o = &scene.output;
        let post = match o.format {
            OutputFormat::Hdr => Post::Hdr,
            OutputFormat::Srgb8 if o.tonemap == Tonemap::None && o.encoding == Encoding::Srgb && o.exposure == 1.0 && !o.auto_exposure => {
                Post::None
            }
            OutputFormat::Srgb8 => Post::Encode { tonemap: o.tonemap, exposure: o.exposure, encoding: o.encoding },
        };
        // Float targets are 32-bit: half floats overflow to infinity above 65504.
        let format = if post == Post::None { ColorFormat::Rgba8Srgb } else { ColorFormat::Rgba32F };
        let auto_exposure = o.auto_exposure && post != Post::Hdr;
        let target = TargetDesc {
            width: o.width,
            height: o.height,
            format,
            samples: o.msaa,
            depth: true,
            supersampling: o.supersampling,
            readback_for_shaders: auto_exposure,
        };
        let has_transparent = pipelines.iter().any(|p| p.blend);
        let needs_tangents = pipelines.iter().any(PipelineKey::tangents);
        let passes = passes(scene, shadow_lights.len(), has_transparent, &target, post);
        FramePlan {
            passes,
            pipelines,
            shadow_lights,
            light_order,
            light_groups,
            shadow_resolution,
            needs_lights,
            has_transparent,
            needs_tangents,
            target,
            post,
        }
    }

    /// A radiosity frame: the solution (made once) drawn into a float target with depth, read
    /// back and encoded like a traced frame. No lights, shadow maps or material pipelines.
    fn radiosity(scene: &Scene) -> FramePlan {
        let mut plan = Self::ray_traced(scene);
        let o = &scene.output;
        plan.target = TargetDesc { depth: true, samples: o.msaa, supersampling: o.supersampling, ..plan.target };
        plan.needs_lights = false;
        plan.passes[0] = PassKind::RadiositySolve;
        plan.passes.insert(1, PassKind::RadiosityDisplay);
        if o.msaa > 1 {
            plan.passes.insert(2, PassKind::Resolve(o.msaa));
        }
        if o.supersampling > 1 {
            plan.passes.insert(2 + (o.msaa > 1) as usize, PassKind::Downsample(o.supersampling));
        }
        plan
    }

    /// A ray-traced frame: one compute pass into float pixels, read back (and encoded on the
    /// CPU for 8-bit output). No pipelines, shadow maps or attachments; every light gets
    /// shadow rays, so none is in a shadowed group.
    fn ray_traced(scene: &Scene) -> FramePlan {
        let (light_order, light_groups) = group_lights(scene, &[]);
        // The tracer's one shader serves every model, so it always reads the light buffer
        // (its loops run over the groups' sizes, 0 where a scene has none).
        let needs_lights = true;
        let o = &scene.output;
        let post = match o.format {
            OutputFormat::Hdr => Post::Hdr,
            OutputFormat::Srgb8 => Post::Encode { tonemap: o.tonemap, exposure: o.exposure, encoding: o.encoding },
        };
        let target = TargetDesc { readback_for_shaders: o.auto_exposure && post != Post::Hdr, ..TargetDesc::new(o.width, o.height) }
            .format(ColorFormat::Rgba32F)
            .depth(false);
        let mut passes = vec![PassKind::RayTrace(scene.render.integrator, scene.render.acceleration)];
        passes.extend(output_passes(scene, post));
        FramePlan {
            passes,
            pipelines: Vec::new(),
            shadow_lights: Vec::new(),
            light_order,
            light_groups,
            shadow_resolution: 0,
            needs_lights,
            has_transparent: false,
            needs_tangents: false,
            target,
            post,
        }
    }

    pub fn shadows(&self) -> bool {
        !self.shadow_lights.is_empty()
    }

    pub fn has(&self, pass: PassKind) -> bool {
        self.passes.contains(&pass)
    }

    pub fn depth_format(&self) -> vk::Format {
        crate::gpu::conv::DEPTH_FORMAT
    }
}

#[cfg(test)]
mod tests;
