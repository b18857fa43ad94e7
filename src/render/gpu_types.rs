//! Rust mirrors of the GLSL structs in `shaders/include/scene.glsl` and `lights.glsl`
//! (the material record has its own module, `material_record`).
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
            instance_buffer: None,
        }
    }
}

/// The tangent stream (binding 1, location 3), present only when a normal map is drawn.
pub fn with_tangents(mut layout: VertexLayout) -> VertexLayout {
    layout.extra_buffers.push((16, vec![VertexAttribute { location: 3, format: vk::Format::R32G32B32A32_SFLOAT, offset: 0 }]));
    layout
}

/// Where the instance buffer is bound as per-instance vertex data (after the tangents).
pub const INSTANCE_BINDING: u32 = 2;

/// `InstanceData` as per-instance attributes (binding 2, locations 8-11: the three rows and
/// the info): fetched by the vertex input stage once per instance, where a storage-buffer
/// read indexed by gl_InstanceIndex costs every vertex (10,000 meshes on lavapipe: about
/// a tenth of the frame).
pub fn with_instances(mut layout: VertexLayout) -> VertexLayout {
    let f = |location, format, offset| VertexAttribute { location, format, offset };
    let row = vk::Format::R32G32B32A32_SFLOAT;
    layout.instance_buffer = Some((
        INSTANCE_BINDING,
        std::mem::size_of::<InstanceData>() as u32,
        vec![f(8, row, 0), f(9, row, 16), f(10, row, 32), f(11, vk::Format::R32G32B32A32_UINT, 48)],
    ));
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
    /// Orthographic: xyz the world direction the camera looks, w 1; perspective: all 0.
    pub camera: [f32; 4],
    /// Patches: x target_px (0: each mesh's uniform level), y the most segments an edge
    /// gets, zw the viewport in pixels.
    pub tessellation: [f32; 4],
    /// x: 1 to cull patches outside the view volume.
    pub tessellation_flags: [f32; 4],
}

/// `Instance`, std430.
#[repr(C)]
#[derive(Debug, Clone, Copy, Pod, Zeroable)]
pub struct InstanceData {
    /// Rows of the 3x4 object-to-camera-relative-world matrix.
    pub rows: [[f32; 4]; 3],
    pub info: [u32; 4],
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

pub const LIGHT_DIRECTIONAL: f32 = crate::shader_ids::LIGHT_DIRECTIONAL as f32;
pub const LIGHT_POINT: f32 = crate::shader_ids::LIGHT_POINT as f32;
pub const LIGHT_SPOT: f32 = crate::shader_ids::LIGHT_SPOT as f32;

const _: () = assert!(std::mem::size_of::<MeshVertex>() == 32);
const _: () = assert!(std::mem::size_of::<FrameData>() == 256);
const _: () = assert!(std::mem::size_of::<InstanceData>() == 64);
const _: () = assert!(std::mem::size_of::<LightData>() == 80);

#[cfg(test)]
mod tests {
    use super::*;
    use crate::gpu::shader::{self, DisplaceTese, ForwardFrag, ForwardVert, Shader};
    use crate::gpu::struct_layout::{rust_fields, struct_layout};

    fn check(shader: Shader, glsl: &str, (fields, size): (Vec<(&str, usize, usize)>, usize)) {
        let layout = struct_layout(shader.spirv(), glsl).unwrap_or_else(|e| panic!("{shader}: {e}"));
        layout.check(&format!("{glsl} in {shader}"), &fields, size).unwrap_or_else(|e| panic!("{e}"));
    }

    /// Every struct the forward shaders share with Rust, member by member, from the SPIR-V.
    #[test]
    fn the_shared_structs_match_their_spirv_layout() {
        check(
            ForwardVert::default().shader(),
            "Frame",
            rust_fields!(FrameData { view, proj, view_proj, ambient, camera, tessellation, tessellation_flags }),
        );
        check(shader::SHADOW_VERT, "Instance", rust_fields!(InstanceData { rows, info }));
        check(DisplaceTese::default().shader(), "Instance", rust_fields!(InstanceData { rows, info }));
        check(
            ForwardFrag::default().shader(),
            "Light",
            rust_fields!(LightData { position_kind, direction_shadow, color, attenuation, cone }),
        );
        check(
            ForwardVert { gouraud: true, ..Default::default() }.shader(),
            "Light",
            rust_fields!(LightData { position_kind, direction_shadow, color, attenuation, cone }),
        );
    }

    /// The forward pass reads instances as vertex attributes: their offsets are the struct's.
    #[test]
    fn the_instance_attributes_cover_the_instance_struct() {
        let (binding, stride, attrs) = with_instances(MeshVertex::layout()).instance_buffer.unwrap();
        assert_eq!((binding, stride as usize), (INSTANCE_BINDING, std::mem::size_of::<InstanceData>()));
        let rows = std::mem::offset_of!(InstanceData, rows) as u32;
        let offsets: Vec<u32> = attrs.iter().map(|a| a.offset).collect();
        assert_eq!(offsets, vec![rows, rows + 16, rows + 32, std::mem::offset_of!(InstanceData, info) as u32]);
        assert_eq!(attrs.iter().map(|a| a.location).collect::<Vec<_>>(), vec![8, 9, 10, 11]);
    }

    #[test]
    fn a_layout_that_differs_is_reported() {
        let layout = struct_layout(ForwardFrag::default().shader().spirv(), "Light").unwrap();
        let (mut fields, size) = rust_fields!(LightData { position_kind, direction_shadow, color, attenuation, cone });
        fields.swap(0, 1);
        assert!(layout.check("Light", &fields, size).unwrap_err().contains("differ"));
        let (fields, _) = rust_fields!(LightData { position_kind, direction_shadow, color, attenuation, cone });
        assert!(layout.check("Light", &fields, 96).unwrap_err().contains("96 in Rust"));
        assert!(struct_layout(ForwardFrag::default().shader().spirv(), "NoSuchStruct").unwrap_err().contains("no struct"));
    }
}
