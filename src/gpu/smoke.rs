//! Smoke tests of the device: a triangle drawn against its analytic expectation
//! and an atomic OR kernel checked exactly against the CPU. `rptam selftest` runs
//! both; the test suite runs them under validation.

use ash::vk;

use crate::gpu::bindings::{self, SmokeOr, SmokeTriangle};
use crate::gpu::layout::{self, SmokeOrParams, SmokeTriangleParams};
use crate::gpu::pipeline::{Blend, ComputePipeline, GraphicsDesc, GraphicsPipeline, VertexLayout};
use crate::gpu::shaders;
use crate::gpu::{barrier, target, Access, Buffer, BufferDesc, Context, RenderTarget, Submitter};
use crate::util::error::{Error, Result};

/// Draws one flat-colored triangle given in normalized device coordinates.
pub struct TrianglePass {
    pipeline: GraphicsPipeline<SmokeTriangle, SmokeTriangleParams>,
}

impl TrianglePass {
    /// Creates the pipeline for [`target::COLOR_FORMAT`] targets.
    pub fn new(ctx: &Context) -> Result<Self> {
        let desc = GraphicsDesc {
            vertex: &shaders::SMOKE_TRIANGLE_VERT,
            fragment: &shaders::SMOKE_TRIANGLE_FRAG,
            vertex_layout: VertexLayout::default(),
            color_format: target::COLOR_FORMAT,
            depth_format: target::DEPTH_FORMAT,
            depth_test: true,
            depth_bias: false,
            surface_format: vk::Format::UNDEFINED,
            blend: Blend::Replace,
            specialization: &[],
        };
        Ok(Self {
            pipeline: GraphicsPipeline::new(ctx, bindings::SMOKE_TRIANGLE, &desc)?,
        })
    }

    /// Records the draw.
    ///
    /// # Safety
    /// `cmd` must be recording inside dynamic rendering to a `COLOR_FORMAT` color
    /// and `DEPTH_FORMAT` depth attachment with viewport and scissor set.
    pub unsafe fn record(
        &self,
        ctx: &Context,
        cmd: vk::CommandBuffer,
        params: &SmokeTriangleParams,
    ) {
        // SAFETY: guaranteed by the caller.
        unsafe {
            ctx.debug()
                .begin_label(cmd, "smoke triangle", [0.2, 0.6, 1.0, 1.0]);
            self.pipeline.bind(ctx, cmd, &SmokeTriangle {}, params);
            ctx.device().cmd_draw(cmd, 3, 1, 0, 0);
            ctx.debug().end_label(cmd);
        }
    }

    /// Destroys the pipeline and its layout.
    ///
    /// # Safety
    /// No pending GPU work may use it.
    pub unsafe fn destroy(self, ctx: &Context) {
        // SAFETY: guaranteed by the caller.
        unsafe { self.pipeline.destroy(ctx) };
    }
}

/// The smoke triangle scene: its vertices (NDC) and color.
pub fn default_triangle() -> SmokeTriangleParams {
    SmokeTriangleParams {
        color: [1.0, 0.5, 0.25, 1.0],
        v0: [-0.8, -0.7],
        v1: [0.7, -0.5],
        v2: [-0.1, 0.8],
        _pad: [0.0; 2],
    }
}

/// Renders the triangle on a cleared (white) `width` x `height` target.
pub fn render_triangle(
    ctx: &Context,
    width: u32,
    height: u32,
    params: &SmokeTriangleParams,
) -> Result<image::RgbaImage> {
    let pass = ctx.scoped(TrianglePass::new(ctx)?);
    let target = ctx.scoped(RenderTarget::new(ctx, width, height, "smoke target")?);
    let submitter = ctx.scoped(Submitter::new(ctx, "smoke")?);
    submitter.run(ctx, |cmd| {
        // SAFETY: `cmd` is recording; the target and pipeline are live and
        // rendering is begun before the draw and ended after it.
        unsafe {
            target.begin_rendering(ctx, cmd, [1.0; 4]);
            pass.record(ctx, cmd, params);
            target.end_rendering_and_read_back(ctx, cmd);
        }
        Ok(())
    })?;
    target.read_image()
}

/// Which pixels the analytic triangle covers: `Some(true)` inside, `Some(false)`
/// outside, `None` within `margin` pixels of an edge (rasterization rules decide).
pub fn triangle_coverage(
    params: &SmokeTriangleParams,
    width: u32,
    height: u32,
    x: u32,
    y: u32,
    margin: f64,
) -> Option<bool> {
    // Pixel centre in NDC (Vulkan: y down, +1 at the bottom).
    let to_px = |v: [f32; 2]| {
        (
            (f64::from(v[0]) + 1.0) * 0.5 * f64::from(width),
            (f64::from(v[1]) + 1.0) * 0.5 * f64::from(height),
        )
    };
    let (a, b, c) = (to_px(params.v0), to_px(params.v1), to_px(params.v2));
    let p = (f64::from(x) + 0.5, f64::from(y) + 0.5);
    // Signed distance of p from each edge, positive inside for either winding.
    let area = (b.0 - a.0) * (c.1 - a.1) - (b.1 - a.1) * (c.0 - a.0);
    let edge = |s: (f64, f64), e: (f64, f64)| {
        let len = ((e.0 - s.0).powi(2) + (e.1 - s.1).powi(2)).sqrt();
        ((e.0 - s.0) * (p.1 - s.1) - (e.1 - s.1) * (p.0 - s.0)) * area.signum() / len
    };
    let d = edge(a, b).min(edge(b, c)).min(edge(c, a));
    if d.abs() < margin {
        None
    } else {
        Some(d > 0.0)
    }
}

/// Sets one bit per input value with `atomicOr` on the GPU: value `v` sets bit
/// `v & 31` of word `(v >> 5) % word_count`.
pub struct AtomicOrPass {
    pipeline: ComputePipeline<SmokeOr, SmokeOrParams>,
}

impl AtomicOrPass {
    /// Creates the compute pipeline.
    pub fn new(ctx: &Context) -> Result<Self> {
        let pipeline = ComputePipeline::new(ctx, bindings::SMOKE_OR, &shaders::SMOKE_OR_COMP)?;
        Ok(Self { pipeline })
    }

    /// Records the dispatch. The output words must be zeroed (or hold bits to keep)
    /// and visible to compute shader writes; the pass reads `values` and
    /// reads/writes `words` in the compute stage ([`Access::COMPUTE_READ_WRITE`]).
    ///
    /// # Safety
    /// `cmd` must be recording outside a render pass; `values` must hold at least
    /// `value_count` u32s and `words` at least `word_count` u32s.
    pub unsafe fn record(
        &self,
        ctx: &Context,
        cmd: vk::CommandBuffer,
        values: vk::Buffer,
        words: vk::Buffer,
        value_count: u32,
        word_count: u32,
    ) -> Result<()> {
        let bindings = SmokeOr { values, words };
        let params = SmokeOrParams {
            value_count,
            word_count,
            _pad0: 0,
            _pad1: 0,
        };
        // SAFETY: guaranteed by the caller.
        unsafe {
            ctx.debug()
                .begin_label(cmd, "smoke atomic or", [1.0, 0.6, 0.2, 1.0]);
            self.pipeline.bind(ctx, cmd, &bindings, &params);
            ctx.device()
                .cmd_dispatch(cmd, value_count.div_ceil(layout::SMOKE_OR_WORKGROUP), 1, 1);
            ctx.debug().end_label(cmd);
        }
        Ok(())
    }

    /// Destroys the pipeline.
    ///
    /// # Safety
    /// No pending GPU work may use it.
    pub unsafe fn destroy(self, ctx: &Context) {
        // SAFETY: guaranteed by the caller.
        unsafe { self.pipeline.destroy(ctx) };
    }
}

/// The CPU reference of [`AtomicOrPass`].
pub fn atomic_or_reference(values: &[u32], word_count: u32) -> Vec<u32> {
    let mut words = vec![0u32; word_count as usize];
    for &v in values {
        words[((v >> 5) % word_count) as usize] |= 1 << (v & 31);
    }
    words
}

/// Runs [`AtomicOrPass`] on `values` and reads the words back.
pub fn run_atomic_or(ctx: &Context, values: &[u32], word_count: u32) -> Result<Vec<u32>> {
    if word_count == 0 || values.is_empty() {
        return Err(Error::invalid(
            "atomic OR input",
            "needs at least one value and one word",
        ));
    }
    let pass = ctx.scoped(AtomicOrPass::new(ctx)?);
    let input = ctx.scoped(Buffer::with_data(
        ctx,
        values,
        vk::BufferUsageFlags::STORAGE_BUFFER,
        "smoke or values",
    )?);
    let output = ctx.scoped(Buffer::new(
        ctx,
        &BufferDesc::readback(u64::from(word_count) * 4),
        "smoke or words",
    )?);
    let submitter = ctx.scoped(Submitter::new(ctx, "smoke or")?);
    submitter.run(ctx, |cmd| {
        let device = ctx.device();
        // SAFETY: `cmd` is recording; buffers are live and sized for the dispatch.
        unsafe {
            device.cmd_fill_buffer(cmd, output.raw, 0, vk::WHOLE_SIZE, 0);
            barrier::memory_barrier(
                device,
                cmd,
                Access::TRANSFER_WRITE,
                Access::COMPUTE_READ_WRITE,
            );
            pass.record(
                ctx,
                cmd,
                input.raw,
                output.raw,
                values.len() as u32,
                word_count,
            )?;
            barrier::memory_barrier(device, cmd, Access::COMPUTE_READ_WRITE, Access::HOST_READ);
        }
        Ok(())
    })?;
    output.read::<u32>()
}

crate::gpu::scoped::impl_destroy!(TrianglePass, AtomicOrPass);
