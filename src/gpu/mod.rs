//! The Vulkan layer: one module per object family, nothing scene-specific.

pub mod aliased;
pub mod barrier;
pub mod buffer;
pub mod commands;
pub mod context;
pub mod conv;
pub mod debug;
pub mod descriptor;
pub mod device;
pub mod image;
mod instance;
pub mod mipmaps;
pub mod oneshot;
pub mod pipeline;
pub mod pipeline_cache;
pub mod readback;
pub mod sampler;
pub mod shader;
pub mod struct_layout;
pub mod upload;

pub use buffer::{Buffer, BufferDesc, BufferMemory};
pub use commands::Commands;
pub use context::{list_devices, parse_bytes, Context, ContextOptions, DeviceMemory, PipelineCacheStatus, StartupTimings};
pub use conv::{ColorFormat, CullMode};
pub use debug::DebugReport;
pub use device::{Device, DeviceInfo, DeviceKind};
pub use image::{Image, ImageDesc};
pub use pipeline::{Blend, ComputeDesc, DepthTest, GraphicsDesc, Pipeline, Tessellation, VertexAttribute, VertexLayout};
pub use sampler::{Sampler, SamplerDesc};
