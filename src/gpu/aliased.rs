//! Buffers that share one block of device memory, each bound at an offset its owner chose:
//! the frame graph's transient buffers, where those never alive at the same time take the
//! same bytes. The owner also orders every use of shared bytes (the graph derives those
//! barriers). Dropped in order: the buffers, then the memory.

use std::sync::Arc;

use ash::vk;
use gpu_allocator::vulkan::{Allocation, AllocationCreateDesc, AllocationScheme};
use gpu_allocator::MemoryLocation;

use super::{Buffer, BufferDesc, BufferMemory, Device};
use crate::error::{Error, Result, VkContext};

pub struct AliasedBuffers {
    buffers: Vec<Buffer>,
    memory: Option<Allocation>,
    device: Arc<Device>,
}

impl AliasedBuffers {
    /// Creates a device-local buffer for each (name, size, usage) of `specs`, asks `place`
    /// where each goes given their memory requirements (offsets, each a multiple of its
    /// alignment, and the block's size), allocates one block for them all and binds them.
    pub fn new(
        device: &Arc<Device>,
        name: &str,
        specs: &[(String, u64, vk::BufferUsageFlags)],
        place: impl FnOnce(&[vk::MemoryRequirements]) -> (Vec<u64>, u64),
    ) -> Result<AliasedBuffers> {
        let mut out = AliasedBuffers { buffers: Vec::new(), memory: None, device: device.clone() };
        let mut requirements = Vec::new();
        for (n, size, usage) in specs {
            let (b, r) = Buffer::unbound(device, BufferDesc { size: *size, usage: *usage, memory: BufferMemory::Device }, n)?;
            out.buffers.push(b);
            requirements.push(r);
        }
        if specs.is_empty() {
            return Ok(out);
        }
        let (offsets, size) = place(&requirements);
        let types = requirements.iter().fold(u32::MAX, |t, r| t & r.memory_type_bits);
        if types == 0 || offsets.len() != specs.len() {
            return Err(Error::invalid(format!("transient buffers ({name})"), "no memory type suits them all"));
        }
        let block = vk::MemoryRequirements {
            size,
            alignment: requirements.iter().map(|r| r.alignment).max().unwrap_or(1),
            memory_type_bits: types,
        };
        let memory = device.allocate(&AllocationCreateDesc {
            name,
            requirements: block,
            location: MemoryLocation::GpuOnly,
            linear: true,
            allocation_scheme: AllocationScheme::GpuAllocatorManaged,
        })?;
        let memory = out.memory.insert(memory);
        for ((b, r), at) in out.buffers.iter().zip(&requirements).zip(&offsets) {
            if at % r.alignment.max(1) != 0 || at + r.size > size {
                return Err(Error::invalid(
                    format!("transient buffers ({name})"),
                    format!("offset {at} does not suit a buffer of {} bytes", r.size),
                ));
            }
            // SAFETY: the block satisfies every buffer's memory type, and each offset its
            // alignment and size (checked above); the owner orders uses of shared bytes.
            unsafe { device.raw.bind_buffer_memory(b.raw, memory.memory(), memory.offset() + at) }.vk("vkBindBufferMemory")?;
        }
        Ok(out)
    }

    pub fn buffers(&self) -> &[Buffer] {
        &self.buffers
    }

    /// The bytes of the one block.
    pub fn memory_size(&self) -> u64 {
        self.memory.as_ref().map_or(0, |m| m.size())
    }
}

impl Drop for AliasedBuffers {
    fn drop(&mut self) {
        // The buffers first: none may outlive the memory bound to them.
        self.buffers.clear();
        if let Some(m) = self.memory.take() {
            self.device.free(m, "transient buffers");
        }
    }
}
