//! The `Context`: created once per program, shared by everything that renders.

use std::path::PathBuf;
use std::sync::Arc;
use std::time::{Duration, Instant};

use super::debug::DebugReport;
use super::device::{self, Candidate, Device, DeviceInfo};
use super::instance::Instance;
use crate::error::Result;

/// Environment variable that picks a device by index or name fragment.
pub const DEVICE_ENV: &str = "ASHLAR_DEVICE";
/// Environment variable that turns the validation layer on (`1`, `true`, `on`).
pub const VALIDATION_ENV: &str = "ASHLAR_VALIDATION";
/// Environment variable naming a folder for the on-disk pipeline cache.
pub const PIPELINE_CACHE_ENV: &str = "ASHLAR_PIPELINE_CACHE";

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
}

impl Default for ContextOptions {
    /// Reads `ASHLAR_VALIDATION`, `ASHLAR_DEVICE` and `ASHLAR_PIPELINE_CACHE`.
    fn default() -> Self {
        let validation =
            std::env::var(VALIDATION_ENV).map(|v| matches!(v.to_ascii_lowercase().as_str(), "1" | "true" | "on" | "yes")).unwrap_or(false);
        let pipeline_cache = std::env::var_os(PIPELINE_CACHE_ENV).filter(|v| !v.is_empty()).map(PathBuf::from);
        ContextOptions { validation, device: std::env::var(DEVICE_ENV).ok(), loader: None, pipeline_cache }
    }
}

impl ContextOptions {
    pub fn with_validation(mut self, on: bool) -> Self {
        self.validation = on;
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
        let device = Arc::new(Device::new(instance, options.device.as_deref(), options.pipeline_cache.as_deref())?);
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

/// Every device the loader reports: whether Ashlar can use it, and its details.
pub fn list_devices() -> Result<Vec<(Candidate, DeviceInfo)>> {
    let instance = Instance::new(false, None)?;
    let found = device::candidates(&instance)?;
    Ok(found.into_iter().map(|(c, p)| (c, device::device_info(&instance.raw, p))).collect())
}
