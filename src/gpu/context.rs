//! The `Context`: created once per program, shared by everything that renders.

use std::path::PathBuf;
use std::sync::Arc;
use std::time::{Duration, Instant};

use super::debug::DebugReport;
use super::device::{self, Candidate, Device, DeviceInfo};
use super::instance::Instance;
use crate::error::{Error, Result};

/// Environment variable that picks a device by index or name fragment.
pub const DEVICE_ENV: &str = "ASHLAR_DEVICE";
/// Environment variable that turns the validation layer on (`1`, `true`, `on`).
pub const VALIDATION_ENV: &str = "ASHLAR_VALIDATION";
/// Environment variable naming a folder for the on-disk pipeline cache.
pub const PIPELINE_CACHE_ENV: &str = "ASHLAR_PIPELINE_CACHE";
/// Environment variable capping the device memory a context holds (`512M`, `2G`, bytes).
pub const MEMORY_LIMIT_ENV: &str = "ASHLAR_DEVICE_MEMORY_LIMIT";

#[derive(Debug, Clone)]
pub struct ContextOptions {
    /// Enable VK_LAYER_KHRONOS_validation and count its messages.
    pub validation: bool,
    /// Device index or case-insensitive name fragment; `None` picks the best device.
    pub device: Option<String>,
    /// A Vulkan loader library to use instead of the system's `libvulkan.so.1`.
    pub loader: Option<PathBuf>,
    /// A folder to keep the pipeline cache in between runs (one file per device and driver
    /// version); `None` keeps it in memory only. Read from `ASHLAR_PIPELINE_CACHE`.
    pub pipeline_cache: Option<PathBuf>,
    /// The most device memory this context's buffers and images may hold at once, in bytes;
    /// beyond it an allocation fails with `Error::OutOfDeviceMemory` as it would on a full
    /// device. For sharing a GPU between processes and for testing out-of-memory paths. It
    /// bounds the allocations' bytes; the allocator takes memory from the device in blocks
    /// (up to 256 MiB), so the blocks held may exceed it by less than one block.
    /// `None` reads `ASHLAR_DEVICE_MEMORY_LIMIT` (no limit when it is unset).
    pub memory_limit: Option<u64>,
}

impl Default for ContextOptions {
    /// Reads `ASHLAR_VALIDATION`, `ASHLAR_DEVICE` and `ASHLAR_PIPELINE_CACHE`.
    fn default() -> Self {
        let validation =
            std::env::var(VALIDATION_ENV).map(|v| matches!(v.to_ascii_lowercase().as_str(), "1" | "true" | "on" | "yes")).unwrap_or(false);
        let pipeline_cache = std::env::var_os(PIPELINE_CACHE_ENV).filter(|v| !v.is_empty()).map(PathBuf::from);
        ContextOptions { validation, device: std::env::var(DEVICE_ENV).ok(), loader: None, pipeline_cache, memory_limit: None }
    }
}

impl ContextOptions {
    pub fn with_validation(mut self, on: bool) -> Self {
        self.validation = on;
        self
    }

    pub fn with_memory_limit(mut self, bytes: u64) -> Self {
        self.memory_limit = Some(bytes);
        self
    }

    /// Keeps the pipeline cache in `dir` between runs.
    pub fn with_pipeline_cache(mut self, dir: impl Into<PathBuf>) -> Self {
        self.pipeline_cache = Some(dir.into());
        self
    }
}

#[derive(Debug, Clone, PartialEq, Eq)]
pub struct PipelineCacheStatus {
    pub file: Option<PathBuf>,
    /// What was read from the file at start-up (0: none, or not valid for this device).
    pub loaded_bytes: usize,
    pub bytes: usize,
}

/// How long start-up took, by step.
#[derive(Debug, Clone, Copy, Default)]
pub struct StartupTimings {
    pub instance: Duration,
    pub device: Duration,
}

/// The Vulkan instance, device, queue and allocator. Cheap to clone; the device goes away
/// when the last clone and the last resource made from it are dropped.
#[derive(Clone)]
pub struct Context {
    pub(crate) device: Arc<Device>,
    report: Arc<DebugReport>,
    pub timings: StartupTimings,
}

impl Context {
    pub fn new(options: &ContextOptions) -> Result<Context> {
        let t0 = Instant::now();
        let instance = Arc::new(Instance::new(options.validation, options.loader.as_deref())?);
        let t1 = Instant::now();
        let report = instance.report.clone();
        let memory_limit = match options.memory_limit {
            Some(l) => Some(l),
            None => match std::env::var(MEMORY_LIMIT_ENV) {
                Ok(v) if !v.trim().is_empty() => Some(parse_bytes(&v).map_err(|p| Error::invalid(MEMORY_LIMIT_ENV, p))?),
                _ => None,
            },
        };
        let device = Arc::new(Device::new(instance, options.device.as_deref(), options.pipeline_cache.as_deref(), memory_limit)?);
        let timings = StartupTimings { instance: t1 - t0, device: t1.elapsed() };
        log::info!("ashlar: using {} ({:?}, Vulkan {})", device.info.name, device.info.kind, device.info.api_version);
        Ok(Context { device, report, timings })
    }

    pub fn info(&self) -> &DeviceInfo {
        &self.device.info
    }

    /// The validation layer's messages; stays readable after the context is dropped.
    pub fn report(&self) -> Arc<DebugReport> {
        self.report.clone()
    }

    pub fn device(&self) -> &Arc<Device> {
        &self.device
    }

    /// The pipeline cache every renderer of this context shares: its file when persisted,
    /// the bytes it was loaded with, and its size now.
    pub fn pipeline_cache(&self) -> Result<PipelineCacheStatus> {
        let (file, loaded_bytes, bytes) = self.device.pipeline_cache_status()?;
        Ok(PipelineCacheStatus { file, loaded_bytes, bytes })
    }

    /// Writes the pipeline cache to its file now (it is written anyway when the last clone
    /// of the context and its resources are gone); `None` when it is not persisted.
    pub fn save_pipeline_cache(&self) -> Result<Option<usize>> {
        self.device.save_pipeline_cache()
    }

    /// The cap on the device memory this context's buffers and images hold, if any.
    pub fn memory_limit(&self) -> Option<u64> {
        self.device.memory_limit()
    }

    /// Changes the cap (`None`: none), for a program that shares the device with other work
    /// as that work comes and goes. What is held already stays; a cap below it refuses every
    /// new allocation until enough is freed.
    pub fn set_memory_limit(&self, limit: Option<u64>) {
        self.device.set_memory_limit(limit)
    }

    /// Waits until the device has finished all submitted work.
    pub fn wait_idle(&self) -> Result<()> {
        self.device.wait_idle()
    }

    /// Device memory as the allocator holds it now: live allocations, their bytes, and the
    /// bytes of the memory blocks they are cut from (what the device has given out).
    pub fn device_memory(&self) -> DeviceMemory {
        let r = self.device.allocator().generate_report();
        DeviceMemory { allocations: r.allocations.len(), allocated_bytes: r.total_allocated_bytes, block_bytes: r.total_capacity_bytes }
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct DeviceMemory {
    pub allocations: usize,
    pub allocated_bytes: u64,
    pub block_bytes: u64,
}

/// A byte count as people write one: `1048576`, `512K`, `64M`, `2G` (powers of 1024;
/// `KiB`, `MB` and the like are read the same).
pub fn parse_bytes(text: &str) -> std::result::Result<u64, String> {
    let t = text.trim();
    let split = t.find(|c: char| !c.is_ascii_digit() && c != '.').unwrap_or(t.len());
    let (number, unit) = t.split_at(split);
    let shift = match unit.trim().to_ascii_lowercase().trim_end_matches('b').trim_end_matches('i') {
        "" => 0,
        "k" => 10,
        "m" => 20,
        "g" => 30,
        "t" => 40,
        u => return Err(format!("{text:?}: unknown unit {u:?} (give bytes, or K, M, G, T)")),
    };
    let value: f64 = number.parse().map_err(|_| format!("{text:?}: not a size (like 512M or 2G)"))?;
    let bytes = value * (1u64 << shift) as f64;
    if !(bytes >= 1.0 && bytes < u64::MAX as f64) {
        return Err(format!("{text:?}: a size must be at least 1 byte"));
    }
    Ok(bytes as u64)
}

/// Every device the loader reports: whether Ashlar can use it, and its details.
pub fn list_devices() -> Result<Vec<(Candidate, DeviceInfo)>> {
    let instance = Instance::new(false, None)?;
    let found = device::candidates(&instance)?;
    Ok(found.into_iter().map(|(c, p)| (c, device::device_info(&instance.raw, p))).collect())
}

#[cfg(test)]
mod tests {
    use super::parse_bytes;

    #[test]
    fn sizes_are_read_as_people_write_them() {
        assert_eq!(parse_bytes("1048576"), Ok(1 << 20));
        assert_eq!(parse_bytes("512K"), Ok(512 << 10));
        assert_eq!(parse_bytes("64M"), Ok(64 << 20));
        assert_eq!(parse_bytes("64MiB"), Ok(64 << 20));
        assert_eq!(parse_bytes(" 2g "), Ok(2 << 30));
        assert_eq!(parse_bytes("1.5G"), Ok(3 << 29));
        for bad in ["", "M", "12X", "-5M", "0", "0.1", "1e400", "nan"] {
            assert!(parse_bytes(bad).is_err(), "{bad:?} was read as a size");
        }
    }
}
