//! The baselines the paper compares against (docs/method.md sections 6 and 7), rendered
//! by this renderer on the same geometry, lighting and resolution, and drawn from the
//! same style as the hatching (its layers' strokes, sizes, angles, tone ranges and
//! density): Tonal Art Maps (`baseline_tam.frag`, maps from [`tam`]), Dynamic Solid
//! Textures in their 2D form (`baseline_dst.frag`, textures and tone table from
//! [`dst`]), and the floor (`baseline_floor.frag`): the same geometry writing a
//! constant color. Both are calibrated so that their mean ink is the tone.

pub mod dst;
pub mod tam;

use ash::vk;

use crate::gpu::bindings::{self, BaselineDst, BaselineFloor, BaselineTam};
use crate::gpu::interface::{PassInterface, SampledImage};
use crate::gpu::layout::SpecConstant;
use crate::gpu::memory::Buffer;
use crate::gpu::pipeline::{Blend, GraphicsDesc, GraphicsPipeline};
use crate::gpu::shaders;
use crate::gpu::target::{self, Headless};
use crate::gpu::Context;
use crate::method::settings::HatchSettings;
use crate::method::stroke::{Sampling, StrokeTexture, TextureArray};
use crate::method::style::Style;
use crate::passes::hatch::FrameBuffer;
use crate::scene::camera::Camera;
use crate::scene::material::{BaseColorTextures, GpuBaseColor, MaterialIo};
use crate::scene::mesh::{Draw, VertexFormat, VertexInput};
use crate::util::error::Result;

/// Which baseline.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, serde::Serialize)]
pub enum BaselineKind {
    /// Constant color: the cost of rasterizing the scene.
    Floor,
    /// Tonal Art Maps.
    Tam,
    /// Dynamic Solid Textures, 2D form.
    Dst,
}

crate::util::names::named!(BaselineKind, "baseline", {
    Floor => "floor",
    Tam => "tam",
    Dst => "dst",
});

/// A raster pass drawing one baseline.
pub struct BaselinePass {
    /// Which baseline.
    pub kind: BaselineKind,
    /// Whether it samples the draws' base colour textures (as
    /// [`crate::passes::hatch::HatchPass::base_color_textures`]; the floor
    /// samples none either way).
    pub base_color_textures: bool,
    input: VertexInput,
    pipeline: BaselinePipeline,
}

/// The pipeline of a baseline, with the descriptors it binds.
enum BaselinePipeline {
    Floor(GraphicsPipeline<BaselineFloor>),
    Tam(GraphicsPipeline<BaselineTam>),
    Dst(GraphicsPipeline<BaselineDst>),
}

impl BaselinePipeline {
    /// # Safety
    /// No pending GPU work may use it.
    unsafe fn destroy(&self, ctx: &Context) {
        // SAFETY: guaranteed by the caller.
        unsafe {
            match self {
                Self::Floor(p) => p.destroy(ctx),
                Self::Tam(p) => p.destroy(ctx),
                Self::Dst(p) => p.destroy(ctx),
            }
        }
    }
}

impl BaselinePass {
    /// The declaration of a baseline's pass: its bindings and accesses.
    pub const fn interface(kind: BaselineKind) -> &'static PassInterface {
        match kind {
            BaselineKind::Floor => bindings::BASELINE_FLOOR.interface,
            BaselineKind::Tam => bindings::BASELINE_TAM.interface,
            BaselineKind::Dst => bindings::BASELINE_DST.interface,
        }
    }

    /// Creates the pipeline for `color_format` (depth: `target::DEPTH_FORMAT`),
    /// drawing rptam's [`crate::scene::mesh::Vertex`] ([`VertexFormat::RPTAM`]),
    /// with the base colour texture path where `base_color_textures` (without,
    /// every draw is shaded as if it had no texture: the same image for a draw
    /// without one, faster; [`SpecConstant::BaseColorTextures`]).
    pub fn new(
        ctx: &Context,
        kind: BaselineKind,
        base_color_textures: bool,
        color_format: vk::Format,
    ) -> Result<Self> {
        let input = VertexInput::new(ctx, &VertexFormat::RPTAM, "baseline")?;
        let desc = GraphicsDesc {
            vertex: &shaders::HATCH_VERT,
            fragment: match kind {
                BaselineKind::Floor => &shaders::BASELINE_FLOOR_FRAG,
                BaselineKind::Tam => &shaders::BASELINE_TAM_FRAG,
                BaselineKind::Dst => &shaders::BASELINE_DST_FRAG,
            },
            vertex_layout: input.layout(),
            color_format,
            depth_format: target::DEPTH_FORMAT,
            depth_test: true,
            depth_bias: false,
            surface_format: vk::Format::UNDEFINED,
            blend: Blend::Replace,
            specialization: &[(SpecConstant::BaseColorTextures, base_color_textures)],
        };
        let pipeline =
            match kind {
                BaselineKind::Floor => GraphicsPipeline::new(ctx, bindings::BASELINE_FLOOR, &desc)
                    .map(BaselinePipeline::Floor),
                BaselineKind::Tam => GraphicsPipeline::new(ctx, bindings::BASELINE_TAM, &desc)
                    .map(BaselinePipeline::Tam),
                BaselineKind::Dst => GraphicsPipeline::new(ctx, bindings::BASELINE_DST, &desc)
                    .map(BaselinePipeline::Dst),
            };
        let pipeline = match pipeline {
            Ok(p) => p,
            Err(e) => {
                // SAFETY: nothing used it.
                unsafe { input.destroy(ctx) };
                return Err(e);
            }
        };
        Ok(Self {
            kind,
            base_color_textures,
            input,
            pipeline,
        })
    }

    /// Records the draw. `texture` is the TAM array or the DST hatch textures with
    /// the DST's tone table (a uniform buffer the TAM does not read), `material`
    /// the draw's base colour texture (both ignored by the floor).
    ///
    /// # Safety
    /// As [`crate::passes::hatch::HatchPass::record`]; `frame` holds a `HatchFrame`.
    pub unsafe fn record(
        &self,
        ctx: &Context,
        cmd: vk::CommandBuffer,
        frame: vk::Buffer,
        texture: Option<(&TextureArray, vk::Buffer)>,
        material: MaterialIo,
        draw: &Draw,
    ) -> Result<()> {
        let label = Self::interface(self.kind).name;
        // Records the label, the binding `bind` makes and the draw.
        let record = |bind: &dyn Fn()| {
            // SAFETY: guaranteed by the caller.
            unsafe {
                ctx.debug().begin_label(cmd, label, [0.5, 0.5, 0.9, 1.0]);
                bind();
                let drawn = self.input.record_draw(ctx.device(), cmd, &draw.mesh);
                ctx.debug().end_label(cmd);
                drawn
            }
        };
        let base_color_texture = SampledImage::new(material.base_color, material.sampler);
        match (&self.pipeline, texture) {
            (BaselinePipeline::Floor(p), _) => {
                // SAFETY: guaranteed by the caller.
                record(&|| unsafe { p.bind(ctx, cmd, &BaselineFloor { frame }, &()) })
            }
            (BaselinePipeline::Tam(p), Some((t, _))) => {
                let b = BaselineTam {
                    frame,
                    baseline_texture: SampledImage::new(t.image.view, t.sampler),
                    base_color_texture,
                };
                // SAFETY: guaranteed by the caller.
                record(&|| unsafe { p.bind(ctx, cmd, &b, &()) })
            }
            (BaselinePipeline::Dst(p), Some((t, tone))) => {
                let b = BaselineDst {
                    frame,
                    baseline_texture: SampledImage::new(t.image.view, t.sampler),
                    base_color_texture,
                    tone_table: tone,
                };
                // SAFETY: guaranteed by the caller.
                record(&|| unsafe { p.bind(ctx, cmd, &b, &()) })
            }
            (_, None) => Err(crate::Error::invalid(
                "baseline io",
                format!("the {:?} baseline needs its texture", self.kind),
            )),
        }
    }

    /// Destroys the pipeline, its layout and its vertex input.
    ///
    /// # Safety
    /// No pending GPU work may use it.
    pub unsafe fn destroy(self, ctx: &Context) {
        // SAFETY: guaranteed by the caller.
        unsafe { self.pipeline.destroy(ctx) };
        // SAFETY: guaranteed by the caller.
        unsafe { self.input.destroy(ctx) };
    }
}

/// Headless rendering of the baselines, with the TAM and DST textures generated
/// once per style.
pub struct BaselineRenderer {
    headless: Headless,
    frame: FrameBuffer,
    passes: Vec<BaselinePass>,
    desc: tam::TamDesc,
    made: Option<StyleTextures>,
    /// What draws without a base colour texture sample.
    white: GpuBaseColor,
}

/// The baselines' textures of one style.
struct StyleTextures {
    style: Style,
    tam: TextureArray,
    dst: TextureArray,
    tone: Buffer,
}

impl StyleTextures {
    fn new(ctx: &Context, style: &Style, desc: &tam::TamDesc) -> Result<Self> {
        let strokes = style
            .layers
            .iter()
            .map(|l| StrokeTexture::load(&l.stroke))
            .collect::<Result<Vec<_>>>()?;
        let maps = tam::generate(style, &strokes, desc);
        let dst = dst::Dst::new(style, &strokes);
        let tam_array = ctx.scoped(TextureArray::with_sampling(
            ctx,
            &maps.textures(),
            Sampling::Tiled,
            "tam",
        )?);
        let dst_array = ctx.scoped(TextureArray::with_sampling(
            ctx,
            &dst.textures,
            Sampling::Tiled,
            "dst hatch",
        )?);
        let tone = Buffer::with_data(
            ctx,
            &dst.uniform(),
            vk::BufferUsageFlags::UNIFORM_BUFFER,
            "dst tone table",
        )?;
        use crate::gpu::Scoped;
        Ok(Self {
            style: style.clone(),
            tam: Scoped::into_inner(tam_array),
            dst: Scoped::into_inner(dst_array),
            tone,
        })
    }

    /// # Safety
    /// No pending GPU work may use them.
    unsafe fn destroy(self, ctx: &Context) {
        // SAFETY: guaranteed by the caller.
        unsafe {
            self.tam.destroy(ctx);
            self.dst.destroy(ctx);
            self.tone.destroy(ctx);
        }
    }
}

/// A rendered baseline frame.
pub struct BaselineFrame {
    /// The image.
    pub image: image::RgbaImage,
    /// GPU time of the draw (clear included), milliseconds.
    pub ms: f64,
}

impl BaselineRenderer {
    /// Makes the target; the TAM (`tam` says how) and the DST textures are made
    /// from the style of the first frame that needs them, again when it changes.
    pub fn new(ctx: &Context, width: u32, height: u32, tam: &tam::TamDesc) -> Result<Self> {
        let white = ctx.scoped(GpuBaseColor::new(
            ctx,
            &BaseColorTextures::white(),
            "baseline white base colour",
        )?);
        let headless = ctx.scoped(Headless::new(ctx, width, height, 1, "baseline target")?);
        let frame = FrameBuffer::new(ctx, "baseline frame")?;
        use crate::gpu::Scoped;
        Ok(Self {
            headless: Scoped::into_inner(headless),
            frame,
            passes: Vec::new(),
            desc: *tam,
            made: None,
            white: Scoped::into_inner(white),
        })
    }

    /// Renders `kind` (tone and transforms as the hatching would have them).
    pub fn render(
        &mut self,
        ctx: &Context,
        kind: BaselineKind,
        draw: &Draw,
        style: &Style,
        camera: &Camera,
        settings: &HatchSettings,
    ) -> Result<BaselineFrame> {
        // A draw without a base colour texture gets the variant without the
        // texture path (the same image, faster).
        let textured = draw.material.is_some();
        let index = match self
            .passes
            .iter()
            .position(|p| p.kind == kind && p.base_color_textures == textured)
        {
            Some(i) => i,
            None => {
                self.passes.push(BaselinePass::new(
                    ctx,
                    kind,
                    textured,
                    target::COLOR_FORMAT,
                )?);
                self.passes.len() - 1
            }
        };
        if kind != BaselineKind::Floor && self.made.as_ref().is_none_or(|m| m.style != *style) {
            if let Some(old) = self.made.take() {
                // SAFETY: every frame that read them was waited for (`run` waits).
                unsafe { old.destroy(ctx) };
            }
            self.made = Some(StyleTextures::new(ctx, style, &self.desc)?);
        }
        // The baselines read no layer list.
        self.frame.write(draw, style, camera, settings, 0)?;
        let made = self.made.as_ref();
        let texture = match kind {
            BaselineKind::Floor => None,
            BaselineKind::Tam => made.map(|m| (&m.tam, m.tone.raw)),
            BaselineKind::Dst => made.map(|m| (&m.dst, m.tone.raw)),
        };
        let (pass, frame) = (&self.passes[index], self.frame.buffer.raw);
        let material = draw.material.unwrap_or_else(|| self.white.io());
        let (image, ms) = self.headless.run(
            ctx,
            0,
            |_| Ok(()),
            |cmd| {
                // SAFETY: inside the headless target's rendering; all resources are live.
                unsafe { pass.record(ctx, cmd, frame, texture, material, draw) }
            },
        )?;
        Ok(BaselineFrame { image, ms })
    }

    /// Destroys everything.
    pub fn destroy(self, ctx: &Context) {
        for p in self.passes {
            // SAFETY: no pending GPU work uses it (never submitted, or waited for).
            unsafe { p.destroy(ctx) };
        }
        if let Some(made) = self.made {
            // SAFETY: no pending GPU work uses them (never submitted, or waited for).
            unsafe { made.destroy(ctx) };
        }
        // SAFETY: no pending GPU work uses it (never submitted, or waited for).
        unsafe { self.white.destroy(ctx) };
        // SAFETY: no pending GPU work uses it (never submitted, or waited for).
        unsafe { self.frame.destroy(ctx) };
        self.headless.destroy(ctx);
    }
}

crate::gpu::scoped::impl_destroy!(BaselinePass, BaselineRenderer);
