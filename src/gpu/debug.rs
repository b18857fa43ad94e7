//! The validation messenger: routes layer messages to `log` and counts them, so a test can
//! fail on any validation error (including leaks reported when the device is destroyed).

use std::ffi::{c_void, CStr};
use std::sync::atomic::{AtomicU32, Ordering};
use std::sync::Mutex;

use ash::vk;

/// What the validation layer said over a context's life. Kept alive by the instance and by
/// anyone who asked for it, so it can be read after the device and instance are gone.
#[derive(Debug, Default)]
pub struct DebugReport {
    errors: AtomicU32,
    /// Warnings not in `ALLOWED_WARNINGS`: a test fails on them as on errors.
    warnings: AtomicU32,
    messages: Mutex<Vec<String>>,
}

/// Validation warnings that are wrong for a device Ashlar runs on, each with the reason:
/// a message containing the pattern is logged at debug level and not counted, so it does not
/// fail a test. Every other warning does.
pub const ALLOWED_WARNINGS: &[(&str, &str)] = &[];

const KEPT_MESSAGES: usize = 64;

impl DebugReport {
    pub fn errors(&self) -> u32 {
        self.errors.load(Ordering::SeqCst)
    }
    /// Warnings that are not allow-listed.
    pub fn warnings(&self) -> u32 {
        self.warnings.load(Ordering::SeqCst)
    }
    /// The first error and warning messages (at most 64), for test failure output.
    pub fn messages(&self) -> Vec<String> {
        self.messages.lock().map(|m| m.clone()).unwrap_or_default()
    }

    fn record(&self, severity: vk::DebugUtilsMessageSeverityFlagsEXT, text: &str) {
        let label = if severity.contains(vk::DebugUtilsMessageSeverityFlagsEXT::ERROR) {
            self.errors.fetch_add(1, Ordering::SeqCst);
            log::error!("vulkan: {text}");
            "error"
        } else if severity.contains(vk::DebugUtilsMessageSeverityFlagsEXT::WARNING) {
            if let Some((_, why)) = ALLOWED_WARNINGS.iter().find(|(pattern, _)| text.contains(pattern)) {
                log::debug!("vulkan (allowed warning: {why}): {text}");
                return;
            }
            self.warnings.fetch_add(1, Ordering::SeqCst);
            log::warn!("vulkan: {text}");
            "warning"
        } else {
            log::debug!("vulkan: {text}");
            return;
        };
        if let Ok(mut kept) = self.messages.lock() {
            if kept.len() < KEPT_MESSAGES {
                kept.push(format!("{label}: {text}"));
            }
        }
    }
}

/// The messenger create info; chained into `VkInstanceCreateInfo` as well, so messages from
/// instance creation and destruction (where leaks are reported) are counted too.
pub(crate) fn messenger_info(report: &DebugReport) -> vk::DebugUtilsMessengerCreateInfoEXT<'static> {
    vk::DebugUtilsMessengerCreateInfoEXT::default()
        .message_severity(
            vk::DebugUtilsMessageSeverityFlagsEXT::ERROR
                | vk::DebugUtilsMessageSeverityFlagsEXT::WARNING
                | vk::DebugUtilsMessageSeverityFlagsEXT::INFO,
        )
        .message_type(
            vk::DebugUtilsMessageTypeFlagsEXT::GENERAL
                | vk::DebugUtilsMessageTypeFlagsEXT::VALIDATION
                | vk::DebugUtilsMessageTypeFlagsEXT::PERFORMANCE,
        )
        .pfn_user_callback(Some(callback))
        .user_data(report as *const DebugReport as *mut c_void)
}

unsafe extern "system" fn callback(
    severity: vk::DebugUtilsMessageSeverityFlagsEXT,
    _types: vk::DebugUtilsMessageTypeFlagsEXT,
    data: *const vk::DebugUtilsMessengerCallbackDataEXT<'_>,
    user: *mut c_void,
) -> vk::Bool32 {
    // SAFETY: the layer passes valid callback data for the duration of the call, and `user`
    // points at the DebugReport that the instance keeps alive until after vkDestroyInstance.
    unsafe {
        if user.is_null() || data.is_null() {
            return vk::FALSE;
        }
        let report = &*(user as *const DebugReport);
        let msg = (*data).p_message;
        let text = if msg.is_null() { "(no message)".into() } else { CStr::from_ptr(msg).to_string_lossy() };
        report.record(severity, &text);
    }
    vk::FALSE
}
