//! A memory budget: the most bytes one piece of work may need, known before any of
//! it is allocated, so that work too large for the process is refused at once
//! with both numbers named instead of aborting on allocation minutes later.
//!
//! The limit is the smallest of: the limit asked for (`--memory-limit`), else
//! [`DEFAULT_LIMIT`]; the process's address-space limit (`RLIMIT_AS`) and data
//! limit (`RLIMIT_DATA`), each less what the process already maps and
//! [`DRIVER_RESERVE`] for the Vulkan driver; and the memory the system has
//! available (`MemAvailable` of /proc/meminfo). Callers compute what a job needs
//! from its counts and sizes and call [`MemoryBudget::check`].

use std::fmt;

/// The limit when none is asked for: 8 GiB.
pub const DEFAULT_LIMIT: u64 = 8 << 30;

/// Address space the Vulkan driver (lavapipe's LLVM, its threads' stacks) maps
/// beyond what a job allocates: a 64x64 render needs more than 700 MB of address
/// space under `ulimit -v` (measured with Mesa 22.3.6).
pub const DRIVER_RESERVE: u64 = 1 << 30;

/// Where a budget's limit comes from.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum LimitSource {
    /// Asked for (`--memory-limit`).
    Requested,
    /// [`DEFAULT_LIMIT`].
    Default,
    /// The address-space limit `RLIMIT_AS` (`ulimit -v`) of this many bytes.
    AddressSpace(u64),
    /// The data limit `RLIMIT_DATA` (`ulimit -d`) of this many bytes.
    Data(u64),
    /// The system's available memory (`MemAvailable`).
    Available,
}

impl fmt::Display for LimitSource {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            LimitSource::Requested => write!(f, "--memory-limit"),
            LimitSource::Default => write!(f, "the default limit (--memory-limit raises it)"),
            LimitSource::AddressSpace(n) => write!(
                f,
                "the process's address-space limit RLIMIT_AS of {n} bytes, less what it maps and {DRIVER_RESERVE} bytes for the Vulkan driver"
            ),
            LimitSource::Data(n) => write!(
                f,
                "the process's data limit RLIMIT_DATA of {n} bytes, less what it maps and {DRIVER_RESERVE} bytes for the Vulkan driver"
            ),
            LimitSource::Available => write!(f, "the memory available on this system (MemAvailable)"),
        }
    }
}

/// Work too large for its budget.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct OverBudget {
    /// What needed the memory, e.g. `render at 16384x16384`.
    pub what: String,
    /// Bytes it needs.
    pub bytes: u64,
    /// The budget's limit.
    pub limit: u64,
    /// Where the limit comes from.
    pub source: LimitSource,
}

impl fmt::Display for OverBudget {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "{} needs about {} bytes ({}), more than the memory limit of {} bytes ({}) set by {}",
            self.what,
            self.bytes,
            human(self.bytes),
            self.limit,
            human(self.limit),
            self.source
        )
    }
}

impl std::error::Error for OverBudget {}

/// A byte count for people: `1.50 GiB`.
pub fn human(bytes: u64) -> String {
    const UNITS: [&str; 5] = ["bytes", "KiB", "MiB", "GiB", "TiB"];
    let mut value = bytes as f64;
    let mut unit = 0;
    while value >= 1024.0 && unit + 1 < UNITS.len() {
        value /= 1024.0;
        unit += 1;
    }
    if unit == 0 {
        format!("{bytes} bytes")
    } else {
        format!("{value:.2} {}", UNITS[unit])
    }
}

/// The most memory one job may use.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct MemoryBudget {
    limit: u64,
    source: LimitSource,
}

impl MemoryBudget {
    /// A budget of exactly `limit` bytes, from `source` (tests, hosts).
    pub fn with_limit(limit: u64, source: LimitSource) -> Self {
        MemoryBudget { limit, source }
    }

    /// The budget of this process: `requested` (else [`DEFAULT_LIMIT`]), lowered
    /// to the process's limits and the system's available memory (see the module
    /// documentation).
    pub fn for_process(requested: Option<u64>) -> Self {
        let mut budget = match requested {
            Some(limit) => MemoryBudget::with_limit(limit, LimitSource::Requested),
            None => MemoryBudget::with_limit(DEFAULT_LIMIT, LimitSource::Default),
        };
        let mapped = process_mapped().unwrap_or(0);
        let usable = |limit: u64| limit.saturating_sub(mapped).saturating_sub(DRIVER_RESERVE);
        if let Some(n) = rlimit(Resource::AddressSpace) {
            budget.lower(usable(n), LimitSource::AddressSpace(n));
        }
        if let Some(n) = rlimit(Resource::Data) {
            budget.lower(usable(n), LimitSource::Data(n));
        }
        if let Some(n) = mem_available() {
            budget.lower(n, LimitSource::Available);
        }
        budget
    }

    fn lower(&mut self, limit: u64, source: LimitSource) {
        if limit < self.limit {
            self.limit = limit;
            self.source = source;
        }
    }

    /// The most bytes a job may need.
    pub fn limit(&self) -> u64 {
        self.limit
    }

    /// Where the limit comes from.
    pub fn source(&self) -> &LimitSource {
        &self.source
    }

    /// Fails if `what` needs more than the limit, naming both numbers.
    pub fn check(&self, what: &str, bytes: u64) -> Result<(), OverBudget> {
        if bytes > self.limit {
            return Err(OverBudget {
                what: what.to_string(),
                bytes,
                limit: self.limit,
                source: self.source.clone(),
            });
        }
        Ok(())
    }
}

/// The smallest and largest `--memory-limit`: 64 MiB to 1 PiB.
pub const LIMIT_RANGE: (u64, u64) = (64 << 20, 1 << 50);

/// Reads a byte count: digits with an optional binary suffix K, M, G or T (also
/// KB/KiB, ...; case-insensitive), e.g. `2G`, `512M`, `1073741824`; within
/// [`LIMIT_RANGE`].
pub fn parse_bytes(s: &str) -> Result<u64, String> {
    let t = s.trim();
    let digits = t.bytes().take_while(u8::is_ascii_digit).count();
    let (number, suffix) = t.split_at(digits);
    let shift = match suffix.to_ascii_lowercase().as_str() {
        "" | "b" => 0,
        "k" | "kb" | "kib" => 10,
        "m" | "mb" | "mib" => 20,
        "g" | "gb" | "gib" => 30,
        "t" | "tb" | "tib" => 40,
        _ => return Err(format!("{:?}: expected bytes such as 2G, 512M or 1073741824 (suffixes K, M, G, T: powers of 1024)", short(s))),
    };
    let value: u64 = number.parse().map_err(|_| {
        format!(
            "{:?}: expected a whole number of bytes with an optional suffix K, M, G or T, e.g. 2G",
            short(s)
        )
    })?;
    let bytes = value
        .checked_mul(1 << shift)
        .filter(|b| (LIMIT_RANGE.0..=LIMIT_RANGE.1).contains(b))
        .ok_or_else(|| {
            format!(
                "{:?}: expected {} to {} bytes (64M to 1024T)",
                short(s),
                LIMIT_RANGE.0,
                LIMIT_RANGE.1
            )
        })?;
    Ok(bytes)
}

/// At most 80 characters of `s`, for messages.
fn short(s: &str) -> String {
    match s.char_indices().nth(80) {
        None => s.to_string(),
        Some((end, _)) => format!("{}... ({} bytes)", &s[..end], s.len()),
    }
}

enum Resource {
    AddressSpace,
    Data,
}

/// The soft limit of `resource`, if it has one.
fn rlimit(resource: Resource) -> Option<u64> {
    #[cfg(unix)]
    {
        let which = match resource {
            Resource::AddressSpace => libc::RLIMIT_AS,
            Resource::Data => libc::RLIMIT_DATA,
        };
        let mut limit = libc::rlimit {
            rlim_cur: 0,
            rlim_max: 0,
        };
        // SAFETY: getrlimit writes one `rlimit` to the pointer, which is valid.
        let ok = unsafe { libc::getrlimit(which, &mut limit) } == 0;
        (ok && limit.rlim_cur != libc::RLIM_INFINITY).then_some(limit.rlim_cur)
    }
    #[cfg(not(unix))]
    {
        let _ = resource;
        None
    }
}

/// A `kB` field of a /proc file, in bytes.
fn proc_kb(file: &str, field: &str) -> Option<u64> {
    let text = super::input::read_text(std::path::Path::new(file), 1 << 20).ok()?;
    text.lines()
        .find_map(|l| l.strip_prefix(field)?.strip_prefix(':'))
        .and_then(|v| v.trim().strip_suffix("kB")?.trim().parse::<u64>().ok())
        .map(|kb| kb * 1024)
}

/// The system's available memory (Linux).
fn mem_available() -> Option<u64> {
    proc_kb("/proc/meminfo", "MemAvailable")
}

/// The address space this process maps now (Linux).
fn process_mapped() -> Option<u64> {
    proc_kb("/proc/self/status", "VmSize")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn byte_counts_parse_with_suffixes() {
        assert_eq!(parse_bytes("2G"), Ok(2 << 30));
        assert_eq!(parse_bytes("512m"), Ok(512 << 20));
        assert_eq!(parse_bytes("1GiB"), Ok(1 << 30));
        assert_eq!(parse_bytes("1073741824"), Ok(1 << 30));
        assert!(parse_bytes("1M").unwrap_err().contains("67108864 to"));
        assert!(parse_bytes("2X").unwrap_err().contains("expected bytes"));
        assert!(parse_bytes("-1G").unwrap_err().contains("expected bytes"));
        assert!(parse_bytes("G").unwrap_err().contains("whole number"));
        assert!(parse_bytes("99999999999T").is_err());
        let long = "9".repeat(1000);
        assert!(parse_bytes(&long).unwrap_err().contains("... (1000 bytes)"));
    }

    #[test]
    fn check_names_both_numbers() {
        let budget = MemoryBudget::with_limit(1 << 30, LimitSource::Requested);
        assert_eq!(budget.limit(), 1 << 30);
        assert!(budget.check("x", 1 << 30).is_ok());
        let e = budget.check("render at 9x9", (1 << 30) + 1).unwrap_err();
        assert_eq!(
            e.to_string(),
            "render at 9x9 needs about 1073741825 bytes (1.00 GiB), more than the memory limit of 1073741824 bytes (1.00 GiB) set by --memory-limit"
        );
    }

    #[test]
    fn the_process_budget_is_at_most_what_was_asked() {
        let budget = MemoryBudget::for_process(Some(100 << 20));
        assert!(budget.limit() <= 100 << 20);
        let default = MemoryBudget::for_process(None);
        assert!(default.limit() <= DEFAULT_LIMIT);
    }
}
