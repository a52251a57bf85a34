//! Outlines drawn with the hatching: silhouette and crease lines of a constant
//! width in pixels, found in screen space.
//!
//! The outlined variant of the hatching pass ([`crate::passes::hatch::HatchPass`] with
//! `outlined`) also writes, per pixel, the unit normal and the inverse view depth
//! (`gl_FragCoord.w`; through an orthographic camera, whose clip w is 1, the
//! affine `1 - z / 2` of the depth buffer's z instead:
//! [`Camera::surface_depth`](crate::scene::camera::Camera::surface_depth)) into a
//! second color attachment, the *surface*
//! ([`SURFACE_FORMAT`], cleared to 0: the background). After that rendering,
//! [`OutlinePass`] draws a fullscreen triangle that finds edges in the surface and
//! multiplies the line's ink onto the color attachment. The rule (the shader is
//! `shaders/outline.frag`; [`reference`](crate::reference::outline) evaluates the same rule in f64):
//!
//! - an edge lies on the side shared by two neighbouring pixels when exactly one
//!   shows the background (a silhouette against the background), when their
//!   normals are further apart than the crease angle (a crease), or when the
//!   inverse depth jumps between them by more than twice the smaller step on
//!   either side plus [`DEPTH_JUMP`](crate::method::style::DEPTH_JUMP) times the larger inverse depth (a silhouette
//!   in front of other geometry; on a plane the inverse depth is affine in screen
//!   space, so steps equal the jump, and no plane is ever marked however steeply
//!   it is seen);
//! - a pixel's ink is the coverage of a line `width_px` wide centred on the nearest
//!   edge side: `clamp(width_px / 2 + 1/2 - distance, 0, 1)`.
//!
//! Everything the rule looks at is a per-pixel property of the visible surface, so
//! the lines move with the surface under rotation and zoom; the width is fixed in
//! pixels. The frame's cost is one more pass over the image, and none when the
//! style has no outline.

use ash::vk;

use crate::gpu::bindings::{self, Outline as OutlineBindings};
use crate::gpu::interface::{PassInterface, SampledImage};
use crate::gpu::layout::OutlineParams;
use crate::gpu::pipeline::{Blend, GraphicsDesc, GraphicsPipeline, VertexLayout};
use crate::gpu::shaders;
use crate::gpu::{Context, Image, ImageDesc};
use crate::method::style::Outline;
use crate::util::error::{Error, Result, VkResultExt};

/// Format of the outline surface: unit normal (xyz) and inverse view depth (w).
pub const SURFACE_FORMAT: vk::Format = vk::Format::R32G32B32A32_SFLOAT;

/// A `width` x `height` outline surface: a color attachment the outline pass
/// samples.
pub fn surface_image(ctx: &Context, width: u32, height: u32, name: &str) -> Result<Image> {
    Image::new(
        ctx,
        &ImageDesc::new_2d(SURFACE_FORMAT, width, height)
            .usage(vk::ImageUsageFlags::COLOR_ATTACHMENT | vk::ImageUsageFlags::SAMPLED),
        name,
    )
}

/// What [`OutlinePass::record`] needs.
#[derive(Clone, Copy, Debug)]
pub struct OutlineIo {
    /// The outline surface's view, in `SHADER_READ_ONLY_OPTIMAL`, written by the
    /// outlined hatching pass.
    pub surface: vk::ImageView,
}

/// The outline pass: a fullscreen triangle that multiplies the outline's ink onto
/// the color attachment. Its pipeline is made for one reach
/// ([`Outline::reach`], from the line width): the shader's loops are unrolled for
/// it.
pub struct OutlinePass {
    /// The reach it was made for.
    pub reach: u32,
    pipeline: GraphicsPipeline<OutlineBindings, OutlineParams>,
    sampler: vk::Sampler,
}

impl OutlinePass {
    /// Its declaration: a sampled read of the surface in the fragment stage and the
    /// color attachment (read by blending, written). A host records it inside a
    /// rendering of the color attachment alone, loaded, after the outlined
    /// hatching's rendering ([`crate::gpu::Attachments::begin_outline_rendering`]).
    pub const fn interface() -> &'static PassInterface {
        bindings::OUTLINE.interface
    }

    /// Creates the pipeline for a `color_format` attachment and the reach of
    /// `outline` (its width).
    pub fn new(ctx: &Context, color_format: vk::Format, outline: &Outline) -> Result<Self> {
        outline.validate("outline")?;
        let reach = outline.reach();
        let desc = GraphicsDesc {
            vertex: &shaders::OUTLINE_VERT,
            fragment: match reach {
                1 => &shaders::OUTLINE_R1_FRAG,
                2 => &shaders::OUTLINE_R2_FRAG,
                _ => &shaders::OUTLINE_WIDE_FRAG,
            },
            vertex_layout: VertexLayout::default(),
            color_format,
            depth_format: vk::Format::UNDEFINED,
            depth_test: false,
            depth_bias: false,
            surface_format: vk::Format::UNDEFINED,
            blend: Blend::Multiply,
            specialization: &[],
        };
        let info = vk::SamplerCreateInfo::default()
            .mag_filter(vk::Filter::NEAREST)
            .min_filter(vk::Filter::NEAREST)
            .address_mode_u(vk::SamplerAddressMode::CLAMP_TO_EDGE)
            .address_mode_v(vk::SamplerAddressMode::CLAMP_TO_EDGE)
            .address_mode_w(vk::SamplerAddressMode::CLAMP_TO_EDGE);
        // SAFETY: valid create info; destroyed in `destroy`.
        let sampler = unsafe { ctx.device().create_sampler(&info, None) }.vk("vkCreateSampler")?;
        ctx.debug().name(sampler, "outline sampler");
        match GraphicsPipeline::new(ctx, bindings::OUTLINE, &desc) {
            Ok(pipeline) => Ok(Self {
                reach,
                pipeline,
                sampler,
            }),
            Err(e) => {
                // SAFETY: never used.
                unsafe { ctx.device().destroy_sampler(sampler, None) };
                Err(e)
            }
        }
    }

    /// Records the outline of `outline`, which must have the pass's reach.
    /// Allocates nothing.
    ///
    /// # Safety
    /// `cmd` must be recording inside a rendering of one color attachment of the
    /// format given to [`OutlinePass::new`], viewport and scissor set; `io.surface`
    /// must be live, of the color attachment's size, written by the outlined
    /// hatching pass and visible to fragment-shader sampled reads.
    pub unsafe fn record(
        &self,
        ctx: &Context,
        cmd: vk::CommandBuffer,
        io: &OutlineIo,
        outline: &Outline,
    ) -> Result<()> {
        let params = outline.params();
        if outline.reach() != self.reach {
            return Err(Error::invalid(
                "outline",
                format!(
                    "width {} px needs the pipeline of reach {}, this one has reach {}",
                    outline.width_px,
                    outline.reach(),
                    self.reach
                ),
            ));
        }
        let bindings = OutlineBindings {
            surface: SampledImage::new(io.surface, self.sampler),
        };
        // SAFETY: guaranteed by the caller.
        unsafe {
            ctx.debug()
                .begin_label(cmd, "outline", [0.0, 0.0, 0.0, 1.0]);
            self.pipeline.bind(ctx, cmd, &bindings, &params);
            ctx.device().cmd_draw(cmd, 3, 1, 0, 0);
            ctx.debug().end_label(cmd);
        }
        Ok(())
    }

    /// Destroys the pipeline and the sampler.
    ///
    /// # Safety
    /// No pending GPU work may use it.
    pub unsafe fn destroy(self, ctx: &Context) {
        // SAFETY: guaranteed by the caller.
        unsafe {
            self.pipeline.destroy(ctx);
            ctx.device().destroy_sampler(self.sampler, None);
        }
    }
}

crate::gpu::scoped::impl_destroy!(OutlinePass);
