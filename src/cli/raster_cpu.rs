//! CPU time of lavapipe's rasterizer threads: what lavapipe spends on a frame,
//! which other load on a shared machine does not inflate as it does wall time.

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

/// The CPU time so far of the calling thread, in ns (Linux's
/// `/proc/thread-self/schedstat`); `None` elsewhere. For CPU work done on this
/// thread beside a frame (building a view mesh), in the same units as
/// [`raster_cpu_ns`].
pub(super) fn thread_cpu_ns() -> Option<u64> {
    let stat = std::fs::read_to_string("/proc/thread-self/schedstat").ok()?;
    stat.split_whitespace().next()?.parse().ok()
}
