//! `rptam tone`: tone reproduction. Renders the plane at constant target tones
//! from 0 to 1 and measures the mean ink of each image, per preset, fading mode and
//! tone curve, at several level-of-detail fractions and tilts.

use std::path::PathBuf;

use anyhow::{bail, Context as _};
use clap::Args;
use glam::DMat4;
use rptam::calibration::{Calibration, ToneCurve};
use rptam::hatch::{Draw, Fade, HatchSettings, Renderer};
use rptam::mesh::GpuMesh;
use rptam::names::Named;
use rptam::style::Preset;
use rptam::tone_ramp::{self, RampView};

use super::plot::{self, Curve};
use super::GpuArgs;

/// Options of `rptam tone`.
#[derive(Args, Debug)]
pub struct ToneArgs {
    /// Presets to measure (comma-separated; default: all).
    #[arg(long, value_delimiter = ',', value_parser = super::choice::<Preset>())]
    preset: Vec<Preset>,
    /// Fading modes, over tone and level of detail together (comma-separated;
    /// default: all).
    #[arg(long, value_delimiter = ',', value_parser = super::choice::<Fade>())]
    fade: Vec<Fade>,
    /// Tone curves (comma-separated; default: calibrated,raw).
    #[arg(long, value_delimiter = ',', value_parser = super::choice::<ToneCurve>())]
    tone_curve: Vec<ToneCurve>,
    /// Target tones: this many steps from 0 to 1 (2 to 101).
    #[arg(long, default_value_t = 21)]
    tones: u32,
    /// Level-of-detail fractions within one octave (comma-separated, 0 to 1).
    #[arg(long, value_delimiter = ',', default_value = "0,0.33,0.67", value_parser = super::finite)]
    lod_fractions: Vec<f64>,
    /// Whole nesting levels the fractions are added to (comma-separated integers,
    /// -16 to 32): the fades' order turns by one seed per level (docs/method.md,
    /// "The order from level to level"); with an ordered tone fade and at most 64
    /// seeds a layer has a drive table per level class (n mod seeds).
    #[arg(
        long,
        value_delimiter = ',',
        default_value = "0",
        allow_negative_numbers = true
    )]
    levels: Vec<i32>,
    /// Tilts of the plane from facing, degrees (comma-separated, 0 to 80).
    #[arg(long, value_delimiter = ',', default_value = "0,60", value_parser = super::finite)]
    tilts: Vec<f64>,
    /// Seeds per layer of the presets.
    #[arg(long, default_value_t = 64)]
    seeds: u64,
    /// Fraction of strokes in transition for interleaved fading (0 to 1).
    #[arg(long, default_value_t = 0.25, value_parser = super::finite)]
    interleave: f64,
    /// Image side in pixels (64 to 2048); the mean ink is taken over the centred
    /// part that holds a whole number of seed-space periods.
    #[arg(long, default_value_t = 384)]
    size: u32,
    /// Write the plot of mean ink against target tone here (.png).
    #[arg(long, value_name = "FILE")]
    plot: Option<PathBuf>,
    /// Print every measurement as JSON instead of the summary table.
    #[arg(long)]
    json: bool,
}

/// One configuration's ramp.
#[derive(serde::Serialize)]
struct Ramp {
    preset: Preset,
    fade: Fade,
    tone_curve: ToneCurve,
    view: RampView,
    /// (target tone, mean ink) per step.
    points: Vec<(f64, f64)>,
    /// Largest |ink - tone| over target tones 0 to 0.95.
    max_error: f64,
    /// Mean ink at tone 1.
    ink_at_full_tone: f64,
    /// The ink the calibration predicts at tone 1 (`None` when raw).
    predicted_max_ink: Option<f64>,
}

/// Runs `rptam tone`.
pub fn run(gpu: &GpuArgs, args: &ToneArgs) -> anyhow::Result<()> {
    super::check_range("--tones", args.tones, 2, 101, "")?;
    super::check_range("--size", args.size, 64, 2048, " pixels")?;
    super::check_range("--interleave", args.interleave, 0.0, 1.0, "")?;
    for &m in &args.lod_fractions {
        super::check_range("--lod-fractions", m, 0.0, 1.0, "")?;
    }
    for &n in &args.levels {
        super::check_range("--levels", n, -16, 32, "")?;
    }
    for &t in &args.tilts {
        super::check_range("--tilts", t, 0.0, 80.0, " degrees")?;
    }
    if let Some(p) = &args.plot {
        super::check_output("--plot", p, Some("png"))?;
    }
    let presets = or_all(&args.preset, Preset::ALL);
    let fades = or_all(&args.fade, Fade::ALL);
    let curves = or_all(&args.tone_curve, &[ToneCurve::Calibrated, ToneCurve::Raw]);
    let ctx = gpu.context()?;
    // SAFETY: every submission that uses it is waited for (the renderer waits).
    let mut renderer =
        unsafe { rptam::gpu::Scoped::new(&ctx, Renderer::new(&ctx, args.size, args.size)?) };
    let tones: Vec<f64> = (0..args.tones)
        .map(|i| f64::from(i) / f64::from(args.tones - 1))
        .collect();
    let views: Vec<RampView> = args
        .tilts
        .iter()
        .flat_map(|&tilt_deg| {
            args.levels.iter().flat_map(move |&n| {
                args.lod_fractions.iter().map(move |&m| RampView {
                    tilt_deg,
                    lod_fraction: f64::from(n) + m,
                })
            })
        })
        .collect();
    let total = presets.len() * fades.len() * curves.len() * views.len() * tones.len();
    let bar = indicatif::ProgressBar::new(total as u64).with_style(
        indicatif::ProgressStyle::with_template("{msg:32} {wide_bar} {pos}/{len} {eta}")
            .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
    );
    let mut ramps = Vec::new();
    for &preset in &presets {
        let (style, look) = preset.style(args.seeds, 1).context("invalid style")?;
        for &fade in &fades {
            for &tone_curve in &curves {
                let mut settings = HatchSettings::default();
                settings.apply_look(&look);
                settings.tone_fade = fade;
                settings.lod_fade = fade;
                settings.interleave = args.interleave;
                settings.tone_curve = tone_curve;
                bar.set_message(format!(
                    "{} {} {}",
                    preset.name(),
                    fade.name(),
                    tone_curve.name()
                ));
                for view in &views {
                    let plane = view.plane(&style, args.size);
                    let mesh = GpuMesh::new(&ctx, &plane.mesh(), "plane")?;
                    // SAFETY: every submission that uses it is waited for.
                    let mesh = unsafe { rptam::gpu::Scoped::new(&ctx, mesh) };
                    let draw = Draw {
                        mesh: mesh.io(),
                        model: DMat4::IDENTITY,
                        uv_origin: plane.uv_origin(),
                        material: None,
                    };
                    let camera = plane.camera(args.size, args.size);
                    let mut points = Vec::with_capacity(tones.len());
                    for &tone in &tones {
                        let lit = tone_ramp::constant_tone(&settings, tone);
                        let frame = renderer
                            .render(&ctx, &draw, &style, &camera, &lit)
                            .context("rendering failed")?;
                        let region = view.measured_region(&style, args.size);
                        points.push((tone, tone_ramp::mean_ink(&frame.image, region)));
                        bar.inc(1);
                    }
                    let calibration =
                        Calibration::of(&style, renderer.stroke_textures(), &settings);
                    ramps.push(Ramp {
                        preset,
                        fade,
                        tone_curve,
                        view: *view,
                        max_error: points
                            .iter()
                            .filter(|(t, _)| *t <= 0.95 + 1e-9)
                            .map(|(t, ink)| (ink - t).abs())
                            .fold(0.0, f64::max),
                        ink_at_full_tone: points.last().map_or(0.0, |p| p.1),
                        predicted_max_ink: calibration.max_ink(),
                        points,
                    });
                }
            }
        }
    }
    bar.finish_and_clear();
    super::check_validation(&ctx)?;
    if let Some(path) = &args.plot {
        let image = plot_ramps(&ramps, &presets, &curves, args)?;
        rptam::output::save_png(&image, path)?;
    }
    if args.json {
        let report = serde_json::json!({
            "device": ctx.info().name, "driver": ctx.info().driver,
            "size": args.size, "seeds": args.seeds, "interleave": args.interleave,
            "ramps": ramps,
        });
        println!("{}", serde_json::to_string_pretty(&report)?);
    } else {
        print_summary(&ramps, &views);
    }
    if let Some(p) = &args.plot {
        eprintln!("wrote {}", p.display());
    }
    Ok(())
}

fn or_all<T: Copy>(given: &[T], all: &[T]) -> Vec<T> {
    if given.is_empty() {
        all.to_vec()
    } else {
        given.to_vec()
    }
}

/// Markdown: per configuration the largest error over tones 0 to 0.95 (over all
/// views) and the ink at tone 1.
fn print_summary(ramps: &[Ramp], views: &[RampView]) {
    println!("| preset | fading | tone curve | max abs(ink - tone), tones 0 to 0.95, {} views | ink at tone 1 (min to max) | strokes reach (calibration) |", views.len());
    println!("|---|---|---|---|---|---|");
    for group in
        ramps.chunk_by(|a, b| (a.preset, a.fade, a.tone_curve) == (b.preset, b.fade, b.tone_curve))
    {
        let first = &group[0];
        let err = group.iter().map(|r| r.max_error).fold(0.0, f64::max);
        let lo = group.iter().map(|r| r.ink_at_full_tone).fold(1.0, f64::min);
        let hi = group.iter().map(|r| r.ink_at_full_tone).fold(0.0, f64::max);
        let predicted = first
            .predicted_max_ink
            .map_or("-".to_string(), |p| format!("{p:.3}"));
        println!(
            "| {} | {} | {} | {err:.3} | {lo:.3} to {hi:.3} | {predicted} |",
            first.preset.name(),
            first.fade.name(),
            first.tone_curve.name()
        );
    }
}

fn plot_ramps(
    ramps: &[Ramp],
    presets: &[Preset],
    curves: &[ToneCurve],
    args: &ToneArgs,
) -> anyhow::Result<image::RgbImage> {
    let mut panels = Vec::new();
    for &preset in presets {
        for &curve in curves {
            let lines: Vec<Curve<'_>> = ramps
                .iter()
                .filter(|r| r.preset == preset && r.tone_curve == curve)
                .map(|r| Curve {
                    series: r.fade.name(),
                    points: &r.points,
                })
                .collect();
            panels.push((format!("{}, {}", preset.name(), curve.name()), lines));
        }
    }
    if panels.is_empty() {
        bail!("nothing to plot");
    }
    let subtitle = format!(
        "plane at constant tone, {} px, {} seeds per layer; each line one view (tilts {:?} deg, level fractions {:?})",
        args.size, args.seeds, args.tilts, args.lod_fractions
    );
    plot::tone_curves(
        &panels,
        "Mean ink against target tone",
        &subtitle,
        curves.len() as u32,
    )
}
