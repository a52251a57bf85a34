//! The hatching pass (docs/method.md sections 3 and 4, the paper's Algorithm 1) and its
//! per-frame parameters.
//!
//! [`HatchPass`] is the forward raster pass an engine records; it comes in two
//! variants of the same shading code (`shaders/include/hatching.glsl`): brute force
//! evaluates every seed, coverage only the seeds the coverage texture lists. The
//! [`Renderer`](crate::engine::Renderer) owns everything for headless use: it rebuilds style resources and the
//! coverage texture only when the style changes, and skips the coverage passes
//! entirely on the brute-force path.

mod pass;

pub use pass::{HatchCoverageIo, HatchIo, HatchPass, LayerDraw, PaperPass};

use glam::DMat4;

use crate::gpu::layout::{HatchFrame, HatchLayer};
use crate::method::reach::{layer_mask, shaded_layers};
use crate::method::settings::HatchSettings;
use crate::method::stroke::StrokeTexture;
use crate::method::style::Style;
use crate::scene::camera::Camera;
use crate::scene::material::Filter;
use crate::scene::mesh::Draw;

fn mat4_f32(m: DMat4) -> [[f32; 4]; 4] {
    m.to_cols_array_2d().map(|c| c.map(|v| v as f32))
}

/// The per-frame GPU parameters.
///
/// `uv_origin` is added to the mesh's UVs in seed space (zero for meshes with
/// absolute UVs); it is passed as a double-float, so it keeps f64 precision. The
/// base colour texture is taken to be filtered bilinearly (`base_color[3]`);
/// [`FrameBuffer::write`] sets the draw's material's filter.
pub fn frame_params(
    camera: &Camera,
    model: DMat4,
    uv_origin: [f64; 2],
    style: &Style,
    settings: &HatchSettings,
) -> HatchFrame {
    let hi = uv_origin.map(|v| v as f32);
    let lo = [0, 1].map(|k| (uv_origin[k] - f64::from(hi[k])) as f32);
    let light = settings.light();
    let b = settings.base_color;
    HatchFrame {
        view_proj: mat4_f32(camera.view_proj()),
        model: mat4_f32(model),
        light: [
            light[0] as f32,
            light[1] as f32,
            light[2] as f32,
            settings.ambient as f32,
        ],
        base_color: [b[0] as f32, b[1] as f32, b[2] as f32, 1.0],
        viewport: [camera.width as f32, camera.height as f32],
        density: style.density as f32,
        layer_count: 0,
        lod_mode: settings.lod.shader_value(),
        coverage_resolution: settings.coverage.resolution,
        coverage_list_words: settings.coverage.list_words,
        level_limit: settings.level_limit as f32,
        uv_origin: [hi[0], hi[1], lo[0], lo[1]],
        tone_fade: settings.tone_fade.shader_value(),
        lod_fade: settings.lod_fade.shader_value(),
        modulate: settings.modulate.shader_value(),
        interleave: settings.interleave as f32,
        eye: if camera.is_orthographic() {
            let b = camera.toward_eye(glam::DVec3::ZERO);
            [b.x as f32, b.y as f32, b.z as f32, 0.0]
        } else {
            let e = camera.eye();
            [e.x as f32, e.y as f32, e.z as f32, 1.0]
        },
        specular: [
            settings.specular[0] as f32,
            settings.specular[1] as f32,
            0.0,
            0.0,
        ],
        candidate_cap: settings.shortcuts.shader_candidate_cap(),
        stop_brightness: settings.shortcuts.shader_stop_brightness(),
        ..Default::default()
    }
    .with_layers(style, layer_mask(style.layers.len()))
}

impl HatchFrame {
    /// The frame shading only the layers of `layers` (bit `l`: layer `l`; the
    /// layers [`Reach`](crate::method::reach::Reach) found some pixel can reach), listed by
    /// [`shaded_layers`].
    pub fn with_layers(self, style: &Style, layers: u32) -> Self {
        let list = shaded_layers(style, layers);
        Self {
            layer_count: list.len() as u32,
            layer_list: list
                .iter()
                .enumerate()
                .fold(0, |list, (k, &l)| list | (l as u32) << (4 * k)),
            ..self
        }
    }
}

/// The per-layer GPU parameters.
pub fn layer_params(style: &Style) -> Vec<HatchLayer> {
    let mut seed_offset = 0u32;
    style
        .layers
        .iter()
        .enumerate()
        .map(|(i, l)| {
            let first = seed_offset;
            seed_offset += l.seeds.len() as u32;
            let (s, c) = l.angle_deg.to_radians().sin_cos();
            HatchLayer {
                rotation: [c as f32, s as f32, -s as f32, c as f32],
                stroke_px: [l.stroke_px[0] as f32, l.stroke_px[1] as f32],
                tone_range: [l.tone_range[0] as f32, l.tone_range[1] as f32],
                detail_dir: [-s as f32, c as f32],
                texture_layer: i as f32,
                stroke_lod: StrokeTexture::lod_for(l.stroke_px) as f32,
                seed_offset: first,
                seed_count: l.seeds.len() as u32,
                ..Default::default()
            }
        })
        .collect()
}

/// The host-visible buffer holding one frame's [`HatchFrame`] (the hatching pass
/// and the baselines read it).
pub struct FrameBuffer {
    /// The buffer.
    pub buffer: crate::gpu::Buffer,
}

impl FrameBuffer {
    /// Creates the buffer.
    pub fn new(ctx: &crate::gpu::Context, name: &str) -> crate::Result<Self> {
        let desc = crate::gpu::BufferDesc::upload(
            std::mem::size_of::<HatchFrame>() as u64,
            ash::vk::BufferUsageFlags::UNIFORM_BUFFER,
        );
        Ok(Self {
            buffer: crate::gpu::Buffer::new(ctx, &desc, name)?,
        })
    }

    /// Writes the parameters of `draw` seen by `camera`, shading the layers of
    /// `layers` (bit `l`: layer `l`). The GPU must be done with the previous frame.
    pub fn write(
        &mut self,
        draw: &Draw,
        style: &Style,
        camera: &Camera,
        settings: &HatchSettings,
        layers: u32,
    ) -> crate::Result<()> {
        let mut params = frame_params(camera, draw.model, draw.uv_origin, style, settings)
            .with_layers(style, layers);
        params.base_color[3] = draw
            .material
            .map_or(Filter::Linear, |m| m.filter)
            .shader_flag();
        self.buffer.write(0, bytemuck::bytes_of(&params))
    }

    /// Destroys the buffer.
    ///
    /// # Safety
    /// No pending GPU work may use it.
    pub unsafe fn destroy(self, ctx: &crate::gpu::Context) {
        // SAFETY: guaranteed by the caller.
        unsafe { self.buffer.destroy(ctx) };
    }
}

crate::gpu::scoped::impl_destroy!(FrameBuffer);

// `HatchFrame::layer_list` holds every layer in 4 bits.
const _: () = assert!(crate::gpu::layout::MAX_LAYERS <= 8);

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shaded_layers_ascend_in_tone_and_pack_into_the_frame() {
        let (mut style, _) = crate::method::style::Preset::Pencil.style(16, 1).unwrap();
        let starts = [0.5, 0.0, 0.75, 0.25];
        for (l, s) in style.layers.iter_mut().zip(starts) {
            l.tone_range = [s, s + 0.25];
        }
        assert_eq!(shaded_layers(&style, 0b1111), [1, 3, 0, 2]);
        assert_eq!(shaded_layers(&style, 0b1010), [1, 3]);
        let lens = crate::scene::camera::Lens {
            fov_y: 1.0,
            near: 0.1,
            far: 10.0,
        };
        let camera = Camera::look_at(
            glam::DVec3::Z,
            glam::DVec3::ZERO,
            glam::DVec3::Y,
            &lens,
            64,
            64,
        );
        let f = frame_params(
            &camera,
            DMat4::IDENTITY,
            [0.0; 2],
            &style,
            &HatchSettings::default(),
        );
        assert_eq!(f.layer_count, 4);
        assert_eq!(f.layer_list, 1 | 3 << 4 | 2 << 12);
        let f = f.with_layers(&style, 0b0101);
        assert_eq!(f.layer_count, 2);
        assert_eq!(f.layer_list, 2 << 4);
    }
}
