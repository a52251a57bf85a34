//! `rptam bench --coherence`: the three temporal-coherence criteria of the paper
//! (strokes keep their size on screen, move with the surface, never pop), the tone
//! error and the time per frame, for rptam, TAM and DST drawn from one style, on
//! the plane, the teapot and a glTF model (the Duck) under orbit, pan, zoom and
//! light motion. What each figure means: [`metrics`].

pub mod knobs;

pub use rptam::reference::coherence as metrics;

use std::path::{Path, PathBuf};

use anyhow::Context as _;
use clap::Args;
use glam::{DMat4, DVec2, DVec3};
use rptam::baseline::{tam::TamDesc, BaselineKind, BaselineRenderer};
use rptam::camera::Camera;
use rptam::gpu::{Context, Scoped};
use rptam::hatch::{Draw, HatchSettings, Renderer};
use rptam::material::GpuBaseColor;
use rptam::mesh::GpuMesh;
use rptam::plane::PlaneView;
use rptam::reference::ReferenceMesh;
use rptam::scene::{Scene, SceneSource};
use rptam::style::{Preset, Style};
use rptam::view_mesh::{ViewMesh, WorldMesh};

use metrics::{Continuity, Extent, Shot, StrokeSize, ToneBin};

/// Options of `rptam bench --coherence`.
#[derive(Args, Debug)]
pub struct CoherenceArgs {
    /// Instead of Table 1: measure flatness (stroke length and width over a
    /// two-octave zoom and across a tilted plane's depth), motion coherence,
    /// temporal continuity, tone error per tone bin and time per frame, for rptam,
    /// TAM and DST on the plane, the teapot and the Duck under orbit, pan, zoom and
    /// light motion; uses --json, --quick.
    #[arg(long, conflicts_with_all = ["sweep", "plot", "replot", "cost_model"])]
    coherence: bool,
    /// Image size of the animations (16x16 to 1920x1200; --coherence and the
    /// fronts of --sweep).
    #[arg(long, default_value = "160x120", value_parser = super::measure::parse_size, value_name = "WxH", requires = "coherence_or_sweep")]
    coherence_resolution: (u32, u32),
    /// Steps per animation (2 to 64; each animation renders steps + 1 frames).
    #[arg(long, default_value_t = 6, requires = "coherence_or_sweep")]
    coherence_steps: u32,
    /// Side of the square flatness images, pixels (64 to 1024).
    #[arg(long, default_value_t = 384, requires = "coherence_or_sweep")]
    flatness_size: u32,
    /// The glTF model of the third scene [default: tests/data/Duck.gltf, left out
    /// with a note when it is not there].
    #[arg(long, value_name = "FILE", requires = "coherence")]
    coherence_model: Option<PathBuf>,
    /// The style all three methods draw (a style file; --coherence and the fronts
    /// of --sweep) [default: the pencil preset, 64 seeds].
    #[arg(long, value_name = "FILE", requires = "coherence_or_sweep")]
    coherence_style: Option<PathBuf>,
    /// The scenes measured (comma-separated, of plane, teapot, duck).
    #[arg(
        long,
        value_delimiter = ',',
        default_value = "plane,teapot,duck",
        value_name = "NAMES",
        requires = "coherence"
    )]
    coherence_scenes: Vec<String>,
    /// Tilt of the plane scene's animations, degrees (0 to 80; 0: the plane faces
    /// the camera, so that a pan or a roll keeps every point's level of detail and
    /// nothing fades).
    #[arg(
        long,
        default_value_t = 50.0,
        value_name = "DEG",
        requires = "coherence"
    )]
    coherence_tilt: f64,
    /// Write the report as markdown here.
    #[arg(long, value_name = "FILE", requires = "coherence")]
    coherence_markdown: Option<PathBuf>,
}

/// The fronts of `bench --sweep` (its JSON's `fronts`).
#[derive(Clone, Debug, serde::Serialize, serde::Deserialize)]
pub struct KnobsReport {
    /// Device name.
    pub device: String,
    /// Driver.
    pub driver: String,
    /// Load average (1, 5, 15 min) before.
    pub load_before: Option<[f64; 3]>,
    /// Load average after.
    pub load_after: Option<[f64; 3]>,
    /// Animation image size.
    pub resolution: (u32, u32),
    /// Timed frames per configuration and round.
    #[serde(default)]
    pub frames: u32,
    /// Timing rounds (alternating over the configurations).
    #[serde(default)]
    pub rounds: u32,
    /// The configurations' figures.
    pub points: Vec<knobs::KnobPoint>,
    /// Per error axis, the configurations on the front.
    pub fronts: Vec<(String, Vec<String>)>,
}

fn knobs_subtitle(r: &KnobsReport) -> String {
    let load = r
        .load_before
        .map_or("load average unknown".to_string(), |l| {
            format!("load average {:.1} {:.1} {:.1}", l[0], l[1], l[2])
        });
    format!(
        "{}, {}x{}, {load}",
        r.driver, r.resolution.0, r.resolution.1
    )
}

/// Writes the fronts' plots, one per error axis (`front-AXIS.png`), into `dir`.
pub fn plot_fronts(report: &KnobsReport, dir: &Path, size: (u32, u32)) -> anyhow::Result<()> {
    knobs::plot(&report.points, &knobs_subtitle(report), dir, size)
}

/// The knobs table and the fronts as markdown, with the machine and its load.
pub fn fronts_markdown(report: &KnobsReport) -> String {
    format!(
        "Run time against every error axis on the plane, {}x{}, {} ({}), load average before {:?}, after {:?}:\n\n{}",
        report.resolution.0,
        report.resolution.1,
        report.device,
        report.driver,
        report.load_before,
        report.load_after,
        knobs::markdown(&report.points)
    )
}

impl CoherenceArgs {
    /// Whether `--coherence` was given.
    pub fn requested(&self) -> bool {
        self.coherence
    }
}

/// The methods compared.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Method {
    /// This project's hatching.
    Rptam,
    /// Tonal Art Maps.
    Tam,
    /// Dynamic Solid Textures.
    Dst,
}

const METHODS: [Method; 3] = [Method::Rptam, Method::Tam, Method::Dst];

/// The animations.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Motion {
    /// The camera turns about the model (the plane: rolls about the view axis).
    Orbit,
    /// The camera slides sideways (the plane: its target moves).
    Pan,
    /// The camera moves towards the surface.
    Zoom,
    /// The light turns; the camera stays.
    Light,
}

const MOTIONS: [Motion; 4] = [Motion::Orbit, Motion::Pan, Motion::Zoom, Motion::Light];

/// What one step of each motion does (slow: a few pixels per step).
const ORBIT_DEG_PER_STEP: f64 = 0.75;
const PAN_PX_PER_STEP: f64 = 2.0;
const ZOOM_OCTAVES_PER_STEP: f64 = 1.0 / 32.0;
const LIGHT_DEG_PER_STEP: f64 = 2.0;

/// The flatness zoom: two octaves in quarter-octave steps.
const FLATNESS_OCTAVES: f64 = 2.0;
const FLATNESS_STEPS: u32 = 8;
/// The tilted plane of the flatness measurement, and its depth bands.
const FLATNESS_TILT_DEG: f64 = 60.0;
const FLATNESS_BANDS: u32 = 4;

/// One animation's figures.
#[derive(Clone, Debug, serde::Serialize)]
pub struct AnimationResult {
    /// Method.
    pub method: Method,
    /// Scene name.
    pub scene: String,
    /// Motion.
    pub motion: Motion,
    /// Frames rendered (steps + 1).
    pub frames: usize,
    /// Continuity and motion coherence (`None` if no pixel was seen twice).
    pub continuity: Option<Continuity>,
    /// Tone error per bin over all frames.
    pub tone_bins: Vec<ToneBin>,
    /// Largest |ink - target| over the bins.
    pub tone_error: f64,
    /// Median GPU time per frame, ms (rptam: coverage build included when it ran).
    pub ms_median: f64,
}

/// Both readings of one flatness image ([`metrics`]).
#[derive(Clone, Copy, Debug, serde::Serialize)]
pub struct Reading {
    /// The strokes that lie alone, measured one by one
    /// ([`metrics::isolated_strokes`]): the stroke size.
    pub strokes: Option<StrokeSize>,
    /// The texture's correlation extent ([`metrics::stroke_extent`]): it also
    /// counts each stroke's neighbours, so it follows the seed pattern's spacing.
    pub texture: Option<Extent>,
}

/// Max / min of `f` over the readings there are (NaN with fewer than 2).
fn ratio_of_read<T>(readings: &[Option<T>], f: impl Fn(&T) -> f64) -> f64 {
    let values: Vec<f64> = readings.iter().flatten().map(f).collect();
    if values.len() < 2 {
        f64::NAN
    } else {
        metrics::spread(&values)
    }
}

/// Max / min of `f` over `readings` (NaN where one has no reading).
fn ratio<T>(readings: &[Option<T>], f: impl Fn(&T) -> f64) -> f64 {
    let values: Vec<f64> = readings
        .iter()
        .map(|e| e.as_ref().map_or(f64::NAN, &f))
        .collect();
    if values.is_empty() || values.iter().any(|x| !x.is_finite()) {
        f64::NAN
    } else {
        metrics::spread(&values)
    }
}

/// Max / min of the stroke size and of the texture extent over some readings.
#[derive(Clone, Copy, Debug, serde::Serialize)]
pub struct Spreads {
    /// Stroke length (strokes alone), over the readings that found strokes
    /// alone: at least this where some did not (`missing`).
    pub length: f64,
    /// Stroke width (strokes alone), likewise.
    pub width: f64,
    /// Readings that found too few strokes alone (a stroke too small or too
    /// blurred to stand apart, as TAM's far levels).
    pub missing: usize,
    /// Texture correlation length.
    pub texture_length: f64,
    /// Texture correlation width.
    pub texture_width: f64,
}

impl Spreads {
    /// The spreads of `readings`.
    pub fn of(readings: &[Reading]) -> Spreads {
        let strokes: Vec<_> = readings.iter().map(|r| r.strokes).collect();
        let texture: Vec<_> = readings.iter().map(|r| r.texture).collect();
        Spreads {
            length: ratio_of_read(&strokes, |e| e.length),
            width: ratio_of_read(&strokes, |e| e.width),
            missing: strokes.iter().filter(|s| s.is_none()).count(),
            texture_length: ratio(&texture, |e| e.length),
            texture_width: ratio(&texture, |e| e.width),
        }
    }
}

/// Flatness of one method.
#[derive(Clone, Debug, serde::Serialize)]
pub struct FlatnessResult {
    /// Method.
    pub method: Method,
    /// The readings at each zoom step, facing plane.
    pub zoom: Vec<Reading>,
    /// The readings in each depth band (top = far) of the tilted plane.
    pub tilt: Vec<Reading>,
    /// Max / min over the zoom.
    pub zoom_spread: Spreads,
    /// Max / min across the depth bands.
    pub tilt_spread: Spreads,
    /// Per depth band, the length and width (pixels) that foreshortening gives a
    /// stroke of the layer's size sized along the detail direction, as rptam
    /// sizes it ([`foreshortened`], at the band's centre).
    pub tilt_foreshortened: Vec<Option<[f64; 2]>>,
    /// Max / min across the depth bands of the stroke length and width over
    /// `tilt_foreshortened`: the change of size that foreshortening does not
    /// explain (length, width).
    pub tilt_unexplained: [f64; 2],
    /// Mean ink against target on the facing plane at constant tones.
    pub tones: Vec<ToneBin>,
    /// Largest |ink - target| of `tones`.
    pub tone_error: f64,
}

/// The whole report.
#[derive(Clone, Debug, serde::Serialize)]
pub struct Report {
    /// Device name.
    pub device: String,
    /// Driver.
    pub driver: String,
    /// Load average (1, 5, 15 min) before and after.
    pub load_before: Option<[f64; 3]>,
    /// Load average after.
    pub load_after: Option<[f64; 3]>,
    /// Animation image size.
    pub resolution: (u32, u32),
    /// Steps per animation.
    pub steps: u32,
    /// Tilt of the plane scene, degrees.
    pub plane_tilt_deg: f64,
    /// Flatness image side.
    pub flatness_size: u32,
    /// The style: layers and density.
    pub style: String,
    /// Flatness per method (first layer of the style alone).
    pub flatness: Vec<FlatnessResult>,
    /// Per method, scene and motion.
    pub animations: Vec<AnimationResult>,
    /// What was left out, and why.
    pub notes: Vec<String>,
}

/// A scene as the measurement draws it.
enum Subject {
    Plane(PlaneView),
    Model(Box<Model>),
}

/// A model scene: the scene, its world mesh (drawn) and its f64 reference (the
/// correspondence).
struct Model {
    name: String,
    scene: Scene,
    world: WorldMesh,
    reference: ReferenceMesh,
}

impl Subject {
    fn name(&self) -> &str {
        match self {
            Subject::Plane(_) => "plane",
            Subject::Model(m) => &m.name,
        }
    }
}

/// One frame of an animation: what the camera and the light are.
#[derive(Clone, Copy, Debug)]
struct Pose {
    /// Plane: the view; models: unused.
    plane: PlaneView,
    /// Models: the camera.
    camera: Option<Camera>,
    settings: HatchSettings,
}

/// Renders the methods and keeps the GPU objects.
struct Methods<'a> {
    ctx: &'a Context,
    renderer: Renderer,
    baselines: BaselineRenderer,
    size: (u32, u32),
}

impl Methods<'_> {
    /// Renders `pose` of `subject` with `method`: the ink image and GPU ms.
    fn render(
        &mut self,
        method: Method,
        subject: &Subject,
        material: Option<rptam::material::MaterialIo>,
        style: &Style,
        pose: &Pose,
    ) -> anyhow::Result<(Vec<f64>, f64)> {
        let ctx = self.ctx;
        let kind = match method {
            Method::Rptam => None,
            Method::Tam => Some(BaselineKind::Tam),
            Method::Dst => Some(BaselineKind::Dst),
        };
        let (image, ms) = match subject {
            Subject::Plane(_) => {
                let view = &pose.plane;
                let (w, h) = self.size;
                // SAFETY: every submission that uses it is waited for (the renderers wait).
                let mesh = unsafe { Scoped::new(ctx, GpuMesh::new(ctx, &view.mesh(), "plane")?) };
                let draw = Draw {
                    mesh: mesh.io(),
                    model: DMat4::IDENTITY,
                    uv_origin: view.uv_origin(),
                    material: None,
                };
                let camera = view.camera(w, h);
                match kind {
                    None => {
                        let f = self
                            .renderer
                            .render(ctx, &draw, style, &camera, &pose.settings)?;
                        (f.image, frame_ms(&f.timings))
                    }
                    Some(k) => {
                        let f =
                            self.baselines
                                .render(ctx, k, &draw, style, &camera, &pose.settings)?;
                        (f.image, f.ms)
                    }
                }
            }
            Subject::Model(m) => {
                let world = &m.world;
                let camera = pose.camera.context("a model pose has a camera")?;
                match kind {
                    None => {
                        let (f, _) = self.renderer.render_world(
                            ctx,
                            world,
                            material,
                            style,
                            &camera,
                            &pose.settings,
                        )?;
                        (f.image, frame_ms(&f.timings))
                    }
                    Some(k) => {
                        let view = world.view_mesh(&camera, style, pose.settings.level_limit);
                        // SAFETY: `render` waits for the frame that reads it.
                        let gpu = unsafe { Scoped::new(ctx, view.upload(ctx)?) };
                        let draw = ViewMesh::draw(&gpu, material);
                        let f = self.baselines.render(
                            ctx,
                            k,
                            &draw,
                            style,
                            &view.camera,
                            &pose.settings,
                        )?;
                        (f.image, f.ms)
                    }
                }
            }
        };
        let ink = metrics::ink(&image);
        Ok((ink, ms))
    }
}

fn frame_ms(t: &rptam::hatch::FrameTimings) -> f64 {
    t.hatch_ms + t.coverage_build_ms.unwrap_or(0.0) + t.coverage_compact_ms.unwrap_or(0.0)
}

/// The exact surface points of `pose` (the correspondence), `w x h`.
fn points(
    subject: &Subject,
    pose: &Pose,
    (w, h): (u32, u32),
) -> (Camera, DVec3, Vec<Option<(DVec3, f64)>>) {
    match subject {
        Subject::Plane(_) => {
            let view = &pose.plane;
            let camera = view.camera(w, h);
            let rays = camera.rays();
            let offset = view.target.extend(0.0);
            let eye = camera.eye();
            let mut points = Vec::with_capacity((w * h) as usize);
            for y in 0..h {
                for x in 0..w {
                    points.push(view.hit(&rays, f64::from(x), f64::from(y)).map(|p| {
                        let tone =
                            rptam::reference::tone(DVec3::Z, DVec3::ONE, eye - p, &pose.settings);
                        (p + offset, tone)
                    }));
                }
            }
            (camera, offset, points)
        }
        Subject::Model(m) => {
            let reference = &m.reference;
            let camera = pose.camera.expect("a model pose has a camera");
            (
                camera,
                DVec3::ZERO,
                reference.surface_points(&camera, &pose.settings),
            )
        }
    }
}

/// The base settings: the bench's light (a ramp of tones over curved surfaces).
fn base_settings(look: &rptam::style::StyleLook, base_color: [f64; 3]) -> HatchSettings {
    let mut s = HatchSettings {
        base_color,
        light_dir: [0.2, -1.0, 1.2],
        ambient: 0.25,
        ..HatchSettings::default()
    };
    s.apply_look(look);
    s
}

fn rotate_z(v: [f64; 3], deg: f64) -> [f64; 3] {
    let (s, c) = deg.to_radians().sin_cos();
    [c * v[0] - s * v[1], s * v[0] + c * v[1], v[2]]
}

/// The pose at step `i` of `motion`.
fn pose(
    subject: &Subject,
    motion: Motion,
    i: u32,
    settings: &HatchSettings,
    (w, h): (u32, u32),
) -> Pose {
    let step = f64::from(i);
    let light = |s: &HatchSettings| HatchSettings {
        light_dir: if motion == Motion::Light {
            rotate_z(s.light_dir, LIGHT_DEG_PER_STEP * step)
        } else {
            s.light_dir
        },
        ..*s
    };
    match subject {
        Subject::Plane(base) => {
            let mut view = *base;
            // World units per pixel at the looked-at point.
            let px = 2.0 * view.distance * (view.fov_y_deg.to_radians() * 0.5).tan() / f64::from(h);
            match motion {
                Motion::Orbit => view.roll_deg += ORBIT_DEG_PER_STEP * step,
                Motion::Pan => view.target += DVec2::new(PAN_PX_PER_STEP * px * step, 0.0),
                Motion::Zoom => view.distance *= (-ZOOM_OCTAVES_PER_STEP * step).exp2(),
                Motion::Light => {}
            }
            Pose {
                plane: view,
                camera: None,
                settings: light(settings),
            }
        }
        Subject::Model(m) => {
            let scene = &m.scene;
            let (yaw, zoom) = match motion {
                Motion::Orbit => ((ORBIT_DEG_PER_STEP * step).to_radians(), 0.0),
                Motion::Zoom => (0.0, ZOOM_OCTAVES_PER_STEP * step),
                _ => (0.0, 0.0),
            };
            let mut camera = scene.camera(w, h, zoom, yaw, 0.0);
            if motion == Motion::Pan {
                // Sideways in view space by PAN_PX_PER_STEP pixels at the looked-at
                // point's depth.
                let target = scene.zoom_target(f64::from(w) / f64::from(h), 0.0, 0.0);
                let depth = target.gap;
                let px = 2.0 * depth * (1.0 / camera.proj.y_axis.y.abs()) / f64::from(h);
                camera.view =
                    DMat4::from_translation(DVec3::new(-PAN_PX_PER_STEP * px * step, 0.0, 0.0))
                        * camera.view;
            }
            Pose {
                plane: PlaneView::default(),
                camera: Some(camera),
                settings: light(settings),
            }
        }
    }
}

fn load_model(path: &Path, name: &str) -> anyhow::Result<Subject> {
    let scene = Scene::load(&SceneSource::Gltf {
        path: path.to_path_buf(),
        options: Default::default(),
    })?;
    subject_of(scene, name)
}

fn subject_of(scene: Scene, name: &str) -> anyhow::Result<Subject> {
    let world = WorldMesh::new(&scene.mesh, DMat4::IDENTITY)?;
    let reference =
        ReferenceMesh::new(&scene.mesh, DMat4::IDENTITY)?.with_textures(scene.textures.clone());
    Ok(Subject::Model(Box::new(Model {
        name: name.to_string(),
        scene,
        world,
        reference,
    })))
}

/// Runs the measurement.
pub fn run(
    gpu: &super::GpuArgs,
    args: &CoherenceArgs,
    quick: bool,
    json: Option<&Path>,
) -> anyhow::Result<()> {
    let ((w, h), steps, side) = sizes(args, quick)?;
    if let Some(path) = json {
        super::check_output("--json", path, None)?;
    }
    if let Some(path) = &args.coherence_markdown {
        super::check_output("--coherence-markdown", path, Some("md"))?;
        if let Some(j) = json {
            super::check_distinct(&[("--json", j), ("--coherence-markdown", path)])?;
        }
    }
    if !(0.0..=80.0).contains(&args.coherence_tilt) {
        anyhow::bail!(
            "invalid --coherence-tilt {}: expected 0 to 80 degrees",
            args.coherence_tilt
        );
    }
    let (style, look) = style_of(args)?;
    for name in &args.coherence_scenes {
        if !["plane", "teapot", "duck"].contains(&name.as_str()) {
            anyhow::bail!("invalid --coherence-scenes {name:?}: expected plane, teapot or duck");
        }
    }
    let wanted = |name: &str| args.coherence_scenes.iter().any(|s| s == name);
    let mut notes = Vec::new();
    let mut subjects = Vec::new();
    if wanted("plane") {
        subjects.push(Subject::Plane(PlaneView {
            tilt_deg: args.coherence_tilt,
            ..PlaneView::default()
        }));
    }
    if wanted("teapot") {
        subjects.push(subject_of(
            Scene::load(&SceneSource::Teapot {
                level: if quick { 2 } else { 8 },
            })?,
            "teapot",
        )?);
    }
    let model = args
        .coherence_model
        .clone()
        .unwrap_or_else(|| PathBuf::from("tests/data/Duck.gltf"));
    let duck = wanted("duck");
    if duck && (args.coherence_model.is_some() || model.exists()) {
        subjects.push(
            load_model(&model, "duck")
                .with_context(|| format!("--coherence-model {}", model.display()))?,
        );
    } else if duck {
        notes.push(format!(
            "no {}: the Duck left out (give --coherence-model)",
            model.display()
        ));
    }
    let load_before = super::measure::load_average();
    let ctx = gpu.context()?;
    let tam = tam_desc(quick);
    let total = (METHODS.len() * subjects.len() * MOTIONS.len()) as u64 * u64::from(steps + 1)
        + METHODS.len() as u64 * u64::from(FLATNESS_STEPS + 2 + 5);
    let bar = indicatif::ProgressBar::new(total).with_style(
        indicatif::ProgressStyle::with_template("{msg} {bar:40} {pos}/{len} frames, eta {eta}")
            .expect("valid template"),
    );
    bar.set_message("coherence");
    // SAFETY: every submission that uses them is waited for (the renderers wait).
    let renderer = unsafe { Scoped::new(&ctx, Renderer::new(&ctx, w, h)?) };
    // SAFETY: as above.
    let baselines = unsafe { Scoped::new(&ctx, BaselineRenderer::new(&ctx, w, h, &tam)?) };
    let mut methods = Methods {
        ctx: &ctx,
        renderer: Scoped::into_inner(renderer),
        baselines: Scoped::into_inner(baselines),
        size: (w, h),
    };
    let result = measure(&mut methods, &subjects, &style, &look, steps, &bar);
    let flat = result.and_then(|animations| {
        flatness(&ctx, &style, &look, side, &tam, &bar).map(|f| (animations, f))
    });
    methods.renderer.destroy(&ctx);
    methods.baselines.destroy(&ctx);
    bar.finish_and_clear();
    let (animations, flatness) = flat?;
    super::check_validation(&ctx)?;
    let report = Report {
        device: ctx.info().name.clone(),
        driver: ctx.info().driver.clone(),
        load_before,
        load_after: super::measure::load_average(),
        resolution: (w, h),
        steps,
        plane_tilt_deg: args.coherence_tilt,
        flatness_size: side,
        style: format!(
            "{} layers, F = 1/{:.0}, strokes {}",
            style.layers.len(),
            1.0 / style.density,
            style
                .layers
                .iter()
                .map(|l| format!(
                    "{}x{} px at {} deg",
                    l.stroke_px[0], l.stroke_px[1], l.angle_deg
                ))
                .collect::<Vec<_>>()
                .join(", ")
        ),
        flatness,
        animations,
        notes,
    };
    let markdown = markdown(&report);
    if let Some(path) = &args.coherence_markdown {
        rptam::output::write_atomic(path, markdown.as_bytes())?;
    }
    if let Some(path) = json {
        rptam::output::write_atomic(path, serde_json::to_string_pretty(&report)?.as_bytes())?;
    } else {
        println!("{markdown}");
    }
    Ok(())
}

/// The animation size, steps and flatness side of `args` (`quick`: tiny), checked.
fn sizes(args: &CoherenceArgs, quick: bool) -> anyhow::Result<((u32, u32), u32, u32)> {
    let ((w, h), steps, side) = if quick {
        ((48, 36), 2, 192)
    } else {
        (
            args.coherence_resolution,
            args.coherence_steps,
            args.flatness_size,
        )
    };
    super::check_range("--coherence-resolution width", w, 16, 1920, " pixels")?;
    super::check_range("--coherence-resolution height", h, 16, 1200, " pixels")?;
    super::check_range("--coherence-steps", steps, 2, 64, "")?;
    super::check_range("--flatness-size", side, 64, 1024, " pixels")?;
    Ok(((w, h), steps, side))
}

/// The style all methods draw: `--coherence-style` or the pencil preset.
fn style_of(args: &CoherenceArgs) -> anyhow::Result<(Style, rptam::style::StyleLook)> {
    Ok(match &args.coherence_style {
        Some(path) => Style::from_file(path)?,
        None => Preset::Pencil.style(64, 1)?,
    })
}

fn tam_desc(quick: bool) -> TamDesc {
    if quick {
        TamDesc {
            finest: Some(64),
            levels: 2,
            ..TamDesc::default()
        }
    } else {
        TamDesc::default()
    }
}

/// The fronts of `bench --sweep`: every knob configuration, TAM and DST on the
/// tilted plane, measured on every error axis ([`knobs`]) and timed in `rounds`
/// alternating rounds of `frames` frames.
pub fn fronts(
    ctx: &Context,
    args: &CoherenceArgs,
    quick: bool,
    (frames, rounds): (u32, u32),
) -> anyhow::Result<KnobsReport> {
    let ((w, h), steps, side) = sizes(args, quick)?;
    let (style, look) = style_of(args)?;
    let tam = tam_desc(quick);
    let load_before = super::measure::load_average();
    let bar = indicatif::ProgressBar::new(0).with_style(
        indicatif::ProgressStyle::with_template("{msg} {bar:40} {pos}/{len}, eta {eta}")
            .expect("valid template"),
    );
    bar.set_message("fronts");
    let configs = knobs::config_count(&style)? as u64;
    bar.set_length(
        configs * (2 * u64::from(steps + 1) + u64::from(FLATNESS_STEPS + 1))
            + configs * u64::from(rounds),
    );
    let new = |size: (u32, u32)| -> anyhow::Result<Methods<'_>> {
        // SAFETY: every submission that uses them is waited for (the renderers wait).
        let renderer = unsafe { Scoped::new(ctx, Renderer::new(ctx, size.0, size.1)?) };
        // SAFETY: as above.
        let baselines =
            unsafe { Scoped::new(ctx, BaselineRenderer::new(ctx, size.0, size.1, &tam)?) };
        Ok(Methods {
            ctx,
            renderer: Scoped::into_inner(renderer),
            baselines: Scoped::into_inner(baselines),
            size,
        })
    };
    let mut methods = new((w, h))?;
    let mut flat = match new((side, side)) {
        Ok(f) => f,
        Err(e) => {
            methods.renderer.destroy(ctx);
            methods.baselines.destroy(ctx);
            return Err(e);
        }
    };
    let timing = (frames, rounds);
    let points = knobs::measure(
        &mut methods,
        &mut flat,
        &style,
        &look,
        steps,
        side,
        timing,
        &bar,
    );
    for m in [methods, flat] {
        m.renderer.destroy(ctx);
        m.baselines.destroy(ctx);
    }
    bar.finish_and_clear();
    let points = points?;
    super::check_validation(ctx)?;
    Ok(KnobsReport {
        device: ctx.info().name.clone(),
        driver: ctx.info().driver.clone(),
        load_before,
        load_after: super::measure::load_average(),
        resolution: (w, h),
        frames,
        rounds,
        fronts: knobs::fronts(&points),
        points,
    })
}

fn measure(
    methods: &mut Methods<'_>,
    subjects: &[Subject],
    style: &Style,
    look: &rptam::style::StyleLook,
    steps: u32,
    bar: &indicatif::ProgressBar,
) -> anyhow::Result<Vec<AnimationResult>> {
    let size = methods.size;
    let mut results = Vec::new();
    for subject in subjects {
        let (base_color, textures) = match subject {
            Subject::Plane(_) => (HatchSettings::default().base_color, None),
            Subject::Model(m) => (m.scene.base_color, m.scene.textures.as_ref()),
        };
        let material = match textures {
            Some(t) => Some(GpuBaseColor::new(methods.ctx, t, "base colour")?),
            None => None,
        };
        // SAFETY: every submission that uses it is waited for (the renderers wait).
        let material = unsafe { Scoped::new(methods.ctx, material) };
        let io = material.as_ref().map(GpuBaseColor::io);
        let settings = base_settings(look, base_color);
        for motion in MOTIONS {
            let poses: Vec<Pose> = (0..=steps)
                .map(|i| pose(subject, motion, i, &settings, size))
                .collect();
            let correspondence: Vec<_> = poses.iter().map(|p| points(subject, p, size)).collect();
            for method in METHODS {
                let mut shots = Vec::new();
                let mut times = Vec::new();
                for (p, (camera, offset, pts)) in poses.iter().zip(&correspondence) {
                    let (ink, ms) = methods.render(method, subject, io, style, p)?;
                    times.push(ms);
                    shots.push(Shot {
                        ink,
                        camera: *camera,
                        offset: *offset,
                        points: pts.clone(),
                    });
                    bar.inc(1);
                }
                let bins = metrics::tone_bins(&shots);
                times.sort_by(f64::total_cmp);
                results.push(AnimationResult {
                    method,
                    scene: subject.name().to_string(),
                    motion,
                    frames: shots.len(),
                    continuity: metrics::continuity(&shots),
                    tone_error: metrics::tone_error(&bins),
                    tone_bins: bins,
                    ms_median: times[times.len() / 2],
                });
            }
        }
    }
    Ok(results)
}

/// The facing plane of the flatness zoom for `one` (a one-layer style) at its
/// nearest: level fraction 0 at the centre (one UV unit spans 1/F pixels).
fn flatness_view(one: &Style, side: u32) -> PlaneView {
    let facing = rptam::tone_ramp::RampView {
        tilt_deg: 0.0,
        lod_fraction: 0.0,
    }
    .plane(one, side);
    PlaneView {
        fov_y_deg: 30.0,
        distance: facing.distance * (5f64.to_radians().tan() / 15f64.to_radians().tan()),
        ..facing
    }
}

/// The flatness lighting of `one`: a constant tone its layer reaches, mid-range
/// (the texture's extent).
fn flatness_light(one: &Style, settings: &HatchSettings) -> HatchSettings {
    let r = one.layers[0].tone_range;
    let mid_tone = 0.5 * (r[0] + r[1]).min(1.0);
    rptam::tone_ramp::constant_tone(settings, mid_tone.clamp(0.2, 0.5))
}

/// The tone of the stroke-size images: with sequential fading a few strokes per
/// seed tile, lying apart.
const SPARSE_TONE: f64 = 0.06;

/// The lighting of the stroke-size images: [`SPARSE_TONE`], the strokes fading in
/// one by one (sequential tone fading; the level of detail's fading is the
/// style's). With opacity modulation the fading changes which strokes show and
/// how dark, never their size.
fn sparse_light(settings: &HatchSettings) -> HatchSettings {
    HatchSettings {
        tone_fade: rptam::hatch::Fade::Sequential,
        ..rptam::tone_ramp::constant_tone(settings, SPARSE_TONE)
    }
}

/// The readings of `view` drawn by `method` with `one` (a one-layer style) in
/// each of `rects`: the strokes at [`sparse_light`], the texture at
/// [`flatness_light`].
#[allow(clippy::too_many_arguments)]
fn read_view(
    methods: &mut Methods<'_>,
    method: Method,
    one: &Style,
    settings: &HatchSettings,
    view: PlaneView,
    rects: &[(u32, u32, u32, u32)],
    bar: &indicatif::ProgressBar,
) -> anyhow::Result<Vec<Reading>> {
    let plane = Subject::Plane(PlaneView::default());
    let side = methods.size.0;
    let mut draw = |lit: HatchSettings| {
        let pose = Pose {
            plane: view,
            camera: None,
            settings: lit,
        };
        methods
            .render(method, &plane, None, one, &pose)
            .map(|r| r.0)
    };
    let sparse = draw(sparse_light(settings))?;
    let texture = draw(flatness_light(one, settings))?;
    bar.inc(1);
    Ok(rects
        .iter()
        .map(|&rect| Reading {
            strokes: metrics::isolated_strokes(&sparse, side, rect),
            texture: metrics::stroke_extent(&texture, side, rect),
        })
        .collect())
}

/// The on-screen length and width (pixels) of a stroke of `px` (length, width)
/// at `angle_deg` in UV space, sized along the detail direction `h` (across the
/// stroke in UV) as rptam sizes it (docs/method.md section 3: `e` pixels along
/// the image of `h`), at pixel `(x, y)` of `view` on a `side`-pixel square image.
/// With `J` the UV-to-pixel Jacobian there and `s` the stroke direction, the
/// stroke's image is a parallelogram with sides `J s` and `J h`: its length is
/// `px[0] |J s| / |J h|` and its width across it `px[1] |J s x J h| / (|J s| |J h|)`.
/// On a foreshortened surface `J s` and `J h` are not perpendicular: the stroke
/// is thinner (and sheared) by the sine of their angle, which no isotropic level
/// of detail changes.
pub fn foreshortened(
    view: &PlaneView,
    side: u32,
    (x, y): (f64, f64),
    angle_deg: f64,
    px: [f64; 2],
) -> Option<[f64; 2]> {
    let camera = view.camera(side, side);
    let rays = camera.rays();
    let uv = |x: f64, y: f64| view.hit(&rays, x, y).map(|p| view.uv_at(p.truncate()));
    let d = 0.5;
    let du_dx = (uv(x + d, y)? - uv(x - d, y)?) / (2.0 * d);
    let du_dy = (uv(x, y + d)? - uv(x, y - d)?) / (2.0 * d);
    let to_px = glam::DMat2::from_cols(du_dx, du_dy).inverse();
    let (sin, cos) = angle_deg.to_radians().sin_cos();
    let (js, jh) = (to_px * DVec2::new(cos, sin), to_px * DVec2::new(-sin, cos));
    let (ls, lh) = (js.length(), jh.length());
    (ls.is_finite() && lh > 0.0)
        .then(|| [px[0] * ls / lh, px[1] * js.perp_dot(jh).abs() / (ls * lh)])
}

/// The readings at each step of the two-octave zoom of the facing plane, drawn
/// by `method` with `one` (a one-layer style).
fn zoom_extents(
    methods: &mut Methods<'_>,
    method: Method,
    one: &Style,
    settings: &HatchSettings,
    side: u32,
    bar: &indicatif::ProgressBar,
) -> anyhow::Result<Vec<Reading>> {
    let facing = flatness_view(one, side);
    // All but a margin of the image: the extent of a window of a few strokes is
    // noisy (the middle half read rptam's fixed-size strokes 1.26x apart over the
    // zoom, this one 1.15x).
    let centre = (side / 16, side / 16, 15 * side / 16, 15 * side / 16);
    let mut zoom = Vec::new();
    for i in 0..=FLATNESS_STEPS {
        let view = PlaneView {
            distance: facing.distance
                * (FLATNESS_OCTAVES * f64::from(i) / f64::from(FLATNESS_STEPS)).exp2(),
            ..facing
        };
        zoom.extend(read_view(
            methods,
            method,
            one,
            settings,
            view,
            &[centre],
            bar,
        )?);
    }
    Ok(zoom)
}

/// Flatness on the plane with the style's first layer alone, and the tone at
/// constant tones on the facing plane.
fn flatness(
    ctx: &Context,
    style: &Style,
    look: &rptam::style::StyleLook,
    side: u32,
    tam: &TamDesc,
    bar: &indicatif::ProgressBar,
) -> anyhow::Result<Vec<FlatnessResult>> {
    let one = Style {
        layers: style.layers[..1].to_vec(),
        ..style.clone()
    };
    let settings = base_settings(look, HatchSettings::default().base_color);
    // SAFETY: every submission that uses them is waited for (the renderers wait).
    let renderer = unsafe { Scoped::new(ctx, Renderer::new(ctx, side, side)?) };
    // SAFETY: as above.
    let baselines = unsafe { Scoped::new(ctx, BaselineRenderer::new(ctx, side, side, tam)?) };
    let mut methods = Methods {
        ctx,
        renderer: Scoped::into_inner(renderer),
        baselines: Scoped::into_inner(baselines),
        size: (side, side),
    };
    let result = (|| -> anyhow::Result<Vec<FlatnessResult>> {
        let mut out = Vec::new();
        let plane = Subject::Plane(PlaneView::default());
        let facing = flatness_view(&one, side);
        for method in METHODS {
            let zoom = zoom_extents(&mut methods, method, &one, &settings, side, bar)?;
            let tilted = PlaneView {
                tilt_deg: FLATNESS_TILT_DEG,
                ..facing
            };
            let band = side / FLATNESS_BANDS;
            let rects: Vec<_> = (0..FLATNESS_BANDS)
                .map(|b| (side / 8, b * band, side - side / 8, (b + 1) * band))
                .collect();
            let tilt = read_view(&mut methods, method, &one, &settings, tilted, &rects, bar)?;
            let layer = &one.layers[0];
            let expected: Vec<Option<[f64; 2]>> = (0..FLATNESS_BANDS)
                .map(|b| {
                    let centre = (
                        0.5 * f64::from(side),
                        (f64::from(b) + 0.5) * f64::from(band),
                    );
                    foreshortened(&tilted, side, centre, layer.angle_deg, layer.stroke_px)
                })
                .collect();
            let unexplained = |k: usize| -> f64 {
                let v: Vec<Option<f64>> = tilt
                    .iter()
                    .zip(&expected)
                    .map(|(r, e)| {
                        let (r, e) = (r.strokes?, (*e)?);
                        Some([r.length, r.width][k] / e[k])
                    })
                    .collect();
                ratio(&v, |x| *x)
            };
            out.push(FlatnessResult {
                method,
                zoom_spread: Spreads::of(&zoom),
                tilt_spread: Spreads::of(&tilt),
                tilt_unexplained: [unexplained(0), unexplained(1)],
                tilt_foreshortened: expected,
                tone_error: f64::NAN,
                zoom,
                tilt,
                tones: Vec::new(),
            });
        }
        // After all methods' flatness (one style change for the baselines).
        for result in &mut out {
            let method = result.method;
            // Tone at constant tones on the facing plane (the whole style).
            let mut tones = Vec::new();
            let ramp = rptam::tone_ramp::RampView {
                tilt_deg: 0.0,
                lod_fraction: 0.5,
            };
            let view = ramp.plane(style, side);
            for t in [0.15, 0.35, 0.55, 0.75, 0.95] {
                let pose = Pose {
                    plane: view,
                    camera: None,
                    settings: rptam::tone_ramp::constant_tone(&settings, t),
                };
                let (ink, _) = methods.render(method, &plane, None, style, &pose)?;
                let (rw, rh) = ramp.measured_region(style, side);
                let (x0, y0) = ((side - rw) / 2, (side - rh) / 2);
                let mut sum = 0.0;
                for y in y0..y0 + rh {
                    for x in x0..x0 + rw {
                        sum += ink[(y * side + x) as usize];
                    }
                }
                let n = (rw * rh) as usize;
                tones.push(ToneBin {
                    from: t,
                    pixels: n,
                    target: t,
                    ink: sum / n as f64,
                });
                bar.inc(1);
            }
            result.tone_error = metrics::tone_error(&tones);
            result.tones = tones;
        }
        Ok(out)
    })();
    methods.renderer.destroy(ctx);
    methods.baselines.destroy(ctx);
    result
}

fn fmt(x: f64, digits: usize) -> String {
    if x.is_finite() {
        format!("{x:.digits$}")
    } else {
        "-".to_string()
    }
}

/// The report as markdown tables.
pub fn markdown(r: &Report) -> String {
    let mut s = String::new();
    s.push_str(&format!(
        "Temporal coherence, {} ({}), animations {}x{} with {} steps (the plane tilted {} degrees), flatness {}x{}; style: {}; load average before {:?}, after {:?}.\n\n",
        r.device, r.driver, r.resolution.0, r.resolution.1, r.steps, r.plane_tilt_deg, r.flatness_size, r.flatness_size, r.style, r.load_before, r.load_after
    ));
    s.push_str("Flatness (first layer alone; max/min, 1 is ideal; strokes: the strokes that lie alone, measured one by one; texture: the autocorrelation, which also counts neighbouring strokes) and tone (facing plane, constant tones):\n\n");
    s.push_str("| method | length over 2-octave zoom | width over zoom | length across depth | width across depth | length across depth, foreshortening out | width across depth, foreshortening out | texture length, zoom | texture width, zoom | texture length, depth | texture width, depth | tone error (max over 0.15..0.95) |\n|---|---|---|---|---|---|---|---|---|---|---|---|\n");
    for f in &r.flatness {
        let (z, t) = (f.zoom_spread, f.tilt_spread);
        // At least the figure where some readings found no strokes alone.
        let least = |x: f64, sp: &Spreads| {
            if sp.missing > 0 && x.is_finite() {
                format!(">= {} ({} unread)", fmt(x, 2), sp.missing)
            } else {
                fmt(x, 2)
            }
        };
        s.push_str(&format!(
            "| {:?} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} |\n",
            f.method,
            least(z.length, &z),
            least(z.width, &z),
            least(t.length, &t),
            least(t.width, &t),
            fmt(f.tilt_unexplained[0], 2),
            fmt(f.tilt_unexplained[1], 2),
            fmt(z.texture_length, 2),
            fmt(z.texture_width, 2),
            fmt(t.texture_length, 2),
            fmt(t.texture_width, 2),
            fmt(f.tone_error, 3)
        ));
    }
    s.push_str("\nAnimations: motion coherence (warped residual / unrelated, 0 ideal; glued: the same for the first frame glued to the surface, what resampling alone costs), change per step (median, ink), largest step / median (1 ideal), two steps / one (2 = proportional), tone error (max over tone bins), GPU ms per frame (median):\n\n");
    s.push_str("| scene | motion | method | coherence | glued | change | max/median | 2-step/1-step | tone error | ms |\n|---|---|---|---|---|---|---|---|---|---|\n");
    for a in &r.animations {
        let c = a.continuity;
        s.push_str(&format!(
            "| {} | {:?} | {:?} | {} | {} | {} | {} | {} | {} | {} |\n",
            a.scene,
            a.motion,
            a.method,
            c.map_or("-".into(), |c| fmt(c.motion_coherence, 3)),
            c.map_or("-".into(), |c| fmt(c.glued_coherence, 3)),
            c.map_or("-".into(), |c| fmt(c.median_change, 4)),
            c.map_or("-".into(), |c| fmt(c.max_over_median, 2)),
            c.map_or("-".into(), |c| fmt(c.scaling, 2)),
            fmt(a.tone_error, 3),
            fmt(a.ms_median, 2)
        ));
    }
    for n in &r.notes {
        s.push_str(&format!("\nNote: {n}\n"));
    }
    s
}
