//! Image and buffer state transitions, turned into synchronization2 barriers in one place.

use ash::vk;

/// What an image is being used for. Each state implies a stage, an access and a layout.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum ImageState {
    /// Contents may be discarded.
    Undefined,
    ColorAttachment,
    DepthAttachment,
    TransferSrc,
    TransferDst,
    FragmentShaderRead,
    /// Sampled by compute shaders (a ray tracer reading a texture or a shadow map).
    ComputeShaderRead,
    /// A storage image that compute shaders read and write (GENERAL layout): an
    /// accumulation buffer, a ray tracer's output.
    ComputeStorage,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct StageAccess {
    pub stage: vk::PipelineStageFlags2,
    pub access: vk::AccessFlags2,
    pub layout: vk::ImageLayout,
}

/// The stage, access and layout of a state when an image is used in it.
pub fn state_info(state: ImageState) -> StageAccess {
    let access = match state {
        ImageState::Undefined => {
            return StageAccess { stage: vk::PipelineStageFlags2::NONE, access: vk::AccessFlags2::NONE, layout: vk::ImageLayout::UNDEFINED }
        }
        ImageState::ColorAttachment => ImageAccess::Color,
        ImageState::DepthAttachment => ImageAccess::Depth,
        ImageState::TransferSrc => ImageAccess::TransferSrc,
        ImageState::TransferDst => ImageAccess::TransferDst,
        ImageState::FragmentShaderRead => ImageAccess::Sampled(Shaders::Fragment),
        ImageState::ComputeShaderRead => ImageAccess::Sampled(Shaders::Compute),
        ImageState::ComputeStorage => ImageAccess::Storage(Shaders::Compute),
    };
    access.info()
}

/// The shader stages that touch a resource.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Shaders {
    Vertex,
    Fragment,
    /// Every graphics stage: vertex, tessellation and fragment shaders.
    Graphics,
    Compute,
}

impl Shaders {
    pub fn stages(self) -> vk::PipelineStageFlags2 {
        use vk::PipelineStageFlags2 as S;
        match self {
            Shaders::Vertex => S::VERTEX_SHADER,
            Shaders::Fragment => S::FRAGMENT_SHADER,
            Shaders::Graphics => S::VERTEX_SHADER | S::TESSELLATION_CONTROL_SHADER | S::TESSELLATION_EVALUATION_SHADER | S::FRAGMENT_SHADER,
            Shaders::Compute => S::COMPUTE_SHADER,
        }
    }
}

/// How a pass uses an image: the frame graph's words for it. Each implies a stage, an
/// access and a layout.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum ImageAccess {
    /// A colour attachment, read and written (blending).
    Color,
    /// A depth attachment, tested and written.
    Depth,
    TransferSrc,
    TransferDst,
    /// Read through a sampler.
    Sampled(Shaders),
    /// A storage image read and written (GENERAL layout).
    Storage(Shaders),
}

impl ImageAccess {
    pub fn info(self) -> StageAccess {
        use vk::AccessFlags2 as A;
        use vk::PipelineStageFlags2 as S;
        let (stage, access, layout) = match self {
            ImageAccess::Color => (
                S::COLOR_ATTACHMENT_OUTPUT,
                A::COLOR_ATTACHMENT_READ | A::COLOR_ATTACHMENT_WRITE,
                vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL,
            ),
            ImageAccess::Depth => (
                S::EARLY_FRAGMENT_TESTS | S::LATE_FRAGMENT_TESTS,
                A::DEPTH_STENCIL_ATTACHMENT_READ | A::DEPTH_STENCIL_ATTACHMENT_WRITE,
                vk::ImageLayout::DEPTH_ATTACHMENT_OPTIMAL,
            ),
            ImageAccess::TransferSrc => (S::ALL_TRANSFER, A::TRANSFER_READ, vk::ImageLayout::TRANSFER_SRC_OPTIMAL),
            ImageAccess::TransferDst => (S::ALL_TRANSFER, A::TRANSFER_WRITE, vk::ImageLayout::TRANSFER_DST_OPTIMAL),
            ImageAccess::Sampled(s) => (s.stages(), A::SHADER_SAMPLED_READ, vk::ImageLayout::SHADER_READ_ONLY_OPTIMAL),
            ImageAccess::Storage(s) => (s.stages(), A::SHADER_STORAGE_READ | A::SHADER_STORAGE_WRITE, vk::ImageLayout::GENERAL),
        };
        StageAccess { stage, access, layout }
    }
}

/// How a pass uses a buffer.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum BufferAccess {
    TransferSrc,
    TransferDst,
    Uniform(Shaders),
    StorageRead(Shaders),
    StorageWrite(Shaders),
    /// Read and written by the same pass.
    Storage(Shaders),
    /// Per-vertex or per-instance attributes.
    Vertex,
    Index,
    /// Read by the host after the frame's fence.
    HostRead,
}

impl BufferAccess {
    pub fn info(self) -> StageAccess {
        use vk::AccessFlags2 as A;
        use vk::PipelineStageFlags2 as S;
        let (stage, access) = match self {
            BufferAccess::TransferSrc => (S::ALL_TRANSFER, A::TRANSFER_READ),
            BufferAccess::TransferDst => (S::ALL_TRANSFER, A::TRANSFER_WRITE),
            BufferAccess::Uniform(s) => (s.stages(), A::UNIFORM_READ),
            BufferAccess::StorageRead(s) => (s.stages(), A::SHADER_STORAGE_READ),
            BufferAccess::StorageWrite(s) => (s.stages(), A::SHADER_STORAGE_WRITE),
            BufferAccess::Storage(s) => (s.stages(), A::SHADER_STORAGE_READ | A::SHADER_STORAGE_WRITE),
            BufferAccess::Vertex => (S::VERTEX_ATTRIBUTE_INPUT, A::VERTEX_ATTRIBUTE_READ),
            BufferAccess::Index => (S::INDEX_INPUT, A::INDEX_READ),
            BufferAccess::HostRead => (S::HOST, A::HOST_READ),
        };
        StageAccess { stage, access, layout: vk::ImageLayout::UNDEFINED }
    }
}

/// The barrier that moves `image` from one state to another.
///
/// From `Undefined` the previous contents are discarded, but earlier writes of the same kind
/// (last frame's attachment writes) are still waited for, so reusing an image across frames
/// has no write-after-write hazard.
pub fn image_transition(
    image: vk::Image,
    range: vk::ImageSubresourceRange,
    from: ImageState,
    to: ImageState,
) -> vk::ImageMemoryBarrier2<'static> {
    let src = state_info(from);
    let dst = state_info(to);
    let (src_stage, src_access) =
        if from == ImageState::Undefined { (dst.stage, writes_of(dst.access)) } else { (src.stage, writes_of(src.access)) };
    image_barrier(image, range, (src_stage, src_access), (dst.stage, dst.access), (src.layout, dst.layout))
}

/// A barrier on `image`: `src` (stages, accesses) before `dst`, and its layout from one to the other.
pub fn image_barrier(
    image: vk::Image,
    range: vk::ImageSubresourceRange,
    src: (vk::PipelineStageFlags2, vk::AccessFlags2),
    dst: (vk::PipelineStageFlags2, vk::AccessFlags2),
    (old, new): (vk::ImageLayout, vk::ImageLayout),
) -> vk::ImageMemoryBarrier2<'static> {
    vk::ImageMemoryBarrier2::default()
        .src_stage_mask(src.0)
        .src_access_mask(src.1)
        .dst_stage_mask(dst.0)
        .dst_access_mask(dst.1)
        .old_layout(old)
        .new_layout(new)
        .src_queue_family_index(vk::QUEUE_FAMILY_IGNORED)
        .dst_queue_family_index(vk::QUEUE_FAMILY_IGNORED)
        .image(image)
        .subresource_range(range)
}

/// A barrier on the whole of `buffer`: `src` (stages, accesses) before `dst`.
pub fn buffer_barrier(
    buffer: vk::Buffer,
    src: (vk::PipelineStageFlags2, vk::AccessFlags2),
    dst: (vk::PipelineStageFlags2, vk::AccessFlags2),
) -> vk::BufferMemoryBarrier2<'static> {
    vk::BufferMemoryBarrier2::default()
        .src_stage_mask(src.0)
        .src_access_mask(src.1)
        .dst_stage_mask(dst.0)
        .dst_access_mask(dst.1)
        .src_queue_family_index(vk::QUEUE_FAMILY_IGNORED)
        .dst_queue_family_index(vk::QUEUE_FAMILY_IGNORED)
        .buffer(buffer)
        .offset(0)
        .size(vk::WHOLE_SIZE)
}

/// Only writes need to be made available; reads in the source scope need just the stage.
pub fn writes_of(access: vk::AccessFlags2) -> vk::AccessFlags2 {
    use vk::AccessFlags2 as A;
    access & (A::COLOR_ATTACHMENT_WRITE | A::DEPTH_STENCIL_ATTACHMENT_WRITE | A::TRANSFER_WRITE | A::SHADER_WRITE | A::SHADER_STORAGE_WRITE)
}

/// Makes transfer writes to a buffer visible to the host after the fence wait.
pub fn transfer_to_host(buffer: vk::Buffer) -> vk::BufferMemoryBarrier2<'static> {
    use vk::AccessFlags2 as A;
    use vk::PipelineStageFlags2 as S;
    buffer_barrier(buffer, (S::ALL_TRANSFER, A::TRANSFER_WRITE), (S::HOST, A::HOST_READ))
}

/// A global memory dependency: `src` writes made visible to `dst` accesses.
pub fn memory(
    src: (vk::PipelineStageFlags2, vk::AccessFlags2),
    dst: (vk::PipelineStageFlags2, vk::AccessFlags2),
) -> vk::MemoryBarrier2<'static> {
    vk::MemoryBarrier2::default().src_stage_mask(src.0).src_access_mask(src.1).dst_stage_mask(dst.0).dst_access_mask(dst.1)
}

/// Records one synchronization2 barrier of global, image and buffer dependencies.
pub fn record_all(
    device: &ash::Device,
    cmd: vk::CommandBuffer,
    memory: &[vk::MemoryBarrier2],
    images: &[vk::ImageMemoryBarrier2],
    buffers: &[vk::BufferMemoryBarrier2],
) {
    let dep = vk::DependencyInfo::default().memory_barriers(memory).image_memory_barriers(images).buffer_memory_barriers(buffers);
    // SAFETY: `cmd` is in the recording state (callers hold it between begin and end).
    unsafe { device.cmd_pipeline_barrier2(cmd, &dep) };
}

/// Records one synchronization2 barrier of global memory dependencies.
pub fn record_memory(device: &ash::Device, cmd: vk::CommandBuffer, barriers: &[vk::MemoryBarrier2]) {
    let dep = vk::DependencyInfo::default().memory_barriers(barriers);
    // SAFETY: `cmd` is in the recording state.
    unsafe { device.cmd_pipeline_barrier2(cmd, &dep) };
}

/// Records one synchronization2 barrier command.
pub fn record(device: &ash::Device, cmd: vk::CommandBuffer, images: &[vk::ImageMemoryBarrier2], buffers: &[vk::BufferMemoryBarrier2]) {
    let dep = vk::DependencyInfo::default().image_memory_barriers(images).buffer_memory_barriers(buffers);
    // SAFETY: `cmd` is in the recording state (callers hold it between begin and end).
    unsafe { device.cmd_pipeline_barrier2(cmd, &dep) };
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn undefined_to_attachment_waits_for_previous_writes() {
        let b = image_transition(vk::Image::null(), Default::default(), ImageState::Undefined, ImageState::DepthAttachment);
        assert_eq!(b.old_layout, vk::ImageLayout::UNDEFINED);
        assert_eq!(b.new_layout, vk::ImageLayout::DEPTH_ATTACHMENT_OPTIMAL);
        assert!(b.src_access_mask.contains(vk::AccessFlags2::DEPTH_STENCIL_ATTACHMENT_WRITE));
        assert!(!b.src_access_mask.contains(vk::AccessFlags2::DEPTH_STENCIL_ATTACHMENT_READ));
    }

    #[test]
    fn a_storage_image_is_general_and_its_writes_are_waited_for() {
        let b = image_transition(vk::Image::null(), Default::default(), ImageState::ComputeStorage, ImageState::TransferSrc);
        assert_eq!(b.old_layout, vk::ImageLayout::GENERAL);
        assert_eq!(b.src_stage_mask, vk::PipelineStageFlags2::COMPUTE_SHADER);
        assert_eq!(b.src_access_mask, vk::AccessFlags2::SHADER_STORAGE_WRITE, "only the writes need making available");
        let b = image_transition(vk::Image::null(), Default::default(), ImageState::Undefined, ImageState::ComputeStorage);
        assert_eq!((b.new_layout, b.dst_stage_mask), (vk::ImageLayout::GENERAL, vk::PipelineStageFlags2::COMPUTE_SHADER));
        assert!(b.dst_access_mask.contains(vk::AccessFlags2::SHADER_STORAGE_READ | vk::AccessFlags2::SHADER_STORAGE_WRITE));
        let b = image_transition(vk::Image::null(), Default::default(), ImageState::DepthAttachment, ImageState::ComputeShaderRead);
        assert_eq!((b.new_layout, b.dst_access_mask), (vk::ImageLayout::SHADER_READ_ONLY_OPTIMAL, vk::AccessFlags2::SHADER_SAMPLED_READ));
    }

    #[test]
    fn attachment_to_transfer_src() {
        let b = image_transition(vk::Image::null(), Default::default(), ImageState::ColorAttachment, ImageState::TransferSrc);
        assert_eq!(b.src_stage_mask, vk::PipelineStageFlags2::COLOR_ATTACHMENT_OUTPUT);
        assert_eq!(b.src_access_mask, vk::AccessFlags2::COLOR_ATTACHMENT_WRITE);
        assert_eq!(b.dst_access_mask, vk::AccessFlags2::TRANSFER_READ);
        assert_eq!(b.new_layout, vk::ImageLayout::TRANSFER_SRC_OPTIMAL);
    }
}
