//! `rptam bench --cost-model`: a cost model of the coverage path's hatching pass
//! on the driver in use. The plane is rendered at constant tones in
//! configurations chosen so that four counts vary independently: covered pixels
//! (the fixed part), reached layers, candidate seeds (listed seeds a pixel
//! evaluates) and textured hits (seeds whose stroke rectangle contains the pixel).
//! Each configuration's GPU time (median of the frames of all rounds, the rounds
//! alternating over the configurations) is fitted to the counts, which are exact
//! on the CPU ([`rptam::reference::work`], with the coverage the GPU reads), by
//! non-negative least squares, once with counts per pixel and once per SIMD group
//! of 8 lanes (lavapipe shades 2x2 quads in pairs, 4x2 pixels, and a loop runs
//! until every lane is done). A fifth term, a constant per frame, is separated
//! from the per-pixel part by configurations at half the image size. Both the
//! median and the fastest frame are fitted (the machine may be shared).

mod fit;
mod report;

use super::measure::{load_average, median, parse_size, raster_cpu_ns};
use anyhow::{bail, Context as _};
use clap::Args;
use glam::DMat4;
use rptam::coverage::CoverageDesc;
use rptam::gpu::Scoped;
use rptam::hatch::{Draw, Fade, HatchSettings, LodMode, Renderer, ShadingPath, ToneCurve};
use rptam::mesh::GpuMesh;
use rptam::names::Named;
use rptam::reference::work::{plane_work, TexelSeeds, WorkImage, WorkTotals};
use rptam::style::Style;
use rptam::tone_ramp::{self, RampView};
use serde::Serialize;

use super::GpuArgs;
use fit::fit_model;
use report::print_report;

/// Options of `rptam bench --cost-model`.
#[derive(Args, Debug)]
pub struct CostArgs {
    /// Instead of Table 1: fit the coverage path's GPU time on the plane to a
    /// constant per frame and ns per covered pixel, reached layer, candidate seed
    /// and textured hit (counted exactly on the CPU), counted per pixel and per
    /// 8-lane group; uses --frames (per round) and --json.
    #[arg(long, conflicts_with_all = ["sweep", "plot", "replot"])]
    cost_model: bool,
    /// Image size of the cost model's configurations (a multiple of 8 x 4: some
    /// run at half size too).
    #[arg(long, default_value = "320x200", value_parser = parse_size, value_name = "WxH", requires = "cost_model")]
    cost_resolution: (u32, u32),
    /// Rounds over all the cost model's configurations (alternating, --frames
    /// each per round; the median is over all rounds' frames), 1 to 100.
    #[arg(long, default_value_t = 5, requires = "cost_model", value_name = "N")]
    cost_rounds: u32,
}

impl CostArgs {
    /// Whether `--cost-model` was given.
    pub fn requested(&self) -> bool {
        self.cost_model
    }
}

/// The SIMD group the second model counts in: lavapipe's 8 lanes with AVX2
/// (256-bit vectors, also with AVX-512: llvmpipe caps the width at 256), two 2x2
/// quads side by side.
const GROUP: (u32, u32) = (4, 2);

/// One configuration: a style variant, a constant tone and a level fraction.
#[derive(Clone, Debug, Serialize)]
struct Config {
    label: String,
    seeds: u64,
    /// Stroke length and width at the dense level, px (all layers).
    stroke_px: [f64; 2],
    /// The target tone (raw tone curve: the tone fractions drive the fading).
    tone: f64,
    /// The plane's level-of-detail fraction at the image centre.
    lod_fraction: f64,
    /// Tone ranges moved to [0.5, 1]: the tone reaches no layer.
    no_layer: bool,
    /// The image is the --cost-resolution divided by this on each side (1 or
    /// 2): separates a per-frame constant from the per-pixel fixed part.
    divisor: u32,
    /// Fading over tone: simultaneous (the default look) or sequential, where a
    /// pixel's list loop stops at the first seed beyond the tone (fewer candidates
    /// from the same lists).
    tone_fade: Fade,
}

impl Config {
    fn style(&self) -> anyhow::Result<Style> {
        let mut style = Style::cross_hatch(self.seeds, 4, 1)?;
        let n = style.layers.len() as f64;
        for (i, layer) in style.layers.iter_mut().enumerate() {
            layer.stroke_px = self.stroke_px;
            if self.no_layer {
                layer.tone_range = [0.5 + 0.5 * i as f64 / n, 0.5 + 0.5 * (i + 1) as f64 / n];
            }
        }
        style.validate()?;
        Ok(style)
    }

    /// Configurations with the same style share a renderer.
    fn style_key(&self) -> (u64, [u64; 2], bool) {
        (self.seeds, self.stroke_px.map(f64::to_bits), self.no_layer)
    }
}

/// The configurations: seeds 16/64/256 (candidates) x tones reaching 0-4 layers
/// (layers; the last one part way, which leaves candidates without hits), stroke
/// sizes (candidates and hits per candidate) and level fractions (hits per
/// candidate at the same lists).
fn configs(quick: bool) -> Vec<Config> {
    let any =
        |seeds, stroke_px: [f64; 2], tone, lod_fraction, no_layer, divisor, tone_fade: Fade| {
            Config {
                label: format!(
                    "{}{seeds}, {}x{} px, tone {tone}, m {lod_fraction}{}{}",
                    if no_layer { "no layer: " } else { "" },
                    stroke_px[0],
                    stroke_px[1],
                    if divisor > 1 {
                        format!(", image / {divisor}")
                    } else {
                        String::new()
                    },
                    if tone_fade == Fade::Simultaneous {
                        String::new()
                    } else {
                        format!(", {} fade", tone_fade.name())
                    }
                ),
                seeds,
                stroke_px,
                tone,
                lod_fraction,
                no_layer,
                divisor,
                tone_fade,
            }
        };
    let sized = |seeds, stroke_px, tone, lod_fraction, no_layer, divisor| {
        any(
            seeds,
            stroke_px,
            tone,
            lod_fraction,
            no_layer,
            divisor,
            Fade::Simultaneous,
        )
    };
    let c = |seeds, stroke_px, tone, lod_fraction, no_layer| {
        sized(seeds, stroke_px, tone, lod_fraction, no_layer, 1)
    };
    let sequential = |seeds, tone| any(seeds, STROKE, tone, 0.5, false, 1, Fade::Sequential);
    const STROKE: [f64; 2] = [30.0, 3.0];
    if quick {
        return vec![
            c(16, STROKE, 0.25, 0.5, true),
            c(16, STROKE, 0.49, 0.5, false),
            c(64, STROKE, 1.0, 0.5, false),
            c(64, [15.0, 6.0], 1.0, 0.9, false),
            sized(64, STROKE, 1.0, 0.5, false, 2),
            sequential(64, 0.13),
        ];
    }
    let mut v = Vec::new();
    for seeds in [16, 64, 256] {
        v.push(c(seeds, STROKE, 0.25, 0.5, true));
        // Away from the layer boundaries (0.25, 0.5, 0.75), where f32 and f64
        // could disagree on a layer being reached.
        for tone in [0.13, 0.245, 0.49, 0.74, 1.0] {
            v.push(c(seeds, STROKE, tone, 0.5, false));
        }
    }
    for stroke in [[15.0, 3.0], [45.0, 3.0], [30.0, 1.5], [30.0, 8.0]] {
        v.push(c(64, stroke, 1.0, 0.5, false));
    }
    for m in [0.05, 0.95] {
        v.push(c(64, STROKE, 1.0, m, false));
        v.push(c(256, STROKE, 1.0, m, false));
    }
    v.push(sized(64, STROKE, 0.25, 0.5, true, 2));
    v.push(sized(64, STROKE, 1.0, 0.5, false, 2));
    v.push(sized(256, STROKE, 1.0, 0.5, false, 2));
    for (seeds, tone) in [(64, 0.13), (64, 0.49), (256, 0.13), (256, 0.74)] {
        v.push(sequential(seeds, tone));
    }
    v
}

/// The settings of every configuration: coverage path, analytic level of detail
/// (the plane reference's), raw tone curve, lists long enough that no texel
/// overflows to the bitmask (a fifth kind of work the model leaves out).
fn settings(tone: f64, tone_fade: Fade, list_words: u32) -> HatchSettings {
    let base = HatchSettings {
        tone_fade,
        path: ShadingPath::Coverage,
        lod: LodMode::Analytic,
        tone_curve: ToneCurve::Raw,
        coverage: CoverageDesc {
            list_words,
            ..CoverageDesc::default()
        },
        ..HatchSettings::default()
    };
    tone_ramp::constant_tone(&base, tone)
}

/// One configuration, measured and counted.
#[derive(Clone, Debug, Serialize)]
struct Measured {
    #[serde(flatten)]
    config: Config,
    resolution: (u32, u32),
    list_words: u32,
    /// Median GPU time of the hatching pass over all rounds' frames.
    ms: f64,
    /// Median CPU time of lavapipe's rasterizer threads per frame, where the
    /// driver has them (see [`raster_cpu_ns`]).
    raster_cpu_ms: Option<f64>,
    /// Each round's median.
    round_ms: Vec<f64>,
    per_pixel: WorkTotals,
    per_group: WorkTotals,
    /// Largest |GPU - counted evaluation| over covered pixels, /255 (the counted
    /// work is the image drawn).
    max_diff_vs_counted: f64,
    /// Mean of the same, /255.
    mean_diff_vs_counted: f64,
}

/// The model's terms, in order: a constant per frame, then the four counts.
const TERMS: [&str; 5] = [
    "per frame",
    "fixed (per covered pixel)",
    "per reached layer",
    "per candidate seed",
    "per textured hit",
];

/// Bytes per pixel of one configuration's counted work (`WorkImage`: a
/// `PixelWork` with a heap list per reached layer of its candidates' hits, and the
/// intensity): peak RSS grew by 6,345 bytes per pixel of --cost-resolution from
/// 64x32 to 256x128 over the 33 configurations (lavapipe Mesa 22.3.6), about 200
/// per configuration's pixel with the renderers'; rounded up.
const WORK_BYTES_PER_PIXEL: u64 = 224;

/// The memory the cost model needs at `(w, h)`: each configuration's counted work
/// image, and a renderer per style and image size; checked before any is made.
fn check_memory(gpu: &GpuArgs, configs: &[Config], (w, h): (u32, u32)) -> anyhow::Result<()> {
    let pixels = |c: &Config| u64::from(w / c.divisor) * u64::from(h / c.divisor);
    let work_per_pixel = WORK_BYTES_PER_PIXEL;
    let mut renderers = std::collections::HashSet::new();
    let mut bytes = 0u64;
    for c in configs {
        bytes += pixels(c) * work_per_pixel;
        if renderers.insert((c.style_key(), c.divisor)) {
            bytes += pixels(c) * super::render::STILL_BYTES_PER_PIXEL;
        }
    }
    gpu.budget().check(
        &format!(
            "bench --cost-model at --cost-resolution {w}x{h} ({} configurations, {} renderers)",
            configs.len(),
            renderers.len()
        ),
        bytes,
    )?;
    Ok(())
}

/// `rptam bench --cost-model`.
pub fn run(
    gpu: &GpuArgs,
    args: &CostArgs,
    frames: u32,
    quick: bool,
    json: Option<&std::path::Path>,
) -> anyhow::Result<()> {
    super::check_range("--cost-rounds", args.cost_rounds, 1, 100, "")?;
    let ((w, h), rounds) = if quick {
        ((32, 16), 1)
    } else {
        (args.cost_resolution, args.cost_rounds)
    };
    // Whole SIMD groups at full and at half size.
    if w % (2 * GROUP.0) != 0 || h % (2 * GROUP.1) != 0 {
        bail!(
            "invalid --cost-resolution {w}x{h}: expected a width that is a multiple of {} and a height that is a multiple of {} (whole SIMD groups at half size too)",
            2 * GROUP.0,
            2 * GROUP.1
        );
    }
    let configs = configs(quick);
    check_memory(gpu, &configs, (w, h))?;
    let ctx = gpu.context()?;
    let bar = indicatif::ProgressBar::new((configs.len() as u32 * (rounds + 1)).into()).with_style(
        indicatif::ProgressStyle::with_template("{msg} {bar:40} {pos}/{len}, eta {eta}")
            .expect("valid template"),
    );
    bar.set_message("cost model");

    // Everything that does not change between rounds: styles, renderers, meshes,
    // the counted work (and each configuration's first frame, outside the rounds).
    struct Prepared<'a> {
        style: usize,
        renderer: usize,
        mesh: Scoped<'a, GpuMesh>,
        uv_origin: [f64; 2],
        camera: rptam::camera::Camera,
        settings: HatchSettings,
        list_words: u32,
        size: (u32, u32),
        work: WorkImage,
    }
    type StyleKey = (u64, [u64; 2], bool);
    type RendererKey = (StyleKey, (u32, u32));
    let mut styles: Vec<(StyleKey, Style, TexelSeeds)> = Vec::new();
    let mut renderers: Vec<(RendererKey, Scoped<'_, Renderer>)> = Vec::new();
    let mut prepared = Vec::new();
    for config in &configs {
        let key = config.style_key();
        let size = (w / config.divisor, h / config.divisor);
        let style_index = match styles.iter().position(|s| s.0 == key) {
            Some(i) => i,
            None => {
                let style = config.style().context("invalid cost-model style")?;
                let seeds = TexelSeeds::new(&style, &CoverageDesc::default())?;
                styles.push((key, style, seeds));
                styles.len() - 1
            }
        };
        let renderer_index = match renderers.iter().position(|r| r.0 == (key, size)) {
            Some(i) => i,
            None => {
                // SAFETY: every submission that uses it is waited for (the renderer waits).
                let r = unsafe { Scoped::new(&ctx, Renderer::new(&ctx, size.0, size.1)?) };
                renderers.push(((key, size), r));
                renderers.len() - 1
            }
        };
        let (_, style, seeds) = &styles[style_index];
        let list_words = CoverageDesc::default()
            .list_words
            .max(seeds.max_ids().div_ceil(2) as u32 + 1);
        let settings = settings(config.tone, config.tone_fade, list_words);
        let plane = RampView {
            tilt_deg: 0.0,
            lod_fraction: config.lod_fraction,
        }
        .plane(style, size.1);
        // SAFETY: every submission that uses it is waited for (the renderer waits).
        let mesh = unsafe { Scoped::new(&ctx, GpuMesh::new(&ctx, &plane.mesh(), "plane")?) };
        let camera = plane.camera(size.0, size.1);
        let renderer = &mut renderers[renderer_index].1;
        let draw = Draw {
            mesh: unbounded(mesh.io()),
            model: DMat4::IDENTITY,
            uv_origin: plane.uv_origin(),
            material: None,
        };
        renderer.render(&ctx, &draw, style, &camera, &settings)?;
        let work = plane_work(
            &plane,
            style,
            renderer.stroke_textures(),
            &settings,
            seeds,
            size.0,
            size.1,
        );
        prepared.push(Prepared {
            style: style_index,
            renderer: renderer_index,
            uv_origin: plane.uv_origin(),
            mesh,
            camera,
            settings,
            list_words,
            size,
            work,
        });
        bar.inc(1);
    }

    let load_before = load_average();
    let mut times: Vec<Vec<f64>> = vec![Vec::new(); configs.len()];
    let mut cpu: Vec<Vec<f64>> = vec![Vec::new(); configs.len()];
    let mut round_ms: Vec<Vec<f64>> = vec![Vec::new(); configs.len()];
    let mut images = vec![None; configs.len()];
    for _ in 0..rounds {
        for (i, p) in prepared.iter().enumerate() {
            let draw = Draw {
                mesh: unbounded(p.mesh.io()),
                model: DMat4::IDENTITY,
                uv_origin: p.uv_origin,
                material: None,
            };
            let style = &styles[p.style].1;
            let renderer = &mut renderers[p.renderer].1;
            // One warm-up frame after switching configuration.
            renderer.render(&ctx, &draw, style, &p.camera, &p.settings)?;
            let mut round = Vec::new();
            for _ in 0..frames {
                let before = raster_cpu_ns();
                let f = renderer.render(&ctx, &draw, style, &p.camera, &p.settings)?;
                if f.skips.layers_skipped > 0 || f.skips.paper || f.coverage_rebuilt {
                    bail!(
                        "{}: the frame skipped layers or rebuilt its coverage ({:?}): the cost model needs every layer shaded with the coverage built",
                        configs[i].label,
                        f.skips
                    );
                }
                if let (Some(a), Some(b)) = (before, raster_cpu_ns()) {
                    cpu[i].push(b.saturating_sub(a) as f64 * 1e-6);
                }
                round.push(f.timings.hatch_ms);
                images[i] = Some(f.image);
            }
            round_ms[i].push(median(&round));
            times[i].extend(round);
            bar.inc(1);
        }
    }
    bar.finish_and_clear();
    let load_after = load_average();
    super::check_validation(&ctx)?;

    let measured: Vec<Measured> = configs
        .iter()
        .zip(&prepared)
        .zip(times.iter().zip(round_ms).zip(&images).zip(&cpu))
        .map(|((config, p), (((t, rounds), image), cpu))| {
            let (max, mean) = image
                .as_ref()
                .map_or((f64::NAN, f64::NAN), |img| difference(img, &p.work));
            Measured {
                config: config.clone(),
                resolution: p.size,
                list_words: p.list_words,
                ms: median(t),
                raster_cpu_ms: (cpu.len() == t.len()).then(|| median(cpu)),
                round_ms: rounds,
                per_pixel: p.work.totals(),
                per_group: p.work.group_totals(GROUP.0, GROUP.1),
                max_diff_vs_counted: max,
                mean_diff_vs_counted: mean,
            }
        })
        .collect();
    let counts = |per: WorkTotals| -> [f64; 5] {
        let [a, b, c, d] = per.to_array();
        [1.0, a, b, c, d]
    };
    let median_ms: Vec<f64> = measured.iter().map(|m| m.ms).collect();
    let cpu_ms: Option<Vec<f64>> = measured.iter().map(|m| m.raster_cpu_ms).collect();
    let pixel_rows: Vec<[f64; 5]> = measured.iter().map(|m| counts(m.per_pixel)).collect();
    let group_rows: Vec<[f64; 5]> = measured.iter().map(|m| counts(m.per_group)).collect();
    let mut models = vec![
        fit_model(PER_PIXEL, GPU_TIMER, &pixel_rows, &median_ms),
        fit_model(PER_GROUP, GPU_TIMER, &group_rows, &median_ms),
    ];
    if let Some(cpu_ms) = &cpu_ms {
        models.push(fit_model(PER_PIXEL, RASTER_CPU, &pixel_rows, cpu_ms));
        models.push(fit_model(PER_GROUP, RASTER_CPU, &group_rows, cpu_ms));
    }
    // Per time measured, the counting that fits it better.
    let best: Vec<(&str, &str)> = models
        .chunks(2)
        .filter_map(|pair| {
            pair.iter()
                .min_by(|a, b| a.rms_relative.total_cmp(&b.rms_relative))
                .map(|m| (m.time, m.name))
        })
        .collect();

    let info = ctx.info();
    print_report(&measured, &models, &best, (w, h), frames, rounds, info);
    if let (Some(a), Some(b)) = (load_before, load_after) {
        println!(
            "\nLoad averages (1, 5, 15 min): {:.2} {:.2} {:.2} before the rounds, {:.2} {:.2} {:.2} after",
            a[0], a[1], a[2], b[0], b[1], b[2]
        );
    }
    if let Some(path) = json {
        let doc = serde_json::json!({
            "device": info.name, "driver_name": info.driver_name, "driver": info.driver,
            "api_version": info.api_version, "resolution": [w, h],
            "load_average": {"before": load_before, "after": load_after},
            "frames": frames, "rounds": rounds, "group": [GROUP.0, GROUP.1],
            "terms": TERMS, "configs": measured, "models": models,
            "best_model": best.iter().map(|(time, name)| serde_json::json!({"time": time, "model": name})).collect::<Vec<_>>(),
        });
        super::interrupt::write(path, serde_json::to_string_pretty(&doc)?.as_bytes())?;
    }
    Ok(())
}

/// The mesh without its vertex bounds: the hatcher then skips no layer (item 5's
/// skipping would draw a frame that reaches no layer with the paper pass, not the
/// hatching shader), so every configuration runs the hatching shader with all
/// layers listed and each pixel stops at its first unreached layer, as counted.
fn unbounded(mesh: rptam::mesh::MeshIo) -> rptam::mesh::MeshIo {
    rptam::mesh::MeshIo {
        bounds: None,
        ..mesh
    }
}

const PER_PIXEL: &str = "per pixel";
/// The hatching pass's GPU timer (wall time on lavapipe: disturbed by other load).
const GPU_TIMER: &str = "GPU timer";
/// CPU time of lavapipe's rasterizer threads (not counting time others run).
const RASTER_CPU: &str = "rasterizer CPU";

const PER_GROUP: &str = "per 8-lane group (4x2 pixels)";

/// Largest and mean |GPU - counted evaluation| over covered pixels, /255.
fn difference(image: &image::RgbaImage, work: &WorkImage) -> (f64, f64) {
    let (mut max, mut sum, mut n) = (0.0f64, 0.0, 0usize);
    for ((p, w), v) in image.pixels().zip(&work.pixels).zip(&work.value) {
        if w.covered {
            let d = (f64::from(p.0[0]) - v * 255.0).abs();
            max = max.max(d);
            sum += d;
            n += 1;
        }
    }
    (max, sum / n.max(1) as f64)
}
