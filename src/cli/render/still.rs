//! `rptam render` of a still: timings over --repeat, the f64 reference and the diff.

use anyhow::Context as _;
use rptam::gpu::Context;
use rptam::hatch::{HatchSettings, Renderer};
use rptam::outline;
use rptam::plane::PlaneView;
use rptam::style::Style;

use super::args::RenderArgs;
use super::{check_in_view, mean_ink, save, Drawn, Placed, PAPER_WHITE_NOTE};
use crate::cli::measure::{cpu_ms, load_average, median, raster_cpu_ns};

/// Renders the still (`--repeat` times, the median timed), compares it with the f64
/// reference when --reference or --diff asks, and writes the image and the report.
pub(super) fn render_still(
    ctx: &Context,
    renderer: &mut Renderer,
    drawn: &Drawn<'_>,
    placed: &Placed,
    style: &Style,
    settings: &HatchSettings,
    args: &RenderArgs,
) -> anyhow::Result<()> {
    let with_reference = args.reference.is_some() || args.diff.is_some();
    let camera = placed.camera(args, 0.0);
    check_in_view(drawn, &camera, args)?;
    let settings = &drawn.lit(settings, &camera);
    let (mut frame, counts) = drawn
        .render(ctx, renderer, style, &camera, settings)
        .context("rendering failed")?;
    let first = frame.timings;
    let mut hatch_ms = vec![frame.timings.hatch_ms];
    let mut outline_ms: Vec<f64> = frame.timings.outline_ms.into_iter().collect();
    // lavapipe's rasterizer CPU time of each repeated frame (which other load on
    // the machine does not inflate).
    let mut raster_ms = Vec::new();
    if args.repeat > 1 {
        hatch_ms.clear();
        outline_ms.clear();
        let bar = indicatif::ProgressBar::new(u64::from(args.repeat - 1));
        for _ in 1..args.repeat {
            let before = raster_cpu_ns();
            frame = drawn
                .render(ctx, renderer, style, &camera, settings)
                .context("rendering failed")?
                .0;
            raster_ms.extend(cpu_ms(before, raster_cpu_ns()));
            hatch_ms.push(frame.timings.hatch_ms);
            outline_ms.extend(frame.timings.outline_ms);
            bar.inc(1);
        }
        bar.finish_and_clear();
    }
    crate::cli::check_validation(ctx)?;
    hatch_ms.sort_by(f64::total_cmp);
    let median_ms = hatch_ms[hatch_ms.len() / 2];
    outline_ms.sort_by(f64::total_cmp);
    let outline_median_ms = outline_ms.get(outline_ms.len() / 2).copied();
    let mut report = serde_json::json!({
        "device": ctx.info().name, "driver": ctx.info().driver,
        "width": args.width, "height": args.height, "seeds": style.max_seeds(), "layers": style.layers.len(),
        "path": args.path, "lod": args.lod,
        "first_frame": first, "hatch_ms_median": median_ms, "frames_timed": hatch_ms.len(),
        "raster_cpu_ms_median": (!raster_ms.is_empty()).then(|| median(&raster_ms)),
        "load_average": load_average(),
        "outline": settings.outline, "outline_ms_median": outline_median_ms,
        "ink": mean_ink(&frame.image),
    });
    if let Placed::Model(scene) = &placed {
        report["primitives"] = scene.triangle_primitives.into();
        report["charted_primitives"] = scene.charted_primitives.into();
        // The scene frame's origin in the file's world (z up): cameras and bounds
        // are relative to it.
        report["origin"] = serde_json::to_value(scene.origin)?;
    }
    if let Some(counts) = counts {
        report["view_mesh"] = serde_json::to_value(counts)?;
    }
    report["skips"] = serde_json::to_value(frame.skips)?;
    report["fragments_shaded"] = frame.fragments_shaded.into();
    if let Some(clusters) = &frame.clusters {
        report["clusters"] = serde_json::to_value(clusters)?;
    }
    if let Some(draws) = &frame.layer_draws {
        report["layer_draws"] = serde_json::to_value(draws)?;
    }
    if let Some(n) = args.camera {
        // The file's camera as drawn: its kind and the view it spans at this
        // image size (the aspect ratio is the image's).
        let (p00, p11) = (camera.proj.x_axis.x.abs(), camera.proj.y_axis.y.abs());
        report["camera"] = if camera.is_orthographic() {
            serde_json::json!({
                "index": n, "projection": "orthographic",
                "view_width": 2.0 / p00, "view_height": 2.0 / p11,
            })
        } else {
            serde_json::json!({
                "index": n, "projection": "perspective",
                "yfov": 2.0 * (1.0 / p11).atan(), "xfov": 2.0 * (1.0 / p00).atan(),
            })
        };
    }
    if with_reference {
        let started = std::time::Instant::now();
        let (mut reference, surface) = match &placed {
            Placed::Plane(view) => {
                let view = PlaneView {
                    distance: view.distance * (-args.zoom.from).exp2(),
                    ..*view
                };
                let image = rptam::reference::render_plane(
                    &view,
                    style,
                    renderer.stroke_textures(),
                    settings,
                    args.width,
                    args.height,
                );
                let surface = settings
                    .outline
                    .map(|_| outline::reference::plane_surface(&view, &camera));
                (image, surface)
            }
            Placed::Model(scene) => {
                let mesh = rptam::reference::ReferenceMesh::of_scene(scene)?
                    .with_sub_pixel_bits(ctx.info().limits.sub_pixel_precision_bits);
                report["triangles"] = mesh.triangle_count().into();
                let image = mesh.render(style, renderer.stroke_textures(), settings, &camera);
                (image, settings.outline.map(|_| mesh.surface(&camera)))
            }
        };
        if let (Some(o), Some(surface)) = (&settings.outline, &surface) {
            outline::reference::apply(&mut reference, &outline::reference::ink(surface, o));
        }
        let reference_ms = started.elapsed().as_secs_f64() * 1e3;
        let cmp = rptam::reference::compare(&frame.image, &reference);
        report["reference"] = serde_json::to_value(cmp)?;
        report["reference_ms"] = reference_ms.into();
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
                "vs f64 reference ({reference_ms:.0} ms): {:.4}% of {} pixels within 2/255, mean |error| {:.3}/255, max {:.1}/255; {} of {} covered pixels ({:.2}%) left out near edges",
                100.0 * cmp.within_2,
                cmp.pixels,
                cmp.mean_abs,
                cmp.max_abs,
                cmp.excluded,
                cmp.covered,
                100.0 * cmp.excluded_fraction
            );
        }
    }
    let paper = matches!(placed, Placed::Model(_)) && mean_ink(&frame.image) == 0.0;
    report["paper_white"] = paper.into();
    if paper {
        eprintln!("note: {PAPER_WHITE_NOTE}");
    }
    save(&frame.image, &args.out)?;
    if args.json {
        println!("{}", serde_json::to_string_pretty(&report)?);
    } else {
        println!(
            "wrote {} ({}x{}), hatch pass {median_ms:.2} ms{} (median of {}) on {}",
            args.out.display(),
            args.width,
            args.height,
            outline_median_ms.map_or(String::new(), |ms| format!(", outline pass {ms:.2} ms")),
            hatch_ms.len(),
            ctx.info().name
        );
    }
    Ok(())
}
