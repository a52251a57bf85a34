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
    Seeds(#[from] SeedError),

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

/// The most characters of one piece of quoted input an error message repeats.
pub(crate) const MAX_QUOTED_CHARS: usize = 200;
/// The most characters of a whole parser message an error repeats.
const MAX_MESSAGE_CHARS: usize = 2000;

/// `s` cut to `max` characters, with "…" where it was cut.
pub(crate) fn clip(s: &str, max: usize) -> String {
    match s.char_indices().nth(max) {
        Some((at, _)) => format!("{}…", &s[..at]),
        None => s.to_string(),
    }
}

/// `s` quoted as `{:?}` prints it, cut to [`MAX_QUOTED_CHARS`] characters: for input
/// (names, URIs, paths) repeated in an error message.
pub(crate) fn quote(s: &str) -> String {
    format!("{:?}", clip(s, MAX_QUOTED_CHARS))
}

/// A parser's message (serde's, which repeats the offending input between `"` or
/// backticks) with every quoted span cut to [`MAX_QUOTED_CHARS`] characters and the
/// whole to [`MAX_MESSAGE_CHARS`]: a 50 MB string in a file gives a short message.
pub(crate) fn shorten(message: &str) -> String {
    let mut out = String::with_capacity(message.len().min(MAX_MESSAGE_CHARS + 8));
    let mut chars = message.chars();
    while let Some(c) = chars.next() {
        out.push(c);
        if c != '"' && c != '`' {
            continue;
        }
        // Inside a quoted span: copy up to the closing delimiter (backslash escapes
        // inside "..."), keeping the first MAX_QUOTED_CHARS characters.
        let (mut kept, mut escaped) = (0, false);
        let mut closing = None;
        for d in chars.by_ref() {
            if d == c && !escaped {
                closing = Some(d);
                break;
            }
            escaped = c == '"' && d == '\\' && !escaped;
            if kept < MAX_QUOTED_CHARS {
                out.push(d);
            }
            kept += 1;
        }
        if kept > MAX_QUOTED_CHARS {
            out.push('…');
        }
        out.extend(closing);
    }
    clip(&out, MAX_MESSAGE_CHARS)
}

// The seed sets' limits and errors live here, beside the crate's error that wraps them
// (`crate::method::seeds` re-exports them).

/// The smallest supported order K (N = 4 seeds).
pub const MIN_ORDER: u32 = 1;
/// The largest supported order K (N = 1024 seeds).
pub const MAX_ORDER: u32 = 5;
/// The most candidate sets a selection may compare (best of M): each costs about
/// 0.1 s at 1024 seeds, so 8 layers of 1024 seeds take about a minute at most.
pub const MAX_CANDIDATES: u32 = 64;

/// Errors of seed-set construction and selection. Messages name the parameter and the
/// expected values.
#[derive(Debug, thiserror::Error, Clone, PartialEq, Eq)]
pub enum SeedError {
    /// The seed count is not a power of 4.
    #[error("seed count {count} is not a power of 4 (expected 4, 16, 64, 256 or 1024)")]
    NotPowerOfFour {
        /// The count given.
        count: u64,
    },
    /// The seed count is a power of 4 but outside the supported orders.
    #[error("seed count {count} is out of range (expected 4, 16, 64, 256 or 1024)")]
    CountOutOfRange {
        /// The count given.
        count: u64,
    },
    /// The order K is outside `MIN_ORDER..=MAX_ORDER`.
    #[error("order K = {order} is out of range (expected {MIN_ORDER} to {MAX_ORDER}, i.e. 4 to 1024 seeds)")]
    OrderOutOfRange {
        /// The order given.
        order: u32,
    },
    /// Zero layers were asked for.
    #[error("layer count must be at least 1 (got 0)")]
    ZeroLayers,
    /// Zero candidates were asked for.
    #[error("candidate count (best of M) must be at least 1 (got 0)")]
    ZeroCandidates,
    /// More than [`MAX_CANDIDATES`] candidates were asked for.
    #[error("candidate count (best of M) {count} is too large (expected 1 to {MAX_CANDIDATES})")]
    TooManyCandidates {
        /// The count given.
        count: u32,
    },
    /// A digit passed to [`SeedSet::from_digits`](crate::method::seeds::SeedSet::from_digits) is not in `0..4`.
    #[error("digit {digit} at position {index} is not a base-4 digit (expected 0, 1, 2 or 3)")]
    BadDigit {
        /// Position in the sequence.
        index: usize,
        /// The offending value.
        digit: u8,
    },
    /// The digit sequence passed to [`SeedSet::from_digits`](crate::method::seeds::SeedSet::from_digits) has a bad length.
    #[error("digit sequence length {len} is not a supported power of 4 (expected 4, 16, 64, 256 or 1024)")]
    BadDigitCount {
        /// The length given.
        len: usize,
    },
}
#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn long_quoted_input_is_cut() {
        let long = "x".repeat(5000);
        let message =
            format!("invalid type: string \"{long}\", expected u32 at line 1 column 5012");
        let short = shorten(&message);
        assert_eq!(
            short,
            format!(
                "invalid type: string \"{}…\", expected u32 at line 1 column 5012",
                "x".repeat(MAX_QUOTED_CHARS)
            )
        );
        assert_eq!(shorten("unknown field `ab`"), "unknown field `ab`");
        assert_eq!(shorten(r#"a "q\"uote" b"#), r#"a "q\"uote" b"#);
        assert_eq!(
            shorten(&"y".repeat(5000)).chars().count(),
            MAX_MESSAGE_CHARS + 1
        );
        assert_eq!(quote(&long).chars().count(), MAX_QUOTED_CHARS + 3);
        assert_eq!(clip("héllo", 2), "hé…");
    }
}
