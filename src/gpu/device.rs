//! Physical device choice, the logical device, its queue and its memory allocator.
//!
//! Drop order: every resource holds an `Arc<Device>`, so the device outlives them all; the
//! device frees its allocator before `vkDestroyDevice`, and holds the instance, which is
//! destroyed last.

use std::ffi::CString;
use std::mem::ManuallyDrop;
use std::sync::{Arc, Mutex, MutexGuard};

use ash::vk;
use std::sync::atomic::{AtomicU64, Ordering};

use gpu_allocator::vulkan::{Allocation, AllocationCreateDesc, Allocator, AllocatorCreateDesc};
use gpu_allocator::AllocationError;

use super::conv;
use super::instance::Instance;
use super::pipeline_cache::PipelineCache;
use crate::error::{Error, Result, VkContext};

/// What a program may want to know about the chosen device.
#[derive(Debug, Clone)]
pub struct DeviceInfo {
    pub name: String,
    pub kind: DeviceKind,
    pub api_version: String,
    pub driver: String,
    /// VkPhysicalDeviceDriverProperties::driverID: decisions about a driver's behaviour
    /// are made on this, never on a name.
    pub driver_id: vk::DriverId,
    pub max_image_dimension_2d: u32,
    /// Sample counts usable for both colour and depth attachments.
    pub msaa_counts: Vec<u32>,
    /// 1.0 where anisotropic filtering is not available.
    pub max_anisotropy: f32,
    pub timestamp_period_ns: f32,
    pub tessellation: bool,
    /// maxTessellationGenerationLevel (0 without tessellation shaders).
    pub max_tessellation_level: u32,
    pub max_push_constants_size: u32,
    /// maxMemoryAllocationSize (Vulkan 1.1): no single buffer or image may need more.
    pub max_memory_allocation_size: u64,
    /// maxBufferSize (Vulkan 1.3).
    pub max_buffer_size: u64,
    /// maxStorageBufferRange and maxUniformBufferRange: what one descriptor may span.
    pub max_storage_buffer_range: u32,
    pub max_uniform_buffer_range: u32,
    /// Polygon modes other than fill (wireframe).
    pub fill_mode_non_solid: bool,
    /// Lines wider than one pixel (wideLines), and the widths allowed.
    pub wide_lines: bool,
    pub line_width_range: [f32; 2],
    /// VK_EXT_line_rasterization modes the device draws (enabled when present).
    pub line_modes: LineModes,
    /// The size of the largest device-local memory heap.
    pub device_local_bytes: u64,
}

/// The line rasterization modes of VK_EXT_line_rasterization a device offers.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct LineModes {
    pub rectangular: bool,
    pub bresenham: bool,
    pub smooth: bool,
}

impl LineModes {
    pub fn any(&self) -> bool {
        self.rectangular || self.bresenham || self.smooth
    }
}

/// Whether the device lists an extension.
fn has_extension(instance: &ash::Instance, physical: vk::PhysicalDevice, name: &std::ffi::CStr) -> bool {
    // SAFETY: a plain query on a valid physical device handle.
    let list = unsafe { instance.enumerate_device_extension_properties(physical) }.unwrap_or_default();
    list.iter().any(|e| e.extension_name_as_c_str().is_ok_and(|n| n == name))
}

fn line_modes(instance: &ash::Instance, physical: vk::PhysicalDevice) -> LineModes {
    if !has_extension(instance, physical, ash::ext::line_rasterization::NAME) {
        return LineModes::default();
    }
    let mut lines = vk::PhysicalDeviceLineRasterizationFeaturesEXT::default();
    let mut f2 = vk::PhysicalDeviceFeatures2::default().push_next(&mut lines);
    // SAFETY: the extension is present, so its feature structure may be chained.
    unsafe { instance.get_physical_device_features2(physical, &mut f2) };
    LineModes {
        rectangular: lines.rectangular_lines == vk::TRUE,
        bresenham: lines.bresenham_lines == vk::TRUE,
        smooth: lines.smooth_lines == vk::TRUE,
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub enum DeviceKind {
    Discrete,
    Integrated,
    Virtual,
    Cpu,
    Other,
}

impl DeviceKind {
    fn from_vk(t: vk::PhysicalDeviceType) -> Self {
        match t {
            vk::PhysicalDeviceType::DISCRETE_GPU => DeviceKind::Discrete,
            vk::PhysicalDeviceType::INTEGRATED_GPU => DeviceKind::Integrated,
            vk::PhysicalDeviceType::VIRTUAL_GPU => DeviceKind::Virtual,
            vk::PhysicalDeviceType::CPU => DeviceKind::Cpu,
            _ => DeviceKind::Other,
        }
    }
}

/// One physical device as seen before choosing: whether Ashlar can use it, and why not.
#[derive(Debug, Clone)]
pub struct Candidate {
    pub index: usize,
    pub name: String,
    pub kind: DeviceKind,
    pub unusable: Option<String>,
}

/// Picks a device: by `selector` (an index or a case-insensitive name fragment) when given,
/// else the first usable discrete, then integrated, then virtual, then CPU device.
pub fn choose_device(candidates: &[Candidate], selector: Option<&str>) -> Result<usize> {
    let list = || {
        candidates
            .iter()
            .map(|c| match &c.unusable {
                None => format!("[{}] {}", c.index, c.name),
                Some(why) => format!("[{}] {} (unusable: {why})", c.index, c.name),
            })
            .collect::<Vec<_>>()
            .join(", ")
    };
    if candidates.is_empty() {
        return Err(Error::NoDevice);
    }
    let usable = candidates.iter().filter(|c| c.unusable.is_none());
    if let Some(sel) = selector.map(str::trim).filter(|s| !s.is_empty()) {
        let wanted = sel.to_lowercase();
        let hit = match sel.parse::<usize>() {
            Ok(i) => usable.clone().find(|c| c.index == i),
            Err(_) => usable.clone().find(|c| c.name.to_lowercase().contains(&wanted)),
        };
        return hit.map(|c| c.index).ok_or_else(|| Error::DeviceNotFound { wanted: sel.into(), available: list() });
    }
    usable.min_by_key(|c| (c.kind, c.index)).map(|c| c.index).ok_or_else(|| Error::NoSuitableDevice(list()))
}

pub struct Device {
    pub(crate) raw: ash::Device,
    pub(crate) physical: vk::PhysicalDevice,
    pub(crate) queue_family: u32,
    queue: Mutex<vk::Queue>,
    allocator: ManuallyDrop<Mutex<Allocator>>,
    /// What the context may hold in device memory at once (`ContextOptions::memory_limit`;
    /// `u64::MAX`: no limit).
    memory_limit: AtomicU64,
    /// Bytes of the allocations live now; changed only with the allocator locked.
    memory_in_use: AtomicU64,
    debug_utils: Option<ash::ext::debug_utils::Device>,
    pub(crate) info: DeviceInfo,
    /// Shared by every pipeline made on this device; saved on drop when persisted.
    pipeline_cache: PipelineCache,
    /// Dropped after `Device::drop` has destroyed the device.
    pub(crate) instance: Arc<Instance>,
}

struct Probe {
    candidate: Candidate,
    physical: vk::PhysicalDevice,
    queue_family: Option<u32>,
}

fn probe(instance: &ash::Instance, index: usize, physical: vk::PhysicalDevice) -> Probe {
    // SAFETY: plain queries on a valid physical device handle.
    let (props, families, f13) = unsafe {
        let props = instance.get_physical_device_properties(physical);
        let families = instance.get_physical_device_queue_family_properties(physical);
        let mut f13 = vk::PhysicalDeviceVulkan13Features::default();
        let mut f2 = vk::PhysicalDeviceFeatures2::default().push_next(&mut f13);
        instance.get_physical_device_features2(physical, &mut f2);
        (props, families, (f13.dynamic_rendering, f13.synchronization2))
    };
    let name = props.device_name_as_c_str().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
    let wanted = vk::QueueFlags::GRAPHICS | vk::QueueFlags::COMPUTE;
    let queue_family = families.iter().position(|f| f.queue_flags.contains(wanted)).map(|i| i as u32);
    let unusable = if props.api_version < vk::API_VERSION_1_3 {
        Some(format!("Vulkan {} < 1.3", conv::version_string(props.api_version)))
    } else if f13.0 == vk::FALSE || f13.1 == vk::FALSE {
        Some("no dynamic rendering or synchronization2".into())
    } else if queue_family.is_none() {
        Some("no queue family with graphics and compute".into())
    } else {
        None
    };
    Probe { candidate: Candidate { index, name, kind: DeviceKind::from_vk(props.device_type), unusable }, physical, queue_family }
}

/// Every physical device the loader reports, with whether Ashlar can use it.
pub(crate) fn candidates(instance: &Instance) -> Result<Vec<(Candidate, vk::PhysicalDevice)>> {
    // SAFETY: a plain query on a valid instance.
    let physicals = unsafe { instance.raw.enumerate_physical_devices() }.vk("vkEnumeratePhysicalDevices")?;
    Ok(physicals
        .into_iter()
        .enumerate()
        .map(|(i, p)| {
            let pr = probe(&instance.raw, i, p);
            (pr.candidate, pr.physical)
        })
        .collect())
}

impl DeviceInfo {
    /// The loop iterations one shader invocation may run in all before the driver ends its
    /// loops early: llvmpipe's 65535; `None` where the driver has no such limit.
    pub fn invocation_loop_limit(&self) -> Option<u32> {
        (self.driver_id == vk::DriverId::MESA_LLVMPIPE).then_some(65_535)
    }
}

pub(crate) fn device_info(instance: &ash::Instance, physical: vk::PhysicalDevice) -> DeviceInfo {
    // SAFETY: plain queries on a valid physical device handle.
    let (props, features, driver) = unsafe {
        let mut driver = vk::PhysicalDeviceDriverProperties::default();
        let mut m3 = vk::PhysicalDeviceMaintenance3Properties::default();
        let mut m4 = vk::PhysicalDeviceMaintenance4Properties::default();
        let mut p2 = vk::PhysicalDeviceProperties2::default().push_next(&mut driver).push_next(&mut m3).push_next(&mut m4);
        instance.get_physical_device_properties2(physical, &mut p2);
        let props = p2.properties;
        let driver_name = driver.driver_info_as_c_str().map(|s| s.to_string_lossy().into_owned()).unwrap_or_default();
        let sizes = (m3.max_memory_allocation_size, m4.max_buffer_size);
        (props, instance.get_physical_device_features(physical), (driver_name, driver.driver_id, sizes))
    };
    let (driver, driver_id, (max_allocation, max_buffer)) = driver;
    // 0 is a device that did not fill the structure in: no limit known beyond the others.
    let known = |v: u64| if v == 0 { u64::MAX } else { v };
    let l = &props.limits;
    let counts = l.framebuffer_color_sample_counts & l.framebuffer_depth_sample_counts;
    DeviceInfo {
        name: props.device_name_as_c_str().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default(),
        kind: DeviceKind::from_vk(props.device_type),
        api_version: conv::version_string(props.api_version),
        driver,
        driver_id,
        max_image_dimension_2d: l.max_image_dimension2_d,
        msaa_counts: conv::sample_counts(counts),
        max_anisotropy: if features.sampler_anisotropy == vk::TRUE { l.max_sampler_anisotropy } else { 1.0 },
        timestamp_period_ns: l.timestamp_period,
        tessellation: features.tessellation_shader == vk::TRUE,
        max_tessellation_level: if features.tessellation_shader == vk::TRUE { l.max_tessellation_generation_level } else { 0 },
        max_push_constants_size: l.max_push_constants_size,
        max_memory_allocation_size: known(max_allocation),
        max_buffer_size: known(max_buffer),
        max_storage_buffer_range: l.max_storage_buffer_range,
        max_uniform_buffer_range: l.max_uniform_buffer_range,
        wide_lines: features.wide_lines == vk::TRUE,
        fill_mode_non_solid: features.fill_mode_non_solid == vk::TRUE,
        line_width_range: l.line_width_range,
        line_modes: line_modes(instance, physical),
        device_local_bytes: largest_local_heap(instance, physical),
    }
}

fn largest_local_heap(instance: &ash::Instance, physical: vk::PhysicalDevice) -> u64 {
    // SAFETY: a plain query on a valid physical device handle.
    let m = unsafe { instance.get_physical_device_memory_properties(physical) };
    m.memory_heaps[..m.memory_heap_count as usize]
        .iter()
        .filter(|h| h.flags.contains(vk::MemoryHeapFlags::DEVICE_LOCAL))
        .map(|h| h.size)
        .max()
        .unwrap_or(0)
}

impl Device {
    pub(crate) fn new(
        instance: Arc<Instance>,
        selector: Option<&str>,
        cache_dir: Option<&std::path::Path>,
        memory_limit: Option<u64>,
    ) -> Result<Device> {
        let found = candidates(&instance)?;
        let list: Vec<Candidate> = found.iter().map(|(c, _)| c.clone()).collect();
        let index = choose_device(&list, selector)?;
        let physical = found[index].1;
        let queue_family = probe(&instance.raw, index, physical).queue_family.ok_or(Error::NoDevice)?;
        let info = device_info(&instance.raw, physical);

        let priorities = [1.0f32];
        let queues = [vk::DeviceQueueCreateInfo::default().queue_family_index(queue_family).queue_priorities(&priorities)];
        // Optional core features are enabled when present; later passes ask `info` for them.
        let core = vk::PhysicalDeviceFeatures::default()
            .sampler_anisotropy(info.max_anisotropy > 1.0)
            .tessellation_shader(info.tessellation)
            .wide_lines(info.wide_lines)
            .fill_mode_non_solid(info.fill_mode_non_solid);
        // maintenance4 (required by 1.3) relaxes stage interface matching: a fragment shader may
        // ignore an output of the shared mesh vertex shader.
        let mut f13 = vk::PhysicalDeviceVulkan13Features::default().dynamic_rendering(true).synchronization2(true).maintenance4(true);
        let m = info.line_modes;
        let mut lines = vk::PhysicalDeviceLineRasterizationFeaturesEXT::default()
            .rectangular_lines(m.rectangular)
            .bresenham_lines(m.bresenham)
            .smooth_lines(m.smooth);
        let mut f2 = vk::PhysicalDeviceFeatures2::default().features(core).push_next(&mut f13);
        let extensions = [ash::ext::line_rasterization::NAME.as_ptr()];
        let mut create = vk::DeviceCreateInfo::default().queue_create_infos(&queues);
        if m.any() {
            f2 = f2.push_next(&mut lines);
            create = create.enabled_extension_names(&extensions);
        }
        let create = create.push_next(&mut f2);
        // SAFETY: the physical device belongs to this instance; `create` points at live locals.
        let raw = unsafe { instance.raw.create_device(physical, &create, None) }.vk("vkCreateDevice")?;
        // SAFETY: family and index 0 were requested above.
        let queue = unsafe { raw.get_device_queue(queue_family, 0) };

        let allocator = Allocator::new(&AllocatorCreateDesc {
            instance: instance.raw.clone(),
            device: raw.clone(),
            physical_device: physical,
            debug_settings: Default::default(),
            buffer_device_address: false,
            allocation_sizes: Default::default(),
        });
        let allocator = match allocator {
            Ok(a) => a,
            Err(source) => {
                // SAFETY: nothing was created from the device yet.
                unsafe { raw.destroy_device(None) };
                return Err(Error::Alloc { name: "the allocator".into(), cause: source });
            }
        };
        // SAFETY: a plain query on the chosen physical device.
        let props = unsafe { instance.raw.get_physical_device_properties(physical) };
        let pipeline_cache = match PipelineCache::new(&raw, &props, cache_dir) {
            Ok(c) => c,
            Err(e) => {
                drop(allocator);
                // SAFETY: the allocator is gone and nothing else was created from the device.
                unsafe { raw.destroy_device(None) };
                return Err(e);
            }
        };
        let debug_utils = instance.debug_utils.as_ref().map(|_| ash::ext::debug_utils::Device::new(&instance.raw, &raw));
        Ok(Device {
            pipeline_cache,
            raw,
            physical,
            queue_family,
            queue: Mutex::new(queue),
            allocator: ManuallyDrop::new(Mutex::new(allocator)),
            memory_limit: AtomicU64::new(memory_limit.unwrap_or(u64::MAX)),
            memory_in_use: AtomicU64::new(0),
            debug_utils,
            info,
            instance,
        })
    }

    pub fn info(&self) -> &DeviceInfo {
        &self.info
    }

    /// The raw `ash` device, for programs that record their own Vulkan commands.
    pub fn raw(&self) -> &ash::Device {
        &self.raw
    }

    /// Memory for one buffer or image, within the context's limit. Out of memory (the
    /// limit's or the device's) is `Error::OutOfDeviceMemory`, naming what asked and how
    /// much is in use; nothing is held after it, so smaller work can go on.
    pub(crate) fn allocate(&self, desc: &AllocationCreateDesc<'_>) -> Result<Allocation> {
        let mut allocator = self.allocator();
        let in_use = self.memory_in_use.load(Ordering::Relaxed);
        let requested = desc.requirements.size;
        let out_of_memory = |budget: String| Error::OutOfDeviceMemory { what: desc.name.into(), requested, in_use, budget };
        if let Some(limit) = self.memory_limit() {
            if in_use.saturating_add(requested) > limit {
                return Err(out_of_memory(format!(
                    "the memory limit of {limit} bytes (--memory-limit, ASHLAR_DEVICE_MEMORY_LIMIT, ContextOptions::memory_limit)"
                )));
            }
        }
        match allocator.allocate(desc) {
            Ok(a) => {
                self.memory_in_use.fetch_add(a.size(), Ordering::Relaxed);
                Ok(a)
            }
            Err(AllocationError::OutOfMemory) => {
                Err(out_of_memory(format!("the device's memory ({} bytes device-local)", self.info.device_local_bytes)))
            }
            Err(cause) => Err(Error::Alloc { name: desc.name.into(), cause }),
        }
    }

    /// Gives an allocation from `allocate` back.
    pub(crate) fn free(&self, allocation: Allocation, what: &str) {
        let mut allocator = self.allocator();
        let size = allocation.size();
        match allocator.free(allocation) {
            Ok(()) => {
                self.memory_in_use.fetch_sub(size, Ordering::Relaxed);
            }
            Err(e) => log::error!("freeing {what} memory: {e}"),
        }
    }

    pub fn memory_limit(&self) -> Option<u64> {
        Some(self.memory_limit.load(Ordering::Relaxed)).filter(|&l| l != u64::MAX)
    }

    pub(crate) fn set_memory_limit(&self, limit: Option<u64>) {
        // Under the allocator's lock, so that it changes between allocations, not during one.
        let _allocator = self.allocator();
        self.memory_limit.store(limit.unwrap_or(u64::MAX), Ordering::Relaxed);
    }

    pub(crate) fn allocator(&self) -> MutexGuard<'_, Allocator> {
        // A poisoned lock only means another thread panicked mid-allocation; the allocator's
        // own state is still consistent, so keep using it.
        self.allocator.lock().unwrap_or_else(|p| p.into_inner())
    }

    /// The queue, locked: Vulkan requires external synchronization of submissions.
    pub(crate) fn queue(&self) -> MutexGuard<'_, vk::Queue> {
        self.queue.lock().unwrap_or_else(|p| p.into_inner())
    }

    /// Gives a Vulkan object a debug name, shown in validation messages and GPU debuggers.
    pub(crate) fn set_name<H: vk::Handle>(&self, handle: H, name: &str) {
        let Some(du) = &self.debug_utils else { return };
        let Ok(cname) = CString::new(name.replace('\0', " ")) else { return };
        let info = vk::DebugUtilsObjectNameInfoEXT::default().object_handle(handle).object_name(&cname);
        // SAFETY: the handle is a live object of this device. Naming is best effort.
        let _ = unsafe { du.set_debug_utils_object_name(&info) };
    }

    pub(crate) fn format_properties(&self, format: vk::Format) -> vk::FormatProperties {
        // SAFETY: a plain query on the device's physical device.
        unsafe { self.instance.raw.get_physical_device_format_properties(self.physical, format) }
    }

    pub(crate) fn pipeline_cache(&self) -> vk::PipelineCache {
        self.pipeline_cache.raw
    }

    /// The cache file (when persisted), the bytes it started with, and its size now.
    pub(crate) fn pipeline_cache_status(&self) -> Result<(Option<std::path::PathBuf>, usize, usize)> {
        let now = self.pipeline_cache.data(&self.raw)?.len();
        Ok((self.pipeline_cache.file.clone(), self.pipeline_cache.loaded_bytes, now))
    }

    /// Writes the pipeline cache to its file now (it is also written when the device goes).
    pub(crate) fn save_pipeline_cache(&self) -> Result<Option<usize>> {
        self.pipeline_cache.save(&self.raw)
    }

    pub(crate) fn wait_idle(&self) -> Result<()> {
        let _queue = self.queue();
        // SAFETY: the queue lock keeps other submissions out while we wait.
        unsafe { self.raw.device_wait_idle() }.vk("vkDeviceWaitIdle")
    }
}

impl Drop for Device {
    fn drop(&mut self) {
        // SAFETY: every resource holds an Arc<Device>, so none is alive now. The allocator
        // frees its memory blocks while the device still exists, then the device goes.
        if let Err(e) = self.pipeline_cache.save(&self.raw) {
            log::warn!("the pipeline cache was not saved: {e}");
        }
        unsafe {
            let _ = self.raw.device_wait_idle();
            self.raw.destroy_pipeline_cache(self.pipeline_cache.raw, None);
            ManuallyDrop::drop(&mut self.allocator);
            self.raw.destroy_device(None);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn c(index: usize, name: &str, kind: DeviceKind, unusable: Option<&str>) -> Candidate {
        Candidate { index, name: name.into(), kind, unusable: unusable.map(Into::into) }
    }

    #[test]
    fn prefers_discrete_then_integrated_then_cpu() {
        let list = [
            c(0, "llvmpipe", DeviceKind::Cpu, None),
            c(1, "Intel UHD", DeviceKind::Integrated, None),
            c(2, "NVIDIA H100", DeviceKind::Discrete, None),
        ];
        assert_eq!(choose_device(&list, None).unwrap(), 2);
        assert_eq!(choose_device(&list[..2], None).unwrap(), 1);
        assert_eq!(choose_device(&list[..1], None).unwrap(), 0);
    }

    #[test]
    fn skips_unusable_devices() {
        let list = [c(0, "old gpu", DeviceKind::Discrete, Some("Vulkan 1.1 < 1.3")), c(1, "llvmpipe", DeviceKind::Cpu, None)];
        assert_eq!(choose_device(&list, None).unwrap(), 1);
        let err = choose_device(&list[..1], None).unwrap_err().to_string();
        assert!(err.contains("old gpu (unusable: Vulkan 1.1 < 1.3)"), "{err}");
    }

    #[test]
    fn selector_by_index_or_name() {
        let list = [c(0, "llvmpipe (LLVM 15)", DeviceKind::Cpu, None), c(1, "NVIDIA H100", DeviceKind::Discrete, None)];
        assert_eq!(choose_device(&list, Some("0")).unwrap(), 0);
        assert_eq!(choose_device(&list, Some("LLVMPIPE")).unwrap(), 0);
        assert_eq!(choose_device(&list, Some("h100")).unwrap(), 1);
        let err = choose_device(&list, Some("radeon")).unwrap_err().to_string();
        assert!(err.contains("ASHLAR_DEVICE=\"radeon\"") && err.contains("[1] NVIDIA H100"), "{err}");
        assert!(matches!(choose_device(&[], None), Err(Error::NoDevice)));
    }
}
