//! The library's error type.

use ash::vk;

/// Everything that can go wrong in the library. Runtime conditions are reported
/// here, never by panicking.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// The Vulkan loader library could not be loaded at all.
    #[error(
        "cannot load the Vulkan loader (libvulkan.so.1): {0}\n\
         install a loader and a driver, e.g. on Debian: apt-get install libvulkan1 mesa-vulkan-drivers"
    )]
    Loader(String),

    /// A Vulkan entry point returned an error code.
    #[error("{call} failed: {result}")]
    Vk {
        /// The Vulkan function that failed.
        call: &'static str,
        /// What it returned.
        result: vk::Result,
    },

    /// The Khronos validation layer was requested but is not installed.
    #[error(
        "the Khronos validation layer (VK_LAYER_KHRONOS_validation) was requested but is not installed\n\
         install it, e.g. on Debian: apt-get install vulkan-validationlayers (or run without validation)"
    )]
    MissingValidationLayer,

    /// No physical device is usable; the message lists every device and what it lacks.
    #[error("no usable Vulkan device: {0}")]
    NoSuitableDevice(String),

    /// GPU memory allocation failed.
    #[error("GPU memory allocation failed for {what}: {source}")]
    Allocation {
        /// The resource being allocated.
        what: String,
        /// The allocator's error.
        source: gpu_allocator::AllocationError,
    },

    /// The validation layer reported messages (only when validation is on).
    #[error("{count} validation message(s), the first: {first}")]
    Validation {
        /// How many messages were reported.
        count: usize,
        /// The first message, in full.
        first: String,
    },

    /// A window cannot be presented to: its window system is not supported, the
    /// loader lacks its surface extension, or the device's queue cannot present to it.
    #[error("cannot present to the window: {0}")]
    Window(String),

    /// A parameter of a library call is out of its valid range.
    #[error("invalid {what}: {why}")]
    InvalidInput {
        /// Which parameter or field.
        what: String,
        /// What was expected.
        why: String,
    },

    /// A seed set could not be built.
    #[error(transparent)]
    Seeds(#[from] crate::seeds::SeedError),

    /// A file could not be read or written.
    #[error("cannot {action} {path}")]
    Io {
        /// "read" or "write".
        action: &'static str,
        /// The file.
        path: String,
        /// The OS error.
        source: std::io::Error,
    },

    /// An image could not be encoded or decoded.
    #[error("cannot decode or encode the image {path}")]
    Image {
        /// The file.
        path: String,
        /// The codec's error.
        source: image::ImageError,
    },
}

/// Shorthand for results of this crate.
pub type Result<T, E = Error> = std::result::Result<T, E>;

impl Error {
    /// An [`Error::InvalidInput`] from anything printable.
    pub fn invalid(what: impl Into<String>, why: impl Into<String>) -> Self {
        Error::InvalidInput {
            what: what.into(),
            why: why.into(),
        }
    }
}

/// Attaches the name of the Vulkan call to a raw `VkResult`.
pub(crate) trait VkResultExt<T> {
    /// Maps `Err(result)` to [`Error::Vk`] naming `call`.
    fn vk(self, call: &'static str) -> Result<T>;
}

impl<T> VkResultExt<T> for std::result::Result<T, vk::Result> {
    fn vk(self, call: &'static str) -> Result<T> {
        self.map_err(|result| Error::Vk { call, result })
    }
}
