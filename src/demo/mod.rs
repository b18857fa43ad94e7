//! The first pictures: a triangle, a cube with a colour per face, and a textured quad.
//! Used by `ashlar render --demo`, the tests and the benchmark.

mod cube;
mod mesh;
mod textured;
mod triangle;

use ash::vk;
use bytemuck::{Pod, Zeroable};

pub use cube::{Cube, CubeOptions, FACE_COLORS};
pub use textured::{texels, TexturedQuad};
pub use triangle::Triangle;

use crate::gpu::{VertexAttribute, VertexLayout};

/// The vertex format of `mesh.vert`.
#[repr(C)]
#[derive(Debug, Clone, Copy, Pod, Zeroable)]
pub struct Vertex {
    pub position: [f32; 3],
    pub color: [f32; 3],
    pub uv: [f32; 2],
}

impl Vertex {
    pub fn layout() -> VertexLayout {
        let f = |location, format, offset| VertexAttribute { location, format, offset };
        VertexLayout {
            stride: std::mem::size_of::<Vertex>() as u32,
            attributes: vec![
                f(0, vk::Format::R32G32B32_SFLOAT, 0),
                f(1, vk::Format::R32G32B32_SFLOAT, 12),
                f(2, vk::Format::R32G32_SFLOAT, 24),
            ],
            extra_buffers: Vec::new(),
            instance_buffer: None,
        }
    }
}

/// `shaders/include/transform.glsl`, std140.
#[repr(C)]
#[derive(Debug, Clone, Copy, Pod, Zeroable)]
pub struct Transform {
    pub clip_from_object: [f32; 16],
}
