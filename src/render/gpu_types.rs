//! Rust mirrors of the GLSL structs in `shaders/include/scene.glsl` and `lights.glsl`.
//! The sizes are asserted here; a change on one side without the other fails the build.

use ash::vk;
use bytemuck::{Pod, Zeroable};

use crate::gpu::{VertexAttribute, VertexLayout};

/// The vertex format of `forward.vert` and `shadow.vert`.
#[repr(C)]
#[derive(Debug, Clone, Copy, Pod, Zeroable)]
pub struct MeshVertex {
    pub position: [f32; 3],
    pub normal: [f32; 3],
    pub uv: [f32; 2],
}

impl MeshVertex {
    pub fn layout() -> VertexLayout {
        let f = |location, format, offset| VertexAttribute { location, format, offset };
        VertexLayout {
            stride: std::mem::size_of::<MeshVertex>() as u32,
            attributes: vec![
                f(0, vk::Format::R32G32B32_SFLOAT, 0),
                f(1, vk::Format::R32G32B32_SFLOAT, 12),
                f(2, vk::Format::R32G32_SFLOAT, 24),
            ],
            extra_buffers: Vec::new(),
        }
    }
}

/// The tangent stream (binding 1, location 3), present only when a normal map is drawn.
pub fn with_tangents(mut layout: VertexLayout) -> VertexLayout {
    layout.extra_buffers.push((16, vec![VertexAttribute { location: 3, format: vk::Format::R32G32B32A32_SFLOAT, offset: 0 }]));
    layout
}

impl MeshVertex {
    /// Positions only, same stride: what depth-only passes read.
    pub fn position_layout() -> VertexLayout {
        let mut l = Self::layout();
        l.attributes.truncate(1);
        l
    }
}

/// `Frame`, std140.
#[repr(C)]
#[derive(Debug, Clone, Copy, Pod, Zeroable)]
pub struct FrameData {
    pub view: [f32; 16],
    pub proj: [f32; 16],
    pub view_proj: [f32; 16],
    pub ambient: [f32; 4],
    pub counts: [u32; 4],
    /// Orthographic: xyz the world direction the camera looks, w 1; perspective: all 0.
    pub camera: [f32; 4],
}

/// `Instance`, std430.
#[repr(C)]
#[derive(Debug, Clone, Copy, Pod, Zeroable)]
pub struct InstanceData {
    /// Rows of the 3x4 object-to-camera-relative-world matrix.
    pub rows: [[f32; 4]; 3],
    pub info: [u32; 4],
}

/// `Material`, std430.
#[repr(C)]
#[derive(Debug, Clone, Copy, Pod, Zeroable)]
pub struct MaterialData {
    pub diffuse_opacity: [f32; 4],
    pub specular_shininess: [f32; 4],
    pub ambient_metallic: [f32; 4],
    pub emissive_roughness: [f32; 4],
    pub params: [f32; 4],
    pub maps: [f32; 4],
    pub map_scales: [f32; 4],
    pub procedural: [f32; 4],
    pub procedural_a: [f32; 4],
    pub procedural_b: [f32; 4],
    pub environment: [f32; 4],
    /// x: scale, y: midlevel, z: tessellation level.
    pub displacement: [f32; 4],
    /// xy: the displacement map's UV scale; z: 1 for linear filtering.
    pub displacement_uv: [f32; 4],
}

/// `Light`, std430.
#[repr(C)]
#[derive(Debug, Clone, Copy, Pod, Zeroable)]
pub struct LightData {
    pub position_kind: [f32; 4],
    pub direction_shadow: [f32; 4],
    pub color: [f32; 4],
    pub attenuation: [f32; 4],
    pub cone: [f32; 4],
}

pub const LIGHT_DIRECTIONAL: f32 = 1.0;
pub const LIGHT_POINT: f32 = 2.0;
pub const LIGHT_SPOT: f32 = 3.0;

const _: () = assert!(std::mem::size_of::<MeshVertex>() == 32);
const _: () = assert!(std::mem::size_of::<FrameData>() == 240);
const _: () = assert!(std::mem::size_of::<InstanceData>() == 64);
const _: () = assert!(std::mem::size_of::<MaterialData>() == 208);
const _: () = assert!(std::mem::size_of::<LightData>() == 80);
