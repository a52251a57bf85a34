//! The measurement helpers of the benchmarks: the CPU time of lavapipe's rasterizer
//! threads (what lavapipe spends on a frame, which other load on a shared machine
//! does not inflate as it does wall time), medians, the machine's load average and
//! the `WxH` size option.

/// The CPU time so far of this process's lavapipe rasterizer threads (named
/// `llvmpipe-N`), in ns, from Linux's `/proc/self/task/*/schedstat`; `None`
/// where there are none (another driver, another system). Unlike the GPU timer
/// it does not count the time other processes take the cores, so it separates
/// the costs on a shared machine; it sums the threads (about the wall time times
/// the threads on an idle machine). A frame's difference covers the hatching
/// pass (clear and draw: the coverage is not rebuilt between frames of a
/// configuration); copies run on the driver's queue thread, not counted.
pub(super) fn raster_cpu_ns() -> Option<u64> {
    let mut total = None;
    for task in std::fs::read_dir("/proc/self/task").ok()?.flatten() {
        let comm = std::fs::read_to_string(task.path().join("comm")).unwrap_or_default();
        if !comm.starts_with("llvmpipe-") {
            continue;
        }
        let stat = std::fs::read_to_string(task.path().join("schedstat")).ok()?;
        let ns: u64 = stat.split_whitespace().next()?.parse().ok()?;
        total = Some(total.unwrap_or(0) + ns);
    }
    total
}

/// The CPU time so far of the calling thread, in ns (`CLOCK_THREAD_CPUTIME_ID`);
/// `None` where the clock fails. For CPU work done on this thread beside a frame
/// (building a view mesh), in the same units as [`raster_cpu_ns`]. Not from
/// `schedstat`: for the running thread that is updated only at scheduler ticks,
/// so a build of a few milliseconds read from it often took no time at all.
#[cfg(unix)]
pub(super) fn thread_cpu_ns() -> Option<u64> {
    let mut now = libc::timespec {
        tv_sec: 0,
        tv_nsec: 0,
    };
    // SAFETY: `now` is a valid timespec for the call to write.
    let failed = unsafe { libc::clock_gettime(libc::CLOCK_THREAD_CPUTIME_ID, &mut now) } != 0;
    if failed {
        return None;
    }
    Some(u64::try_from(now.tv_sec).ok()? * 1_000_000_000 + u64::try_from(now.tv_nsec).ok()?)
}

/// Elsewhere: no thread CPU clock (the rows that need it print "-").
#[cfg(not(unix))]
pub(super) fn thread_cpu_ns() -> Option<u64> {
    None
}

/// Milliseconds between two CPU-time readings in ns (`None` if either is missing).
pub(super) fn cpu_ms(before: Option<u64>, after: Option<u64>) -> Option<f64> {
    before
        .zip(after)
        .map(|(a, b)| b.saturating_sub(a) as f64 * 1e-6)
}

/// The median (the upper one of an even count; NaN for none) of `v`.
pub(super) fn median(v: impl AsRef<[f64]>) -> f64 {
    let mut v = v.as_ref().to_vec();
    v.sort_by(f64::total_cmp);
    v.get(v.len() / 2).copied().unwrap_or(f64::NAN)
}

/// The machine's load averages (1, 5, 15 minutes), where /proc/loadavg has them.
pub(super) fn load_average() -> Option<[f64; 3]> {
    let text = std::fs::read_to_string("/proc/loadavg").ok()?;
    let mut v = text.split_whitespace().map(|t| t.parse::<f64>().ok());
    Some([v.next()??, v.next()??, v.next()??])
}

/// Parses a `WxH` size option, each side in 1..=16384.
pub(super) fn parse_size(s: &str) -> Result<(u32, u32), String> {
    let (w, h) = s
        .split_once('x')
        .ok_or_else(|| format!("{s:?} is not WIDTHxHEIGHT"))?;
    let p = |t: &str| {
        t.parse::<u32>()
            .ok()
            .filter(|&v| (1..=16384).contains(&v))
            .ok_or(format!("{t:?} is not a size in 1..=16384"))
    };
    Ok((p(w)?, p(h)?))
}
