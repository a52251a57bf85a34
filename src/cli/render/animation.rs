//! `rptam render --frames N`: the animation, as a GIF and PNG frames.

use anyhow::{bail, Context as _};
use rptam::gpu::Context;
use rptam::hatch::{HatchSettings, Renderer};
use rptam::style::Style;

use glam::DMat4;
use rptam::view_mesh::WorldMesh;

use super::args::RenderArgs;
use super::{mean_ink, Drawn, Placed};

/// Renders the zoom animation: frames to a temporary folder put in place at the end
/// (see [`crate::cli::frames`]: nothing rptam did not write is ever replaced or
/// removed), and the GIF staged beside its target and renamed last, so a failure
/// (or a signal, polled between frames) leaves neither partial nor new output.
#[allow(clippy::too_many_arguments)]
pub(super) fn render_animation(
    ctx: &Context,
    renderer: &mut Renderer,
    drawn: &Drawn<'_>,
    placed: &Placed,
    animation: Option<usize>,
    style: &Style,
    settings: &HatchSettings,
    args: &RenderArgs,
) -> anyhow::Result<()> {
    let section = crate::cli::interrupt::Section::open();
    let mut frames =
        crate::cli::frames::Frames::create(crate::cli::frames::frames_dir(&args.out), args.frames)?;
    let bar = indicatif::ProgressBar::new(u64::from(args.frames))
        .with_style(
            indicatif::ProgressStyle::with_template("{msg} {bar:40} {pos}/{len} frames, eta {eta}")
                .expect("valid template"),
        )
        .with_message("rendering animation");
    let mut gif_bytes = Vec::new();
    // Frames that show no pixel of the model.
    let mut blank = Vec::new();
    let mut per_frame = Vec::new();
    {
        let mut encoder = image::codecs::gif::GifEncoder::new_with_speed(&mut gif_bytes, 10);
        encoder.set_repeat(image::codecs::gif::Repeat::Infinite)?;
        for i in 0..args.frames {
            section.check()?;
            let t = f64::from(i) / f64::from(args.frames - 1);
            let camera = placed.camera(args, t);
            // --time FROM:TO: this frame's pose through the camera-relative path.
            let time = args.time.map(|span| span.at(t));
            let posed = match (placed, animation, time) {
                (Placed::Model(scene), Some(a), Some(time)) => scene
                    .posed(Some(a), time)
                    .map(|(mesh, positions)| {
                        WorldMesh::with_positions(&mesh, &positions, DMat4::IDENTITY)
                    })
                    .transpose()?,
                _ => None,
            };
            let drawn = match &posed {
                Some(world) => Drawn {
                    fixed: None,
                    world: Some(world),
                    material: drawn.material,
                    key_light: drawn.key_light,
                },
                None => Drawn { ..*drawn },
            };
            if !drawn.covers_a_pixel(&camera) {
                blank.push(i);
            }
            let settings = &drawn.lit(settings, &camera);
            let (frame, _) = drawn
                .render(ctx, renderer, style, &camera, settings)
                .context("rendering failed")?;
            frames.write(&frame.image)?;
            per_frame.push(serde_json::json!({
                "frame": i, "zoom": args.zoom.at(t), "time": time, "timings": frame.timings, "ink": mean_ink(&frame.image),
            }));
            let delay = image::Delay::from_numer_denom_ms(80, 1);
            encoder.encode_frame(image::Frame::from_parts(frame.image, 0, 0, delay))?;
            bar.inc(1);
        }
    }
    bar.finish_and_clear();
    crate::cli::check_validation(ctx)?;
    if blank.len() == args.frames as usize {
        bail!(
            "no frame shows the model: no pixel centre of the {}x{} images meets it from --zoom {} to {} (nothing written)",
            args.width,
            args.height,
            args.zoom.from,
            args.zoom.to
        );
    }
    if !blank.is_empty() {
        eprintln!(
            "note: {} of {} frames show no pixel of the model (the first: frame {})",
            blank.len(),
            args.frames,
            blank[0]
        );
    }
    // The GIF first, beside its target: a full disk fails here, before the
    // frames folder is touched.
    let gif = rptam::output::stage(&args.out, &gif_bytes)?;
    section.check()?;
    let frames_dir = frames.dir().to_path_buf();
    let placed_frames = frames.commit()?;
    if let Err(e) = gif.commit() {
        placed_frames.undo();
        return Err(e.into());
    }
    section.check()?;
    if args.json {
        let report = serde_json::json!({
            "device": ctx.info().name, "driver": ctx.info().driver,
            "width": args.width, "height": args.height,
            "gif": args.out, "frames_dir": frames_dir, "frames": per_frame,
        });
        println!("{}", serde_json::to_string_pretty(&report)?);
        return Ok(());
    }
    println!(
        "wrote {} and {} ({} frames, zoom 2^{} to 2^{}{})",
        args.out.display(),
        frames_dir.display(),
        args.frames,
        args.zoom.from,
        args.zoom.to,
        args.time.map_or(String::new(), |t| format!(
            ", time {} to {} s",
            t.from, t.to
        ))
    );
    Ok(())
}
