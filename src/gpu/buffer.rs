//! Buffers: raw handle + description + allocation, freed in `Drop`.

use std::sync::Arc;

use ash::vk;
use gpu_allocator::vulkan::{Allocation, AllocationCreateDesc, AllocationScheme};
use gpu_allocator::MemoryLocation;

use super::device::Device;
use crate::error::{Error, Result, VkContext};

/// Where a buffer's memory lives, by how it is used.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum BufferMemory {
    /// Device-local; filled through a staging buffer.
    Device,
    /// Host-visible, written by the CPU each frame (uniforms, staging).
    Upload,
    /// Host-visible and cached, read by the CPU (readback).
    Readback,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct BufferDesc {
    pub size: u64,
    pub usage: vk::BufferUsageFlags,
    pub memory: BufferMemory,
}

pub struct Buffer {
    pub(crate) raw: vk::Buffer,
    pub desc: BufferDesc,
    allocation: Option<Allocation>,
    device: Arc<Device>,
}

impl Buffer {
    pub fn new(device: &Arc<Device>, desc: BufferDesc, name: &str) -> Result<Buffer> {
        if desc.size == 0 {
            return Err(Error::invalid(format!("buffer {name}"), "size is 0"));
        }
        let info = vk::BufferCreateInfo::default().size(desc.size).usage(desc.usage).sharing_mode(vk::SharingMode::EXCLUSIVE);
        // SAFETY: a valid create info on a live device.
        let raw = unsafe { device.raw.create_buffer(&info, None) }.vk("vkCreateBuffer")?;
        // SAFETY: `raw` was just created on this device.
        let requirements = unsafe { device.raw.get_buffer_memory_requirements(raw) };
        let location = match desc.memory {
            BufferMemory::Device => MemoryLocation::GpuOnly,
            BufferMemory::Upload => MemoryLocation::CpuToGpu,
            BufferMemory::Readback => MemoryLocation::GpuToCpu,
        };
        let alloc = device.allocator().allocate(&AllocationCreateDesc {
            name,
            requirements,
            location,
            linear: true,
            allocation_scheme: AllocationScheme::GpuAllocatorManaged,
        });
        // From here on `buffer` owns `raw`, so every early return frees it.
        let mut buffer = Buffer { raw, desc, allocation: None, device: device.clone() };
        let alloc = alloc.map_err(|cause| Error::Alloc { name: name.into(), cause })?;
        // SAFETY: the allocation satisfies the buffer's requirements and is not bound elsewhere.
        unsafe { device.raw.bind_buffer_memory(raw, alloc.memory(), alloc.offset()) }.vk("vkBindBufferMemory")?;
        buffer.allocation = Some(alloc);
        device.set_name(raw, name);
        Ok(buffer)
    }

    /// The mapped bytes of a host-visible buffer.
    /// The Vulkan handle, for code that records its own commands on Ashlar's device.
    pub fn handle(&self) -> vk::Buffer {
        self.raw
    }

    pub fn mapped(&self) -> Option<&[u8]> {
        let a = self.allocation.as_ref()?;
        a.mapped_slice().map(|s| &s[..self.desc.size as usize])
    }

    /// Copies `data` to the start of a host-visible buffer.
    pub fn write(&mut self, data: &[u8]) -> Result<()> {
        let size = self.desc.size;
        let dst = self
            .allocation
            .as_mut()
            .and_then(|a| a.mapped_slice_mut())
            .ok_or_else(|| Error::invalid("buffer write", "the buffer is not host-visible"))?;
        if data.len() as u64 > size {
            return Err(Error::invalid("buffer write", format!("{} bytes do not fit in {size}", data.len())));
        }
        dst[..data.len()].copy_from_slice(data);
        Ok(())
    }
}

impl Drop for Buffer {
    fn drop(&mut self) {
        // SAFETY: the caller has waited for any GPU work using this buffer (frames wait on
        // their fence before returning); the device is alive, held by our Arc.
        unsafe { self.device.raw.destroy_buffer(self.raw, None) };
        if let Some(a) = self.allocation.take() {
            if let Err(e) = self.device.allocator().free(a) {
                log::error!("freeing buffer memory: {e}");
            }
        }
    }
}
