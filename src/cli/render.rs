//! `rptam render`: the main job.

use std::path::PathBuf;

use anyhow::Context as _;
use clap::{Args, ValueEnum};
use glam::DMat4;
use rptam::coverage::CoverageDesc;
use rptam::hatch::{Draw, Fade, HatchSettings, LodMode, Modulate, Renderer, ShadingPath};
use rptam::mesh::GpuMesh;
use rptam::plane::PlaneView;
use rptam::style::Style;

use super::GpuArgs;

/// The scene to render.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
enum Scene {
    /// The analytic scene: a hatched plane under a perspective camera.
    Plane,
    /// The smoke-test triangle (no hatching).
    Smoke,
}

/// Options of `rptam render`.
#[derive(Args, Debug)]
pub struct RenderArgs {
    /// Which scene.
    #[arg(long, value_enum, default_value_t = Scene::Plane)]
    scene: Scene,
    /// Where to write the PNG.
    #[arg(long, short, default_value = "rptam.png", value_name = "FILE")]
    out: PathBuf,
    /// Image width in pixels.
    #[arg(long, default_value_t = 800)]
    width: u32,
    /// Image height in pixels.
    #[arg(long, default_value_t = 600)]
    height: u32,
    /// Seeds per hatching layer (4, 16, 64, 256 or 1024).
    #[arg(long, default_value_t = 64, value_name = "N")]
    seeds: u64,
    /// Number of cross-hatching layers (1 to 8).
    #[arg(long, default_value_t = 4)]
    layers: u32,
    /// Seed of the seed-set selection.
    #[arg(long, default_value_t = 1)]
    rng_seed: u64,
    /// Brute force (every seed) or coverage (only listed seeds); same image.
    #[arg(long, value_enum, default_value_t = ShadingPath::Coverage)]
    path: ShadingPath,
    /// Level of detail from UV derivatives or analytically from the tangent frame.
    #[arg(long, value_enum, default_value_t = LodMode::Derivatives)]
    lod: LodMode,
    /// Fading over tone.
    #[arg(long, value_enum, default_value_t = Fade::Simultaneous)]
    tone_fade: Fade,
    /// Fading over level of detail.
    #[arg(long, value_enum, default_value_t = Fade::Simultaneous)]
    lod_fade: Fade,
    /// What fading modulates.
    #[arg(long, value_enum, default_value_t = Modulate::Opacity)]
    modulate: Modulate,
    /// Coverage texels per side.
    #[arg(long, default_value_t = CoverageDesc::default().resolution)]
    coverage_resolution: u32,
    /// Plane: tilt of the view from the plane normal, degrees.
    #[arg(long, default_value_t = 50.0)]
    tilt: f64,
    /// Plane: roll about the view axis, degrees.
    #[arg(long, default_value_t = 0.0)]
    roll: f64,
    /// Plane: camera distance.
    #[arg(long, default_value_t = 1.3)]
    distance: f64,
    /// Plane: zoom in by 2^K (negative K zooms out).
    #[arg(
        long,
        default_value_t = 0.0,
        allow_negative_numbers = true,
        value_name = "K"
    )]
    zoom: f64,
    /// Plane: UV units per world unit.
    #[arg(long, default_value_t = 1.0)]
    uv_scale: f64,
    /// Plane: store absolute f32 UVs in the mesh instead of camera-relative UVs
    /// plus an exact origin (shows where f32 UVs run out of precision).
    #[arg(long)]
    absolute_uv: bool,
    /// Plane: also write the CPU f64 reference image here.
    #[arg(long, value_name = "FILE")]
    reference: Option<PathBuf>,
    /// Plane: also write a difference image (GPU vs reference, x8) here.
    #[arg(long, value_name = "FILE")]
    diff: Option<PathBuf>,
    /// Print timings (and the comparison with the reference) as JSON.
    #[arg(long)]
    json: bool,
    /// Render this many frames and report the median GPU time of the hatching pass
    /// (the first frame, which also builds the coverage, is not counted when N > 1).
    #[arg(long, default_value_t = 1, value_name = "N")]
    repeat: u32,
}

pub fn run(gpu: &GpuArgs, args: &RenderArgs) -> anyhow::Result<()> {
    let ctx = gpu.context()?;
    if args.scene == Scene::Smoke {
        let image = rptam::smoke::render_triangle(
            &ctx,
            args.width,
            args.height,
            &rptam::smoke::default_triangle(),
        )
        .context("rendering failed")?;
        super::check_validation(&ctx)?;
        rptam::output::save_png(&image, &args.out)
            .with_context(|| format!("cannot write {}", args.out.display()))?;
        println!("wrote {}", args.out.display());
        return Ok(());
    }
    let style =
        Style::cross_hatch(args.seeds, args.layers, args.rng_seed).context("invalid style")?;
    let settings = HatchSettings {
        path: args.path,
        lod: args.lod,
        tone_fade: args.tone_fade,
        lod_fade: args.lod_fade,
        modulate: args.modulate,
        coverage: CoverageDesc {
            resolution: args.coverage_resolution,
            ..CoverageDesc::default()
        },
        ..HatchSettings::default()
    };
    let view = PlaneView {
        tilt_deg: args.tilt,
        roll_deg: args.roll,
        distance: args.distance * (-args.zoom).exp2(),
        uv_scale: args.uv_scale,
        absolute_uv: args.absolute_uv,
        ..PlaneView::default()
    };
    anyhow::ensure!(
        view.distance.is_finite() && view.distance > 0.0,
        "invalid --distance/--zoom: the camera distance must be positive and finite"
    );
    let camera = view.camera(args.width, args.height);
    let mesh = ctx.scoped(GpuMesh::new(&ctx, &view.mesh(), "plane")?);
    let mut renderer = ctx.scoped(Renderer::new(&ctx, args.width, args.height)?);
    let draw = Draw {
        mesh: &mesh,
        model: DMat4::IDENTITY,
        uv_origin: view.uv_origin(),
    };
    let mut frame = renderer
        .render(&ctx, &draw, &style, &camera, &settings)
        .context("rendering failed")?;
    let first = frame.timings;
    let mut hatch_ms = vec![frame.timings.hatch_ms];
    if args.repeat > 1 {
        hatch_ms.clear();
        let bar = indicatif::ProgressBar::new(u64::from(args.repeat - 1));
        for _ in 1..args.repeat {
            frame = renderer
                .render(&ctx, &draw, &style, &camera, &settings)
                .context("rendering failed")?;
            hatch_ms.push(frame.timings.hatch_ms);
            bar.inc(1);
        }
        bar.finish_and_clear();
    }
    hatch_ms.sort_by(f64::total_cmp);
    let median_ms = hatch_ms[hatch_ms.len() / 2];
    super::check_validation(&ctx)?;
    let mut report = serde_json::json!({
        "device": ctx.info().name, "driver": ctx.info().driver,
        "width": args.width, "height": args.height, "seeds": args.seeds, "layers": args.layers,
        "path": args.path, "lod": args.lod,
        "first_frame": first, "hatch_ms_median": median_ms, "frames_timed": hatch_ms.len(),
    });
    if args.reference.is_some() || args.diff.is_some() {
        let reference = rptam::reference::render_plane(
            &view,
            &style,
            renderer.stroke_textures(),
            &settings,
            args.width,
            args.height,
        );
        let cmp = rptam::reference::compare(&frame.image, &reference);
        report["reference"] = serde_json::to_value(cmp)?;
        if let Some(path) = &args.reference {
            rptam::output::save_png(&rptam::reference::to_image(&reference), path)
                .with_context(|| format!("cannot write {}", path.display()))?;
        }
        if let Some(path) = &args.diff {
            rptam::output::save_png(
                &rptam::reference::diff_image(&frame.image, &reference),
                path,
            )
            .with_context(|| format!("cannot write {}", path.display()))?;
        }
        if !args.json {
            println!(
                "vs f64 reference: {:.4}% of {} pixels within 2/255, mean |error| {:.3}/255, max {:.1}/255",
                100.0 * cmp.within_2,
                cmp.pixels,
                cmp.mean_abs,
                cmp.max_abs
            );
        }
    }
    rptam::output::save_png(&frame.image, &args.out)
        .with_context(|| format!("cannot write {}", args.out.display()))?;
    if args.json {
        println!("{}", serde_json::to_string_pretty(&report)?);
    } else {
        println!(
            "wrote {} ({}x{}), hatch pass {:.2} ms on {}",
            args.out.display(),
            args.width,
            args.height,
            frame.timings.hatch_ms,
            ctx.info().name
        );
    }
    Ok(())
}
