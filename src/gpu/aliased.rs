//! Buffers that share one block of device memory, and images that share blocks of their
//! own, bound at offsets their owner chose: the frame graph's transients, where those never
//! alive at the same time take the same bytes. The owner also orders every use of shared
//! bytes (the graph derives those barriers). Dropped in order: the buffers or images, then the memory.

use std::sync::Arc;

use ash::vk;
use gpu_allocator::vulkan::{Allocation, AllocationCreateDesc, AllocationScheme};
use gpu_allocator::MemoryLocation;

use super::{Buffer, BufferDesc, BufferMemory, Device, Image, ImageDesc};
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
        // The allocation named with what it holds: an out-of-memory error says.
        let names: Vec<&str> = specs.iter().map(|s| s.0.as_str()).collect();
        let memory = block(device, &format!("{name}: {}", names.join(", ")), "buffer", &requirements, &offsets, size, true)?;
        let memory = out.memory.insert(memory);
        for (b, at) in out.buffers.iter().zip(&offsets) {
            // SAFETY: `block` checked that the memory suits every buffer at its offset; the
            // owner orders uses of shared bytes.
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

/// One block of device memory of `size` bytes for resources with `requirements`
/// (`linear`: buffers; else optimally tiled images, kept apart from buffers so that no
/// granularity rule applies), each at its offset of `offsets`, checked against its
/// alignment, size and memory types. The allocation is named `name`, with what it holds.
fn block(
    device: &Arc<Device>,
    name: &str,
    what: &str,
    requirements: &[vk::MemoryRequirements],
    offsets: &[u64],
    size: u64,
    linear: bool,
) -> Result<Allocation> {
    let types = requirements.iter().fold(u32::MAX, |t, r| t & r.memory_type_bits);
    if types == 0 || offsets.len() != requirements.len() {
        return Err(Error::invalid(format!("transient {what}s ({name})"), "no memory type suits them all"));
    }
    for (r, at) in requirements.iter().zip(offsets) {
        if at % r.alignment.max(1) != 0 || at + r.size > size {
            return Err(Error::invalid(
                format!("transient {what}s ({name})"),
                format!("offset {at} does not suit a {what} of {} bytes", r.size),
            ));
        }
    }
    // One allocation holds them all: name the limit, not "out of memory".
    if size > device.info.max_memory_allocation_size {
        return Err(Error::TooLarge {
            what: format!("transient {what}s ({name})"),
            size,
            limit_name: "maxMemoryAllocationSize",
            limit: device.info.max_memory_allocation_size,
        });
    }
    let block =
        vk::MemoryRequirements { size, alignment: requirements.iter().map(|r| r.alignment).max().unwrap_or(1), memory_type_bits: types };
    device.allocate(&AllocationCreateDesc {
        name,
        requirements: block,
        location: MemoryLocation::GpuOnly,
        linear,
        allocation_scheme: AllocationScheme::GpuAllocatorManaged,
    })
}

/// Where `AliasedImages::new`'s caller put each image: its block, its offset there, and
/// each block's size.
pub struct Placement {
    pub block: Vec<usize>,
    pub offsets: Vec<u64>,
    pub sizes: Vec<u64>,
}

/// Images that share blocks of device memory, as `AliasedBuffers` do buffers: the frame
/// graph's transient images, in as many blocks as one allocation's limit asks for.
/// Dropped in order: the images, then the memory.
pub struct AliasedImages {
    images: Vec<Image>,
    memory: Vec<Allocation>,
    device: Arc<Device>,
}

impl AliasedImages {
    /// Creates an image for each (name, description) of `specs`, asks `place` where each
    /// goes given their memory requirements (the block of each, with the offset there, and
    /// each block's size), allocates the blocks, binds the images and makes their views.
    pub fn new(
        device: &Arc<Device>,
        name: &str,
        specs: &[(String, ImageDesc)],
        place: impl FnOnce(&[vk::MemoryRequirements]) -> Placement,
    ) -> Result<AliasedImages> {
        let mut out = AliasedImages { images: Vec::new(), memory: Vec::new(), device: device.clone() };
        let mut requirements = Vec::new();
        for (n, desc) in specs {
            let (image, r) = Image::unbound(device, *desc, n)?;
            out.images.push(image);
            requirements.push(r);
        }
        if specs.is_empty() {
            return Ok(out);
        }
        let p = place(&requirements);
        if p.block.len() != specs.len() || p.offsets.len() != specs.len() || p.block.iter().any(|&b| b >= p.sizes.len()) {
            return Err(Error::invalid(format!("transient images ({name})"), "placed in no block"));
        }
        for (b, &size) in p.sizes.iter().enumerate() {
            let in_block: Vec<usize> = (0..specs.len()).filter(|&k| p.block[k] == b).collect();
            // The allocation named with what it holds: an out-of-memory error says.
            let names: Vec<&str> = in_block.iter().map(|&k| specs[k].0.as_str()).collect();
            let what = format!("{name}: {}", names.join(", "));
            let reqs: Vec<vk::MemoryRequirements> = in_block.iter().map(|&k| requirements[k]).collect();
            let at: Vec<u64> = in_block.iter().map(|&k| p.offsets[k]).collect();
            let memory = block(device, &what, "image", &reqs, &at, size, false)?;
            // SAFETY: the block lives until the images are dropped (`Drop`).
            let (raw, base) = unsafe { (memory.memory(), memory.offset()) };
            out.memory.push(memory);
            for (&k, at) in in_block.iter().zip(at) {
                // SAFETY: `block` checked that the memory suits every image at its offset,
                // and the images go before it (`Drop`); the owner orders uses of shared bytes.
                unsafe { out.images[k].bind(raw, base + at, &specs[k].0) }?;
            }
        }
        Ok(out)
    }

    pub fn images(&self) -> &[Image] {
        &self.images
    }

    /// The bytes of all its blocks.
    pub fn memory_size(&self) -> u64 {
        self.memory.iter().map(|m| m.size()).sum()
    }

    /// The blocks of memory.
    pub fn blocks(&self) -> usize {
        self.memory.len()
    }
}

impl Drop for AliasedImages {
    fn drop(&mut self) {
        self.images.clear();
        for m in self.memory.drain(..) {
            self.device.free(m, "transient images");
        }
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
