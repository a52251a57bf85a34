//! Base colour textures: the CPU images (sRGB RGBA8, one layer per glTF image, all of
//! one size) with the glTF sampler's wrap and filter modes, their f64 lookup for the
//! reference, and their GPU 2D array texture for the hatching pass.
//!
//! The tone of a pixel is computed from its base colour: the frame's base colour
//! factor times the vertex colour ([`crate::scene::mesh::Vertex::color`]: the primitive's
//! base colour factor times `COLOR_0`) times the base colour texture at the vertex's
//! [`material_uv`](crate::scene::mesh::Vertex::material_uv) (u, v, layer; a negative layer
//! reads white). The GPU samples one mip level (no mipmaps: minified textures alias,
//! which changes the tone, never the strokes' density) and filters it itself
//! (`base_color_at` in shaders/include/lighting.glsl): it fetches the texels with a
//! nearest sampler at their centres (so the sampler's wrap modes apply), decodes
//! sRGB with the formula and interpolates in f32. A driver's own sRGB decode and
//! filtering are approximations: lavapipe's (Mesa 22.3.6) made the Duck's tone about
//! 1e-3 darker, which put 0.65% of its pixels beyond 2/255 of the reference, as
//! fading strokes are that sensitive to tone. [`BaseColorTextures::sample`] repeats
//! the lookup texel by texel in f64.

use ash::vk;
use glam::DVec3;

use crate::gpu::{Context, Image, ImageDesc};
use crate::util::error::{Error, Result, VkResultExt};

/// How texture coordinates outside [0, 1] wrap (glTF `wrapS` / `wrapT`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Wrap {
    /// `REPEAT` (10497, the glTF default).
    #[default]
    Repeat,
    /// `CLAMP_TO_EDGE` (33071).
    ClampToEdge,
    /// `MIRRORED_REPEAT` (33648).
    MirroredRepeat,
}

/// Texel filtering (glTF `magFilter`; `minFilter`'s base filter, mipmaps aside).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Filter {
    /// Bilinear (the default).
    #[default]
    Linear,
    /// Nearest texel.
    Nearest,
}

/// The sampler of a base colour texture.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Sampling {
    /// Along u.
    pub wrap_u: Wrap,
    /// Along v.
    pub wrap_v: Wrap,
    /// Filter.
    pub filter: Filter,
}

/// Base colour images as sRGB-encoded RGBA8 (alpha unused), one per layer of a
/// `width` x `height` array; each image keeps its own size ([`Self::sizes`]) in the
/// top-left corner of its layer, and is sampled over that size alone (texture
/// coordinates in [0, 1] span the image, the wrap modes repeat the image): a 2 x 2
/// checker next to a 1024 x 1024 photograph stays a checker.
#[derive(Clone, Debug, PartialEq)]
pub struct BaseColorTextures {
    /// Texels per row of a layer (at least every image's width).
    pub width: u32,
    /// Rows of a layer (at least every image's height).
    pub height: u32,
    /// One image per layer, `width` x `height` texels row-major, row 0 at v = 0;
    /// outside its own size, padding that is never sampled.
    pub layers: Vec<Vec<[u8; 4]>>,
    /// Each layer's image size `[width, height]`, at least 1 and at most the
    /// array's.
    pub sizes: Vec<[u32; 2]>,
    /// How every layer is sampled.
    pub sampling: Sampling,
}

/// sRGB-encoded 8-bit value to linear, as the shader decodes it (`decode_srgb`).
pub fn srgb_to_linear(v: u8) -> f64 {
    let c = f64::from(v) / 255.0;
    if c <= 0.04045 {
        c / 12.92
    } else {
        ((c + 0.055) / 1.055).powf(2.4)
    }
}

impl BaseColorTextures {
    /// One white texel: what a model without base colour textures binds.
    pub fn white() -> Self {
        Self {
            width: 1,
            height: 1,
            layers: vec![vec![[255; 4]]],
            sizes: vec![[1, 1]],
            sampling: Sampling::default(),
        }
    }

    /// Images of one size each, one per layer (`width` x `height` texels each).
    pub fn uniform(width: u32, height: u32, layers: Vec<Vec<[u8; 4]>>, sampling: Sampling) -> Self {
        let sizes = vec![[width, height]; layers.len()];
        Self {
            width,
            height,
            layers,
            sizes,
            sampling,
        }
    }

    /// The linear RGB the GPU samples at `(u, v, layer)`: white for a negative
    /// layer; else the layer's image's sRGB-decoded texels, filtered (bilinear or
    /// nearest) with the wrap modes over the image's own size.
    pub fn sample(&self, uvl: [f64; 3]) -> DVec3 {
        if uvl[2].is_nan() || uvl[2] < 0.0 {
            return DVec3::ONE;
        }
        let k = (uvl[2].round() as usize).min(self.layers.len() - 1);
        let layer = &self.layers[k];
        let [iw, ih] = self
            .sizes
            .get(k)
            .copied()
            .unwrap_or([self.width, self.height]);
        let (w, h) = (i64::from(iw), i64::from(ih));
        let row = i64::from(self.width);
        let wrap = |i: i64, n: i64, mode: Wrap| -> i64 {
            match mode {
                Wrap::Repeat => i.rem_euclid(n),
                Wrap::ClampToEdge => i.clamp(0, n - 1),
                Wrap::MirroredRepeat => {
                    let m = i.rem_euclid(2 * n);
                    if m < n {
                        m
                    } else {
                        2 * n - 1 - m
                    }
                }
            }
        };
        let texel = |x: i64, y: i64| {
            let (x, y) = (
                wrap(x, w, self.sampling.wrap_u),
                wrap(y, h, self.sampling.wrap_v),
            );
            let t = layer[(y * row + x) as usize];
            DVec3::new(
                srgb_to_linear(t[0]),
                srgb_to_linear(t[1]),
                srgb_to_linear(t[2]),
            )
        };
        let (tx, ty) = (uvl[0] * w as f64, uvl[1] * h as f64);
        if !(tx.is_finite() && ty.is_finite()) {
            return texel(0, 0);
        }
        // Texel indices stay far from i64's range (beyond 2^52 no fraction is left).
        let (tx, ty) = (tx.clamp(-4.5e15, 4.5e15), ty.clamp(-4.5e15, 4.5e15));
        match self.sampling.filter {
            Filter::Nearest => texel(tx.floor() as i64, ty.floor() as i64),
            Filter::Linear => {
                let (sx, sy) = (tx - 0.5, ty - 0.5);
                let (x0, y0) = (sx.floor(), sy.floor());
                let (fx, fy) = (sx - x0, sy - y0);
                let (x0, y0) = (x0 as i64, y0 as i64);
                let top = texel(x0, y0) * (1.0 - fx) + texel(x0 + 1, y0) * fx;
                let bottom = texel(x0, y0 + 1) * (1.0 - fx) + texel(x0 + 1, y0 + 1) * fx;
                top * (1.0 - fy) + bottom * fy
            }
        }
    }
}

/// The views a hatching pass samples the base colour from.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct MaterialIo {
    /// A 2D array view of an `R8G8B8A8_UNORM` image holding sRGB-encoded texels (the
    /// shader decodes them; an `_SRGB` view would decode twice), in
    /// `SHADER_READ_ONLY_OPTIMAL`.
    pub base_color: vk::ImageView,
    /// Its sampler: nearest filtering, single mip level, the texture's wrap modes
    /// (the shader fetches texel centres and filters them itself).
    pub sampler: vk::Sampler,
    /// How the shader filters the texels.
    pub filter: Filter,
}

impl Filter {
    /// The value of `HatchFrame::base_color.w` for a texture filtered this way (the
    /// shader's switch): 1 bilinear, 0 nearest.
    pub fn shader_flag(self) -> f32 {
        match self {
            Filter::Linear => 1.0,
            Filter::Nearest => 0.0,
        }
    }
}

/// [`BaseColorTextures`] on the GPU.
pub struct GpuBaseColor {
    /// The array image (one layer per texture, one mip level), left in
    /// `SHADER_READ_ONLY_OPTIMAL` by the upload.
    pub image: Image,
    /// Its sampler (nearest, see [`MaterialIo::sampler`]).
    pub sampler: vk::Sampler,
    /// The texture's filter, applied by the shader.
    pub filter: Filter,
}

impl GpuBaseColor {
    /// Uploads `textures` (submits and waits: creation time, not per frame).
    pub fn new(ctx: &Context, textures: &BaseColorTextures, name: &str) -> Result<Self> {
        let (w, h) = (textures.width, textures.height);
        let layers = u32::try_from(textures.layers.len()).unwrap_or(u32::MAX);
        if w == 0 || h == 0 || layers == 0 {
            return Err(Error::invalid(name, "an empty base colour texture"));
        }
        let max_layers = ctx.info().limits.max_image_array_layers;
        if layers > max_layers {
            return Err(Error::invalid(
                name,
                format!(
                    "{layers} base colour images, more than this device's maxImageArrayLayers ({max_layers}): expected at most {max_layers} images"
                ),
            ));
        }
        if let Some(k) = textures
            .layers
            .iter()
            .position(|l| l.len() != (w * h) as usize)
        {
            return Err(Error::invalid(
                name,
                format!("layer {k} does not hold {w} x {h} texels"),
            ));
        }
        if textures.sizes.len() != textures.layers.len() {
            return Err(Error::invalid(
                name,
                format!("{} image sizes for {layers} layers", textures.sizes.len()),
            ));
        }
        if let Some(k) = textures
            .sizes
            .iter()
            .position(|&[iw, ih]| iw == 0 || ih == 0 || iw > w || ih > h || iw > 8192 || ih > 8192)
        {
            return Err(Error::invalid(
                name,
                format!(
                    "layer {k}'s image is {:?}; expected 1 to {w} x {h} (and at most 8192 a side)",
                    textures.sizes[k]
                ),
            ));
        }
        // One more row per layer: its first texel says the image's size and the
        // wrap modes (`layer_info` in shaders/include/lighting.glsl).
        let wrap_code = |wrap: Wrap| match wrap {
            Wrap::Repeat => 0u8,
            Wrap::ClampToEdge => 1,
            Wrap::MirroredRepeat => 2,
        };
        let (cu, cv) = (
            wrap_code(textures.sampling.wrap_u),
            wrap_code(textures.sampling.wrap_v),
        );
        let mut data: Vec<[u8; 4]> =
            Vec::with_capacity((w as usize) * (h as usize + 1) * textures.layers.len());
        for (layer, &[iw, ih]) in textures.layers.iter().zip(&textures.sizes) {
            data.extend_from_slice(layer);
            let (mw, mh) = (iw - 1, ih - 1);
            data.push([
                (mw & 255) as u8,
                (mw >> 8) as u8 | cu << 6,
                (mh & 255) as u8,
                (mh >> 8) as u8 | cv << 6,
            ]);
            data.extend(std::iter::repeat_n([0u8; 4], w as usize - 1));
        }
        let region = vk::BufferImageCopy::default()
            .image_subresource(vk::ImageSubresourceLayers {
                aspect_mask: vk::ImageAspectFlags::COLOR,
                mip_level: 0,
                base_array_layer: 0,
                layer_count: layers,
            })
            .image_extent(vk::Extent3D {
                width: w,
                height: h + 1,
                depth: 1,
            });
        let image = ctx.scoped(Image::upload(
            ctx,
            &ImageDesc::new_2d(vk::Format::R8G8B8A8_UNORM, w, h + 1)
                .usage(vk::ImageUsageFlags::SAMPLED)
                .array(layers, 1),
            &data,
            &[region],
            name,
        )?);
        let address = |wrap: Wrap| match wrap {
            Wrap::Repeat => vk::SamplerAddressMode::REPEAT,
            Wrap::ClampToEdge => vk::SamplerAddressMode::CLAMP_TO_EDGE,
            Wrap::MirroredRepeat => vk::SamplerAddressMode::MIRRORED_REPEAT,
        };
        let info = vk::SamplerCreateInfo::default()
            .mag_filter(vk::Filter::NEAREST)
            .min_filter(vk::Filter::NEAREST)
            .mipmap_mode(vk::SamplerMipmapMode::NEAREST)
            .address_mode_u(address(textures.sampling.wrap_u))
            .address_mode_v(address(textures.sampling.wrap_v))
            .address_mode_w(vk::SamplerAddressMode::CLAMP_TO_EDGE)
            .max_lod(0.0);
        // SAFETY: valid create info; destroyed in `destroy`.
        let sampler = unsafe { ctx.device().create_sampler(&info, None) }.vk("vkCreateSampler")?;
        ctx.debug().name(sampler, &format!("{name} sampler"));
        Ok(Self {
            image: crate::gpu::Scoped::into_inner(image),
            sampler,
            filter: textures.sampling.filter,
        })
    }

    /// What a [`crate::scene::mesh::Draw`] samples.
    pub fn io(&self) -> MaterialIo {
        MaterialIo {
            base_color: self.image.view,
            sampler: self.sampler,
            filter: self.filter,
        }
    }

    /// Destroys the sampler and the image.
    ///
    /// # Safety
    /// No pending GPU work may use it.
    pub unsafe fn destroy(self, ctx: &Context) {
        // SAFETY: no pending work samples the texture.
        unsafe { ctx.device().destroy_sampler(self.sampler, None) };
        // SAFETY: guaranteed by the caller.
        unsafe { self.image.destroy(ctx) };
    }
}

crate::gpu::scoped::impl_destroy!(GpuBaseColor);

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lookup_wraps_filters_and_decodes_srgb() {
        let mut t = BaseColorTextures {
            width: 2,
            height: 1,
            layers: vec![vec![[0, 0, 0, 255], [255, 255, 255, 255]]],
            sizes: vec![[2, 1]],
            sampling: Sampling::default(),
        };
        assert_eq!(t.sample([0.25, 0.5, 0.0]), DVec3::ZERO);
        assert_eq!(t.sample([0.75, 0.5, 0.0]), DVec3::ONE);
        // Halfway between the texel centres, and across the repeat border.
        assert!((t.sample([0.5, 0.5, 0.0]).x - 0.5).abs() < 1e-12);
        assert!((t.sample([1.0, 0.5, 0.0]).x - 0.5).abs() < 1e-12);
        assert_eq!(t.sample([0.5, 0.5, -1.0]), DVec3::ONE);
        t.sampling.wrap_u = Wrap::ClampToEdge;
        assert_eq!(t.sample([1.0, 0.5, 0.0]), DVec3::ONE);
        t.sampling.wrap_u = Wrap::MirroredRepeat;
        assert_eq!(t.sample([1.25, 0.5, 0.0]), DVec3::ONE);
        assert_eq!(t.sample([1.75, 0.5, 0.0]), DVec3::ZERO);
        t.sampling.filter = Filter::Nearest;
        assert_eq!(t.sample([0.49, 0.5, 0.0]), DVec3::ZERO);
        assert!((srgb_to_linear(188) - 0.5).abs() < 0.005);
    }

    #[test]
    fn each_layer_is_sampled_over_its_own_size() {
        // Layer 1 holds a 2 x 1 image (black, white) in a 4 x 2 array; its padding
        // (grey) is never read, whatever the coordinates.
        let grey = [128, 128, 128, 255];
        let mut padded = vec![grey; 8];
        padded[0] = [0, 0, 0, 255];
        padded[1] = [255; 4];
        let mut t = BaseColorTextures {
            width: 4,
            height: 2,
            layers: vec![vec![[255; 4]; 8], padded],
            sizes: vec![[4, 2], [2, 1]],
            sampling: Sampling::default(),
        };
        let grey_linear = srgb_to_linear(128);
        for filter in [Filter::Nearest, Filter::Linear] {
            t.sampling.filter = filter;
            for k in 0..200 {
                let uv = [k as f64 * 0.037 - 3.0, k as f64 * 0.051 - 4.0];
                let c = t.sample([uv[0], uv[1], 1.0]);
                assert!((c.x - grey_linear).abs() > 0.1 || filter == Filter::Linear);
                assert!(c.x >= 0.0 && c.x <= 1.0);
            }
        }
        t.sampling.filter = Filter::Nearest;
        assert_eq!(t.sample([0.25, 0.9, 1.0]), DVec3::ZERO);
        assert_eq!(t.sample([0.75, 0.1, 1.0]), DVec3::ONE);
        assert_eq!(t.sample([1.25, 7.5, 1.0]), DVec3::ZERO);
        t.sampling.filter = Filter::Linear;
        // Halfway between the image's two texel centres (not the array's).
        assert!((t.sample([0.5, 0.5, 1.0]).x - 0.5).abs() < 1e-12);
        assert!((t.sample([0.0, 0.5, 1.0]).x - 0.5).abs() < 1e-12);
    }
}
