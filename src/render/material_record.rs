//! A material's GPU record: `MaterialRecord` in `shaders/include/material.glsl`, packed here
//! and unpacked there by `unpack_material` into the named fields every shader reads. The
//! pair is checked twice: member by member against the SPIR-V layout (the test below) and
//! for meaning, each field's value from a material through the packer and the shader's
//! unpacker and back (`unpacked_on_gpu`,
//! `tests/shading.rs::a_material_means_the_same_packed_and_unpacked`).

use bytemuck::{Pod, Zeroable};

use crate::error::Result;
use crate::gpu::{oneshot, shader, Context};
use crate::scene::{FilterMode, Material, TextureDesc};
use crate::shader_ids::{MATERIAL_DISPLACEMENT_LINEAR, MATERIAL_DOUBLE_SIDED, MATERIAL_FRESNEL};

/// `MaterialRecord`, std430: a vec3 and the float after it share 16 bytes.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Pod, Zeroable)]
pub struct MaterialRecord {
    pub diffuse: [f32; 3],
    pub opacity: f32,
    pub specular: [f32; 3],
    pub shininess: f32,
    pub ambient: [f32; 3],
    pub metallic: f32,
    pub emission: [f32; 3],
    pub roughness: f32,
    pub ward_alpha: [f32; 2],
    pub wrap: f32,
    pub flags: u32,
    pub diffuse_uv: [f32; 2],
    pub normal_uv: [f32; 2],
    pub bump_uv: [f32; 2],
    pub bump_scale: f32,
    pub normal_scale: f32,
    pub pattern_a: [f32; 3],
    pub pattern: u32,
    pub pattern_b: [f32; 3],
    pub pattern_scale: f32,
    pub pattern_octaves: u32,
    pub pattern_turbulence: f32,
    pub environment: u32,
    pub ior: f32,
    pub displacement_uv: [f32; 2],
    pub displacement_scale: f32,
    pub displacement_midlevel: f32,
    pub tessellation: f32,
    pub spare: [u32; 3],
}

const _: () = assert!(std::mem::size_of::<MaterialRecord>() == 192);

fn uv_scale(t: &Option<TextureDesc>) -> [f32; 2] {
    t.as_ref().map_or([1.0, 1.0], |t| t.scale)
}

impl MaterialRecord {
    /// The record of a checked material: the one place that says which lane holds what.
    pub fn pack(m: &Material) -> Self {
        let d = &m.desc;
        let flag = |on: bool, bit: u32| if on { bit } else { 0 };
        let linear_heights = d.displacement_map.as_ref().is_some_and(|t| t.mag_filter == FilterMode::Linear);
        let p = d.procedural.as_ref();
        MaterialRecord {
            diffuse: d.diffuse,
            opacity: d.opacity,
            specular: d.specular,
            shininess: d.shininess,
            ambient: m.ambient,
            metallic: d.metallic,
            emission: d.emission(),
            roughness: m.roughness,
            ward_alpha: [d.alpha_x, d.alpha_y],
            wrap: d.wrap,
            flags: flag(d.fresnel, MATERIAL_FRESNEL)
                | flag(d.double_sided, MATERIAL_DOUBLE_SIDED)
                | flag(linear_heights, MATERIAL_DISPLACEMENT_LINEAR),
            diffuse_uv: uv_scale(&d.diffuse_map),
            normal_uv: uv_scale(&d.normal_map),
            bump_uv: uv_scale(&d.bump_map),
            bump_scale: d.bump_scale,
            normal_scale: d.normal_scale,
            pattern_a: p.map_or([0.0; 3], |p| p.colors[0]),
            pattern: p.map_or(0, |p| p.kind.id()),
            pattern_b: p.map_or([0.0; 3], |p| p.colors[1]),
            pattern_scale: p.map_or(0.0, |p| p.scale),
            pattern_octaves: p.map_or(0, |p| p.octaves),
            pattern_turbulence: p.map_or(0.0, |p| p.turbulence),
            environment: d.environment.id(),
            ior: d.ior,
            displacement_uv: uv_scale(&d.displacement_map),
            displacement_scale: d.displacement_scale,
            displacement_midlevel: d.displacement_midlevel,
            tessellation: d.tessellation as f32,
            spare: [0; 3],
        }
    }
}

/// Floats `material_check.comp` writes per record.
const FIELD_FLOATS: usize = 64;

/// What the shaders' `unpack_material` makes of each record: `Material`'s fields in their
/// declared order as floats (bools 0 or 1, integers converted), run by `material_check.comp`.
pub fn unpacked_on_gpu(ctx: &Context, records: &[MaterialRecord]) -> Result<Vec<Vec<f32>>> {
    let n = records.len();
    let floats =
        oneshot::run(ctx, "material check", shader::MATERIAL_CHECK_COMP, bytemuck::cast_slice(records), n as u32, n * FIELD_FLOATS)?;
    Ok(floats.chunks_exact(FIELD_FLOATS).map(|c| c.to_vec()).collect())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::gpu::shader::{ForwardFrag, PathComp};
    use crate::gpu::struct_layout::{rust_fields, struct_layout};

    /// The record's members, by name, offset and size, in the SPIR-V of a rasterizer's and
    /// the path tracer's shaders and the check shader's.
    #[test]
    fn the_record_matches_its_spirv_layout() {
        let fields = || {
            rust_fields!(MaterialRecord {
                diffuse,
                opacity,
                specular,
                shininess,
                ambient,
                metallic,
                emission,
                roughness,
                ward_alpha,
                wrap,
                flags,
                diffuse_uv,
                normal_uv,
                bump_uv,
                bump_scale,
                normal_scale,
                pattern_a,
                pattern,
                pattern_b,
                pattern_scale,
                pattern_octaves,
                pattern_turbulence,
                environment,
                ior,
                displacement_uv,
                displacement_scale,
                displacement_midlevel,
                tessellation,
                spare,
            })
        };
        for s in [ForwardFrag::default().shader(), PathComp::default().shader(), shader::MATERIAL_CHECK_COMP] {
            let layout = struct_layout(s.spirv(), "MaterialRecord").unwrap_or_else(|e| panic!("{s}: {e}"));
            let (f, size) = fields();
            layout.check(&format!("MaterialRecord in {s}"), &f, size).unwrap_or_else(|e| panic!("{e}"));
        }
    }

    /// No shader reads the material table but through `material_at` (scene.glsl), and no
    /// shader reads a record's lanes: what they hold is said in material.glsl and `pack`.
    #[test]
    fn shaders_read_materials_only_unpacked() {
        let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("shaders");
        let mut files = Vec::new();
        for d in [dir.clone(), dir.join("include")] {
            for e in std::fs::read_dir(&d).unwrap() {
                let p = e.unwrap().path();
                if p.is_file() {
                    files.push(p);
                }
            }
        }
        assert!(files.len() > 30, "the shaders were found: {}", files.len());
        for p in files {
            let name = p.file_name().unwrap().to_string_lossy().to_string();
            let text = std::fs::read_to_string(&p).unwrap();
            if name != "scene.glsl" {
                assert!(!text.contains("b_materials"), "{name} reads the material table directly");
            }
            if !matches!(name.as_str(), "material.glsl" | "material_check.comp" | "scene.glsl") {
                assert!(!text.contains("MaterialRecord"), "{name} reads a material record, not its unpacked fields");
            }
        }
    }
}
