//! The library's one error type. Every message names the input or limit at fault.

use std::path::PathBuf;

use ash::vk;

pub type Result<T, E = Error> = std::result::Result<T, E>;

#[derive(Debug, thiserror::Error)]
pub enum Error {
    #[error("no Vulkan loader could be loaded ({0}); install the Debian package libvulkan1")]
    NoLoader(String),
    #[error(
        "no Vulkan device found; install mesa-vulkan-drivers for lavapipe (Vulkan on the CPU) \
         or the driver for your GPU"
    )]
    NoDevice,
    #[error("no Vulkan device is usable by Ashlar: {0}")]
    NoSuitableDevice(String),
    #[error("ASHLAR_DEVICE={wanted:?} matches no usable device; devices: {available}")]
    DeviceNotFound { wanted: String, available: String },
    #[error(
        "the validation layer VK_LAYER_KHRONOS_validation is not installed; \
         install the Debian package vulkan-validationlayers"
    )]
    NoValidationLayer,
    #[error(
        "{what}: the GPU did not finish within {seconds} s; the work may still be running, so this renderer \
         refuses more until wait_idle() has waited it out"
    )]
    GpuTimeout { what: String, seconds: f64 },
    #[error("{what}: an earlier submission timed out and may still be running; call wait_idle() before more work")]
    GpuBusy { what: String },
    #[error("{what} failed: {result}")]
    Vulkan { what: &'static str, result: vk::Result },
    // The causes below are part of each message and deliberately not `#[source]`: a chain
    // printer (anyhow's `{:#}`) would say them twice.
    #[error("allocating GPU memory for {name}: {cause}")]
    Alloc { name: String, cause: gpu_allocator::AllocationError },
    #[error(
        "out of device memory: {what} needs {requested} bytes with {in_use} bytes in use, beyond {budget}; \
         free what is no longer needed or render smaller; smaller work goes on"
    )]
    OutOfDeviceMemory { what: String, requested: u64, in_use: u64, budget: String },
    #[error("{samples}x MSAA is not supported by {device} for {format}; supported sample counts: {supported:?}")]
    UnsupportedSamples { samples: u32, device: String, format: String, supported: Vec<u32> },
    #[error("image size {width}x{height} is beyond the device limit maxImageDimension2D = {limit}")]
    ImageTooLarge { width: u32, height: u32, limit: u32 },
    #[error("{what} needs {size} bytes, beyond the device limit {limit_name} = {limit}")]
    TooLarge { what: String, size: u64, limit_name: &'static str, limit: u64 },
    #[error("image size {width}x{height} is invalid: width and height must be at least 1")]
    ZeroSizedImage { width: u32, height: u32 },
    #[error("format {format} does not support {feature} on this device")]
    UnsupportedFormat { format: String, feature: &'static str },
    #[error("shader {0:?} is not among the shaders compiled from shaders/")]
    UnknownShader(String),
    #[error("reflecting SPIR-V of shader {shader}: {message}")]
    Reflection { shader: String, message: String },
    #[error("shader/layout mismatch: {0}")]
    LayoutMismatch(String),
    /// A problem in a scene: `file` is the scene file (or "scene" when built in code),
    /// `key` the path of the offending key, like `objects[3].material`.
    #[error("{file}: {key}: {problem}")]
    Scene { file: String, key: String, problem: String },
    #[error("{what}: {problem}")]
    InvalidArgument { what: String, problem: String },
    #[error("writing {}: {cause}", path.display())]
    Write { path: PathBuf, cause: std::io::Error },
    #[error("encoding {}: {cause}", path.display())]
    Encode { path: PathBuf, cause: image::ImageError },
}

/// What kind of failure an error is, for exit codes and a scheduler's retry policy: bad
/// input fails again wherever it runs; a device, driver or machine failure may not.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Failure {
    BadInput,
    Device,
}

impl Error {
    pub fn failure(&self) -> Failure {
        match self {
            Error::Scene { .. }
            | Error::InvalidArgument { .. }
            | Error::UnsupportedSamples { .. }
            | Error::ImageTooLarge { .. }
            | Error::TooLarge { .. }
            | Error::ZeroSizedImage { .. }
            | Error::UnsupportedFormat { .. }
            | Error::DeviceNotFound { .. }
            | Error::Encode { .. } => Failure::BadInput,
            // No device or loader here, a lost or busy device, memory, a full disk, and
            // shaders the build should have made: another try (or another machine) may pass.
            Error::NoLoader(_)
            | Error::NoDevice
            | Error::NoSuitableDevice(_)
            | Error::NoValidationLayer
            | Error::GpuTimeout { .. }
            | Error::GpuBusy { .. }
            | Error::Vulkan { .. }
            | Error::Alloc { .. }
            | Error::OutOfDeviceMemory { .. }
            | Error::UnknownShader(_)
            | Error::Reflection { .. }
            | Error::LayoutMismatch(_)
            | Error::Write { .. } => Failure::Device,
        }
    }

    /// Bad input or an impossible setting: `what` names the input, `problem` says what is
    /// wrong with it. The harness and embedding programs report their own inputs this way.
    pub fn invalid(what: impl Into<String>, problem: impl Into<String>) -> Self {
        Error::InvalidArgument { what: what.into(), problem: problem.into() }
    }
}

/// Attaches the name of the failed Vulkan call to a `vk::Result`.
pub(crate) trait VkContext<T> {
    fn vk(self, what: &'static str) -> Result<T>;
}

impl<T> VkContext<T> for std::result::Result<T, vk::Result> {
    fn vk(self, what: &'static str) -> Result<T> {
        self.map_err(|result| Error::Vulkan { what, result })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Printed as a chain (anyhow's `{:#}`, what the CLI prints), each cause appears once.
    #[test]
    fn each_cause_is_said_once() {
        let io = || std::io::Error::new(std::io::ErrorKind::IsADirectory, "Is a directory (os error 21)");
        let errors = [
            Error::Write { path: "out/x.png".into(), cause: io() },
            Error::Encode { path: "out/x.png".into(), cause: image::ImageError::IoError(io()) },
            Error::Alloc { name: "target colour".into(), cause: gpu_allocator::AllocationError::OutOfMemory },
        ];
        for e in errors {
            let chain = format!("{:#}", anyhow::Error::from(e));
            for cause in ["Is a directory (os error 21)", "Out of memory"] {
                assert!(chain.matches(cause).count() <= 1, "{chain}");
            }
            assert!(chain.contains("out/x.png") || chain.contains("target colour"), "{chain}");
        }
    }
}
