//! Shaders compiled from `shaders/` by build.rs, and their interfaces read from SPIR-V.
//!
//! Pipeline layouts are derived from reflection, and checked against what the Rust side
//! declares it will bind, so GLSL and Rust cannot drift apart silently.

use std::collections::BTreeMap;
use std::sync::Arc;

use ash::vk;

use super::device::Device;
use crate::error::{Error, Result, VkContext};

mod embedded {
    include!(concat!(env!("OUT_DIR"), "/shaders.rs"));
}

/// The SPIR-V of a shader, by its file name under `shaders/` (e.g. `"mesh.vert"`).
pub fn spirv(name: &str) -> Result<&'static [u8]> {
    embedded::ALL.iter().find(|(n, _)| *n == name).map(|(_, b)| *b).ok_or_else(|| Error::UnknownShader(name.into()))
}

/// The names of every embedded shader.
pub fn names() -> impl Iterator<Item = &'static str> {
    embedded::ALL.iter().map(|(n, _)| *n)
}

pub fn stage_of(name: &str) -> Result<vk::ShaderStageFlags> {
    let ext = name.rsplit('.').next().unwrap_or("");
    Ok(match ext {
        "vert" => vk::ShaderStageFlags::VERTEX,
        "frag" => vk::ShaderStageFlags::FRAGMENT,
        "comp" => vk::ShaderStageFlags::COMPUTE,
        "tesc" => vk::ShaderStageFlags::TESSELLATION_CONTROL,
        "tese" => vk::ShaderStageFlags::TESSELLATION_EVALUATION,
        "geom" => vk::ShaderStageFlags::GEOMETRY,
        _ => return Err(Error::UnknownShader(name.into())),
    })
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
pub fn reflect(name: &str) -> Result<Interface> {
    reflect_spirv(name, spirv(name)?, stage_of(name)?)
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
    pub(crate) fn new(device: &Arc<Device>, name: &str) -> Result<ShaderModule> {
        let code = spirv(name)?;
        let words = ash::util::read_spv(&mut std::io::Cursor::new(code)).map_err(|e| reflect_error(name, e))?;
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
