//! Debug utils: the validation message log, object names and command labels.

use std::ffi::{c_void, CStr, CString};
use std::sync::Mutex;

use ash::vk;

/// Validation messages collected for one context (never a global: tests running in
/// parallel each see only their own).
#[derive(Debug, Default)]
pub struct MessageLog {
    messages: Mutex<Vec<String>>,
}

impl MessageLog {
    fn push(&self, message: String) {
        // A poisoned lock only means another thread panicked while pushing; the
        // vector itself is still valid.
        let mut guard = self.messages.lock().unwrap_or_else(|e| e.into_inner());
        guard.push(message);
    }

    /// Removes and returns every message collected so far.
    pub fn take(&self) -> Vec<String> {
        let mut guard = self.messages.lock().unwrap_or_else(|e| e.into_inner());
        std::mem::take(&mut *guard)
    }

    /// Number of messages collected so far.
    pub fn len(&self) -> usize {
        self.messages
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .len()
    }

    /// True if nothing has been reported.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
}

/// Severities that count as a validation failure.
pub(crate) fn reported_severities() -> vk::DebugUtilsMessageSeverityFlagsEXT {
    vk::DebugUtilsMessageSeverityFlagsEXT::WARNING | vk::DebugUtilsMessageSeverityFlagsEXT::ERROR
}

/// Message types that are collected.
pub(crate) fn reported_types() -> vk::DebugUtilsMessageTypeFlagsEXT {
    vk::DebugUtilsMessageTypeFlagsEXT::GENERAL
        | vk::DebugUtilsMessageTypeFlagsEXT::VALIDATION
        | vk::DebugUtilsMessageTypeFlagsEXT::PERFORMANCE
}

/// The messenger callback; `user` points at the context's [`MessageLog`].
pub(crate) unsafe extern "system" fn messenger_callback(
    severity: vk::DebugUtilsMessageSeverityFlagsEXT,
    types: vk::DebugUtilsMessageTypeFlagsEXT,
    data: *const vk::DebugUtilsMessengerCallbackDataEXT<'_>,
    user: *mut c_void,
) -> vk::Bool32 {
    if data.is_null() || user.is_null() {
        return vk::FALSE;
    }
    // SAFETY: the layer passes a valid callback data struct for the duration of the
    // call, and `user` is the `MessageLog` that the owning context keeps alive for as
    // long as the messenger exists (it is destroyed before the log is dropped).
    let (data, log) = unsafe { (&*data, &*(user as *const MessageLog)) };
    // SAFETY: when non-null these are NUL-terminated strings owned by the layer.
    let text = |p: *const std::ffi::c_char| unsafe {
        if p.is_null() {
            String::new()
        } else {
            CStr::from_ptr(p).to_string_lossy().into_owned()
        }
    };
    log.push(format!(
        "[{severity:?} {types:?}] {}: {}",
        text(data.p_message_id_name),
        text(data.p_message)
    ));
    vk::FALSE
}

/// Object names and command-buffer labels; no-ops when debug utils is not enabled.
#[derive(Clone)]
pub struct DebugUtils {
    device: Option<ash::ext::debug_utils::Device>,
}

impl DebugUtils {
    pub(crate) fn new(device: Option<ash::ext::debug_utils::Device>) -> Self {
        Self { device }
    }

    /// Names a Vulkan object for capture tools and validation messages.
    pub fn name<H: vk::Handle>(&self, handle: H, name: &str) {
        let Some(utils) = &self.device else { return };
        let Ok(name) = CString::new(name) else { return };
        let info = vk::DebugUtilsObjectNameInfoEXT::default()
            .object_handle(handle)
            .object_name(&name);
        // SAFETY: `handle` is a live object of this device (callers name objects right
        // after creating them) and `info` outlives the call. Naming is best effort:
        // a failure only loses a label in a capture tool.
        let _ = unsafe { utils.set_debug_utils_object_name(&info) };
    }

    /// Opens a labelled region in `cmd`. Allocates nothing (the name is copied to
    /// the stack, cut at 63 bytes), so passes can label their recordings.
    ///
    /// # Safety
    /// `cmd` must be a command buffer of this device in the recording state.
    pub unsafe fn begin_label(&self, cmd: vk::CommandBuffer, name: &str, color: [f32; 4]) {
        let Some(utils) = &self.device else { return };
        let mut bytes = [0u8; 64];
        let len = name
            .bytes()
            .take(bytes.len() - 1)
            .take_while(|&b| b != 0)
            .count();
        bytes[..len].copy_from_slice(&name.as_bytes()[..len]);
        let Ok(name) = CStr::from_bytes_until_nul(&bytes) else {
            return;
        };
        let label = vk::DebugUtilsLabelEXT::default()
            .label_name(name)
            .color(color);
        // SAFETY: guaranteed by the caller (recording state, same device).
        unsafe { utils.cmd_begin_debug_utils_label(cmd, &label) };
    }

    /// Closes the region opened by [`DebugUtils::begin_label`].
    ///
    /// # Safety
    /// `cmd` must be recording and have an open label.
    pub unsafe fn end_label(&self, cmd: vk::CommandBuffer) {
        if let Some(utils) = &self.device {
            // SAFETY: guaranteed by the caller.
            unsafe { utils.cmd_end_debug_utils_label(cmd) };
        }
    }
}
