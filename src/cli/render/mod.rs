//! `rptam render`: the main job.

use std::path::Path;

use anyhow::{bail, Context as _};
use glam::{DMat4, DVec3};
use rptam::baseline::{tam::TamDesc, BaselineKind, BaselineRenderer};
use rptam::camera::{Camera, KEY_LIGHT};
use rptam::coverage::CoverageDesc;
use rptam::gpu::Context;
use rptam::hatch::{Draw, Fade, HatchSettings, Renderer};
use rptam::material::{GpuBaseColor, MaterialIo};
use rptam::mesh::GpuMesh;
use rptam::outline::Outline;
use rptam::plane::PlaneView;
use rptam::scene::{Scene, SceneSource};
use rptam::style::{Style, StyleLook};
use rptam::util::names::Named as _;
use rptam::view_mesh::{ViewCounts, ViewMesh, WorldMesh};

use super::GpuArgs;

mod animation;
mod args;
mod still;

use animation::render_animation;
pub use args::RenderArgs;
pub(super) use args::STILL_BYTES_PER_PIXEL;

/// The zooms `--zoom` accepts on the plane, octaves: out past 2^-64 the levels of
/// detail run out, in past 2^120 the plane's f32 depth.
const PLANE_ZOOM: (f64, f64) = (-64.0, 120.0);
use args::{check_args, check_memory, Method, SceneKind};
use still::render_still;

/// A scene ready to draw: its mesh on the GPU and how to place the camera.
enum Placed {
    Plane(PlaneView),
    Model(Box<Scene>),
}

impl Placed {
    /// The camera at animation time `t` (0: the first frame, 1: the last; a still
    /// is `t = 0`), every --zoom, --yaw, --pitch, --roll and --pan at its value then.
    fn camera(&self, args: &RenderArgs, t: f64) -> Camera {
        if let (Placed::Model(scene), Some(n)) = (self, args.camera) {
            // `run` checked the camera first (`check_file_camera`).
            if let Ok(camera) = scene.file_camera(n, args.width, args.height) {
                return camera;
            }
        }
        let zoom = args.zoom.at(t);
        let (camera, depth) = match self {
            Placed::Plane(view) => {
                let view = PlaneView {
                    distance: view.distance * (-zoom).exp2(),
                    roll_deg: args.roll.at(t),
                    ..*view
                };
                (view.camera(args.width, args.height), view.distance)
            }
            Placed::Model(scene) => {
                let target = scene.zoom_target(
                    f64::from(args.width) / f64::from(args.height),
                    args.yaw.at(t).to_radians(),
                    args.pitch.at(t).to_radians(),
                );
                let target = match args.from_normal {
                    Some(deg) => target.tilted(deg),
                    None => target,
                };
                let gap = target.gap * (-zoom).exp2();
                (target.camera(args.width, args.height, zoom), gap)
            }
        };
        pan(camera, args.pan.at(t), depth)
    }
}

/// `camera` slid sideways (along its view's x axis) by `px` pixels measured at
/// view depth `depth`.
fn pan(mut camera: Camera, px: f64, depth: f64) -> Camera {
    if px != 0.0 {
        // proj.y_axis.y is +-1 / tan(fov_y / 2).
        let per_px = 2.0 * depth / camera.proj.y_axis.y.abs() / f64::from(camera.height);
        camera.view = DMat4::from_translation(DVec3::new(-px * per_px, 0.0, 0.0)) * camera.view;
    }
    camera
}

/// What a frame draws: a fixed mesh as it is (the plane's quad, or a model with
/// `--world-space`), or a model's world mesh through the camera-relative path.
struct Drawn<'a> {
    fixed: Option<Draw>,
    world: Option<&'a WorldMesh>,
    /// The model's base colour textures, if it has any.
    material: Option<MaterialIo>,
    /// The light follows the view ([`KEY_LIGHT`]): a model whose style sets no
    /// light of its own.
    key_light: bool,
}

impl Drawn<'_> {
    /// `settings` for the frame of `camera`: with the key light of that view
    /// where the light follows it ([`KEY_LIGHT`], above, left of and in front of
    /// the camera), so that a model facing the camera is never paper white.
    fn lit(&self, settings: &HatchSettings, camera: &Camera) -> HatchSettings {
        let mut lit = *settings;
        if self.key_light {
            lit.light_dir = camera.view_to_world(KEY_LIGHT);
        }
        lit
    }

    /// Whether the frame seen by `camera` shows any pixel of what it draws: a
    /// model's world mesh meets the ray through some pixel centre
    /// ([`WorldMesh::covers_a_pixel`]); the plane's quad and `--world-space`
    /// meshes are taken to (the plane's zoom range keeps it in view).
    fn covers_a_pixel(&self, camera: &Camera) -> bool {
        self.world.is_none_or(|w| w.covers_a_pixel(camera))
    }

    /// Renders one frame; for a model also the counts of its view mesh.
    fn render(
        &self,
        ctx: &Context,
        renderer: &mut Renderer,
        style: &Style,
        camera: &Camera,
        settings: &HatchSettings,
    ) -> rptam::Result<(rptam::hatch::Frame, Option<ViewCounts>)> {
        match (&self.fixed, self.world) {
            (Some(draw), _) => Ok((renderer.render(ctx, draw, style, camera, settings)?, None)),
            (None, Some(world)) => {
                let (frame, counts) =
                    renderer.render_world(ctx, world, self.material, style, camera, settings)?;
                Ok((frame, Some(counts)))
            }
            (None, None) => Err(rptam::Error::invalid("render", "nothing to draw")),
        }
    }
}

/// The animation --time plays (--animation, else the first), or why there is none.
fn pick_animation(scene: &Scene, args: &RenderArgs) -> anyhow::Result<usize> {
    let model = args
        .model
        .as_ref()
        .map_or(String::new(), |m| m.display().to_string());
    let Some(rig) = scene.rig.as_ref().filter(|r| !r.animations().is_empty()) else {
        bail!("{model}: --time: the model has no animations");
    };
    rig.find(args.animation.as_deref().unwrap_or("0"))
        .map_err(|e| anyhow::anyhow!("{model}: --animation: {e}"))
}

/// Refuses a still whose camera shows no pixel of the model (before anything is
/// written).
fn check_in_view(drawn: &Drawn<'_>, camera: &Camera, args: &RenderArgs) -> anyhow::Result<()> {
    if !drawn.covers_a_pixel(camera) {
        if let Some(n) = args.camera {
            bail!(
                "nothing to see: no pixel centre of the {}x{} image through --camera {n} meets the model (it looks away from it, or clips it at its znear and zfar); nothing written",
                args.width,
                args.height
            );
        }
        bail!(
            "nothing to see: no pixel centre of the {}x{} image meets the model at --zoom {} (with --yaw {}, --pitch {}); nothing written. Zoom in, or change --yaw, --pitch or --from-normal",
            args.width,
            args.height,
            args.zoom.from,
            args.yaw.from,
            args.pitch.from
        );
    }
    Ok(())
}

/// Refuses zooms beyond what the scene's precision proves: the plane's
/// [`PlaneView::zoom_range`], a model's [`rptam::scene::ZoomTarget::precise_zoom_limit`].
fn check_precision(args: &RenderArgs, placed: &Placed) -> anyhow::Result<()> {
    let zooms = [args.zoom.from, args.zoom.to];
    match placed {
        Placed::Plane(view) => {
            let (lo, hi) = view.zoom_range(args.height);
            let (near, far) = rptam::scene::plane::PLANE_DISTANCE;
            for k in zooms {
                if !(lo..=hi).contains(&k) {
                    // Where the range is empty, or lies wholly outside the zooms
                    // --zoom accepts, no --zoom draws this distance.
                    let (least, most) = PLANE_ZOOM;
                    let range = if lo > hi {
                        "no zoom".to_string()
                    } else if hi < least || lo > most {
                        format!(
                            "only from 2^{lo:.1} to 2^{hi:.1}, outside the zooms --zoom accepts ({least} to {most}): no --zoom draws this distance"
                        )
                    } else {
                        format!("from 2^{lo:.1} to 2^{hi:.1}")
                    };
                    bail!(
                        "invalid --zoom {k} with --distance {} at height {}: the plane holds its precision {range} (the camera distance times 2^-zoom within {near:e} to {far:e}, where f32 positions and their squares stay normal; and a pixel spanning at least {} spacings of its UV in the {} bits of the mesh's UV origin, so that it resolves 1/64 of a pixel)",
                        readable(args.distance),
                        args.height,
                        rptam::scene::PRECISION_ULPS,
                        rptam::scene::plane::UV_ORIGIN_BITS
                    );
                }
            }
        }
        Placed::Model(scene) => {
            let target = scene.zoom_target(
                f64::from(args.width) / f64::from(args.height),
                args.yaw.from.to_radians(),
                args.pitch.from.to_radians(),
            );
            let target = match args.from_normal {
                Some(deg) => target.tilted(deg),
                None => target,
            };
            let limit = target.precise_zoom_limit(args.height);
            for k in zooms {
                if k > limit {
                    bail!(
                        "invalid --zoom {k}: at this model's zoom target (coordinates up to {:.3e} units from the model frame's origin) f64 resolves 1/64 of a pixel of a {}-pixel-high image only up to 2^{limit:.1}",
                        target.focus.abs().max_element(),
                        args.height
                    );
                }
            }
        }
    }
    Ok(())
}

fn style_and_settings(
    args: &RenderArgs,
    model: bool,
    base_color: [f64; 3],
) -> anyhow::Result<(Style, HatchSettings, bool)> {
    let seeds = args.seeds.unwrap_or(64);
    let (mut style, look): (Style, StyleLook) = match &args.style {
        Some(path) => {
            if args.seeds.is_some() || args.layers.is_some() {
                bail!(
                    "--seeds and --layers set up the presets, and {} sets its own: leave them out with --style",
                    path.display()
                );
            }
            Style::from_file(path)?
        }
        None => args
            .preset
            .style(seeds, args.rng_seed)
            .context("invalid style")?,
    };
    if let (Some(l), None) = (args.layers, &args.style) {
        if l == 0 || l as usize > style.layers.len().max(rptam::layout::MAX_LAYERS as usize) {
            bail!(
                "invalid --layers {l}: expected 1 to {}",
                rptam::layout::MAX_LAYERS
            );
        }
        // The preset's density and stroke size, on `l` layers.
        let stroke_px = style.layers[0].stroke_px;
        let mut layered = Style::cross_hatch(seeds, l, args.rng_seed)?;
        layered.density = style.density;
        for layer in &mut layered.layers {
            layer.stroke_px = stroke_px;
        }
        layered.validate()?;
        style = layered;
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
        settings.ambient = 0.25;
    }
    let key_light = model && look.light_dir.is_none();
    settings.apply_look(&look);
    settings.tone_fade = args.tone_fade.unwrap_or(settings.tone_fade);
    settings.lod_fade = args.lod_fade.unwrap_or(settings.lod_fade);
    settings.modulate = args.modulate.unwrap_or(settings.modulate);
    settings.interleave = args.interleave.unwrap_or(settings.interleave);
    if let Some(q) = args.interleave {
        if settings.tone_fade != Fade::Interleaved && settings.lod_fade != Fade::Interleaved {
            bail!(
                "--interleave {q} has no effect: it sets the fraction of strokes in transition of interleaved fading, and this style fades {} over tone and {} over level of detail; add --tone-fade interleaved or --lod-fade interleaved, or leave --interleave out",
                settings.tone_fade.name(),
                settings.lod_fade.name()
            );
        }
    }
    settings.tone_fill = args.fill.unwrap_or(settings.tone_fill);
    settings.tone_curve = args.tone_curve;
    settings.specular[0] = args.specular;
    settings.depth_prepass = args.depth_prepass;
    settings.outline = outline_option(
        settings.outline,
        args.outline,
        args.outline_width,
        args.crease_deg,
    )?;
    settings.coverage.validate()?;
    Ok((style, settings, key_light))
}

/// The outline of the command line's --outline, --outline-width and --crease-deg
/// on top of the style's (`style`).
pub fn outline_option(
    style: Option<Outline>,
    on: bool,
    width_px: Option<f64>,
    crease_deg: Option<f64>,
) -> anyhow::Result<Option<Outline>> {
    if !on && width_px.is_none() && crease_deg.is_none() {
        return Ok(style);
    }
    let base = style.unwrap_or_default();
    let outline = Outline {
        width_px: width_px.unwrap_or(base.width_px),
        crease_deg: crease_deg.unwrap_or(base.crease_deg),
    };
    outline.validate("--outline")?;
    Ok(Some(outline))
}

pub fn run(gpu: &GpuArgs, args: &RenderArgs) -> anyhow::Result<()> {
    check_args(args)?;
    check_memory(gpu, args)?;
    // Everything that can fail on bad input is checked before any output is written.
    let placed = match (&args.model, args.scene) {
        (Some(path), _) => Placed::Model(Box::new(Scene::load(&SceneSource::Gltf {
            path: path.clone(),
            options: args.gltf.load_options(gpu.budget().limit()),
        })?)),
        (None, SceneKind::Teapot) => Placed::Model(Box::new(Scene::load(&SceneSource::Teapot {
            level: args.tessellation,
        })?)),
        (None, SceneKind::Plane) => {
            let view = PlaneView {
                tilt_deg: args.tilt,
                roll_deg: args.roll.from,
                distance: args.distance,
                uv_scale: args.uv_scale,
                absolute_uv: args.absolute_uv,
                ..PlaneView::default()
            };
            Placed::Plane(view)
        }
        (None, SceneKind::Smoke) => return render_smoke(gpu, args),
    };
    // --time: a still is posed here (framed as posed); an animation keeps the rest
    // pose for the camera and poses each frame.
    let mut placed = placed;
    let animation = match (&mut placed, &args.time) {
        (Placed::Model(scene), Some(time)) => {
            let a = pick_animation(scene, args)?;
            if time.from == time.to {
                scene.set_pose(Some(a), time.from);
                None
            } else {
                Some(a)
            }
        }
        _ => None,
    };
    check_file_camera(args, &placed)?;
    check_precision(args, &placed)?;
    if let Placed::Model(scene) = &placed {
        if let Some(note) = super::charts_note(scene) {
            eprintln!("note: {note}");
        }
        for note in &scene.notes {
            eprintln!("note: {note}");
        }
    }
    let (style, settings, key_light) = match &placed {
        Placed::Model(scene) => style_and_settings(args, true, scene.base_color)?,
        Placed::Plane(_) => style_and_settings(args, false, HatchSettings::default().base_color)?,
    };
    let with_reference = args.reference.is_some() || args.diff.is_some();
    if with_reference && (args.pan.from != 0.0 || args.pan.to != 0.0) {
        bail!("--reference and --diff render the unpanned view: leave out --pan");
    }
    if with_reference && args.frames > 1 {
        bail!("--reference and --diff compare a still: leave out --frames");
    }
    let ctx = gpu.context()?;
    // The plane draws its camera-relative quad; models go through the one
    // camera-relative path of `rptam::view_mesh`, rebuilt for each frame (unless
    // --world-space asks for the model's own mesh, to compare).
    let (fixed_mesh, world) = match &placed {
        Placed::Plane(view) => {
            // The quad spans 64 camera distances around the looked-at point: zoomed
            // out, it is built for the farthest camera, or the view shows its edge.
            let farthest = PlaneView {
                distance: view.distance * (-args.zoom.from.min(args.zoom.to).min(0.0)).exp2(),
                ..*view
            };
            (Some(GpuMesh::new(&ctx, &farthest.mesh(), "plane")?), None)
        }
        Placed::Model(scene) if args.world_space => {
            (Some(GpuMesh::new(&ctx, &scene.mesh, "model")?), None)
        }
        Placed::Model(scene) => (None, Some(WorldMesh::of_scene(scene)?)),
    };
    // SAFETY: every submission that uses it is waited for (the renderers wait).
    let fixed_mesh = fixed_mesh.map(|m| unsafe { rptam::gpu::Scoped::new(&ctx, m) });
    let textures = match &placed {
        Placed::Model(scene) => scene.textures.as_ref(),
        Placed::Plane(_) => None,
    };
    let material = match textures {
        Some(t) => Some(GpuBaseColor::new(&ctx, t, "base colour")?),
        None => None,
    };
    // SAFETY: every submission that uses it is waited for (the renderers wait).
    let material = unsafe { rptam::gpu::Scoped::new(&ctx, material) };
    // SAFETY: every submission that uses it is waited for (the renderers wait).
    let mut renderer =
        unsafe { rptam::gpu::Scoped::new(&ctx, Renderer::new(&ctx, args.width, args.height)?) };
    // Cluster counts are for the report only.
    renderer.set_cluster_counts(args.json);
    renderer.set_cluster_skip(args.cluster_skip);
    let material_io = material.as_ref().map(GpuBaseColor::io);
    let drawn = Drawn {
        fixed: fixed_mesh.as_ref().map(|m| Draw {
            mesh: m.io(),
            model: DMat4::IDENTITY,
            uv_origin: match &placed {
                Placed::Plane(view) => view.uv_origin(),
                Placed::Model(_) => [0.0, 0.0],
            },
            material: material_io,
        }),
        world: world.as_ref(),
        material: material_io,
        key_light,
    };
    if args.method != Method::Rptam {
        if args.outline || args.outline_width.is_some() || args.crease_deg.is_some() {
            bail!(
                "outlines are drawn with the RPTAM hatching: leave out --outline, --outline-width and --crease-deg with --method {:?}",
                args.method
            );
        }
        if args.frames > 1 || with_reference {
            bail!(
                "--method {:?} renders stills without a reference",
                args.method
            );
        }
        let kind = match args.method {
            Method::Tam => BaselineKind::Tam,
            Method::Dst => BaselineKind::Dst,
            _ => BaselineKind::Floor,
        };
        // SAFETY: every submission that uses it is waited for (the renderers wait).
        let mut baselines = unsafe {
            rptam::gpu::Scoped::new(
                &ctx,
                BaselineRenderer::new(&ctx, args.width, args.height, &TamDesc::default())?,
            )
        };
        let camera = placed.camera(args, 0.0);
        check_in_view(&drawn, &camera, args)?;
        let settings = drawn.lit(&settings, &camera);
        let frame = match (&drawn.fixed, drawn.world) {
            (Some(draw), _) => baselines.render(&ctx, kind, draw, &style, &camera, &settings)?,
            (None, Some(world)) => {
                let view = world.view_mesh(&camera, &style, settings.level_limit);
                // SAFETY: `render` waits for the frame that reads it.
                let gpu = unsafe { rptam::gpu::Scoped::new(&ctx, view.upload(&ctx)?) };
                let draw = ViewMesh::draw(&gpu, drawn.material);
                baselines.render(&ctx, kind, &draw, &style, &view.camera, &settings)?
            }
            (None, None) => bail!("nothing to draw"),
        };
        super::check_validation(&ctx)?;
        save(&frame.image, &args.out)?;
        println!(
            "wrote {} ({kind:?}, {:.2} ms)",
            args.out.display(),
            frame.ms
        );
        return Ok(());
    }
    if args.frames > 1 {
        return render_animation(
            &ctx,
            &mut renderer,
            &drawn,
            &placed,
            animation,
            &style,
            &settings,
            args,
        );
    }
    render_still(
        &ctx,
        &mut renderer,
        &drawn,
        &placed,
        &style,
        &settings,
        args,
    )
}

fn save<P, C>(image: &image::ImageBuffer<P, C>, path: &Path) -> anyhow::Result<()>
where
    P: image::PixelWithColorType,
    [P::Subpixel]: image::EncodableLayout,
    C: std::ops::Deref<Target = [P::Subpixel]>,
{
    super::interrupt::save_png(image, path)
}

/// Mean ink (1 - intensity) of an image.
/// Refuses a `--camera` the model cannot render through, naming it and why; notes
/// an `aspectRatio` (perspective) or `xmag / ymag` (orthographic) of the file that
/// differs from the image's (the image's is used, so pixels stay square).
fn check_file_camera(args: &RenderArgs, placed: &Placed) -> anyhow::Result<()> {
    let (Placed::Model(scene), Some(n)) = (placed, args.camera) else {
        return Ok(());
    };
    scene
        .file_camera(n, args.width, args.height)
        .with_context(|| {
            format!(
                "--camera {n} of {}",
                args.model
                    .as_deref()
                    .unwrap_or(std::path::Path::new("the model"))
                    .display()
            )
        })?;
    let image = f64::from(args.width) / f64::from(args.height);
    let differs = |a: f64| (a / image - 1.0).abs() > 1e-3;
    // The image height at --width with the aspect ratio `a` (at least 1 pixel).
    let matching_height = |a: f64| (f64::from(args.width) / a).round().max(1.0);
    match scene.cameras[n].projection {
        rptam::model::cameras::Projection::Perspective {
            aspect_ratio: Some(a),
            ..
        } if differs(a) => eprintln!(
            "note: camera {n}'s aspectRatio is {a}; the image's {}x{} ({image:.4}) is used (its yfov is kept; --height {} gives the file's)",
            args.width,
            args.height,
            matching_height(a)
        ),
        rptam::model::cameras::Projection::Orthographic { xmag, ymag, .. }
            if differs(xmag / ymag) =>
        {
            eprintln!(
                "note: camera {n}'s xmag / ymag is {:.4}; the image's {}x{} ({image:.4}) is used (its ymag is kept: the view is {:.4} units wide instead of 2 xmag = {:.4}; --height {} gives the file's)",
                xmag / ymag,
                args.width,
                args.height,
                2.0 * ymag * image,
                2.0 * xmag,
                matching_height(xmag / ymag)
            );
        }
        _ => {}
    }
    Ok(())
}

/// What `render` says of a model whose visible surface came out paper white.
const PAPER_WHITE_NOTE: &str = "the visible surface is paper white everywhere: no pixel of the model is dark enough for a stroke (the light falls on what the camera sees almost head-on, on a bright base colour); light it from another side with a --style file's light_dir (a direction towards the light, in the model's z-up frame), lower its ambient, or turn the view with --yaw and --pitch";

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

/// `x` as a user would write it: plain decimals in the everyday range, scientific
/// notation outside it (so `--distance 1e300` is echoed as `1e300`, not as 301
/// digits).
fn readable(x: f64) -> String {
    if x == 0.0 || (1e-4..1e9).contains(&x.abs()) {
        format!("{x}")
    } else {
        format!("{x:e}")
    }
}
