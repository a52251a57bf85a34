//! `rptam render`: the main job.

use std::path::{Path, PathBuf};

use anyhow::{bail, Context as _};
use clap::{Args, ValueEnum};
use glam::DMat4;
use rptam::camera::Camera;
use rptam::coverage::CoverageDesc;
use rptam::gpu::Context;
use rptam::hatch::{Draw, Fade, HatchSettings, LodMode, Modulate, Renderer, ShadingPath};
use rptam::mesh::GpuMesh;
use rptam::plane::PlaneView;
use rptam::scene::{Scene, SceneSource};
use rptam::style::{Preset, Style, StyleLook};

use super::GpuArgs;

/// The scene to render.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
enum SceneKind {
    /// The Utah teapot, tessellated from its 32 Bezier patches (the default).
    Teapot,
    /// The analytic scene: a hatched plane under a perspective camera, with a CPU
    /// f64 reference (`--reference`, `--diff`).
    Plane,
    /// The smoke-test triangle (no hatching).
    Smoke,
}

/// A zoom, in octaves: `K` or an animation `FROM:TO`.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Zoom {
    from: f64,
    to: f64,
}

fn parse_zoom(s: &str) -> Result<Zoom, String> {
    let num = |t: &str| {
        t.trim()
            .parse::<f64>()
            .ok()
            .filter(|v| v.is_finite())
            .ok_or(format!("{t:?} is not a finite number"))
    };
    match s.split_once(':') {
        Some((a, b)) => Ok(Zoom {
            from: num(a)?,
            to: num(b)?,
        }),
        None => num(s).map(|k| Zoom { from: k, to: k }),
    }
}

/// Options of `rptam render`.
#[derive(Args, Debug)]
pub struct RenderArgs {
    /// Which built-in scene (ignored with --model).
    #[arg(long, value_enum, default_value_t = SceneKind::Teapot)]
    scene: SceneKind,
    /// Render this glTF 2.0 model (.gltf or .glb) instead of a built-in scene.
    #[arg(long, value_name = "FILE")]
    model: Option<PathBuf>,
    /// glTF: project UVs for primitives without TEXCOORD_0 instead of failing.
    #[arg(long)]
    fallback_uv: bool,
    /// Teapot: quads per patch side.
    #[arg(long, default_value_t = 16, value_name = "N")]
    tessellation: u32,
    /// Where to write the image: a PNG, or with --frames > 1 an animated GIF (the
    /// frames also go to <OUT without extension>-frames/NNNN.png).
    #[arg(long, short, default_value = "rptam.png", value_name = "FILE")]
    out: PathBuf,
    /// Image width in pixels.
    #[arg(long, default_value_t = 800)]
    width: u32,
    /// Image height in pixels.
    #[arg(long, default_value_t = 600)]
    height: u32,
    /// A style preset: pencil, ink or sparse (see docs/styles.md).
    #[arg(long, value_enum, default_value_t = Preset::Pencil)]
    preset: Preset,
    /// A style file (JSON, see docs/styles.md); overrides --preset.
    #[arg(long, value_name = "FILE")]
    style: Option<PathBuf>,
    /// Seeds per hatching layer for the presets (4, 16, 64, 256 or 1024).
    #[arg(long, default_value_t = 64, value_name = "N")]
    seeds: u64,
    /// Number of layers for the presets (1 to 8).
    #[arg(long, value_name = "L")]
    layers: Option<u32>,
    /// Seed of the seed-set selection.
    #[arg(long, default_value_t = 1)]
    rng_seed: u64,
    /// Brute force (every seed) or coverage (only listed seeds); same image.
    #[arg(long, value_enum, default_value_t = ShadingPath::Coverage)]
    path: ShadingPath,
    /// Level of detail from UV derivatives or analytically from the tangent frame.
    #[arg(long, value_enum, default_value_t = LodMode::Derivatives)]
    lod: LodMode,
    /// Fading over tone (default: the style's).
    #[arg(long, value_enum)]
    tone_fade: Option<Fade>,
    /// Fading over level of detail (default: the style's).
    #[arg(long, value_enum)]
    lod_fade: Option<Fade>,
    /// What fading modulates (default: the style's).
    #[arg(long, value_enum)]
    modulate: Option<Modulate>,
    /// Coverage texels per side.
    #[arg(long, default_value_t = CoverageDesc::default().resolution)]
    coverage_resolution: u32,
    /// Zoom in by 2^K (negative K zooms out), or animate from 2^FROM to 2^TO with
    /// --frames. Models: the camera approaches the surface under the image centre.
    #[arg(long, default_value = "0", value_parser = parse_zoom, allow_hyphen_values = true, value_name = "K|FROM:TO")]
    zoom: Zoom,
    /// Frames of the zoom animation (PNG sequence and animated GIF).
    #[arg(long, default_value_t = 1, value_name = "N")]
    frames: u32,
    /// Plane: tilt of the view from the plane normal, degrees.
    #[arg(long, default_value_t = 50.0)]
    tilt: f64,
    /// Plane: roll about the view axis, degrees.
    #[arg(long, default_value_t = 0.0)]
    roll: f64,
    /// Plane: camera distance.
    #[arg(long, default_value_t = 1.3)]
    distance: f64,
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
    /// Render this many frames of a still and report the median GPU time of the
    /// hatching pass (the first frame, which also builds the coverage, is not
    /// counted when N > 1).
    #[arg(long, default_value_t = 1, value_name = "N")]
    repeat: u32,
}

/// The default light for models: from the upper front left of the framing view.
const MODEL_LIGHT: [f64; 3] = [0.2, -1.0, 1.2];

/// A scene ready to draw: its mesh on the GPU and how to place the camera.
enum Placed {
    Plane(PlaneView),
    Model(Scene),
}

impl Placed {
    fn camera(&self, args: &RenderArgs, zoom: f64) -> Camera {
        match self {
            Placed::Plane(view) => PlaneView {
                distance: view.distance * (-zoom).exp2(),
                ..*view
            }
            .camera(args.width, args.height),
            Placed::Model(scene) => scene.camera(args.width, args.height, zoom, 0.0, 0.0),
        }
    }
}

fn style_and_settings(
    args: &RenderArgs,
    model: bool,
    base_color: [f64; 3],
) -> anyhow::Result<(Style, HatchSettings)> {
    let (mut style, look): (Style, StyleLook) = match &args.style {
        Some(path) => Style::from_file(path)?,
        None => args
            .preset
            .style(args.seeds, args.rng_seed)
            .context("invalid style")?,
    };
    if let (Some(l), None) = (args.layers, &args.style) {
        if l == 0 || l as usize > style.layers.len().max(rptam::layout::MAX_LAYERS as usize) {
            bail!(
                "invalid --layers {l}: expected 1 to {}",
                rptam::layout::MAX_LAYERS
            );
        }
        style = Style::cross_hatch(args.seeds, l, args.rng_seed).map(|s| Style {
            density: style.density,
            ..s
        })?;
    }
    let mut settings = HatchSettings {
        path: args.path,
        lod: args.lod,
        coverage: CoverageDesc {
            resolution: args.coverage_resolution,
            ..CoverageDesc::default()
        },
        base_color,
        ..HatchSettings::default()
    };
    if model {
        settings.light_dir = MODEL_LIGHT;
        settings.ambient = 0.25;
    }
    look.apply(&mut settings);
    settings.tone_fade = args.tone_fade.unwrap_or(settings.tone_fade);
    settings.lod_fade = args.lod_fade.unwrap_or(settings.lod_fade);
    settings.modulate = args.modulate.unwrap_or(settings.modulate);
    settings.coverage.validate()?;
    Ok((style, settings))
}

pub fn run(gpu: &GpuArgs, args: &RenderArgs) -> anyhow::Result<()> {
    if args.frames == 0 {
        bail!("invalid --frames 0: expected at least 1");
    }
    if args.frames > 1 && args.out.extension().and_then(|e| e.to_str()) != Some("gif") {
        bail!(
            "with --frames {} the output is an animated GIF: give --out a .gif name",
            args.frames
        );
    }
    // Everything that can fail on bad input is checked before any output is written.
    let placed = match (&args.model, args.scene) {
        (Some(path), _) => Placed::Model(Scene::load(&SceneSource::Gltf {
            path: path.clone(),
            fallback_uv: args.fallback_uv,
        })?),
        (None, SceneKind::Teapot) => Placed::Model(Scene::load(&SceneSource::Teapot {
            level: args.tessellation,
        })?),
        (None, SceneKind::Plane) => {
            let view = PlaneView {
                tilt_deg: args.tilt,
                roll_deg: args.roll,
                distance: args.distance,
                uv_scale: args.uv_scale,
                absolute_uv: args.absolute_uv,
                ..PlaneView::default()
            };
            if !(view.distance.is_finite() && view.distance > 0.0) {
                bail!("invalid --distance {}: must be positive", args.distance);
            }
            Placed::Plane(view)
        }
        (None, SceneKind::Smoke) => return render_smoke(gpu, args),
    };
    let (style, settings) = match &placed {
        Placed::Model(scene) => style_and_settings(args, true, scene.base_color)?,
        Placed::Plane(_) => style_and_settings(args, false, HatchSettings::default().base_color)?,
    };
    if (args.reference.is_some() || args.diff.is_some()) && !matches!(placed, Placed::Plane(_)) {
        bail!("--reference and --diff need --scene plane (the scene with an f64 reference)");
    }
    let ctx = gpu.context()?;
    let (mesh, uv_origin) = match &placed {
        Placed::Plane(view) => (GpuMesh::new(&ctx, &view.mesh(), "plane")?, view.uv_origin()),
        Placed::Model(scene) => (GpuMesh::new(&ctx, &scene.mesh, "model")?, [0.0, 0.0]),
    };
    let mesh = ctx.scoped(mesh);
    let mut renderer = ctx.scoped(Renderer::new(&ctx, args.width, args.height)?);
    let draw = Draw {
        mesh: &mesh,
        model: DMat4::IDENTITY,
        uv_origin,
    };
    if args.frames > 1 {
        return render_animation(&ctx, &mut renderer, &draw, &placed, &style, &settings, args);
    }
    let camera = placed.camera(args, args.zoom.from);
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
    super::check_validation(&ctx)?;
    hatch_ms.sort_by(f64::total_cmp);
    let median_ms = hatch_ms[hatch_ms.len() / 2];
    let mut report = serde_json::json!({
        "device": ctx.info().name, "driver": ctx.info().driver,
        "width": args.width, "height": args.height, "seeds": args.seeds, "layers": style.layers.len(),
        "path": args.path, "lod": args.lod,
        "first_frame": first, "hatch_ms_median": median_ms, "frames_timed": hatch_ms.len(),
        "ink": mean_ink(&frame.image),
    });
    if let (Placed::Plane(view), true) = (&placed, args.reference.is_some() || args.diff.is_some())
    {
        let view = PlaneView {
            distance: view.distance * (-args.zoom.from).exp2(),
            ..*view
        };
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
            save(&rptam::reference::to_image(&reference), path)?;
        }
        if let Some(path) = &args.diff {
            save(
                &rptam::reference::diff_image(&frame.image, &reference),
                path,
            )?;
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
    save(&frame.image, &args.out)?;
    if args.json {
        println!("{}", serde_json::to_string_pretty(&report)?);
    } else {
        println!(
            "wrote {} ({}x{}), hatch pass {median_ms:.2} ms (median of {}) on {}",
            args.out.display(),
            args.width,
            args.height,
            hatch_ms.len(),
            ctx.info().name
        );
    }
    Ok(())
}

fn save<P, C>(image: &image::ImageBuffer<P, C>, path: &Path) -> anyhow::Result<()>
where
    P: image::PixelWithColorType,
    [P::Subpixel]: image::EncodableLayout,
    C: std::ops::Deref<Target = [P::Subpixel]>,
{
    rptam::output::save_png(image, path).with_context(|| format!("cannot write {}", path.display()))
}

/// Mean ink (1 - intensity) of an image.
fn mean_ink(image: &image::RgbaImage) -> f64 {
    image
        .pixels()
        .map(|p| 1.0 - f64::from(p.0[0]) / 255.0)
        .sum::<f64>()
        / f64::from(image.width() * image.height())
}

fn render_smoke(gpu: &GpuArgs, args: &RenderArgs) -> anyhow::Result<()> {
    let ctx = gpu.context()?;
    let image = rptam::smoke::render_triangle(
        &ctx,
        args.width,
        args.height,
        &rptam::smoke::default_triangle(),
    )
    .context("rendering failed")?;
    super::check_validation(&ctx)?;
    save(&image, &args.out)?;
    println!("wrote {}", args.out.display());
    Ok(())
}

/// Renders the zoom animation: frames to a temporary folder renamed into place at
/// the end, and the GIF written atomically, so a failure leaves no partial output.
#[allow(clippy::too_many_arguments)]
fn render_animation(
    ctx: &Context,
    renderer: &mut Renderer,
    draw: &Draw<'_>,
    placed: &Placed,
    style: &Style,
    settings: &HatchSettings,
    args: &RenderArgs,
) -> anyhow::Result<()> {
    let stem = args.out.with_extension("");
    let frames_dir = PathBuf::from(format!("{}-frames", stem.display()));
    let tmp_dir = PathBuf::from(format!(
        "{}-frames.tmp{}",
        stem.display(),
        std::process::id()
    ));
    std::fs::create_dir_all(&tmp_dir)
        .with_context(|| format!("cannot create {}", tmp_dir.display()))?;
    let result = (|| {
        let bar = indicatif::ProgressBar::new(u64::from(args.frames))
            .with_style(
                indicatif::ProgressStyle::with_template(
                    "{msg} {bar:40} {pos}/{len} frames, eta {eta}",
                )
                .expect("valid template"),
            )
            .with_message("rendering zoom");
        let mut gif_bytes = Vec::new();
        {
            let mut encoder = image::codecs::gif::GifEncoder::new_with_speed(&mut gif_bytes, 10);
            encoder.set_repeat(image::codecs::gif::Repeat::Infinite)?;
            for i in 0..args.frames {
                let t = f64::from(i) / f64::from(args.frames - 1);
                let zoom = args.zoom.from + (args.zoom.to - args.zoom.from) * t;
                let camera = placed.camera(args, zoom);
                let frame = renderer
                    .render(ctx, draw, style, &camera, settings)
                    .context("rendering failed")?;
                save(&frame.image, &tmp_dir.join(format!("{i:04}.png")))?;
                let delay = image::Delay::from_numer_denom_ms(80, 1);
                encoder.encode_frame(image::Frame::from_parts(frame.image, 0, 0, delay))?;
                bar.inc(1);
            }
        }
        bar.finish_and_clear();
        super::check_validation(ctx)?;
        if frames_dir.exists() {
            std::fs::remove_dir_all(&frames_dir)
                .with_context(|| format!("cannot replace {}", frames_dir.display()))?;
        }
        std::fs::rename(&tmp_dir, &frames_dir)
            .with_context(|| format!("cannot create {}", frames_dir.display()))?;
        rptam::output::write_atomic(&args.out, &gif_bytes)
            .with_context(|| format!("cannot write {}", args.out.display()))?;
        anyhow::Ok(())
    })();
    if result.is_err() {
        let _ = std::fs::remove_dir_all(&tmp_dir);
    }
    result?;
    println!(
        "wrote {} and {} ({} frames, zoom 2^{} to 2^{})",
        args.out.display(),
        frames_dir.display(),
        args.frames,
        args.zoom.from,
        args.zoom.to
    );
    Ok(())
}
