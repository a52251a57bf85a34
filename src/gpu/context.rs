//! The Vulkan context: instance, device, queue and allocator, owned or borrowed.

use std::ffi::CStr;
use std::mem::ManuallyDrop;
use std::sync::{Arc, Mutex, MutexGuard};

use ash::vk;
use gpu_allocator::vulkan::{Allocator, AllocatorCreateDesc};

use super::debug::{self, DebugUtils, MessageLog};
use crate::util::error::{Error, Result, VkResultExt};

const VALIDATION_LAYER: &CStr = c"VK_LAYER_KHRONOS_validation";

/// Environment variable that picks the device: a substring of its name.
pub const DEVICE_ENV: &str = "RPTAM_DEVICE";
/// Environment variable that turns the validation layer on (`1`) or off (`0`).
pub const VALIDATION_ENV: &str = "RPTAM_VALIDATION";

/// What rptam needs from a device, beyond Vulkan 1.3 itself. A host engine that
/// hands in its own device ([`Context::from_raw`]) must have enabled these.
pub struct Requirements;

impl Requirements {
    /// The lowest Vulkan API version rptam runs on.
    pub const API_VERSION: u32 = vk::API_VERSION_1_3;

    /// Device extensions rptam needs: push descriptors, so that passes bind their
    /// resources at record time without allocating descriptor sets.
    pub const DEVICE_EXTENSIONS: &'static [&'static CStr] = &[ash::khr::push_descriptor::NAME];

    /// The Vulkan 1.3 features rptam's passes use: dynamic rendering for the raster
    /// passes, synchronization2 for every barrier, and maintenance4 so that the
    /// baselines' fragment shaders may ignore vertex outputs they do not need.
    pub fn features13() -> vk::PhysicalDeviceVulkan13Features<'static> {
        vk::PhysicalDeviceVulkan13Features::default()
            .dynamic_rendering(true)
            .synchronization2(true)
            .maintenance4(true)
    }

    /// Checks a physical device; returns what it lacks (empty if it is usable)
    /// and the queue family to use.
    fn check(
        instance: &ash::Instance,
        physical: vk::PhysicalDevice,
        extra: &[&CStr],
    ) -> (Vec<String>, Option<u32>) {
        let mut missing = Vec::new();
        // SAFETY: `physical` was enumerated from `instance`.
        let props = unsafe { instance.get_physical_device_properties(physical) };
        if props.api_version < Self::API_VERSION {
            missing.push(format!(
                "Vulkan 1.3 (it offers {}.{})",
                vk::api_version_major(props.api_version),
                vk::api_version_minor(props.api_version)
            ));
            return (missing, None);
        }
        // SAFETY: as above.
        let available =
            unsafe { instance.enumerate_device_extension_properties(physical) }.unwrap_or_default();
        for wanted in Self::DEVICE_EXTENSIONS.iter().chain(extra) {
            if !available
                .iter()
                .any(|e| e.extension_name_as_c_str().is_ok_and(|n| n == *wanted))
            {
                missing.push(format!("the device extension {}", wanted.to_string_lossy()));
            }
        }
        let mut f13 = vk::PhysicalDeviceVulkan13Features::default();
        let mut f2 = vk::PhysicalDeviceFeatures2::default().push_next(&mut f13);
        // SAFETY: as above; the feature chain lives for the call.
        unsafe { instance.get_physical_device_features2(physical, &mut f2) };
        if f13.dynamic_rendering == vk::FALSE {
            missing.push("the dynamicRendering feature".into());
        }
        if f13.synchronization2 == vk::FALSE {
            missing.push("the synchronization2 feature".into());
        }
        if f13.maintenance4 == vk::FALSE {
            missing.push("the maintenance4 feature".into());
        }
        // SAFETY: as above.
        let families = unsafe { instance.get_physical_device_queue_family_properties(physical) };
        let wanted = vk::QueueFlags::GRAPHICS | vk::QueueFlags::COMPUTE;
        let family = families
            .iter()
            .position(|f| f.queue_flags.contains(wanted) && f.timestamp_valid_bits > 0)
            .map(|i| i as u32);
        if family.is_none() {
            missing.push("a graphics+compute queue with timestamp queries".into());
        }
        (missing, family)
    }
}

/// How to create an owning [`Context`].
#[derive(Clone, Debug)]
pub struct ContextDesc {
    /// Enable `VK_LAYER_KHRONOS_validation` with synchronization validation and
    /// collect its messages in [`Context::messages`].
    pub validation: bool,
    /// Pick the first device whose name contains this (case-insensitive); `None`
    /// takes the first device that meets the [`Requirements`].
    pub device: Option<String>,
    /// Extra instance extensions to enable if the loader offers them (for example
    /// the window-system surface extensions of a viewer); missing ones are skipped.
    pub optional_instance_extensions: Vec<&'static CStr>,
    /// Extra device extensions the device must have (for example the swapchain).
    pub device_extensions: Vec<&'static CStr>,
}

impl ContextDesc {
    /// Validation from `RPTAM_VALIDATION` (`1` = on), device from `RPTAM_DEVICE`.
    pub fn from_env() -> Self {
        Self {
            validation: std::env::var(VALIDATION_ENV).is_ok_and(|v| v == "1"),
            device: std::env::var(DEVICE_ENV).ok().filter(|s| !s.is_empty()),
            optional_instance_extensions: Vec::new(),
            device_extensions: Vec::new(),
        }
    }

    /// Validation on (with synchronization validation), device from `RPTAM_DEVICE`.
    pub fn validated() -> Self {
        Self {
            validation: true,
            ..Self::from_env()
        }
    }
}

/// Why the loader found no driver: the driver list chosen by the environment, when
/// one is, is the first suspect (a missing or empty manifest looks exactly like no
/// driver installed).
fn no_driver_message() -> String {
    let chosen: Vec<String> = ["VK_DRIVER_FILES", "VK_ICD_FILENAMES", "VK_ADD_DRIVER_FILES"]
        .iter()
        .filter_map(|var| {
            let v = std::env::var_os(var)?;
            (!v.is_empty()).then(|| format!("{var}={}", v.to_string_lossy()))
        })
        .collect();
    if chosen.is_empty() {
        "no Vulkan driver is installed (install mesa-vulkan-drivers for the CPU driver lavapipe)"
            .into()
    } else {
        format!(
            "no Vulkan driver could be loaded from {}: expected each listed file to exist and be a valid ICD manifest (JSON naming the driver library); unset the variable to use the installed drivers, or install mesa-vulkan-drivers for the CPU driver lavapipe",
            chosen.join(", ")
        )
    }
}

/// What the context knows about its device.
#[derive(Clone, Debug)]
pub struct DeviceInfo {
    /// The device name as the driver reports it.
    pub name: String,
    /// The driver's own description (for lavapipe: the Mesa and LLVM versions).
    pub driver: String,
    /// The driver's name (`VkPhysicalDeviceDriverProperties::driverName`, e.g.
    /// "llvmpipe").
    pub driver_name: String,
    /// The Vulkan version the device supports, as "major.minor.patch".
    pub api_version: String,
    /// Nanoseconds per timestamp tick.
    pub timestamp_period_ns: f64,
    /// Limits the passes check their parameters against.
    pub limits: vk::PhysicalDeviceLimits,
    /// The `occlusionQueryPrecise` feature is enabled: the headless renderer
    /// counts the fragments its hatching draw shades
    /// ([`crate::gpu::FragmentCounter`]). Enabled by [`Context::new`] where the
    /// device offers it; false for a borrowed device ([`Context::from_raw`]).
    pub precise_occlusion: bool,
}

/// The instance-level objects a context owns only when it created them.
struct OwnedInstance {
    entry: ash::Entry,
    messenger: Option<(ash::ext::debug_utils::Instance, vk::DebugUtilsMessengerEXT)>,
    enabled_extensions: Vec<&'static CStr>,
}

/// Instance, device, one queue and a memory allocator.
///
/// Made either by [`Context::new`] (owns everything, used by the CLI and the tests)
/// or by [`Context::from_raw`] (borrows a host engine's objects).
pub struct Context {
    instance: ash::Instance,
    physical: vk::PhysicalDevice,
    device: ash::Device,
    queue: vk::Queue,
    queue_family: u32,
    allocator: ManuallyDrop<Mutex<Allocator>>,
    debug: DebugUtils,
    push_descriptor: ash::khr::push_descriptor::Device,
    info: DeviceInfo,
    log: Arc<MessageLog>,
    owned: Option<OwnedInstance>,
}

impl Context {
    /// Loads Vulkan, creates an instance (with validation if asked), picks a device
    /// and creates it. Every failure says what is missing.
    pub fn new(desc: &ContextDesc) -> Result<Self> {
        // SAFETY: loading the system loader runs its initialisers; nothing else
        // in this process depends on the loader being absent.
        let entry = unsafe { ash::Entry::load() }.map_err(|e| Error::Loader(e.to_string()))?;
        let log = Arc::new(MessageLog::default());

        // SAFETY: plain queries with no preconditions.
        let layers = unsafe { entry.enumerate_instance_layer_properties() }
            .vk("vkEnumerateInstanceLayerProperties")?;
        let has_layer = layers
            .iter()
            .any(|l| l.layer_name_as_c_str().is_ok_and(|n| n == VALIDATION_LAYER));
        if desc.validation && !has_layer {
            return Err(Error::MissingValidationLayer);
        }
        // SAFETY: as above.
        let extensions = unsafe { entry.enumerate_instance_extension_properties(None) }
            .vk("vkEnumerateInstanceExtensionProperties")?;
        let has_debug_utils = extensions.iter().any(|e| {
            e.extension_name_as_c_str()
                .is_ok_and(|n| n == ash::ext::debug_utils::NAME)
        });

        let mut layer_names = Vec::new();
        let mut ext_names = Vec::new();
        if has_debug_utils {
            ext_names.push(ash::ext::debug_utils::NAME.as_ptr());
        }
        let offered = |name: &CStr| {
            extensions
                .iter()
                .any(|e| e.extension_name_as_c_str().is_ok_and(|n| n == name))
        };
        let mut enabled_optional = Vec::new();
        for &name in &desc.optional_instance_extensions {
            if offered(name) {
                ext_names.push(name.as_ptr());
                enabled_optional.push(name);
            }
        }
        if desc.validation {
            layer_names.push(VALIDATION_LAYER.as_ptr());
            ext_names.push(ash::ext::validation_features::NAME.as_ptr());
        }
        let app_name = c"rptam";
        let app = vk::ApplicationInfo::default()
            .application_name(app_name)
            .engine_name(app_name)
            .api_version(Requirements::API_VERSION);
        let enables = [vk::ValidationFeatureEnableEXT::SYNCHRONIZATION_VALIDATION];
        let mut validation_features =
            vk::ValidationFeaturesEXT::default().enabled_validation_features(&enables);
        // One for instance creation and destruction (chained into the instance
        // info), one for the messenger that covers everything in between.
        let messenger_info = || {
            vk::DebugUtilsMessengerCreateInfoEXT::default()
                .message_severity(debug::reported_severities())
                .message_type(debug::reported_types())
                .pfn_user_callback(Some(debug::messenger_callback))
                .user_data(Arc::as_ptr(&log) as *mut std::ffi::c_void)
        };
        let mut creation_messenger = messenger_info();
        let mut instance_info = vk::InstanceCreateInfo::default()
            .application_info(&app)
            .enabled_layer_names(&layer_names)
            .enabled_extension_names(&ext_names);
        if desc.validation {
            instance_info = instance_info
                .push_next(&mut validation_features)
                .push_next(&mut creation_messenger);
        }
        // SAFETY: every pointer in `instance_info` refers to locals alive for the call.
        let instance = unsafe { entry.create_instance(&instance_info, None) }.map_err(|r| {
            if r == vk::Result::ERROR_INCOMPATIBLE_DRIVER {
                Error::NoSuitableDevice(no_driver_message())
            } else {
                Error::Vk {
                    call: "vkCreateInstance",
                    result: r,
                }
            }
        })?;
        let messenger = if desc.validation && has_debug_utils {
            let utils = ash::ext::debug_utils::Instance::new(&entry, &instance);
            // SAFETY: `messenger_info` points at `log`, which the context keeps alive
            // until after the messenger is destroyed in Drop.
            match unsafe { utils.create_debug_utils_messenger(&messenger_info(), None) } {
                Ok(m) => Some((utils, m)),
                Err(result) => {
                    // SAFETY: nothing was created from the instance yet.
                    unsafe { instance.destroy_instance(None) };
                    return Err(Error::Vk {
                        call: "vkCreateDebugUtilsMessengerEXT",
                        result,
                    });
                }
            }
        } else {
            None
        };
        let owned = OwnedInstance {
            entry,
            messenger,
            enabled_extensions: enabled_optional,
        };

        match Self::create_device(&instance, desc) {
            Ok((physical, device, queue_family, precise)) => {
                // SAFETY: the queue family and index were used to create the device.
                let queue = unsafe { device.get_device_queue(queue_family, 0) };
                let debug_device =
                    has_debug_utils.then(|| ash::ext::debug_utils::Device::new(&instance, &device));
                // On failure `assemble` destroys the device and the instance itself.
                Self::assemble(
                    instance,
                    physical,
                    device,
                    queue_family,
                    queue,
                    debug_device,
                    log,
                    Some(owned),
                    precise,
                )
            }
            Err(e) => {
                destroy_instance(&instance, owned);
                Err(e)
            }
        }
    }

    fn create_device(
        instance: &ash::Instance,
        desc: &ContextDesc,
    ) -> Result<(vk::PhysicalDevice, ash::Device, u32, bool)> {
        // SAFETY: plain query on a live instance.
        let physicals =
            unsafe { instance.enumerate_physical_devices() }.vk("vkEnumeratePhysicalDevices")?;
        if physicals.is_empty() {
            return Err(Error::NoSuitableDevice(
                "the loader found no Vulkan device (install mesa-vulkan-drivers for the CPU driver lavapipe)".into(),
            ));
        }
        let filter = desc.device.as_ref().map(|s| s.to_lowercase());
        let mut report = Vec::new();
        for &physical in &physicals {
            // SAFETY: `physical` was enumerated from `instance`.
            let props = unsafe { instance.get_physical_device_properties(physical) };
            let name = device_name(&props);
            if let Some(f) = &filter {
                if !name.to_lowercase().contains(f) {
                    report.push(format!(
                        "{name}: name does not contain {} ({DEVICE_ENV} / --device)",
                        crate::util::error::quote(f)
                    ));
                    continue;
                }
            }
            let (missing, family) =
                Requirements::check(instance, physical, &desc.device_extensions);
            let Some(family) = family.filter(|_| missing.is_empty()) else {
                report.push(format!("{name}: lacks {}", missing.join(", ")));
                continue;
            };
            let priorities = [1.0];
            let queues = [vk::DeviceQueueCreateInfo::default()
                .queue_family_index(family)
                .queue_priorities(&priorities)];
            let mut f13 = Requirements::features13();
            let exts: Vec<_> = Requirements::DEVICE_EXTENSIONS
                .iter()
                .chain(&desc.device_extensions)
                .map(|e| e.as_ptr())
                .collect();
            // SAFETY: `physical` was enumerated from `instance`.
            let offered = unsafe { instance.get_physical_device_features(physical) };
            let precise = offered.occlusion_query_precise == vk::TRUE;
            let core = vk::PhysicalDeviceFeatures::default().occlusion_query_precise(precise);
            let info = vk::DeviceCreateInfo::default()
                .queue_create_infos(&queues)
                .enabled_extension_names(&exts)
                .enabled_features(&core)
                .push_next(&mut f13);
            // SAFETY: the device was checked for every feature enabled here.
            let device =
                unsafe { instance.create_device(physical, &info, None) }.vk("vkCreateDevice")?;
            return Ok((physical, device, family, precise));
        }
        Err(Error::NoSuitableDevice(report.join("; ")))
    }

    /// Borrows a host engine's Vulkan objects. rptam creates its own allocator on
    /// the device and never destroys the borrowed objects.
    ///
    /// # Safety
    /// - `instance` and `device` must be live, `physical` the device's physical device,
    ///   created with API version 1.3 or later and with [`Requirements::features13`]
    ///   and [`Requirements::DEVICE_EXTENSIONS`] enabled.
    /// - `queue` must belong to `queue_family` of `device` and support graphics and
    ///   compute; the caller synchronises access to it with its own submissions.
    /// - `debug_utils_enabled` may only be true if the instance enabled `VK_EXT_debug_utils`.
    /// - All of them must outlive the returned context.
    pub unsafe fn from_raw(
        entry: &ash::Entry,
        instance: ash::Instance,
        physical: vk::PhysicalDevice,
        device: ash::Device,
        queue_family: u32,
        queue: vk::Queue,
        debug_utils_enabled: bool,
    ) -> Result<Self> {
        let _ = entry; // Only the instance's function table is needed; kept for symmetry with `new`.
        let (missing, _) = Requirements::check(&instance, physical, &[]);
        if !missing.is_empty() {
            return Err(Error::NoSuitableDevice(format!(
                "the host's device lacks {}",
                missing.join(", ")
            )));
        }
        let debug_device =
            debug_utils_enabled.then(|| ash::ext::debug_utils::Device::new(&instance, &device));
        Self::assemble(
            instance,
            physical,
            device,
            queue_family,
            queue,
            debug_device,
            Arc::new(MessageLog::default()),
            None,
            false,
        )
    }

    #[allow(clippy::too_many_arguments)]
    fn assemble(
        instance: ash::Instance,
        physical: vk::PhysicalDevice,
        device: ash::Device,
        queue_family: u32,
        queue: vk::Queue,
        debug_device: Option<ash::ext::debug_utils::Device>,
        log: Arc<MessageLog>,
        owned: Option<OwnedInstance>,
        precise_occlusion: bool,
    ) -> Result<Self> {
        let allocator = Allocator::new(&AllocatorCreateDesc {
            instance: instance.clone(),
            device: device.clone(),
            physical_device: physical,
            debug_settings: Default::default(),
            buffer_device_address: false,
            allocation_sizes: Default::default(),
        });
        let allocator = match allocator {
            Ok(a) => a,
            Err(source) => {
                if let Some(owned) = owned {
                    // SAFETY: the device was created by `new` and nothing uses it yet.
                    unsafe { device.destroy_device(None) };
                    destroy_instance(&instance, owned);
                }
                return Err(Error::Allocation {
                    what: "the allocator".into(),
                    source,
                });
            }
        };
        // SAFETY: `physical` belongs to `instance`.
        let props = unsafe { instance.get_physical_device_properties(physical) };
        let mut driver = vk::PhysicalDeviceDriverProperties::default();
        let mut props2 = vk::PhysicalDeviceProperties2::default().push_next(&mut driver);
        // SAFETY: as above; the chain lives for the call.
        unsafe { instance.get_physical_device_properties2(physical, &mut props2) };
        let info = DeviceInfo {
            name: device_name(&props),
            driver: driver
                .driver_info_as_c_str()
                .map(|s| s.to_string_lossy().into_owned())
                .unwrap_or_default(),
            driver_name: driver
                .driver_name_as_c_str()
                .map(|s| s.to_string_lossy().into_owned())
                .unwrap_or_default(),
            api_version: format!(
                "{}.{}.{}",
                vk::api_version_major(props.api_version),
                vk::api_version_minor(props.api_version),
                vk::api_version_patch(props.api_version)
            ),
            timestamp_period_ns: f64::from(props.limits.timestamp_period),
            limits: props.limits,
            precise_occlusion,
        };
        let push_descriptor = ash::khr::push_descriptor::Device::new(&instance, &device);
        Ok(Self {
            push_descriptor,
            instance,
            physical,
            device,
            queue,
            queue_family,
            allocator: ManuallyDrop::new(Mutex::new(allocator)),
            debug: DebugUtils::new(debug_device),
            info,
            log,
            owned,
        })
    }

    /// The instance's function table.
    pub fn instance(&self) -> &ash::Instance {
        &self.instance
    }
    /// The physical device.
    pub fn physical_device(&self) -> vk::PhysicalDevice {
        self.physical
    }
    /// The device's function table.
    pub fn device(&self) -> &ash::Device {
        &self.device
    }
    /// The queue rptam's own submissions use.
    pub fn queue(&self) -> vk::Queue {
        self.queue
    }
    /// The queue's family.
    pub fn queue_family(&self) -> u32 {
        self.queue_family
    }
    /// Device name, driver and limits.
    pub fn info(&self) -> &DeviceInfo {
        &self.info
    }
    /// The loader entry points (owning contexts only).
    pub fn entry(&self) -> Option<&ash::Entry> {
        self.owned.as_ref().map(|o| &o.entry)
    }

    /// Whether an optional instance extension of [`ContextDesc`] was enabled.
    pub fn instance_extension_enabled(&self, name: &CStr) -> bool {
        self.owned
            .as_ref()
            .is_some_and(|o| o.enabled_extensions.contains(&name))
    }

    /// The push-descriptor entry points.
    pub fn push_descriptor(&self) -> &ash::khr::push_descriptor::Device {
        &self.push_descriptor
    }
    /// Object names and labels.
    pub fn debug(&self) -> &DebugUtils {
        &self.debug
    }
    /// The validation messages of this context (always empty without validation
    /// or for a borrowed context).
    pub fn messages(&self) -> &MessageLog {
        &self.log
    }
    /// Fails with [`Error::Validation`] if any message was reported; clears the log.
    pub fn check_validation(&self) -> Result<()> {
        let messages = self.log.take();
        match messages.first() {
            None => Ok(()),
            Some(first) => Err(Error::Validation {
                count: messages.len(),
                first: first.clone(),
            }),
        }
    }
    /// The memory allocator.
    pub fn allocator(&self) -> MutexGuard<'_, Allocator> {
        self.allocator.lock().unwrap_or_else(|e| e.into_inner())
    }
    /// Waits until the device is idle (for teardown and tests, never a hot path).
    pub fn wait_idle(&self) -> Result<()> {
        // SAFETY: the device is live; callers do not record concurrently.
        unsafe { self.device.device_wait_idle() }.vk("vkDeviceWaitIdle")
    }
}

impl Drop for Context {
    fn drop(&mut self) {
        // SAFETY: the allocator is dropped exactly once, here, before the device;
        // for an owning context the device and instance are destroyed after all
        // work has finished, in reverse order of creation.
        unsafe {
            let _ = self.device.device_wait_idle();
            ManuallyDrop::drop(&mut self.allocator);
            if let Some(owned) = self.owned.take() {
                self.device.destroy_device(None);
                destroy_instance(&self.instance, owned);
            }
        }
    }
}

fn destroy_instance(instance: &ash::Instance, owned: OwnedInstance) {
    // SAFETY: called once per owned instance after every child object is gone;
    // the messenger is destroyed before the instance that made it.
    unsafe {
        if let Some((utils, messenger)) = owned.messenger {
            utils.destroy_debug_utils_messenger(messenger, None);
        }
        instance.destroy_instance(None);
    }
}

fn device_name(props: &vk::PhysicalDeviceProperties) -> String {
    props
        .device_name_as_c_str()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|_| "<unnamed device>".into())
}
