//! Timing one row: the median GPU time of a hatching, camera-relative or baseline
//! frame after a warm-up, with lavapipe's rasterizer CPU time.

use crate::cli::measure::{cpu_ms, median, raster_cpu_ns, thread_cpu_ns};

use super::table::RowLayers;
use rptam::baseline::{BaselineKind, BaselineRenderer};
use rptam::camera::Camera;
use rptam::gpu::Context;
use rptam::hatch::{Draw, HatchSettings, Renderer};
use rptam::style::Style;
use rptam::view_mesh::WorldMesh;

/// The rasterizer CPU time of each frame of a row ([`raster_cpu_ns`]).
#[derive(Default)]
struct RasterCpu(Vec<f64>);

/// Runs one frame (which waits for its GPU work), with its rasterizer CPU time.
fn raster_timed<T>(render: impl FnOnce() -> rptam::Result<T>) -> rptam::Result<(T, Option<f64>)> {
    let before = raster_cpu_ns();
    let frame = render()?;
    Ok((frame, cpu_ms(before, raster_cpu_ns())))
}

impl RasterCpu {
    /// Runs one frame and records its rasterizer CPU time.
    fn frame<T>(&mut self, render: impl FnOnce() -> rptam::Result<T>) -> rptam::Result<T> {
        let (frame, ms) = raster_timed(render)?;
        self.0.extend(ms);
        Ok(frame)
    }

    /// The median, if the driver has rasterizer threads.
    fn median(self) -> Option<f64> {
        (!self.0.is_empty()).then(|| median(self.0))
    }
}

/// What one hatching row measured.
pub(super) struct Timed {
    /// Median GPU time of the hatching pass.
    pub(super) ms: f64,
    /// Median rasterizer CPU time of a frame.
    pub(super) raster_cpu_ms: Option<f64>,
    /// The warm-up frame's coverage build and compaction.
    pub(super) build_ms: Option<f64>,
    pub(super) image: image::RgbaImage,
    pub(super) layers: RowLayers,
}

#[allow(clippy::too_many_arguments)]
pub(super) fn time_hatch(
    ctx: &Context,
    renderer: &mut Renderer,
    draw: &Draw,
    style: &Style,
    camera: &Camera,
    settings: &HatchSettings,
    frames: u32,
    bar: &indicatif::ProgressBar,
) -> anyhow::Result<Timed> {
    let warm = renderer.render(ctx, draw, style, camera, settings)?;
    bar.inc(1);
    let build_ms = warm
        .timings
        .coverage_build_ms
        .zip(warm.timings.coverage_compact_ms)
        .map(|(a, b)| a + b);
    let coverage_built = warm.skips.coverage_layers_built;
    let (mut times, mut cpu) = (Vec::new(), RasterCpu::default());
    let (mut image, mut skips) = (warm.image, warm.skips);
    for _ in 0..frames {
        let f = cpu.frame(|| renderer.render(ctx, draw, style, camera, settings))?;
        times.push(f.timings.hatch_ms);
        (image, skips) = (f.image, f.skips);
        bar.inc(1);
    }
    Ok(Timed {
        ms: median(times),
        raster_cpu_ms: cpu.median(),
        build_ms,
        image,
        layers: RowLayers {
            style: style.layers.len() as u32,
            shaded: skips.layers_shaded,
            skipped: skips.layers_skipped,
            coverage_built,
            paper: skips.paper,
        },
    })
}

/// What [`time_hatch_world`] measured (medians, ms).
pub(super) struct WorldTimes {
    /// The static draw's hatching pass (GPU).
    pub(super) fixed: f64,
    /// The camera-relative draw's hatching pass (GPU).
    pub(super) relative: f64,
    /// Building the view mesh (CPU).
    pub(super) build: f64,
    /// Uploading it (CPU, waits for the copy).
    pub(super) upload: f64,
    /// Building and uploading the view mesh (CPU, wall).
    pub(super) mesh: f64,
    /// The camera-relative frame: its pass, build and upload.
    pub(super) frame: f64,
    /// Lavapipe's rasterizer threads' CPU time per frame, static and
    /// camera-relative (where the driver has them).
    pub(super) fixed_raster_cpu: Option<f64>,
    pub(super) relative_raster_cpu: Option<f64>,
    /// This thread's CPU time building and uploading the view mesh.
    pub(super) mesh_cpu: Option<f64>,
    /// The camera-relative frame in CPU time: its rasterizer threads' time plus
    /// `mesh_cpu`.
    pub(super) frame_cpu: Option<f64>,
}

/// The same frame drawn, alternately, with the model's static mesh (`draw`) and
/// through the camera-relative path (the view mesh built and uploaded in each
/// frame, as `Renderer::render_world` does: as if the camera moved in every
/// frame), so that both see the same load.
#[allow(clippy::too_many_arguments)]
pub(super) fn time_hatch_world(
    ctx: &Context,
    renderer: &mut Renderer,
    draw: &Draw,
    world: &WorldMesh,
    style: &Style,
    camera: &Camera,
    settings: &HatchSettings,
    frames: u32,
    bar: &indicatif::ProgressBar,
) -> anyhow::Result<WorldTimes> {
    renderer.render(ctx, draw, style, camera, settings)?;
    renderer.render_world(ctx, world, None, style, camera, settings)?;
    bar.inc(1);
    let mut t: [Vec<f64>; 6] = Default::default();
    let (mut fixed_raster, mut relative_raster) = (RasterCpu::default(), RasterCpu::default());
    let (mut mesh_cpu, mut frame_cpu) = (Vec::new(), Vec::new());
    for _ in 0..frames {
        let fixed = fixed_raster.frame(|| renderer.render(ctx, draw, style, camera, settings))?;
        let started = std::time::Instant::now();
        let thread_before = thread_cpu_ns();
        let view = world.view_mesh(camera, style, settings.level_limit);
        let built = started.elapsed().as_secs_f64() * 1e3;
        let relative_draw = renderer.upload_view(ctx, &view, None)?;
        let uploaded = started.elapsed().as_secs_f64() * 1e3 - built;
        let thread_ms = cpu_ms(thread_before, thread_cpu_ns());
        let (f, raster_ms) =
            raster_timed(|| renderer.render(ctx, &relative_draw, style, &view.camera, settings))?;
        relative_raster.0.extend(raster_ms);
        let relative = f.timings.hatch_ms;
        mesh_cpu.extend(thread_ms);
        if let Some(cpu) = thread_ms.zip(raster_ms).map(|(t, r)| t + r) {
            frame_cpu.push(cpu);
        }
        for (v, x) in t.iter_mut().zip([
            fixed.timings.hatch_ms,
            relative,
            built,
            uploaded,
            built + uploaded,
            relative + built + uploaded,
        ]) {
            v.push(x);
        }
        bar.inc(1);
    }
    let [fixed, relative, build, upload, mesh, frame] = t.map(median);
    Ok(WorldTimes {
        fixed,
        relative,
        build,
        upload,
        mesh,
        frame,
        fixed_raster_cpu: fixed_raster.median(),
        relative_raster_cpu: relative_raster.median(),
        mesh_cpu: (!mesh_cpu.is_empty()).then(|| median(mesh_cpu)),
        frame_cpu: (!frame_cpu.is_empty()).then(|| median(frame_cpu)),
    })
}

pub(super) fn time_baseline(
    ctx: &Context,
    renderer: &mut BaselineRenderer,
    kind: BaselineKind,
    scene: (&Draw, &Style, &Camera, &HatchSettings),
    frames: u32,
    bar: &indicatif::ProgressBar,
) -> anyhow::Result<(f64, Option<f64>, image::RgbaImage)> {
    let (draw, style, camera, settings) = scene;
    let mut image = renderer
        .render(ctx, kind, draw, style, camera, settings)?
        .image;
    bar.inc(1);
    let (mut times, mut cpu) = (Vec::new(), RasterCpu::default());
    for _ in 0..frames {
        let f = cpu.frame(|| renderer.render(ctx, kind, draw, style, camera, settings))?;
        times.push(f.ms);
        image = f.image;
        bar.inc(1);
    }
    Ok((median(times), cpu.median(), image))
}
