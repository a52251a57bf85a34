//! The pixels of a reference image computed on every core.

/// `pixel(x, y)` for every pixel of a `width` x `height` image, in row-major
/// order. The rows are dealt round-robin to one thread per available core (rows
/// of sky and rows of surface interleave, so the threads finish together); each
/// pixel depends on nothing but its coordinates, so the image is the one a
/// single loop makes.
pub(crate) fn pixels<T: Send>(
    width: u32,
    height: u32,
    pixel: impl Fn(u32, u32) -> T + Sync,
) -> Vec<T> {
    let threads = std::thread::available_parallelism()
        .map_or(1, |n| n.get())
        .min(height as usize)
        .max(1);
    let row = |y: u32| (0..width).map(|x| pixel(x, y)).collect::<Vec<T>>();
    if threads == 1 {
        return (0..height).flat_map(row).collect();
    }
    let bands: Vec<Vec<Vec<T>>> = std::thread::scope(|scope| {
        let jobs: Vec<_> = (0..threads)
            .map(|i| {
                let row = &row;
                scope.spawn(move || {
                    (i..height as usize)
                        .step_by(threads)
                        .map(|y| row(y as u32))
                        .collect()
                })
            })
            .collect();
        jobs.into_iter()
            .map(|j| j.join().unwrap_or_else(|e| std::panic::resume_unwind(e)))
            .collect()
    });
    // Row y is the (y / threads)-th of thread y % threads.
    let mut bands: Vec<std::vec::IntoIter<Vec<T>>> =
        bands.into_iter().map(Vec::into_iter).collect();
    let mut out = Vec::with_capacity(width as usize * height as usize);
    for y in 0..height as usize {
        out.extend(bands[y % threads].next().expect("every row computed"));
    }
    out
}
