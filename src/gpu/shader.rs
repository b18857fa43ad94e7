//! Shaders compiled from `shaders/` by build.rs, and their interfaces read from SPIR-V.
//!
//! Pipeline layouts are derived from reflection, and checked against what the Rust side
//! declares it will bind, so GLSL and Rust cannot drift apart silently.

use std::collections::BTreeMap;
use std::sync::Arc;

use ash::vk;

use super::device::Device;
use crate::error::{Error, Result, VkContext};

/// One compiled shader of `shaders/`, in one variant: an index into the table build.rs
/// generates. Shaders are named by its constants (`shader::MESH_VERT`) and variant types
/// (`ForwardFrag { shadows: true, ..Default::default() }.shader()`), never by strings.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct Shader(u16);

include!(concat!(env!("OUT_DIR"), "/shaders.rs"));

impl Shader {
    /// Its file name as build.rs wrote it (`forward.shadows.frag`), for messages and stats.
    pub fn name(self) -> &'static str {
        TABLE[self.0 as usize].0
    }

    pub fn spirv(self) -> &'static [u8] {
        TABLE[self.0 as usize].1
    }

    pub fn stage(self) -> vk::ShaderStageFlags {
        // build.rs compiles only these stages, so the name ends in one of them.
        match self.name().rsplit('.').next() {
            Some("vert") => vk::ShaderStageFlags::VERTEX,
            Some("frag") => vk::ShaderStageFlags::FRAGMENT,
            Some("tesc") => vk::ShaderStageFlags::TESSELLATION_CONTROL,
            Some("tese") => vk::ShaderStageFlags::TESSELLATION_EVALUATION,
            Some("geom") => vk::ShaderStageFlags::GEOMETRY,
            _ => vk::ShaderStageFlags::COMPUTE,
        }
    }

    /// Every compiled shader and variant.
    pub fn all() -> impl Iterator<Item = Shader> {
        (0..TABLE.len() as u16).map(Shader)
    }

    /// The shader of a file name, for tools that take names from a user.
    pub fn named(name: &str) -> Result<Shader> {
        Shader::all().find(|s| s.name() == name).ok_or_else(|| Error::UnknownShader(name.into()))
    }
}

impl std::fmt::Display for Shader {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// One descriptor binding, as the Rust side declares it or as a shader uses it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Binding {
    pub set: u32,
    pub binding: u32,
    pub kind: vk::DescriptorType,
    pub count: u32,
}

impl Binding {
    pub const fn uniform(set: u32, binding: u32) -> Self {
        Binding { set, binding, kind: vk::DescriptorType::UNIFORM_BUFFER, count: 1 }
    }
    pub const fn texture(set: u32, binding: u32) -> Self {
        Binding { set, binding, kind: vk::DescriptorType::COMBINED_IMAGE_SAMPLER, count: 1 }
    }
    pub const fn storage(set: u32, binding: u32) -> Self {
        Binding { set, binding, kind: vk::DescriptorType::STORAGE_BUFFER, count: 1 }
    }
}

/// What a set of shader stages needs from a pipeline layout.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Interface {
    /// By (set, binding): the binding and the stages that use it.
    pub bindings: BTreeMap<(u32, u32), (Binding, vk::ShaderStageFlags)>,
    /// Bytes of push constants, 0 when none, and the stages that use them.
    pub push_constant_size: u32,
    pub push_stages: vk::ShaderStageFlags,
}

fn reflect_error(shader: &str, e: impl std::fmt::Display) -> Error {
    Error::Reflection { shader: shader.into(), message: e.to_string() }
}

/// The interface of one embedded shader.
pub fn reflect(shader: Shader) -> Result<Interface> {
    reflect_spirv(shader.name(), shader.spirv(), shader.stage())
}

pub fn reflect_spirv(name: &str, code: &[u8], stage: vk::ShaderStageFlags) -> Result<Interface> {
    let r = rspirv_reflect::Reflection::new_from_spirv(code).map_err(|e| reflect_error(name, e))?;
    let mut out = Interface::default();
    for (set, bindings) in r.get_descriptor_sets().map_err(|e| reflect_error(name, e))? {
        for (binding, info) in bindings {
            let count = match info.binding_count {
                rspirv_reflect::BindingCount::One => 1,
                rspirv_reflect::BindingCount::StaticSized(n) => n as u32,
                rspirv_reflect::BindingCount::Unbounded => {
                    return Err(reflect_error(name, format!("set {set} binding {binding}: unbounded arrays are not supported")))
                }
            };
            let kind = vk::DescriptorType::from_raw(info.ty.0 as i32);
            out.bindings.insert((set, binding), (Binding { set, binding, kind, count }, stage));
        }
    }
    if let Some(pc) = r.get_push_constant_range().map_err(|e| reflect_error(name, e))? {
        out.push_constant_size = pc.offset + pc.size;
        out.push_stages = stage;
    }
    Ok(out)
}

/// Joins the interfaces of a pipeline's stages; a binding declared differently in two
/// stages is an error naming both.
pub fn merge(stages: &[(&str, Interface)]) -> Result<Interface> {
    let mut out = Interface::default();
    let mut owner: BTreeMap<(u32, u32), &str> = BTreeMap::new();
    for (name, iface) in stages {
        for (key, (b, st)) in &iface.bindings {
            match out.bindings.get_mut(key) {
                Some((seen, stages)) if seen == b => *stages |= *st,
                Some((seen, _)) => {
                    return Err(Error::LayoutMismatch(format!(
                        "set {} binding {} is {:?} x{} in {} but {:?} x{} in {name}",
                        b.set, b.binding, seen.kind, seen.count, owner[key], b.kind, b.count
                    )))
                }
                None => {
                    out.bindings.insert(*key, (*b, *st));
                    owner.insert(*key, name);
                }
            }
        }
        if iface.push_constant_size > 0 {
            out.push_constant_size = out.push_constant_size.max(iface.push_constant_size);
            out.push_stages |= iface.push_stages;
        }
    }
    Ok(out)
}

/// Checks that the Rust side binds exactly what the shaders use, with the same types, and
/// pushes constants of the size the shaders expect.
pub fn check(shaders: &str, iface: &Interface, expected: &[Binding], push_constant_size: u32) -> Result<()> {
    for e in expected {
        match iface.bindings.get(&(e.set, e.binding)) {
            None => {
                return Err(Error::LayoutMismatch(format!(
                    "Rust binds {:?} at set {} binding {}, which shaders {shaders} do not declare",
                    e.kind, e.set, e.binding
                )))
            }
            Some((b, _)) if b.kind != e.kind || b.count != e.count => {
                return Err(Error::LayoutMismatch(format!(
                    "set {} binding {}: shaders {shaders} declare {:?} x{}, Rust binds {:?} x{}",
                    e.set, e.binding, b.kind, b.count, e.kind, e.count
                )))
            }
            Some(_) => {}
        }
    }
    for (b, _) in iface.bindings.values() {
        if !expected.iter().any(|e| e.set == b.set && e.binding == b.binding) {
            return Err(Error::LayoutMismatch(format!(
                "shaders {shaders} declare {:?} at set {} binding {}, which Rust never binds",
                b.kind, b.set, b.binding
            )));
        }
    }
    if iface.push_constant_size != push_constant_size {
        return Err(Error::LayoutMismatch(format!(
            "shaders {shaders} expect {} bytes of push constants, Rust pushes {push_constant_size}",
            iface.push_constant_size
        )));
    }
    Ok(())
}

/// A shader module, alive only while pipelines are created from it.
pub(crate) struct ShaderModule {
    pub(crate) raw: vk::ShaderModule,
    device: Arc<Device>,
}

impl ShaderModule {
    pub(crate) fn new(device: &Arc<Device>, shader: Shader) -> Result<ShaderModule> {
        let name = shader.name();
        let words = ash::util::read_spv(&mut std::io::Cursor::new(shader.spirv())).map_err(|e| reflect_error(name, e))?;
        let info = vk::ShaderModuleCreateInfo::default().code(&words);
        // SAFETY: the words are SPIR-V produced by shaderc at build time.
        let raw = unsafe { device.raw.create_shader_module(&info, None) }.vk("vkCreateShaderModule")?;
        device.set_name(raw, name);
        Ok(ShaderModule { raw, device: device.clone() })
    }
}

impl Drop for ShaderModule {
    fn drop(&mut self) {
        // SAFETY: modules may be destroyed once pipelines using them are created.
        unsafe { self.device.raw.destroy_shader_module(self.raw, None) };
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A variant value names the file build.rs compiled for it, and no two values one file.
    #[test]
    fn variant_types_name_their_compiled_files() {
        let frag = ForwardFrag { shadows: true, normal: true, env: true, ..Default::default() };
        assert_eq!(frag.shader().name(), "forward.shadows.normal.env.frag");
        assert_eq!(ForwardFrag::default().shader().name(), "forward.frag");
        assert_eq!(WhittedComp { accel: Accel::Grid, ..Default::default() }.shader().name(), "whitted.grid.comp");
        let path = PathComp { area: true, procedural: true, accel: Accel::Spheres, ..Default::default() };
        assert_eq!(path.shader().name(), "path.area.procedural.spheres.comp");
        assert_eq!(MESH_VERT.name(), "mesh.vert");
        assert_eq!(PathComp::default().shader().stage(), vk::ShaderStageFlags::COMPUTE);
        assert_eq!(PatchTese { procedural: true }.shader().stage(), vk::ShaderStageFlags::TESSELLATION_EVALUATION);
        // One member of a group at a time: no `spheres.grid` was compiled.
        assert!(Shader::all().all(|s| !s.name().contains("spheres.grid")));
        let mut names: Vec<&str> = Shader::all().map(Shader::name).collect();
        let count = names.len();
        names.sort();
        names.dedup();
        assert_eq!(names.len(), count);
        assert_eq!(Shader::all().filter(|s| s.name().starts_with("path.")).count(), 16 * 3);
    }
}
