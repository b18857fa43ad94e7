//! One `VkPipelineCache` per device, shared by every pipeline of every renderer made from
//! the context; optionally loaded from and saved to a folder, in a file named by the
//! device's pipeline-cache UUID and driver version so that another driver never reads it.

use std::path::{Path, PathBuf};

use ash::vk;

use crate::error::{Result, VkContext};

/// The file a device's cache lives in, under `dir`.
pub fn file_for(dir: &Path, props: &vk::PhysicalDeviceProperties) -> PathBuf {
    let uuid: String = props.pipeline_cache_uuid.iter().map(|b| format!("{b:02x}")).collect();
    dir.join(format!("ashlar-pipelines-{uuid}-{:08x}.bin", props.driver_version))
}

/// Whether `data` starts with the cache header (`VkPipelineCacheHeaderVersionOne`) of this
/// device: drivers check it too, but a file from elsewhere is dropped here, with a reason.
pub fn header_matches(data: &[u8], props: &vk::PhysicalDeviceProperties) -> std::result::Result<(), String> {
    let word = |i: usize| data.get(4 * i..4 * i + 4).map(|b| u32::from_le_bytes([b[0], b[1], b[2], b[3]]));
    let (Some(size), Some(version), Some(vendor), Some(device)) = (word(0), word(1), word(2), word(3)) else {
        return Err(format!("{} bytes is shorter than a cache header", data.len()));
    };
    if size < 32 || version != vk::PipelineCacheHeaderVersion::ONE.as_raw() as u32 {
        return Err(format!("header size {size}, version {version}: not a version-one cache header"));
    }
    if (vendor, device) != (props.vendor_id, props.device_id) {
        return Err(format!("made by vendor {vendor:#x} device {device:#x}, not {:#x} {:#x}", props.vendor_id, props.device_id));
    }
    if data.get(16..32) != Some(&props.pipeline_cache_uuid[..]) {
        return Err("its pipeline-cache UUID is another driver build's".into());
    }
    Ok(())
}

pub(crate) struct PipelineCache {
    pub raw: vk::PipelineCache,
    /// Where it is saved, when persisted.
    pub file: Option<PathBuf>,
    /// Bytes of cache data it started with (0 for a fresh cache).
    pub loaded_bytes: usize,
}

impl PipelineCache {
    /// A cache for `device`, seeded from `dir`'s file when there is a valid one.
    pub fn new(device: &ash::Device, props: &vk::PhysicalDeviceProperties, dir: Option<&Path>) -> Result<PipelineCache> {
        let file = dir.map(|d| file_for(d, props));
        let initial = match &file {
            Some(f) => match std::fs::read(f) {
                Ok(data) => match header_matches(&data, props) {
                    Ok(()) => data,
                    Err(why) => {
                        log::warn!("pipeline cache {}: not used ({why})", f.display());
                        Vec::new()
                    }
                },
                Err(e) if e.kind() == std::io::ErrorKind::NotFound => Vec::new(),
                Err(e) => {
                    log::warn!("pipeline cache {}: cannot read it ({e}); starting empty", f.display());
                    Vec::new()
                }
            },
            None => Vec::new(),
        };
        let info = vk::PipelineCacheCreateInfo::default().initial_data(&initial);
        // SAFETY: a live device; the initial data passed the header check (the driver checks again).
        let raw = unsafe { device.create_pipeline_cache(&info, None) }.vk("vkCreatePipelineCache")?;
        Ok(PipelineCache { raw, file, loaded_bytes: initial.len() })
    }

    /// The cache's current contents.
    pub fn data(&self, device: &ash::Device) -> Result<Vec<u8>> {
        // SAFETY: the cache belongs to this device; access is externally synchronized by
        // the caller (pipelines are not being created on it concurrently in `Device::drop`).
        unsafe { device.get_pipeline_cache_data(self.raw) }.vk("vkGetPipelineCacheData")
    }

    /// Writes the cache to its file, all or nothing; returns the bytes written.
    pub fn save(&self, device: &ash::Device) -> Result<Option<usize>> {
        let Some(file) = &self.file else { return Ok(None) };
        if let Some(dir) = file.parent() {
            std::fs::create_dir_all(dir).map_err(|cause| crate::error::Error::Write { path: dir.into(), cause })?;
        }
        let data = self.data(device)?;
        crate::files::write_file(file, &data)?;
        Ok(Some(data.len()))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn props() -> vk::PhysicalDeviceProperties {
        vk::PhysicalDeviceProperties {
            vendor_id: 0x10005,
            device_id: 7,
            driver_version: 0x0160_3006,
            pipeline_cache_uuid: *b"0123456789abcdef",
            ..Default::default()
        }
    }

    fn header(vendor: u32, device: u32, uuid: &[u8; 16]) -> Vec<u8> {
        let mut h = Vec::new();
        for w in [32u32, 1, vendor, device] {
            h.extend(w.to_le_bytes());
        }
        h.extend(uuid);
        h.extend([9u8; 40]);
        h
    }

    #[test]
    fn a_cache_file_is_named_by_uuid_and_driver_version() {
        let f = file_for(Path::new("/c"), &props());
        assert_eq!(f, Path::new("/c/ashlar-pipelines-30313233343536373839616263646566-01603006.bin"));
    }

    #[test]
    fn only_this_devices_header_is_accepted() {
        let p = props();
        assert_eq!(header_matches(&header(0x10005, 7, b"0123456789abcdef"), &p), Ok(()));
        assert!(header_matches(&header(0x10de, 7, b"0123456789abcdef"), &p).unwrap_err().contains("vendor"));
        assert!(header_matches(&header(0x10005, 7, b"0123456789abcdeX"), &p).unwrap_err().contains("UUID"));
        assert!(header_matches(&[1, 2, 3], &p).unwrap_err().contains("shorter"));
        let mut bad = header(0x10005, 7, b"0123456789abcdef");
        bad[4] = 2;
        assert!(header_matches(&bad, &p).unwrap_err().contains("version"));
    }
}
