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

#[derive(Debug, Clone)]
pub struct ContextOptions {
    /// Enable VK_LAYER_KHRONOS_validation and count its messages.
    pub validation: bool,
    /// Device index or case-insensitive name fragment; `None` picks the best device.
    pub device: Option<String>,
    /// A Vulkan loader library to use instead of the system's `libvulkan.so.1`.
    pub loader: Option<PathBuf>,
}

impl Default for ContextOptions {
    /// Reads `ASHLAR_VALIDATION` and `ASHLAR_DEVICE`.
    fn default() -> Self {
        let validation =
            std::env::var(VALIDATION_ENV).map(|v| matches!(v.to_ascii_lowercase().as_str(), "1" | "true" | "on" | "yes")).unwrap_or(false);
        ContextOptions { validation, device: std::env::var(DEVICE_ENV).ok(), loader: None }
    }
}

impl ContextOptions {
    pub fn with_validation(mut self, on: bool) -> Self {
        self.validation = on;
        self
    }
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
        let device = Arc::new(Device::new(instance, options.device.as_deref())?);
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

    /// Waits until the device has finished all submitted work.
    pub fn wait_idle(&self) -> Result<()> {
        self.device.wait_idle()
    }
}

/// Every device the loader reports: whether Ashlar can use it, and its details.
pub fn list_devices() -> Result<Vec<(Candidate, DeviceInfo)>> {
    let instance = Instance::new(false, None)?;
    let found = device::candidates(&instance)?;
    Ok(found.into_iter().map(|(c, p)| (c, device::device_info(&instance.raw, p))).collect())
}
