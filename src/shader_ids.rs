// Numbers that GLSL and Rust must agree on. build.rs includes this file and writes every
// constant of `GLSL` into the generated header `ids.glsl`, which the shaders include: no
// shader spells these numbers itself. Plain constants only, since build.rs compiles this
// file on its own.

// Shading models: the forward shaders' MODEL specialization constant.
pub const MODEL_UNLIT: u32 = 0;
pub const MODEL_FLAT: u32 = 1;
pub const MODEL_GOURAUD: u32 = 2;
pub const MODEL_PHONG: u32 = 3;
pub const MODEL_BLINN_PHONG: u32 = 4;
pub const MODEL_LAMBERT: u32 = 5;
pub const MODEL_WARD: u32 = 6;
pub const MODEL_WRAP: u32 = 7;
pub const MODEL_PBR: u32 = 8;

// Light kinds, in the light buffer's position_kind.w.
pub const LIGHT_DIRECTIONAL: u32 = 1;
pub const LIGHT_POINT: u32 = 2;
pub const LIGHT_SPOT: u32 = 3;

// Procedural textures, in the material's `pattern` (0: none).
pub const PROC_CHECKER: u32 = 1;
pub const PROC_NOISE: u32 = 2;
pub const PROC_MARBLE: u32 = 3;
pub const PROC_WOOD: u32 = 4;

// Environment mapping, in the material's `environment`.
pub const ENV_NONE: u32 = 0;
pub const ENV_REFLECT: u32 = 1;
pub const ENV_REFRACT: u32 = 2;
pub const ENV_FRESNEL: u32 = 3;

// Material flags, in the material record's `flags` (render/material_record.rs).
pub const MATERIAL_FRESNEL: u32 = 1;
pub const MATERIAL_DOUBLE_SIDED: u32 = 2;
pub const MATERIAL_DISPLACEMENT_LINEAR: u32 = 4;

// Ray tracing: the pixel filter and the Fresnel term (specialization constants 8 and 9).
pub const FILTER_BOX: u32 = 0;
pub const FILTER_GAUSSIAN: u32 = 1;
pub const FRESNEL_EXACT: u32 = 0;
pub const FRESNEL_SCHLICK: u32 = 1;
// Path tracing: how area lights are sampled (specialization constant 12).
pub const SAMPLING_MIS: u32 = 0;
pub const SAMPLING_BSDF: u32 = 1;
pub const SAMPLING_LIGHTS: u32 = 2;

// BSDF kinds of the global-illumination shaders (`bsdf.glsl`, `gi::bsdf::Bsdf::packed`).
pub const BSDF_LAMBERT: u32 = 0;
pub const BSDF_PHONG: u32 = 1;
pub const BSDF_BLINN_PHONG: u32 = 2;
pub const BSDF_WARD: u32 = 3;
pub const BSDF_GGX: u32 = 4;
pub const BSDF_MIRROR: u32 = 5;
pub const BSDF_DIELECTRIC: u32 = 6;

// Auto exposure's histogram (`exposure_histogram.comp`, `exposure.comp`): bins of 1/8 EV
// over log2 luminance -16..16, bin k centred on k/8 - 16 EV (bin = floor((log2 L + offset)
// x bins per EV + 1/2)). The workgroups are one bin an invocation, so the bin count is also
// their size (256).
pub const EXPOSURE_BINS: u32 = 256;
pub const EXPOSURE_BINS_PER_EV: u32 = 8;
pub const EXPOSURE_EV_OFFSET: u32 = 16;

/// Every constant above, by its GLSL name.
pub const GLSL: &[(&str, u32)] = &[
    ("MODEL_UNLIT", MODEL_UNLIT),
    ("MODEL_FLAT", MODEL_FLAT),
    ("MODEL_GOURAUD", MODEL_GOURAUD),
    ("MODEL_PHONG", MODEL_PHONG),
    ("MODEL_BLINN_PHONG", MODEL_BLINN_PHONG),
    ("MODEL_LAMBERT", MODEL_LAMBERT),
    ("MODEL_WARD", MODEL_WARD),
    ("MODEL_WRAP", MODEL_WRAP),
    ("MODEL_PBR", MODEL_PBR),
    ("LIGHT_DIRECTIONAL", LIGHT_DIRECTIONAL),
    ("LIGHT_POINT", LIGHT_POINT),
    ("LIGHT_SPOT", LIGHT_SPOT),
    ("PROC_CHECKER", PROC_CHECKER),
    ("PROC_NOISE", PROC_NOISE),
    ("PROC_MARBLE", PROC_MARBLE),
    ("PROC_WOOD", PROC_WOOD),
    ("ENV_NONE", ENV_NONE),
    ("ENV_REFLECT", ENV_REFLECT),
    ("ENV_REFRACT", ENV_REFRACT),
    ("ENV_FRESNEL", ENV_FRESNEL),
    ("MATERIAL_FRESNEL", MATERIAL_FRESNEL),
    ("MATERIAL_DOUBLE_SIDED", MATERIAL_DOUBLE_SIDED),
    ("MATERIAL_DISPLACEMENT_LINEAR", MATERIAL_DISPLACEMENT_LINEAR),
    ("FILTER_BOX", FILTER_BOX),
    ("FILTER_GAUSSIAN", FILTER_GAUSSIAN),
    ("FRESNEL_EXACT", FRESNEL_EXACT),
    ("FRESNEL_SCHLICK", FRESNEL_SCHLICK),
    ("SAMPLING_MIS", SAMPLING_MIS),
    ("SAMPLING_BSDF", SAMPLING_BSDF),
    ("SAMPLING_LIGHTS", SAMPLING_LIGHTS),
    ("BSDF_LAMBERT", BSDF_LAMBERT),
    ("BSDF_PHONG", BSDF_PHONG),
    ("BSDF_BLINN_PHONG", BSDF_BLINN_PHONG),
    ("BSDF_WARD", BSDF_WARD),
    ("BSDF_GGX", BSDF_GGX),
    ("BSDF_MIRROR", BSDF_MIRROR),
    ("BSDF_DIELECTRIC", BSDF_DIELECTRIC),
    ("EXPOSURE_BINS", EXPOSURE_BINS),
    ("EXPOSURE_BINS_PER_EV", EXPOSURE_BINS_PER_EV),
    ("EXPOSURE_EV_OFFSET", EXPOSURE_EV_OFFSET),
];

#[cfg(test)]
mod tests {
    use super::GLSL;
    use crate::scene::procedural::ProceduralKind;
    use crate::scene::{EnvironmentMode, ShadingModel};

    fn glsl(prefix: &str) -> Vec<(String, u32)> {
        GLSL.iter().filter(|(n, _)| n.starts_with(prefix)).map(|(n, v)| (n.to_string(), *v)).collect()
    }

    /// Each enum's values are the table's, one entry per variant and one variant per entry,
    /// the names matching (`BlinnPhong` is `MODEL_BLINN_PHONG`).
    #[test]
    fn every_enum_variant_has_its_glsl_constant_and_no_other() {
        let upper = |s: &str| s.to_ascii_uppercase();
        let models: Vec<(String, u32)> = ShadingModel::ALL.iter().map(|m| (format!("MODEL_{}", upper(m.name())), m.id())).collect();
        assert_eq!(models, glsl("MODEL_"));
        let kinds = [ProceduralKind::Checker, ProceduralKind::Noise, ProceduralKind::Marble, ProceduralKind::Wood];
        let procs: Vec<(String, u32)> = kinds.iter().map(|k| (format!("PROC_{}", upper(&format!("{k:?}"))), k.id())).collect();
        assert_eq!(procs, glsl("PROC_"));
        let modes = [EnvironmentMode::None, EnvironmentMode::Reflect, EnvironmentMode::Refract, EnvironmentMode::Fresnel];
        let envs: Vec<(String, u32)> = modes.iter().map(|m| (format!("ENV_{}", upper(&format!("{m:?}"))), m.id())).collect();
        assert_eq!(envs, glsl("ENV_"));
        let names: std::collections::HashSet<_> = GLSL.iter().map(|(n, _)| n).collect();
        assert_eq!(names.len(), GLSL.len(), "no name twice");
    }
}
