//! Soak: many frames through the headless [`Renderer`] (a [`rptam::hatch::Hatcher`]
//! with its own target) with a style change every few frames and a resize (a new
//! renderer at another size) every few more; resident memory, GPU memory (the
//! allocator's report) and live GPU allocations stay flat after warm-up, and the
//! validation layer reports nothing.
//!
//! The short soak runs with the tests; the full one (10,000 frames, a style change
//! every 100, a resize every 1,000) is `cargo test --test soak -- --ignored --nocapture`.

mod common;

use rptam::gpu::Context;
use rptam::hatch::{HatchSettings, Renderer};
use rptam::mesh::GpuMesh;
use rptam::plane::PlaneView;
use rptam::style::{Preset, Style};

/// The sizes the renderer cycles through, one per resize period.
const SIZES: [(u32, u32); 2] = [(96, 64), (128, 80)];

/// What is measured at the end of a resize period.
#[derive(Clone, Debug, PartialEq)]
struct Sample {
    /// Frames rendered so far.
    frames: u32,
    /// Which of [`SIZES`] and which style the last frame used.
    size: usize,
    style: usize,
    /// Resident memory (bytes) from /proc/self/statm.
    resident: u64,
    /// gpu-allocator's live allocations, their bytes, its memory blocks and their bytes.
    allocations: usize,
    /// The live allocations' names, sorted. (The allocator's byte count also holds
    /// alignment padding, which depends on where earlier frees left gaps: it varies
    /// by a few bytes per allocation without a leak.)
    named: Vec<String>,
    allocated_bytes: u64,
    blocks: usize,
    capacity_bytes: u64,
}

fn resident_bytes() -> u64 {
    let statm = std::fs::read_to_string("/proc/self/statm").expect("/proc/self/statm");
    let pages: u64 = statm
        .split_whitespace()
        .nth(1)
        .and_then(|p| p.parse().ok())
        .expect("the resident field of statm");
    pages * 4096
}

fn sample(ctx: &Context, frames: u32, size: usize, style: usize) -> Sample {
    let report = ctx.allocator().generate_report();
    let mut named: Vec<String> = report.allocations.iter().map(|a| a.name.clone()).collect();
    named.sort();
    Sample {
        frames,
        size,
        style,
        resident: resident_bytes(),
        allocations: report.allocations.len(),
        named,
        allocated_bytes: report.total_allocated_bytes,
        blocks: report.blocks.len(),
        capacity_bytes: report.total_capacity_bytes,
    }
}

/// Renders `frames` frames, changing the style every `style_every` frames and making
/// a new renderer of the next size every `resize_every`; samples at the end of each
/// resize period (the renderer alive, the mesh alive).
fn soak(frames: u32, style_every: u32, resize_every: u32) -> Vec<Sample> {
    let ctx = common::validated_context();
    let styles: Vec<Style> = [Preset::Pencil, Preset::Ink, Preset::Sparse]
        .iter()
        .map(|p| p.style(64, 7).unwrap().0)
        .collect();
    let settings = HatchSettings::default();
    let base = PlaneView::default();
    // SAFETY: every submission that uses it is waited for (the renderer waits).
    let mesh = unsafe {
        rptam::gpu::Scoped::new(&ctx, GpuMesh::new(&ctx, &base.mesh(), "plane").unwrap())
    };
    let mut renderer: Option<Renderer> = None;
    let mut samples = Vec::new();
    for frame in 0..frames {
        let period = frame / resize_every;
        let (w, h) = SIZES[period as usize % SIZES.len()];
        if frame % resize_every == 0 {
            if let Some(old) = renderer.take() {
                old.destroy(&ctx);
            }
            renderer = Some(Renderer::new(&ctx, w, h).unwrap());
        }
        // A slow orbit, so that the coverage is rebuilt now and then.
        let view = PlaneView {
            tilt_deg: 20.0 + f64::from(frame % 50),
            ..base
        };
        let style_index = (frame / style_every) as usize % styles.len();
        let style = &styles[style_index];
        let r = renderer.as_mut().unwrap();
        r.render(
            &ctx,
            &common::draw(mesh.io(), view.uv_origin()),
            style,
            &view.camera(w, h),
            &settings,
        )
        .unwrap();
        if (frame + 1) % resize_every == 0 {
            let size = period as usize % SIZES.len();
            samples.push(sample(&ctx, frame + 1, size, style_index));
            common::assert_validation_clean(&ctx);
        }
    }
    if let Some(r) = renderer.take() {
        r.destroy(&ctx);
    }
    drop(mesh);
    common::assert_validation_clean(&ctx);
    samples
}

/// Every sample equals the first one taken with the same size and style (the same
/// GPU objects should be alive) in GPU allocations (by name), blocks and their
/// bytes, and in allocated bytes up to alignment padding (256 bytes per
/// allocation); returns the largest resident growth after the first cycle of sizes
/// (warm-up).
fn check_flat(samples: &[Sample]) -> i64 {
    let mut first: std::collections::HashMap<(usize, usize), Sample> = Default::default();
    let mut repeated = 0;
    for s in samples {
        let gpu = |s: &Sample| (s.allocations, s.blocks, s.capacity_bytes);
        match first.get(&(s.size, s.style)) {
            Some(f) => {
                let context = format!("from frame {} to frame {}", f.frames, s.frames);
                assert_eq!(gpu(f), gpu(s), "GPU memory differs {context}");
                assert_eq!(f.named, s.named, "live allocations differ {context}");
                let slack = 256 * s.allocations as u64;
                assert!(
                    f.allocated_bytes.abs_diff(s.allocated_bytes) <= slack,
                    "allocated bytes differ {context}: {} vs {}",
                    f.allocated_bytes,
                    s.allocated_bytes
                );
                repeated += 1;
            }
            None => {
                first.insert((s.size, s.style), s.clone());
            }
        }
    }
    assert!(
        repeated >= 2,
        "too few repeated configurations: {samples:?}"
    );
    let warm = &samples[SIZES.len()..];
    warm.iter()
        .map(|s| s.resident as i64 - warm[0].resident as i64)
        .max()
        .unwrap_or(0)
}

fn print(samples: &[Sample], growth: i64) {
    for s in samples {
        println!(
            "frame {:5} (size {:?}, style {}): resident {:.1} MB, {} GPU allocations ({} bytes), {} blocks ({} bytes)",
            s.frames,
            SIZES[s.size],
            s.style,
            s.resident as f64 / 1e6,
            s.allocations,
            s.allocated_bytes,
            s.blocks,
            s.capacity_bytes
        );
    }
    println!("largest resident growth after warm-up: {growth} bytes");
}

/// 300 frames, a style change every 30, a resize every 50.
#[test]
fn short_soak_is_flat() {
    let samples = soak(300, 30, 50);
    let growth = check_flat(&samples);
    print(&samples, growth);
    // Resident memory: the validation layer's and the driver's caches move by a few
    // pages; a leak of one image or style per period would be megabytes.
    assert!(growth < 4 << 20, "resident memory grew by {growth} bytes");
}

/// 10,000 frames, a style change every 100, a resize every 1,000 (minutes on a CPU
/// device; BENCHMARKS.md has the measured figures).
#[test]
#[ignore]
fn full_soak_is_flat() {
    let samples = soak(10_000, 100, 1_000);
    let growth = check_flat(&samples);
    print(&samples, growth);
    assert!(growth < 4 << 20, "resident memory grew by {growth} bytes");
}
