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

/// Checks a buffer's size against the device's limits before anything is created, so a
/// huge readback or vertex list is an error naming the buffer and the limit, not an
/// allocation failure (or a descriptor range past what the device can address).
pub fn check_size(info: &super::DeviceInfo, desc: &BufferDesc, name: &str) -> Result<()> {
    let mut limits = vec![("maxBufferSize", info.max_buffer_size), ("maxMemoryAllocationSize", info.max_memory_allocation_size)];
    if desc.usage.contains(vk::BufferUsageFlags::STORAGE_BUFFER) {
        limits.push(("maxStorageBufferRange", info.max_storage_buffer_range as u64));
    }
    if desc.usage.contains(vk::BufferUsageFlags::UNIFORM_BUFFER) {
        limits.push(("maxUniformBufferRange", info.max_uniform_buffer_range as u64));
    }
    match limits.into_iter().find(|(_, limit)| desc.size > *limit) {
        Some((limit_name, limit)) => Err(Error::TooLarge { what: format!("buffer {name}"), size: desc.size, limit_name, limit }),
        None => Ok(()),
    }
}

impl Buffer {
    pub fn new(device: &Arc<Device>, desc: BufferDesc, name: &str) -> Result<Buffer> {
        // From here on `buffer` owns its handle, so every early return frees it.
        let (mut buffer, requirements) = Buffer::unbound(device, desc, name)?;
        let location = match desc.memory {
            BufferMemory::Device => MemoryLocation::GpuOnly,
            BufferMemory::Upload => MemoryLocation::CpuToGpu,
            BufferMemory::Readback => MemoryLocation::GpuToCpu,
        };
        let alloc = device.allocate(&AllocationCreateDesc {
            name,
            requirements,
            location,
            linear: true,
            allocation_scheme: AllocationScheme::GpuAllocatorManaged,
        })?;
        // SAFETY: the allocation satisfies the buffer's requirements and is not bound elsewhere.
        let bound = unsafe { device.raw.bind_buffer_memory(buffer.raw, alloc.memory(), alloc.offset()) };
        // Owned before the bind's result is looked at, so a failed bind frees it in `Drop`.
        buffer.allocation = Some(alloc);
        fail_bind_for_tests(bound).vk("vkBindBufferMemory")?;
        Ok(buffer)
    }

    /// A buffer with no memory yet, named, and its memory requirements: `new` allocates and
    /// binds it; memory shared by several buffers (`gpu::aliased`) binds them itself.
    pub(crate) fn unbound(device: &Arc<Device>, desc: BufferDesc, name: &str) -> Result<(Buffer, vk::MemoryRequirements)> {
        if desc.size == 0 {
            return Err(Error::invalid(format!("buffer {name}"), "size is 0"));
        }
        check_size(&device.info, &desc, name)?;
        let info = vk::BufferCreateInfo::default().size(desc.size).usage(desc.usage).sharing_mode(vk::SharingMode::EXCLUSIVE);
        // SAFETY: a valid create info on a live device.
        let raw = unsafe { device.raw.create_buffer(&info, None) }.vk("vkCreateBuffer")?;
        let buffer = Buffer { raw, desc, allocation: None, device: device.clone() };
        // SAFETY: `raw` was just created on this device.
        let requirements = unsafe { device.raw.get_buffer_memory_requirements(raw) };
        device.set_name(raw, name);
        Ok((buffer, requirements))
    }

    /// The bytes of memory this buffer holds (its allocation, alignment included).
    pub fn memory_size(&self) -> u64 {
        self.allocation.as_ref().map_or(0, |a| a.size())
    }

    /// The Vulkan handle, for code that records its own commands on Ashlar's device.
    pub fn handle(&self) -> vk::Buffer {
        self.raw
    }

    /// The mapped bytes of a host-visible buffer.
    pub fn mapped(&self) -> Option<&[u8]> {
        let a = self.allocation.as_ref()?;
        a.mapped_slice().map(|s| &s[..self.desc.size as usize])
    }

    /// Copies `data` to the start of a host-visible buffer.
    pub fn write(&mut self, data: &[u8]) -> Result<()> {
        self.write_at(0, data)
    }

    /// The whole of a host-visible buffer, for writing.
    fn mapped_mut(&mut self) -> Result<&mut [u8]> {
        let size = self.desc.size as usize;
        let a = self.allocation.as_mut().and_then(|a| a.mapped_slice_mut());
        a.map(|s| &mut s[..size]).ok_or_else(|| Error::invalid("buffer write", "the buffer is not host-visible"))
    }

    /// Sets every byte of a host-visible buffer to 0.
    pub fn fill_zero(&mut self) -> Result<()> {
        self.mapped_mut()?.fill(0);
        Ok(())
    }

    /// Copies `data` into a host-visible buffer from byte `offset` on.
    pub fn write_at(&mut self, offset: usize, data: &[u8]) -> Result<()> {
        let size = self.desc.size;
        let dst = self.mapped_mut()?;
        if (offset + data.len()) as u64 > size {
            let at = if offset == 0 { String::new() } else { format!(" from byte {offset}") };
            return Err(Error::invalid("buffer write", format!("{} bytes{at} do not fit in {size}", data.len())));
        }
        dst[offset..offset + data.len()].copy_from_slice(data);
        Ok(())
    }
}

impl Drop for Buffer {
    fn drop(&mut self) {
        // SAFETY: the caller has waited for any GPU work using this buffer (frames wait on
        // their fence before returning); the device is alive, held by our Arc.
        unsafe { self.device.raw.destroy_buffer(self.raw, None) };
        if let Some(a) = self.allocation.take() {
            self.device.free(a, "buffer");
        }
    }
}

// Fault injection for the leak test: a bind that fails cannot be provoked on a real device.
#[cfg(test)]
thread_local! {
    static FAIL_NEXT_BIND: std::cell::Cell<bool> = const { std::cell::Cell::new(false) };
}

fn fail_bind_for_tests(bound: ash::prelude::VkResult<()>) -> ash::prelude::VkResult<()> {
    #[cfg(test)]
    if FAIL_NEXT_BIND.with(|f| f.replace(false)) {
        return Err(vk::Result::ERROR_OUT_OF_DEVICE_MEMORY);
    }
    bound
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{Context, ContextOptions};

    fn live_allocations(device: &Device) -> usize {
        device.allocator().generate_report().allocations.len()
    }

    /// Issue 9.14: a buffer whose memory fails to bind frees that memory (it leaked before).
    #[test]
    fn a_failed_bind_frees_the_allocation() {
        let ctx = Context::new(&ContextOptions::default().with_validation(true)).expect("a Vulkan device");
        let dev = ctx.device();
        let desc = BufferDesc { size: 4096, usage: vk::BufferUsageFlags::STORAGE_BUFFER, memory: BufferMemory::Upload };
        let before = live_allocations(dev);
        FAIL_NEXT_BIND.with(|f| f.set(true));
        let err = Buffer::new(dev, desc, "doomed").err().expect("the injected bind failure");
        assert!(err.to_string().contains("vkBindBufferMemory"), "{err}");
        assert_eq!(live_allocations(dev), before, "the allocation was freed");
        let ok = Buffer::new(dev, desc, "fine").unwrap();
        assert_eq!(live_allocations(dev), before + 1);
        drop(ok);
        let report = ctx.report();
        drop(ctx);
        assert_eq!(report.errors(), 0, "{:?}", report.messages());
    }

    /// Issue 9.13: sizes past the device's limits are errors that name the buffer and limit.
    #[test]
    fn buffers_beyond_the_device_limits_name_the_limit() {
        let ctx = Context::new(&ContextOptions::default().with_validation(true)).expect("a Vulkan device");
        let info = ctx.info().clone();
        let readback = BufferDesc { size: 16384 * 16384 * 16, usage: vk::BufferUsageFlags::TRANSFER_DST, memory: BufferMemory::Readback };
        let e = Buffer::new(ctx.device(), readback, "target readback").err().expect("4 GiB is beyond lavapipe's 2 GiB");
        let text = e.to_string();
        assert!(readback.size > info.max_memory_allocation_size.min(info.max_buffer_size), "{info:?}");
        assert!(text.contains("target readback") && text.contains("4294967296") && text.contains("max"), "{text}");
        let storage = BufferDesc {
            size: info.max_storage_buffer_range as u64 + 16,
            usage: vk::BufferUsageFlags::STORAGE_BUFFER,
            memory: BufferMemory::Device,
        };
        if storage.size <= info.max_memory_allocation_size.min(info.max_buffer_size) {
            let text = Buffer::new(ctx.device(), storage, "instances").err().unwrap().to_string();
            assert!(text.contains("maxStorageBufferRange"), "{text}");
        }
    }
}
