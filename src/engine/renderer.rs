//! [`Hatcher`], which records the hatching into a host's command buffers with any
//! number of frames in flight, and [`Renderer`], a headless hatcher with its own
//! target, with the "skip what the scene does not need" rules.

use ash::vk;

use super::{CoverageUpdate, StyleResources};
use crate::engine::view_mesh::{
    ClusterCounts, ClusterRuns, LayerDraws, ModelLayout, MovedView, ViewCounts, ViewKey, ViewMesh,
    WorldMesh,
};
use crate::gpu::{target, target::Headless, Buffer, Context, FragmentCounter, GpuTimer};
use crate::method::coverage::CoverageDesc;
use crate::method::reach::{tone_bound, Reach};
use crate::method::settings::{HatchSettings, ShadingPath};
use crate::method::stroke::StrokeTexture;
use crate::method::style::Outline;
use crate::method::style::Style;
use crate::passes::coverage::{CoverageBuildPass, CoverageCompactPass, CoverageTexture};
use crate::passes::hatch::{FrameBuffer, HatchPass, LayerDraw, PaperPass};
use crate::passes::outline::{OutlineIo, OutlinePass, SURFACE_FORMAT};
use crate::scene::camera::Camera;
use crate::scene::material::{BaseColorTextures, GpuBaseColor, MaterialIo};
use crate::scene::mesh::{Draw, GpuMesh};
use crate::util::error::{Error, Result};

/// GPU times of one frame, from timestamps (milliseconds).
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize)]
pub struct FrameTimings {
    /// Coverage build pass, if it ran this frame.
    pub coverage_build_ms: Option<f64>,
    /// Coverage compaction pass, if it ran this frame.
    pub coverage_compact_ms: Option<f64>,
    /// The hatching pass (clear and draw).
    pub hatch_ms: f64,
    /// The outline pass, if the frame has outlines.
    pub outline_ms: Option<f64>,
}

/// What a frame skipped because no pixel needs it ([`Reach`]).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize)]
pub struct FrameSkips {
    /// Layers the frame shades: some pixel may reach them.
    pub layers_shaded: u32,
    /// Layers it skips: no pixel's tone reaches them (neither shaded nor built).
    pub layers_skipped: u32,
    /// Layers whose coverage this frame built (0 when built before, or on the
    /// brute-force path).
    pub coverage_layers_built: u32,
    /// Drawn paper white by the plain [`PaperPass`]: no layer and no fill reached.
    pub paper: bool,
}

/// One rendered frame.
pub struct Frame {
    /// The image (RGBA8, linear).
    pub image: image::RgbaImage,
    /// GPU times.
    pub timings: FrameTimings,
    /// True if the coverage passes were recorded for this frame.
    pub coverage_rebuilt: bool,
    /// What the frame skipped.
    pub skips: FrameSkips,
    /// The hatching followed a depth pre-pass ([`Prepared::depth_prepass`]).
    pub depth_prepass: bool,
    /// Fragments shaded by the draw that coloured the surface (the hatching, or
    /// the paper; not the depth pre-pass): those that passed its depth test, run
    /// before the fragment shader ([`crate::gpu::FragmentCounter`]); `None` where
    /// the device does not count them ([`crate::gpu::DeviceInfo::precise_occlusion`]).
    pub fragments_shaded: Option<u64>,
    /// For a world mesh ([`Renderer::render_world`], when
    /// [`Renderer::set_cluster_counts`] asked for them): its clusters culled and
    /// the layers each of the others' tone can reach.
    pub clusters: Option<ClusterCounts>,
    /// For a world mesh ([`Renderer::render_world`], where
    /// [`Renderer::set_cluster_skip`] turned it on): the hatching draws by the
    /// layers each cluster reaches, and what they skip.
    pub layer_draws: Option<LayerDraws>,
}

/// Creation parameters of a [`Hatcher`]: the host's attachment formats and how
/// many frames it keeps in flight.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct HatcherDesc {
    /// Color attachment format of the rendering the hatching is drawn into.
    pub color_format: vk::Format,
    /// Depth attachment format (`UNDEFINED`: no depth attachment, no depth test).
    pub depth_format: vk::Format,
    /// Frames the host records ahead of the GPU (1 or more); one per-frame
    /// parameter buffer each.
    pub frames_in_flight: u32,
}

/// Something retired while frames that may still read it were in flight.
enum Retired {
    Style(Box<StyleResources>),
    Coverage(Box<CoverageTexture>),
    Calibration(Buffer),
}

/// Everything needed to hatch meshes into a host's rendering: the pipelines for the
/// host's formats, the style resources (rebuilt only when the style changes), the
/// coverage texture (rebuilt only when the style or its parameters change, never
/// built on the brute-force path), and one parameter buffer per frame in flight.
/// It records into the caller's command buffers and never submits or waits.
///
/// Frames: the host numbers its frames in flight `0..frames_in_flight` ("slots")
/// and calls [`Hatcher::prepare`] for a slot once the GPU has finished the previous
/// frame recorded in that slot (the host's fence wait). Resources replaced by a
/// style change are destroyed only after every frame that could read them is done.
/// [`Renderer`] wraps a hatcher with a headless target, the viewer with a swapchain.
pub struct Hatcher {
    desc: HatcherDesc,
    /// What draws without a base colour texture sample.
    white: GpuBaseColor,
    frames: Vec<FrameBuffer>,
    /// The frame number last prepared in each slot.
    slot_frames: Vec<Option<u64>>,
    /// Frames numbered below this are known to be done on the GPU.
    completed: u64,
    next_frame: u64,
    /// The hatching pipelines made so far, one per variant and vertex format.
    passes: Vec<HatchPass>,
    /// The paper-white pipelines (also the depth pre-pass), one per vertex format.
    paper_passes: Vec<PaperPass>,
    outline_passes: Vec<OutlinePass>,
    coverage_passes: Option<(CoverageBuildPass, CoverageCompactPass)>,
    style: Option<StyleResources>,
    /// The layers of the current coverage texture recorded for a build (bit `l`:
    /// layer `l`): a layer is built the first frame that reaches it, once.
    coverage_layers: u32,
    retired: Vec<(u64, Retired)>,
    coverage_builds: u64,
}

/// What [`Hatcher::prepare`] decided for one frame.
#[derive(Clone, Copy, Debug)]
pub struct Prepared {
    /// The coverage passes must be recorded this frame.
    pub rebuild_coverage: bool,
    /// The layers whose coverage they build (bit `l`: layer `l`).
    pub coverage_layers: u32,
    /// The layers and fill some pixel may reach ([`tone_bound`]).
    pub reach: Reach,
    /// Drawn with the [`PaperPass`]: nothing reached, no outline.
    pub paper: bool,
    /// The hatching draw follows a depth pre-pass: [`HatchSettings::depth_prepass`],
    /// where the draw's [`crate::scene::mesh::MeshIo::overdraw`] says it pays.
    pub depth_prepass: bool,
    /// The frame has outlines: the hatching's rendering must have the outline
    /// surface as its second color attachment, and [`Hatcher::record_outline`]
    /// follows it.
    pub outline: Option<Outline>,
    path: ShadingPath,
    pass: usize,
    paper_pass: Option<usize>,
    slot: usize,
}

impl Hatcher {
    /// Creates one parameter buffer per frame in flight; pipelines and style
    /// resources are made on demand.
    pub fn new(ctx: &Context, desc: &HatcherDesc) -> Result<Self> {
        if desc.frames_in_flight == 0 || desc.frames_in_flight > 16 {
            return Err(Error::invalid(
                "frames in flight",
                format!("{} is outside 1..=16", desc.frames_in_flight),
            ));
        }
        let white = ctx.scoped(GpuBaseColor::new(
            ctx,
            &BaseColorTextures::white(),
            "white base colour",
        )?);
        let mut frames = ctx.scoped(Vec::new());
        for i in 0..desc.frames_in_flight {
            frames.push(FrameBuffer::new(ctx, &format!("hatch frame {i}"))?);
        }
        Ok(Self {
            desc: *desc,
            white: crate::gpu::Scoped::into_inner(white),
            frames: crate::gpu::Scoped::into_inner(frames),
            slot_frames: vec![None; desc.frames_in_flight as usize],
            completed: 0,
            next_frame: 0,
            passes: Vec::new(),
            paper_passes: Vec::new(),
            outline_passes: Vec::new(),
            coverage_passes: None,
            style: None,
            coverage_layers: 0,
            retired: Vec::new(),
            coverage_builds: 0,
        })
    }

    /// Its creation parameters.
    pub fn desc(&self) -> &HatcherDesc {
        &self.desc
    }

    /// How many times the coverage passes have been recorded.
    pub fn coverage_builds(&self) -> u64 {
        self.coverage_builds
    }

    /// The layers of the current coverage texture recorded for a build (bit `l`:
    /// layer `l`).
    pub fn coverage_layers(&self) -> u32 {
        self.coverage_layers
    }

    /// The current style's resources (after the first [`Hatcher::prepare`]).
    pub fn style_resources(&self) -> Option<&StyleResources> {
        self.style.as_ref()
    }

    /// The stroke textures of the current style (what the GPU samples).
    pub fn stroke_textures(&self) -> &[StrokeTexture] {
        self.style
            .as_ref()
            .map_or(&[], |s| s.stroke_textures.as_slice())
    }

    fn retire(&mut self, item: Retired) {
        // The frames recorded so far may read it; the next frame will not.
        self.retired.push((self.next_frame, item));
    }

    fn collect_garbage(&mut self, ctx: &Context) {
        let completed = self.completed;
        while let Some(i) = self
            .retired
            .iter()
            .position(|(until, _)| *until <= completed)
        {
            let (_, item) = self.retired.swap_remove(i);
            // SAFETY: every frame numbered below `until` has finished on the GPU,
            // and later frames do not read retired resources.
            unsafe {
                match item {
                    Retired::Style(s) => s.destroy(ctx),
                    Retired::Coverage(t) => t.destroy(ctx),
                    Retired::Calibration(b) => b.destroy(ctx),
                }
            }
        }
    }

    fn prepare_style(
        &mut self,
        ctx: &Context,
        style: &Style,
        settings: &HatchSettings,
    ) -> Result<()> {
        if let Some(current) = self.style.as_mut().filter(|s| s.style() == style) {
            // Same style: the calibration follows the fading settings.
            if let Some(old) = current.set_calibration(ctx, settings)? {
                self.retire(Retired::Calibration(old));
            }
            return Ok(());
        }
        let resources = StyleResources::new(ctx, style, settings)?;
        if let Some(old) = self.style.replace(resources) {
            self.retire(Retired::Style(Box::new(old)));
        }
        self.coverage_layers = 0;
        Ok(())
    }

    /// Makes the coverage texture for `desc` unless it exists; returns the layers of
    /// `reached` not built yet.
    fn prepare_coverage(
        &mut self,
        ctx: &Context,
        desc: &CoverageDesc,
        reached: u32,
    ) -> Result<u32> {
        if self.coverage_passes.is_none() {
            let build = ctx.scoped(CoverageBuildPass::new(ctx)?);
            let compact = CoverageCompactPass::new(ctx)?;
            self.coverage_passes = Some((crate::gpu::Scoped::into_inner(build), compact));
        }
        let Some(style) = self.style.as_mut() else {
            return Err(Error::invalid("hatcher", "no style resources"));
        };
        if let CoverageUpdate::Created { replaced } = style.set_coverage(ctx, desc)? {
            if let Some(old) = replaced {
                self.retire(Retired::Coverage(old));
            }
            self.coverage_layers = 0;
        }
        Ok(reached & !self.coverage_layers)
    }

    /// Gets frame slot `slot` ready to record: (re)builds the style resources if the
    /// style changed, bounds the tone of the draw's pixels to find the layers some
    /// pixel can reach ([`tone_bound`], [`Reach`]), plans the coverage build
    /// of the reached layers not built yet (all of them after a change of the style
    /// or the coverage parameters; never on the brute-force path), makes the
    /// pipeline of the chosen path (and, for outlines, the outlined variant and the
    /// outline pass; with nothing reached and no outline, the [`PaperPass`]; with
    /// the base colour texture path only for a draw with a texture,
    /// `Draw::material`, and [`Hatcher::record_draw`] refuses a textured draw
    /// prepared without one),
    /// writes the slot's frame parameters with the reached layers listed, and
    /// destroys retired resources that no frame in flight can read any more.
    ///
    /// # Safety
    /// The GPU must have finished the last frame recorded with this `slot` (the
    /// host waited for its fence), and the host's frames must execute in the order
    /// they were prepared (one queue, or ordered submissions).
    pub unsafe fn prepare(
        &mut self,
        ctx: &Context,
        slot: usize,
        draw: &Draw,
        style: &Style,
        camera: &Camera,
        settings: &HatchSettings,
    ) -> Result<Prepared> {
        let Some(previous) = self.slot_frames.get(slot).copied() else {
            return Err(Error::invalid(
                "frame slot",
                format!("{slot} is outside 0..{}", self.desc.frames_in_flight),
            ));
        };
        if let Some(frame) = previous {
            self.completed = self.completed.max(frame + 1);
        }
        settings.shortcuts.validate()?;
        self.collect_garbage(ctx);
        self.prepare_style(ctx, style, settings)?;
        let reach = {
            let Some(res) = self.style.as_ref() else {
                return Err(Error::invalid("hatcher", "no style resources"));
            };
            Reach::of(res.style(), res.calibration(), tone_bound(draw, settings))
        };
        let paper = reach.is_paper() && settings.outline.is_none();
        let coverage_layers = match settings.path {
            ShadingPath::Coverage if !paper => {
                self.prepare_coverage(ctx, &settings.coverage, reach.layers)?
            }
            _ => 0,
        };
        if let Some(outline) = &settings.outline {
            outline.validate("outline")?;
            let reach = outline.reach();
            if !self.outline_passes.iter().any(|p| p.reach == reach) {
                let pass = OutlinePass::new(ctx, self.desc.color_format, outline)?;
                self.outline_passes.push(pass);
            }
        }
        // Where the draw says what its geometry costs against what it covers, the
        // pre-pass runs only where it pays.
        let depth_prepass = !paper
            && settings.depth_prepass
            && settings.outline.is_none()
            && draw
                .mesh
                .overdraw
                .is_none_or(|o| super::prepass_pays(&o, reach.count()));
        let format = draw.mesh.format;
        let paper_pass = match self.paper_passes.iter().position(|p| *p.format() == format) {
            Some(i) => Some(i),
            None if paper || depth_prepass => {
                self.paper_passes.push(PaperPass::with_format(
                    ctx,
                    &format,
                    self.desc.color_format,
                    self.desc.depth_format,
                )?);
                Some(self.paper_passes.len() - 1)
            }
            None => None,
        };
        let outlined = settings.outline.is_some();
        // A draw without a base colour texture gets the variant without the
        // texture path (the same image, faster).
        let textured = draw.material.is_some();
        let pass = match self.passes.iter().position(|p| {
            p.path == settings.path
                && p.outlined == outlined
                && p.base_color_textures == textured
                && *p.format() == format
        }) {
            Some(i) => i,
            None => {
                let pass = HatchPass::with_format(
                    ctx,
                    settings.path,
                    outlined,
                    &format,
                    textured,
                    self.desc.color_format,
                    self.desc.depth_format,
                )?;
                self.passes.push(pass);
                self.passes.len() - 1
            }
        };
        let Some(res) = self.style.as_ref() else {
            return Err(Error::invalid("hatcher", "no style resources"));
        };
        self.frames[slot].write(draw, res.style(), camera, settings, reach.layers)?;
        self.slot_frames[slot] = Some(self.next_frame);
        self.next_frame += 1;
        Ok(Prepared {
            rebuild_coverage: coverage_layers != 0,
            coverage_layers,
            reach,
            paper,
            depth_prepass,
            outline: settings.outline,
            path: settings.path,
            pass,
            paper_pass,
            slot,
        })
    }

    /// Records the coverage passes if `prepared` asks for them (regions 0 and 1 of
    /// `timer`), with the barriers before and after.
    ///
    /// # Safety
    /// `cmd` must be recording outside a render pass; `prepared` must come from the
    /// last [`Hatcher::prepare`] on this hatcher.
    pub unsafe fn record_coverage(
        &mut self,
        ctx: &Context,
        cmd: vk::CommandBuffer,
        prepared: &Prepared,
        timer: Option<&GpuTimer>,
    ) -> Result<()> {
        let (Some(res), Some((build, compact))) = (&self.style, &self.coverage_passes) else {
            return Ok(());
        };
        if !prepared.rebuild_coverage {
            return Ok(());
        }
        let layers = prepared.coverage_layers;
        // SAFETY: guaranteed by the caller.
        unsafe { res.record_coverage(ctx, cmd, build, compact, timer, layers)? };
        self.coverage_layers |= layers;
        self.coverage_builds += 1;
        Ok(())
    }

    /// Records the hatching draw of `draw`. Allocates nothing.
    ///
    /// # Safety
    /// `cmd` must be recording inside dynamic rendering to attachments of the
    /// formats in [`HatcherDesc`], viewport and scissor set, after
    /// [`Hatcher::record_coverage`] for the same `prepared` (in this or an earlier
    /// command buffer of the same submission order); `draw.mesh` must be live.
    pub unsafe fn record_draw(
        &self,
        ctx: &Context,
        cmd: vk::CommandBuffer,
        prepared: &Prepared,
        draw: &Draw,
    ) -> Result<()> {
        // SAFETY: guaranteed by the caller.
        unsafe { self.record_draw_counted(ctx, cmd, prepared, draw, None) }
    }

    /// [`Hatcher::record_draw`], with the draw that colours the surface (the
    /// hatching, or the paper of a frame that skips it; not the depth pre-pass)
    /// counted by query `i` of `counter`, where given.
    ///
    /// # Safety
    /// As [`Hatcher::record_draw`]; query `i` of `counter` must be reset and not
    /// begun since.
    pub unsafe fn record_draw_counted(
        &self,
        ctx: &Context,
        cmd: vk::CommandBuffer,
        prepared: &Prepared,
        draw: &Draw,
        counter: Option<(&FragmentCounter, u32)>,
    ) -> Result<()> {
        // SAFETY: guaranteed by the caller.
        unsafe { self.record_draw_split(ctx, cmd, prepared, draw, counter, None) }
    }

    /// [`Hatcher::record_draw_counted`], the hatching drawn as `draws` (ranges of
    /// the mesh's indices in their order, each with its layer limit; `None`: one
    /// draw of the whole mesh, every layer), where the frame is hatched. The depth
    /// pre-pass and the paper are drawn whole. The image is that of one whole draw
    /// where every limit is exact for its range ([`LayerDraw`]); a limit that is
    /// not (the negative control of [`Renderer::set_layer_limit_offset`]) changes
    /// only the image, as the shader shades at most the frame's layers whatever
    /// the limit.
    ///
    /// # Safety
    /// As [`Hatcher::record_draw_counted`].
    pub unsafe fn record_draw_split(
        &self,
        ctx: &Context,
        cmd: vk::CommandBuffer,
        prepared: &Prepared,
        draw: &Draw,
        counter: Option<(&FragmentCounter, u32)>,
        draws: Option<&[LayerDraw]>,
    ) -> Result<()> {
        let res = self
            .style
            .as_ref()
            .ok_or_else(|| Error::invalid("hatcher", "prepare was not called"))?;
        let textured = self
            .passes
            .get(prepared.pass)
            .is_none_or(|p| p.base_color_textures);
        if draw.material.is_some() && !textured {
            // Before anything is recorded.
            return Err(Error::invalid(
                "hatcher",
                "the draw has a base colour texture, but was prepared without one \
                 (prepare and record the same draw)",
            ));
        }
        let frame = self.frames[prepared.slot].buffer.raw;
        let device = ctx.device();
        let paper_pass = prepared.paper_pass.map(|i| &self.paper_passes[i]);
        if let (true, Some(paper)) = (prepared.depth_prepass && !prepared.paper, paper_pass) {
            // The depth pre-pass: the same geometry, vertex shader and depth test.
            // SAFETY: guaranteed by the caller.
            unsafe { paper.record(ctx, cmd, frame, draw.mesh)? };
        }
        if let Some((counter, i)) = counter {
            // SAFETY: guaranteed by the caller; ended below in the same rendering.
            unsafe { counter.begin(device, cmd, i) };
        }
        let recorded = if let (true, Some(paper)) = (prepared.paper, paper_pass) {
            // SAFETY: guaranteed by the caller.
            unsafe { paper.record(ctx, cmd, frame, draw.mesh) }
        } else {
            let pass = &self.passes[prepared.pass];
            let io = res.hatch_io(
                frame,
                draw.mesh,
                draw.material.unwrap_or_else(|| self.white.io()),
                prepared.path,
            );
            // SAFETY: guaranteed by the caller.
            unsafe {
                match draws {
                    Some(draws) => pass.record_draws(ctx, cmd, &io, draws),
                    None => pass.record(ctx, cmd, &io),
                }
            }
        };
        if let Some((counter, i)) = counter {
            // SAFETY: begun above in this rendering.
            unsafe { counter.end(device, cmd, i) };
        }
        recorded
    }

    /// Records the outline pass of a frame whose `prepared` has an outline, reading
    /// the surface the hatching draw wrote. Allocates nothing.
    ///
    /// # Safety
    /// `cmd` must be recording inside the outline rendering (the color attachment
    /// alone, loaded; see [`crate::gpu::Attachments::begin_outline_rendering`])
    /// after [`Hatcher::record_draw`] for the same `prepared` into a rendering with
    /// `surface` as its second color attachment, and the barrier from those writes
    /// to fragment-shader sampled reads in `SHADER_READ_ONLY_OPTIMAL`.
    pub unsafe fn record_outline(
        &self,
        ctx: &Context,
        cmd: vk::CommandBuffer,
        prepared: &Prepared,
        surface: vk::ImageView,
    ) -> Result<()> {
        let pass = prepared
            .outline
            .and_then(|o| self.outline_passes.iter().find(|p| p.reach == o.reach()));
        let (Some(outline), Some(pass)) = (&prepared.outline, pass) else {
            return Err(Error::invalid(
                "hatcher",
                "record_outline for a frame prepared without an outline",
            ));
        };
        // SAFETY: guaranteed by the caller.
        unsafe { pass.record(ctx, cmd, &OutlineIo { surface }, outline) }
    }

    /// Destroys everything.
    ///
    /// # Safety
    /// No pending GPU work may use the hatcher's resources (the host waited for
    /// every frame in flight).
    pub unsafe fn destroy(mut self, ctx: &Context) {
        self.completed = u64::MAX;
        self.collect_garbage(ctx);
        for p in self.outline_passes {
            // SAFETY: guaranteed by the caller.
            unsafe { p.destroy(ctx) };
        }
        for p in self.passes {
            // SAFETY: guaranteed by the caller.
            unsafe { p.destroy(ctx) };
        }
        for p in self.paper_passes {
            // SAFETY: guaranteed by the caller.
            unsafe { p.destroy(ctx) };
        }
        if let Some((b, c)) = self.coverage_passes {
            // SAFETY: guaranteed by the caller.
            unsafe { b.destroy(ctx) };
            // SAFETY: guaranteed by the caller.
            unsafe { c.destroy(ctx) };
        }
        if let Some(s) = self.style {
            // SAFETY: guaranteed by the caller.
            unsafe { s.destroy(ctx) };
        }
        for f in self.frames {
            // SAFETY: guaranteed by the caller.
            unsafe { f.destroy(ctx) };
        }
        // SAFETY: guaranteed by the caller.
        unsafe { self.white.destroy(ctx) };
    }
}

/// A headless [`Hatcher`]: renders into its own target and reads the image back.
pub struct Renderer {
    headless: Headless,
    hatcher: Hatcher,
    /// The camera-relative path's view mesh it holds between frames.
    view: HeldView,
    /// Whether [`Renderer::render_world`] counts the world mesh's clusters for
    /// [`Frame::clusters`] (off unless [`Renderer::set_cluster_counts`] turned it on).
    count_clusters: bool,
    /// Whether [`Renderer::render_world`] draws the hatching by the layers each
    /// cluster reaches (off unless [`Renderer::set_cluster_skip`] turned it on).
    cluster_skip: bool,
    /// Added to every cluster's layer limit ([`Renderer::set_layer_limit_offset`]).
    limit_offset: i32,
}

/// The camera-relative path's view mesh held from frame to frame, in buffers
/// rewritten in place: what [`Renderer::render_world`] draws, and what a host
/// drawing with a [`Hatcher`] into its own targets (the interactive viewer)
/// holds to draw the same way. A still camera draws the mesh it has; a moved
/// camera whose view mesh has the same layout writes only the shared vertices'
/// positions, the pieces and the indices ([`HeldView::prepare_world`]).
pub struct HeldView {
    /// The buffers of the camera-relative path's view mesh, rewritten when a frame
    /// needs another one ([`HeldView::upload_view`], [`HeldView::prepare_world`]).
    view_mesh: Option<GpuMesh>,
    /// What the mesh in `view_mesh` was built from, when [`HeldView::prepare_world`]
    /// put it there (none after [`HeldView::upload_view`]).
    view_built: Option<ViewBuilt>,
    /// View meshes [`HeldView::prepare_world`] has built.
    view_builds: u64,
    /// The layout of the view mesh in `view_mesh` ([`ViewMesh::model_layout`]):
    /// a camera whose view mesh has it too needs only its positions, pieces and
    /// indices written there.
    view_layout: Option<ModelLayout>,
    /// Whether the view mesh in `view_mesh` is whole ([`MovedView::whole`]):
    /// its indices are those of every whole view of its layout.
    view_whole: bool,
    /// Whether the view mesh in `view_mesh` is anchored ([`ViewMesh::anchored`]):
    /// its shared vertices' positions are those of every anchored view of its
    /// layout.
    view_anchored: bool,
    /// Frames [`Renderer::render_world`] drew by writing those alone.
    view_moves: u64,
    /// What is kept of the last moved view written there for the next to
    /// refill ([`MovedView::into_spare`]: its index list alone; counted in
    /// [`HeldView::view_bytes`]).
    view_spare: Option<MovedView>,
    /// Whether [`HeldView::prepare_world`] keeps the view mesh it has when the key
    /// is the same (on unless [`HeldView::set_view_reuse`] turned it off).
    view_reuse: bool,
}

impl Default for HeldView {
    fn default() -> Self {
        Self {
            view_mesh: None,
            view_built: None,
            view_builds: 0,
            view_layout: None,
            view_whole: false,
            view_anchored: false,
            view_moves: 0,
            view_spare: None,
            view_reuse: true,
        }
    }
}

/// The view mesh a renderer holds: what it was built from, the camera it is drawn
/// with and its counts.
#[derive(Debug)]
struct ViewBuilt {
    key: ViewKey,
    camera: Camera,
    counts: ViewCounts,
    runs: ClusterRuns,
}

const REGION_BUILD: u32 = 0;
const REGION_COMPACT: u32 = 1;
const REGION_HATCH: u32 = 2;
const REGION_OUTLINE: u32 = 3;

impl Renderer {
    /// A renderer for `width` x `height` images.
    pub fn new(ctx: &Context, width: u32, height: u32) -> Result<Self> {
        let headless = ctx.scoped(Headless::new(ctx, width, height, 4, "hatch target")?);
        let hatcher = Hatcher::new(
            ctx,
            &HatcherDesc {
                color_format: target::COLOR_FORMAT,
                depth_format: target::DEPTH_FORMAT,
                frames_in_flight: 1,
            },
        )?;
        Ok(Self {
            headless: crate::gpu::Scoped::into_inner(headless),
            hatcher,
            view: HeldView::default(),
            count_clusters: false,
            cluster_skip: false,
            limit_offset: 0,
        })
    }

    /// How many times the coverage passes have been recorded.
    pub fn coverage_builds(&self) -> u64 {
        self.hatcher.coverage_builds()
    }

    /// The layers of the current coverage texture built so far (bit `l`: layer `l`).
    pub fn coverage_layers(&self) -> u32 {
        self.hatcher.coverage_layers()
    }

    /// The stroke textures of the current style (what the GPU samples).
    pub fn stroke_textures(&self) -> &[StrokeTexture] {
        self.hatcher.stroke_textures()
    }

    /// Renders `draw` with `style` (see [`Hatcher::prepare`] for what is rebuilt
    /// when) and reads the image back.
    pub fn render(
        &mut self,
        ctx: &Context,
        draw: &Draw,
        style: &Style,
        camera: &Camera,
        settings: &HatchSettings,
    ) -> Result<Frame> {
        self.render_split(ctx, draw, style, camera, settings, None)
    }

    /// [`Renderer::render`], the hatching of a view mesh of `split`'s world mesh
    /// whose clusters start at its runs drawn by the layers each cluster reaches
    /// ([`WorldMesh::layer_draws`]).
    fn render_split(
        &mut self,
        ctx: &Context,
        draw: &Draw,
        style: &Style,
        camera: &Camera,
        settings: &HatchSettings,
        split: Option<(&WorldMesh, &ClusterRuns)>,
    ) -> Result<Frame> {
        let extent = self.headless.target.extent();
        if (camera.width, camera.height) != (extent.width, extent.height) {
            return Err(Error::invalid(
                "camera viewport",
                format!(
                    "{}x{} differs from the target's {}x{}",
                    camera.width, camera.height, extent.width, extent.height
                ),
            ));
        }
        // SAFETY: `Headless::run` waits for each frame, so slot 0's last frame is done.
        let prepared = unsafe {
            self.hatcher
                .prepare(ctx, 0, draw, style, camera, settings)?
        };
        if prepared.outline.is_some() {
            self.headless
                .target
                .ensure_surface(ctx, SURFACE_FORMAT, "hatch target surface")?;
        }
        let layer_draws = match (split, self.hatcher.style_resources()) {
            (Some((world, runs)), Some(res)) if !prepared.paper => Some(world.layer_draws(
                runs,
                draw.mesh.index_count,
                res.style(),
                res.calibration(),
                settings,
                draw.material.is_some(),
                prepared.reach,
                self.limit_offset,
            )),
            _ => None,
        };
        let draws = layer_draws.as_ref().map(|d| d.draws.as_slice());
        let hatcher = std::cell::RefCell::new(&mut self.hatcher);
        let timer = &self.headless.timer;
        // SAFETY (every closure): `cmd` is recording outside / inside the headless
        // target's rendering / its outline rendering; the coverage passes end with
        // a barrier to fragment reads; every resource is live.
        let coverage = |cmd| unsafe {
            hatcher
                .borrow_mut()
                .record_coverage(ctx, cmd, &prepared, Some(timer))
        };
        let counter = self.headless.counter.as_ref().map(|c| (c, REGION_HATCH));
        let hatch = |cmd| unsafe {
            hatcher
                .borrow()
                .record_draw_split(ctx, cmd, &prepared, draw, counter, draws)
        };
        let (image, hatch_ms, outline_ms) = if prepared.outline.is_some() {
            let (image, hatch_ms, outline_ms) = self.headless.run_outlined(
                ctx,
                REGION_HATCH,
                REGION_OUTLINE,
                coverage,
                hatch,
                |cmd, surface| unsafe {
                    hatcher
                        .borrow()
                        .record_outline(ctx, cmd, &prepared, surface)
                },
            )?;
            (image, hatch_ms, Some(outline_ms))
        } else {
            let (image, hatch_ms) = self.headless.run(ctx, REGION_HATCH, coverage, hatch)?;
            (image, hatch_ms, None)
        };
        let rebuild = prepared.rebuild_coverage;
        let layer_count = self
            .hatcher
            .style_resources()
            .map_or(0, |r| r.style().layers.len() as u32);
        let skips = FrameSkips {
            layers_shaded: prepared.reach.count(),
            layers_skipped: layer_count - prepared.reach.count(),
            coverage_layers_built: prepared.coverage_layers.count_ones(),
            paper: prepared.paper,
        };
        let fragments_shaded = match &self.headless.counter {
            Some(c) => Some(c.read(ctx, REGION_HATCH)?),
            None => None,
        };
        let coverage_ms = if rebuild {
            Some(self.headless.timer.read_ms(ctx, REGION_BUILD, 2)?)
        } else {
            None
        };
        Ok(Frame {
            image,
            timings: FrameTimings {
                coverage_build_ms: coverage_ms.as_ref().map(|t| t[REGION_BUILD as usize]),
                coverage_compact_ms: coverage_ms.as_ref().map(|t| t[REGION_COMPACT as usize]),
                hatch_ms,
                outline_ms,
            },
            coverage_rebuilt: rebuild,
            skips,
            depth_prepass: prepared.depth_prepass,
            fragments_shaded,
            clusters: None,
            layer_draws,
        })
    }

    /// Renders `world` through the camera-relative path of
    /// [`crate::engine::view_mesh`] ([`Renderer::prepare_world`], then
    /// [`Renderer::render`] with the eye-relative camera and the model's
    /// `material`, if any). Also returns the view mesh's counts.
    pub fn render_world(
        &mut self,
        ctx: &Context,
        world: &WorldMesh,
        material: Option<MaterialIo>,
        style: &Style,
        camera: &Camera,
        settings: &HatchSettings,
    ) -> Result<(Frame, ViewCounts)> {
        let (draw, drawn_camera, counts) =
            self.prepare_world(ctx, world, material, style, camera, settings.level_limit)?;
        // The runs of the view mesh just prepared (taken out while the frame is
        // drawn, put back after).
        let built = self.view.view_built.take();
        let split = built
            .as_ref()
            .filter(|_| self.cluster_skip)
            .map(|b| (world, &b.runs));
        let frame = self.render_split(ctx, &draw, style, &drawn_camera, settings, split);
        self.view.view_built = built;
        let mut frame = frame?;
        if !self.count_clusters {
            return Ok((frame, counts));
        }
        frame.clusters = self.hatcher.style_resources().map(|r| {
            world.cluster_counts(
                camera,
                r.style(),
                r.calibration(),
                settings,
                material.is_some(),
            )
        });
        Ok((frame, counts))
    }

    /// The view mesh of `world` for `camera`, `style` and `level_limit` in this
    /// renderer's buffers ([`HeldView::prepare_world`]: the one there for the
    /// same key, else a moved view written there, else built and uploaded).
    /// Returns its draw with the model's `material`, the camera to draw it with
    /// and its counts; the draw is valid until the next frame with another key
    /// or the next upload.
    pub fn prepare_world(
        &mut self,
        ctx: &Context,
        world: &WorldMesh,
        material: Option<MaterialIo>,
        style: &Style,
        camera: &Camera,
        level_limit: f64,
    ) -> Result<(Draw, Camera, ViewCounts)> {
        // SAFETY: every frame this renderer submits is waited for, so no GPU
        // work reads the view mesh.
        unsafe {
            self.view
                .prepare_world(ctx, world, material, style, camera, level_limit)
        }
    }

    /// How many view meshes [`Renderer::render_world`] (or
    /// [`Renderer::prepare_world`]) has built ([`HeldView::view_builds`]).
    pub fn view_builds(&self) -> u64 {
        self.view.view_builds()
    }

    /// How many frames [`Renderer::render_world`] (or [`Renderer::prepare_world`])
    /// drew with a moved view written into the view mesh it had
    /// ([`HeldView::view_moves`]).
    pub fn view_moves(&self) -> u64 {
        self.view.view_moves()
    }

    /// The bytes this renderer holds for the camera-relative path's view mesh
    /// ([`HeldView::view_bytes`]).
    pub fn view_bytes(&self) -> u64 {
        self.view.view_bytes()
    }

    /// Whether [`Renderer::render_world`] reuses the view mesh it has
    /// ([`HeldView::set_view_reuse`]; on by default). Off, it builds one for
    /// every frame: the same images (tested), for measuring and checking the
    /// reuse.
    pub fn set_view_reuse(&mut self, reuse: bool) {
        self.view.set_view_reuse(reuse);
    }

    /// Uploads `view` into this renderer's view-mesh buffers
    /// ([`HeldView::upload_view`]) and returns its draw with the model's
    /// `material`. The draw is valid until the next upload; draw it with
    /// `view.camera`.
    pub fn upload_view(
        &mut self,
        ctx: &Context,
        view: &ViewMesh,
        material: Option<MaterialIo>,
    ) -> Result<Draw> {
        // SAFETY: every frame this renderer submits is waited for.
        unsafe { self.view.upload_view(ctx, view, material) }
    }
}

impl HeldView {
    /// The view mesh of `world` for `camera`, `style` and `level_limit` in these
    /// buffers: the one there if it was built from the same
    /// [`ViewKey`] (a still camera on the same world mesh: the same mesh, as
    /// [`WorldMesh::view_mesh`] is a function of its key); else, where the mesh
    /// there has the same layout (the same world mesh at the same scale) and its
    /// buffers have room, the same mesh made by writing there what
    /// [`WorldMesh::moved_view`] computes: the shared vertices' positions, the
    /// clipped and cut pieces and the indices ([`HeldView::view_moves`] counts
    /// those); else built and uploaded ([`HeldView::view_builds`] counts those).
    /// Returns its draw with the model's `material`, the camera to draw it with
    /// and its counts; the draw is valid until the next frame with another key
    /// (a moved view's write changes the buffers and the index count too) or
    /// the next upload.
    ///
    /// # Safety
    /// No pending GPU work may use the view mesh held (the last frame that drew
    /// it is waited for).
    pub unsafe fn prepare_world(
        &mut self,
        ctx: &Context,
        world: &WorldMesh,
        material: Option<MaterialIo>,
        style: &Style,
        camera: &Camera,
        level_limit: f64,
    ) -> Result<(Draw, Camera, ViewCounts)> {
        let key = ViewKey::new(world, camera, style, level_limit);
        if self.view_reuse {
            if let (Some(built), Some(gpu)) = (&self.view_built, &self.view_mesh) {
                if built.key == key {
                    return Ok((ViewMesh::draw(gpu, material), built.camera, built.counts));
                }
            }
        }
        let moved = world.moved_view(camera, style, level_limit, self.view_spare.take());
        let counts = ViewCounts {
            triangles: moved.indices.len() / 3,
            visible: moved.visible,
            clipped: moved.clipped,
            piece_vertices: moved.pieces.len(),
            sphere_clusters: moved.sphere_clusters,
            tested_clusters: moved.tested_clusters,
            anchored: moved.anchored,
        };
        let same_layout = self.view_layout == Some(moved.layout) && !moved.indices.is_empty();
        if let (true, true, Some(gpu)) = (self.view_reuse, same_layout, self.view_mesh.as_mut()) {
            if gpu.fits(
                world.layout_vertices() + moved.pieces.len(),
                moved.indices.len(),
            ) {
                // The buffers hold the same layout: only the positions, the
                // pieces and the indices differ (the same bits as a build), the
                // positions not where both views are anchored, the indices not
                // where both are whole.
                let whole = moved.whole();
                // (Written where the count differs whatever the views say.)
                let indices = (!(self.view_whole
                    && whole
                    && gpu.index_count as usize == moved.indices.len()))
                .then_some(&moved.indices[..]);
                let positions = (!(self.view_anchored && moved.anchored))
                    .then(|| moved.shared_positions(world));
                // They no longer hold what was there (also if this fails).
                self.view_built = None;
                self.view_layout = None;
                self.view_whole = false;
                self.view_anchored = false;
                // SAFETY: guaranteed by the caller: no GPU work reads the view
                // mesh.
                unsafe {
                    gpu.rewrite_moved(
                        world.layout_vertices(),
                        positions.as_deref(),
                        &moved.pieces,
                        indices,
                    )?
                };
                drop(positions);
                self.view_anchored = moved.anchored;
                gpu.overdraw = Some(moved.overdraw);
                self.view_layout = Some(moved.layout);
                self.view_whole = whole;
                self.view_moves += 1;
                self.view_built = Some(ViewBuilt {
                    key,
                    camera: moved.camera,
                    counts,
                    // (Kept by the spare too where the view is whole.)
                    runs: moved.runs.clone(),
                });
                let camera = moved.camera;
                self.view_spare = Some(moved.into_spare());
                return Ok((ViewMesh::draw(gpu, material), camera, counts));
            }
        }
        let whole = moved.whole();
        let view = moved.into_view_mesh(world)?;
        self.view_builds += 1;
        // SAFETY: guaranteed by the caller.
        let draw = unsafe { self.upload_view(ctx, &view, material)? };
        self.view_whole = whole;
        self.view_built = Some(ViewBuilt {
            key,
            camera: view.camera,
            counts,
            runs: view.runs,
        });
        Ok((draw, view.camera, counts))
    }

    /// How many view meshes [`HeldView::prepare_world`] has built: frames that
    /// drew the one it had (the same key) are not counted.
    pub fn view_builds(&self) -> u64 {
        self.view_builds
    }

    /// How many frames [`HeldView::prepare_world`] prepared with a view mesh it
    /// made by writing a moved camera's positions, pieces and indices into the
    /// one it had, of the same layout ([`WorldMesh::moved_view`]). Not counted
    /// in [`HeldView::view_builds`].
    pub fn view_moves(&self) -> u64 {
        self.view_moves
    }

    /// The bytes held for the camera-relative path's view mesh:
    /// what it keeps of the last moved view ([`MovedView::heap_bytes`] of
    /// [`MovedView::into_spare`]) and its view-mesh buffers as allocated (with
    /// their room to grow).
    pub fn view_bytes(&self) -> u64 {
        let spare = self.view_spare.as_ref().map_or(0, MovedView::heap_bytes);
        let gpu = self
            .view_mesh
            .as_ref()
            .map_or(0, |m| m.vertices.desc.size + m.indices.desc.size);
        spare as u64 + gpu
    }

    /// Whether [`HeldView::prepare_world`] may keep the view mesh it has when the
    /// key is the same, or write only the shared vertices' positions, the pieces
    /// and the indices into its buffers where the new camera's view mesh has the
    /// same layout (on by default). Off, it builds one for every
    /// frame: the same images (tested), for measuring and checking the reuse.
    pub fn set_view_reuse(&mut self, reuse: bool) {
        self.view_reuse = reuse;
    }

    /// Uploads `view` into these view-mesh buffers, kept from frame to frame and
    /// grown when a view needs more ([`ViewMesh::upload_into`]), and returns its
    /// draw with the model's `material`. The draw is valid until the next
    /// upload; draw it with `view.camera`.
    ///
    /// # Safety
    /// No pending GPU work may use the view mesh held.
    pub unsafe fn upload_view(
        &mut self,
        ctx: &Context,
        view: &ViewMesh,
        material: Option<MaterialIo>,
    ) -> Result<Draw> {
        // The buffers no longer hold what `prepare_world` built (also if the
        // upload fails half way).
        self.view_built = None;
        self.view_layout = None;
        self.view_whole = false;
        self.view_anchored = false;
        // SAFETY: guaranteed by the caller: no GPU work reads the previous view
        // mesh.
        let gpu = unsafe { view.upload_into(ctx, &mut self.view_mesh)? };
        self.view_layout = view.model_layout;
        self.view_anchored = view.anchored;
        Ok(ViewMesh::draw(gpu, material))
    }

    /// Destroys the buffers.
    ///
    /// # Safety
    /// No pending GPU work may use them.
    pub unsafe fn destroy(self, ctx: &Context) {
        if let Some(mesh) = self.view_mesh {
            // SAFETY: guaranteed by the caller.
            unsafe { mesh.destroy(ctx) };
        }
    }
}

impl Renderer {
    /// Whether [`Renderer::render_world`] fills [`Frame::clusters`] (off by
    /// default). The counts walk every cluster once per frame, which a still camera
    /// drawing the view mesh it has would otherwise not pay, and they change no
    /// image: a report asks for them (`render --json`).
    pub fn set_cluster_counts(&mut self, count: bool) {
        self.count_clusters = count;
    }

    /// Whether [`Renderer::render_world`] draws the hatching of its view mesh by
    /// the layers each cluster's tone can reach (off by default): one draw per run
    /// of clusters with the same limit, whose fragments stop their layer loop
    /// there ([`WorldMesh::layer_draws`]); off, one draw of the whole mesh. The
    /// images are the same (tested). Off by default because it saves no
    /// measurable time on lavapipe (BENCHMARKS.md "Layer limits per cluster"):
    /// the shader's loop already leaves at the first listed layer that no pixel
    /// of a SIMD group reaches, so a limit saves only that layer's test, while
    /// each draw costs the driver time and memory.
    pub fn set_cluster_skip(&mut self, skip: bool) {
        self.cluster_skip = skip;
    }

    /// Adds `offset` to every cluster's layer limit in [`Renderer::render_world`]
    /// (0 by default; clamped to `0..=` the frame's layers). For checking that
    /// the limits matter: -1 draws each cluster one layer short, which changes
    /// the image wherever that layer had ink.
    pub fn set_layer_limit_offset(&mut self, offset: i32) {
        self.limit_offset = offset;
    }

    /// Destroys everything (its frames are always waited for).
    pub fn destroy(self, ctx: &Context) {
        // SAFETY: `render` waits for every frame it submits.
        unsafe { self.hatcher.destroy(ctx) };
        // SAFETY: as above.
        unsafe { self.view.destroy(ctx) };
        self.headless.destroy(ctx);
    }
}

crate::gpu::scoped::impl_destroy!(Renderer);
