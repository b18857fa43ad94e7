//! A compute shader run once over given records into a readback buffer: how tests compare
//! shader code with what Rust says it computes (the BSDFs' CPU twin, the material packer).

use ash::vk;

use super::descriptor::Resource;
use super::shader::{Binding, Shader};
use super::{barrier, Buffer, BufferDesc, BufferMemory, Commands, ComputeDesc, Context, Pipeline};
use crate::error::{Error, Result};

/// Runs `shader` (set 0: binding 0 the input records, binding 1 the output; 4 bytes of push
/// constants, the record count; 64 invocations a group) over `count` records in `input`,
/// and returns the `output_floats` floats it wrote.
pub fn run(ctx: &Context, name: &str, shader: Shader, input: &[u8], count: u32, output_floats: usize) -> Result<Vec<f32>> {
    if count == 0 {
        return Ok(Vec::new());
    }
    let dev = ctx.device();
    let storage = vk::BufferUsageFlags::STORAGE_BUFFER;
    let mut records =
        Buffer::new(dev, BufferDesc { size: input.len() as u64, usage: storage, memory: BufferMemory::Upload }, &format!("{name} input"))?;
    records.write(input)?;
    let output = Buffer::new(
        dev,
        BufferDesc { size: output_floats as u64 * 4, usage: storage, memory: BufferMemory::Readback },
        &format!("{name} output"),
    )?;
    let pipeline = Pipeline::compute(
        dev,
        &ComputeDesc {
            name,
            shader,
            bindings: &[Binding::storage(0, 0), Binding::storage(0, 1)],
            push_constant_size: 4,
            specialization: &[],
        },
    )?;
    let sets = pipeline.set0(&format!("{name} set"))?;
    sets.write(0, &[(0, Resource::Storage(&records)), (1, Resource::Storage(&output))])?;
    let mut commands = Commands::new(dev, name)?;
    commands.run_settled(|d, cmd| {
        pipeline.bind(d, cmd, sets.raw(0));
        // SAFETY: `cmd` is recording; the layout declares 4 bytes of push constants.
        unsafe {
            d.cmd_push_constants(cmd, pipeline.layout, vk::ShaderStageFlags::COMPUTE, 0, &count.to_ne_bytes());
            d.cmd_dispatch(cmd, count.div_ceil(64), 1, 1);
        }
        use vk::AccessFlags2 as A;
        use vk::PipelineStageFlags2 as S;
        barrier::record_memory(d, cmd, &[barrier::memory((S::COMPUTE_SHADER, A::SHADER_STORAGE_WRITE), (S::HOST, A::HOST_READ))]);
        Ok(())
    })?;
    let bytes = output.mapped().ok_or_else(|| Error::invalid(name, "the output buffer is not host-visible"))?;
    // Copied out as floats: the mapping's bytes need not be aligned for a cast.
    Ok(bytemuck::pod_collect_to_vec(&bytes[..output_floats * 4]))
}
