//! Descriptor set layouts (built from reflected bindings), pools, and set updates.

use std::sync::Arc;

use ash::vk;

use super::buffer::Buffer;
use super::device::Device;
use super::image::Image;
use super::sampler::Sampler;
use super::shader::Binding;
use crate::error::{Error, Result, VkContext};

pub struct DescriptorSetLayout {
    pub(crate) raw: vk::DescriptorSetLayout,
    pub bindings: Vec<Binding>,
    device: Arc<Device>,
}

impl DescriptorSetLayout {
    pub fn new(device: &Arc<Device>, bindings: &[(Binding, vk::ShaderStageFlags)], name: &str) -> Result<Self> {
        let vk_bindings: Vec<_> = bindings
            .iter()
            .map(|(b, stages)| {
                vk::DescriptorSetLayoutBinding::default()
                    .binding(b.binding)
                    .descriptor_type(b.kind)
                    .descriptor_count(b.count)
                    .stage_flags(*stages)
            })
            .collect();
        let info = vk::DescriptorSetLayoutCreateInfo::default().bindings(&vk_bindings);
        // SAFETY: a valid create info on a live device.
        let raw = unsafe { device.raw.create_descriptor_set_layout(&info, None) }.vk("vkCreateDescriptorSetLayout")?;
        device.set_name(raw, name);
        Ok(DescriptorSetLayout { raw, bindings: bindings.iter().map(|(b, _)| *b).collect(), device: device.clone() })
    }
}

impl Drop for DescriptorSetLayout {
    fn drop(&mut self) {
        // SAFETY: pipelines and sets created from the layout keep no reference to it.
        unsafe { self.device.raw.destroy_descriptor_set_layout(self.raw, None) };
    }
}

/// What one binding of a set points at.
pub enum Resource<'a> {
    Uniform(&'a Buffer),
    Storage(&'a Buffer),
    Texture(&'a Image, &'a Sampler),
}

impl Resource<'_> {
    fn kind(&self) -> vk::DescriptorType {
        match self {
            Resource::Uniform(_) => vk::DescriptorType::UNIFORM_BUFFER,
            Resource::Storage(_) => vk::DescriptorType::STORAGE_BUFFER,
            Resource::Texture(..) => vk::DescriptorType::COMBINED_IMAGE_SAMPLER,
        }
    }
}

/// A pool sized for `count` sets of one layout, and those sets. The sets are freed with it.
pub struct DescriptorSets {
    pool: vk::DescriptorPool,
    pub(crate) sets: Vec<vk::DescriptorSet>,
    bindings: Vec<Binding>,
    device: Arc<Device>,
}

impl DescriptorSets {
    pub fn new(device: &Arc<Device>, layout: &DescriptorSetLayout, count: u32, name: &str) -> Result<Self> {
        let sizes: Vec<_> =
            layout.bindings.iter().map(|b| vk::DescriptorPoolSize { ty: b.kind, descriptor_count: b.count * count }).collect();
        let info = vk::DescriptorPoolCreateInfo::default().max_sets(count).pool_sizes(&sizes);
        // SAFETY: a valid create info on a live device.
        let pool = unsafe { device.raw.create_descriptor_pool(&info, None) }.vk("vkCreateDescriptorPool")?;
        let mut this = DescriptorSets { pool, sets: Vec::new(), bindings: layout.bindings.clone(), device: device.clone() };
        device.set_name(pool, &format!("{name} pool"));
        let layouts = vec![layout.raw; count as usize];
        let alloc = vk::DescriptorSetAllocateInfo::default().descriptor_pool(pool).set_layouts(&layouts);
        // SAFETY: the pool was sized for exactly these sets.
        this.sets = unsafe { device.raw.allocate_descriptor_sets(&alloc) }.vk("vkAllocateDescriptorSets")?;
        for (i, s) in this.sets.iter().enumerate() {
            device.set_name(*s, &format!("{name} set {i}"));
        }
        Ok(this)
    }

    /// Points bindings of set `index` at resources; a resource of the wrong kind for its
    /// binding is an error naming the binding.
    pub fn write(&self, index: usize, writes: &[(u32, Resource<'_>)]) -> Result<()> {
        let set = *self.sets.get(index).ok_or_else(|| Error::invalid("descriptor write", format!("no set {index}")))?;
        let mut buffer_infos = Vec::new();
        let mut image_infos = Vec::new();
        for (binding, res) in writes {
            let declared = self
                .bindings
                .iter()
                .find(|b| b.binding == *binding)
                .ok_or_else(|| Error::LayoutMismatch(format!("binding {binding} is not in the layout of this descriptor set")))?;
            if declared.kind != res.kind() {
                return Err(Error::LayoutMismatch(format!(
                    "binding {binding} is {:?} in the layout but was written with {:?}",
                    declared.kind,
                    res.kind()
                )));
            }
            match res {
                Resource::Uniform(b) | Resource::Storage(b) => {
                    buffer_infos.push((*binding, res.kind(), vk::DescriptorBufferInfo { buffer: b.raw, offset: 0, range: vk::WHOLE_SIZE }))
                }
                Resource::Texture(img, smp) => image_infos.push((
                    *binding,
                    vk::DescriptorImageInfo {
                        sampler: smp.raw,
                        image_view: img.view,
                        image_layout: vk::ImageLayout::SHADER_READ_ONLY_OPTIMAL,
                    },
                )),
            }
        }
        let mut vk_writes = Vec::new();
        for (binding, kind, info) in &buffer_infos {
            vk_writes.push(
                vk::WriteDescriptorSet::default()
                    .dst_set(set)
                    .dst_binding(*binding)
                    .descriptor_type(*kind)
                    .buffer_info(std::slice::from_ref(info)),
            );
        }
        for (binding, info) in &image_infos {
            vk_writes.push(
                vk::WriteDescriptorSet::default()
                    .dst_set(set)
                    .dst_binding(*binding)
                    .descriptor_type(vk::DescriptorType::COMBINED_IMAGE_SAMPLER)
                    .image_info(std::slice::from_ref(info)),
            );
        }
        // SAFETY: the set is not in use by pending GPU work (frames wait on their fences).
        unsafe { self.device.raw.update_descriptor_sets(&vk_writes, &[]) };
        Ok(())
    }

    pub fn raw(&self, index: usize) -> vk::DescriptorSet {
        // A null handle for a bad index is caught by validation rather than panicking here.
        self.sets.get(index).copied().unwrap_or_default()
    }
}

impl Drop for DescriptorSets {
    fn drop(&mut self) {
        // SAFETY: destroying the pool frees its sets; none is in use.
        unsafe { self.device.raw.destroy_descriptor_pool(self.pool, None) };
    }
}
