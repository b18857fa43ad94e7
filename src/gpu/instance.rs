//! The Vulkan loader, the instance, and the validation messenger that lives as long as it.

use std::ffi::CStr;
use std::path::Path;
use std::sync::Arc;

use ash::vk;

use super::debug::{messenger_info, DebugReport};
use crate::error::{Error, Result, VkContext};

const VALIDATION_LAYER: &CStr = c"VK_LAYER_KHRONOS_validation";

pub(crate) struct Instance {
    /// Keeps the loader library mapped while the instance exists.
    _entry: ash::Entry,
    pub(crate) raw: ash::Instance,
    pub(crate) debug_utils: Option<ash::ext::debug_utils::Instance>,
    messenger: vk::DebugUtilsMessengerEXT,
    /// Referenced by the messenger's user-data pointer: must outlive `raw`.
    pub(crate) report: Arc<DebugReport>,
}

impl Instance {
    /// `loader`: a path to a Vulkan loader library; `None` loads the system's.
    pub(crate) fn new(validation: bool, loader: Option<&Path>) -> Result<Instance> {
        // SAFETY: loading a Vulkan loader library; ash checks the entry points it finds.
        let entry = match loader {
            None => unsafe { ash::Entry::load() },
            Some(path) => unsafe { ash::Entry::load_from(path) },
        }
        .map_err(|e| Error::NoLoader(e.to_string()))?;
        // SAFETY: a plain query on a loaded entry.
        let version = unsafe { entry.try_enumerate_instance_version() }.vk("vkEnumerateInstanceVersion")?.unwrap_or(vk::API_VERSION_1_0);
        if version < vk::API_VERSION_1_3 {
            return Err(Error::NoSuitableDevice(format!(
                "the Vulkan loader offers {}, Ashlar needs 1.3",
                super::conv::version_string(version)
            )));
        }

        // SAFETY: plain queries on a loaded entry.
        let layers = unsafe { entry.enumerate_instance_layer_properties() }.vk("vkEnumerateInstanceLayerProperties")?;
        let has_layer = layers.iter().any(|l| l.layer_name_as_c_str().is_ok_and(|n| n == VALIDATION_LAYER));
        if validation && !has_layer {
            return Err(Error::NoValidationLayer);
        }
        let exts = unsafe { entry.enumerate_instance_extension_properties(None) }.vk("vkEnumerateInstanceExtensionProperties")?;
        let has_debug_utils = exts.iter().any(|e| e.extension_name_as_c_str().is_ok_and(|n| n == ash::ext::debug_utils::NAME));
        if validation && !has_debug_utils {
            return Err(Error::NoSuitableDevice("the loader lacks VK_EXT_debug_utils, needed for validation".into()));
        }

        let report = Arc::new(DebugReport::default());
        let layer_names = if validation { vec![VALIDATION_LAYER.as_ptr()] } else { vec![] };
        // Debug utils also gives object names, useful in any tool that inspects Vulkan.
        let mut ext_names = if has_debug_utils { vec![ash::ext::debug_utils::NAME.as_ptr()] } else { vec![] };
        // With validation, synchronization validation too: a missing barrier is an error
        // like any other (the layer provides VK_EXT_validation_features).
        // SAFETY: a valid layer name; the loader is loaded.
        let layer_exts = if validation {
            unsafe { entry.enumerate_instance_extension_properties(Some(VALIDATION_LAYER)) }.vk("vkEnumerateInstanceExtensionProperties")?
        } else {
            Vec::new()
        };
        let has_features = layer_exts.iter().any(|e| e.extension_name_as_c_str().is_ok_and(|n| n == ash::ext::validation_features::NAME));
        if has_features {
            ext_names.push(ash::ext::validation_features::NAME.as_ptr());
        }
        let enables = [vk::ValidationFeatureEnableEXT::SYNCHRONIZATION_VALIDATION];
        let mut features = vk::ValidationFeaturesEXT::default().enabled_validation_features(&enables);
        let app = vk::ApplicationInfo::default().application_name(c"ashlar").engine_name(c"ashlar").api_version(vk::API_VERSION_1_3);
        let mut chained = messenger_info(&report);
        let mut info =
            vk::InstanceCreateInfo::default().application_info(&app).enabled_layer_names(&layer_names).enabled_extension_names(&ext_names);
        if validation {
            info = info.push_next(&mut chained);
        }
        if has_features {
            info = info.push_next(&mut features);
        }
        // SAFETY: every pointer in `info` refers to locals that outlive the call.
        let raw = match unsafe { entry.create_instance(&info, None) } {
            Ok(raw) => raw,
            // The loader found no driver manifest (ICD) at all.
            Err(vk::Result::ERROR_INCOMPATIBLE_DRIVER) => return Err(Error::NoDevice),
            Err(result) => return Err(Error::Vulkan { what: "vkCreateInstance", result }),
        };

        let debug_utils = has_debug_utils.then(|| ash::ext::debug_utils::Instance::new(&entry, &raw));
        let mut messenger = vk::DebugUtilsMessengerEXT::null();
        if let (true, Some(du)) = (validation, &debug_utils) {
            // SAFETY: the report outlives the messenger: both are dropped by Instance::drop.
            match unsafe { du.create_debug_utils_messenger(&messenger_info(&report), None) } {
                Ok(m) => messenger = m,
                Err(result) => {
                    // SAFETY: nothing else was created from this instance yet.
                    unsafe { raw.destroy_instance(None) };
                    return Err(Error::Vulkan { what: "vkCreateDebugUtilsMessengerEXT", result });
                }
            }
        }
        Ok(Instance { _entry: entry, raw, debug_utils, messenger, report })
    }
}

impl Drop for Instance {
    fn drop(&mut self) {
        // SAFETY: the device (which holds an Arc of this instance) is already destroyed.
        unsafe {
            if let Some(du) = &self.debug_utils {
                if self.messenger != vk::DebugUtilsMessengerEXT::null() {
                    du.destroy_debug_utils_messenger(self.messenger, None);
                }
            }
            self.raw.destroy_instance(None);
        }
    }
}
