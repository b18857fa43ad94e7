//! What a scene uploads once: its geometry, the textures its drawn materials sample, the
//! material table, the environment cube, and the per-frame buffers (frame uniforms,
//! instances, lights) that each frame rewrites. Passes own their own resources; they bind
//! these.

use ash::vk;

use super::geometry::SceneGeometry;
use super::gpu_types::{FrameData, InstanceData, LightData};
use super::material_record::MaterialRecord;
use super::materials;
use super::passes::Build;
use super::stats::RenderStats;
use crate::error::{Error, Result};
use crate::gpu::descriptor::Resource;
use crate::gpu::sampler::Wrap;
use crate::gpu::shader::Binding;
use crate::gpu::{upload, Buffer, BufferDesc, BufferMemory, Context, Image, Sampler, SamplerDesc};
use crate::render::bindings;

/// Field order is drop order.
pub struct GpuScene {
    /// `None` for textures no drawn material uses.
    pub textures: Vec<Option<Image>>,
    pub geometry: SceneGeometry,
    pub materials: Buffer,
    /// The environment cube map and its sampler, when the scene has one.
    pub environment: Option<(Image, Sampler)>,
    pub frame: Buffer,
    pub instances: Buffer,
    /// Only when something is lit.
    pub lights: Option<Buffer>,
    pub instance_capacity: usize,
}

/// A buffer of at least 16 bytes, listed in the statistics' resources by name.
pub(crate) fn tracked_buffer(
    ctx: &Context,
    size: u64,
    usage: vk::BufferUsageFlags,
    memory: BufferMemory,
    name: &str,
    stats: &mut RenderStats,
) -> Result<Buffer> {
    let buffer = Buffer::new(ctx.device(), BufferDesc { size: size.max(16), usage, memory }, name)?;
    stats.resources.push((name.into(), buffer.memory_size()));
    Ok(buffer)
}

/// A per-frame buffer the passes bind, filled each frame by a copy from the frame slot's host
/// copy (`FrameSlot`), so that frames in flight do not overwrite each other's data.
pub(crate) fn host_buffer(ctx: &Context, size: u64, usage: vk::BufferUsageFlags, name: &str, stats: &mut RenderStats) -> Result<Buffer> {
    tracked_buffer(ctx, size, usage | vk::BufferUsageFlags::TRANSFER_DST, BufferMemory::Upload, name, stats)
}

impl GpuScene {
    pub fn upload(b: &mut Build<'_>) -> Result<GpuScene> {
        let geometry = SceneGeometry::upload(b)?;
        let (ctx, scene, plan, tessellate) = (b.ctx, b.scene, b.plan, b.tessellate);
        let (commands, stats) = (&mut *b.commands, &mut *b.stats);
        if geometry.vertices.is_none() && scene.billboards.is_empty() && scene.particles.is_empty() && scene.curves.is_empty() {
            return Err(Error::Scene {
                file: scene.source.clone(),
                key: "objects".into(),
                problem: "the scene has no objects, curves, billboards or particles to draw".into(),
            });
        }
        let used = materials::used(scene);
        let textures = materials::upload_textures(ctx, scene, &used, tessellate, commands, stats)?;
        let environment = upload_environment(ctx, scene, commands, stats)?;
        let materials = upload_materials(ctx, scene, commands, stats)?;
        let storage = vk::BufferUsageFlags::STORAGE_BUFFER;
        let frame =
            host_buffer(ctx, std::mem::size_of::<FrameData>() as u64, vk::BufferUsageFlags::UNIFORM_BUFFER, "frame uniforms", stats)?;
        // Shadow casters are instances of their own, after the drawn ones.
        let instance_capacity = scene.instance_count() * if plan.shadows() { 2 } else { 1 };
        // Read as per-instance vertex data by the forward pass, from storage by the others.
        let instance_usage = storage | vk::BufferUsageFlags::VERTEX_BUFFER;
        let instances =
            host_buffer(ctx, (instance_capacity * std::mem::size_of::<InstanceData>()) as u64, instance_usage, "instances", stats)?;
        let lights = if plan.needs_lights {
            let n = plan.light_groups.total().max(1) as usize;
            Some(host_buffer(ctx, (n * std::mem::size_of::<LightData>()) as u64, storage, "lights", stats)?)
        } else {
            None
        };
        Ok(GpuScene { textures, geometry, materials, environment, frame, instances, lights, instance_capacity })
    }

    /// What set 0's binding `b` of a scene pipeline binds, if the scene has it (the shadow
    /// map and matrices come from the shadow pass).
    pub fn resource<'a>(&'a self, b: &Binding, shadows: Option<(&'a Image, &'a Sampler, &'a Buffer)>) -> Option<Resource<'a>> {
        match *b {
            x if x == bindings::FRAME => Some(Resource::Uniform(&self.frame)),
            x if x == bindings::INSTANCES => Some(Resource::Storage(&self.instances)),
            x if x == bindings::MATERIALS => Some(Resource::Storage(&self.materials)),
            x if x == bindings::LIGHTS => self.lights.as_ref().map(Resource::Storage),
            x if x == bindings::SHADOW_MAPS => shadows.map(|(m, s, _)| Resource::Texture(m, s)),
            x if x == bindings::SHADOW_MATRICES => shadows.map(|(_, _, b)| Resource::Storage(b)),
            x if x == bindings::ENVIRONMENT => self.environment.as_ref().map(|(c, s)| Resource::Texture(c, s)),
            _ => None,
        }
    }
}

/// The scene's environment cube (RGBA32F) and its sampler, if it has one.
pub fn upload_environment(
    ctx: &Context,
    scene: &crate::scene::Scene,
    commands: &mut crate::gpu::Commands,
    stats: &mut RenderStats,
) -> Result<Option<(Image, Sampler)>> {
    let Some(c) = &scene.environment else { return Ok(None) };
    let dev = ctx.device();
    let faces: Vec<&[u8]> = c.faces.iter().map(|f| bytemuck::cast_slice::<f32, u8>(f.as_raw())).collect();
    let faces: [&[u8]; 6] = [faces[0], faces[1], faces[2], faces[3], faces[4], faces[5]];
    let cube = upload::cube(dev, commands, c.size, crate::gpu::ColorFormat::Rgba32F, &faces, "environment")?;
    stats.resources.push((format!("environment cube {0}x{0} x6 RGBA32F", c.size), cube.memory_size()));
    let sampler = Sampler::new(dev, SamplerDesc { wrap: Wrap::ClampToEdge, ..Default::default() }, "environment sampler")?;
    Ok(Some((cube, sampler)))
}

/// The material table, uploaded once.
pub fn upload_materials(
    ctx: &Context,
    scene: &crate::scene::Scene,
    commands: &mut crate::gpu::Commands,
    stats: &mut RenderStats,
) -> Result<Buffer> {
    let mut material_bytes: Vec<MaterialRecord> = scene.materials.iter().map(MaterialRecord::pack).collect();
    if material_bytes.is_empty() {
        // A scene of billboards only: one unused record, since buffers cannot be empty.
        material_bytes.push(bytemuck::Zeroable::zeroed());
    }
    let materials =
        upload::buffer(ctx.device(), commands, vk::BufferUsageFlags::STORAGE_BUFFER, bytemuck::cast_slice(&material_bytes), "materials")?;
    stats.resources.push(("materials".into(), materials.memory_size()));
    Ok(materials)
}
