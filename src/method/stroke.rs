//! Stroke textures: the generated default pencil stroke, artist strokes from PNG,
//! their mip chains (quantized to f16 exactly as the GPU stores them), the GPU
//! texture array, and the bilinear lookup the CPU reference uses.

use std::path::Path;

use ash::vk;

use crate::gpu::{Context, Image, ImageDesc};
use crate::util::error::{Error, Result, VkResultExt};

/// Width and height of every stroke texture (artist strokes are resampled to it).
/// The length runs along x (z.x), the width along y (z.y).
pub const STROKE_SIZE: [u32; 2] = [128, 16];
/// The largest artist stroke PNG (width, height) [`StrokeTexture::from_png`] reads,
/// checked from the header before decoding: far more than the [`STROKE_SIZE`] it is
/// resampled to. Its RGBA f32 copy is at most 256 MiB.
pub const MAX_STROKE_PNG_SIZE: [u32; 2] = [4096, 4096];
/// The largest stroke PNG file [`StrokeTexture::from_png`] reads, in bytes.
pub const MAX_STROKE_FILE_BYTES: u64 = 64 << 20;
/// Texel format on the GPU: 16-bit float ink, linearly filterable everywhere.
pub const STROKE_FORMAT: vk::Format = vk::Format::R16_SFLOAT;

/// Where a layer's stroke comes from.
#[derive(Clone, Debug, PartialEq)]
pub enum StrokeSource {
    /// The generated tapered pencil mark.
    Pencil,
    /// An artist stroke: ink = alpha * (1 - luminance) of a PNG.
    Png(std::path::PathBuf),
}

/// One mip level of a stroke: ink in [0, 1], row-major, y = 0 at z.y = 0.
#[derive(Clone, Debug, PartialEq)]
pub struct StrokeLevel {
    /// Texels along the stroke.
    pub width: u32,
    /// Texels across the stroke.
    pub height: u32,
    /// Ink per texel, already rounded to f16.
    pub ink: Vec<f32>,
}

/// A stroke's full mip chain.
#[derive(Clone, Debug, PartialEq)]
pub struct StrokeTexture {
    /// Level 0 first.
    pub levels: Vec<StrokeLevel>,
}

fn smoothstep(e0: f64, e1: f64, x: f64) -> f64 {
    let t = ((x - e0) / (e1 - e0)).clamp(0.0, 1.0);
    t * t * (3.0 - 2.0 * t)
}

/// A small integer hash for the pencil grain (deterministic, no RNG state).
fn hash(x: u32, y: u32) -> f64 {
    let mut h = x.wrapping_mul(0x8da6_b343) ^ y.wrapping_mul(0xd816_3841);
    h ^= h >> 13;
    h = h.wrapping_mul(0x85eb_ca6b);
    h ^= h >> 16;
    f64::from(h & 0xffff) / 65535.0
}

/// Rounds to the nearest f16 value (round to nearest even), for inputs in [0, 1].
pub fn round_to_f16(x: f32) -> f32 {
    f16_to_f32(f32_to_f16(x))
}

/// f32 -> IEEE half bits, round to nearest even (finite inputs; clamps overflow).
pub fn f32_to_f16(x: f32) -> u16 {
    let bits = x.to_bits();
    let sign = ((bits >> 16) & 0x8000) as u16;
    let exp = ((bits >> 23) & 0xff) as i32;
    let mant = bits & 0x7f_ffff;
    if exp == 0xff {
        return sign | 0x7c00 | if mant != 0 { 0x200 } else { 0 };
    }
    let e = exp - 127 + 15;
    if e >= 0x1f {
        return sign | 0x7bff;
    }
    if e <= 0 {
        if e < -10 {
            return sign;
        }
        let m = mant | 0x80_0000;
        let shift = (14 - e) as u32;
        let half = 1u32 << (shift - 1);
        let rest = m & ((1 << shift) - 1);
        let mut r = m >> shift;
        if rest > half || (rest == half && r & 1 == 1) {
            r += 1;
        }
        return sign | r as u16;
    }
    let rest = mant & 0x1fff;
    let mut r = ((e as u32) << 10) | (mant >> 13);
    if rest > 0x1000 || (rest == 0x1000 && r & 1 == 1) {
        r += 1;
    }
    sign | r as u16
}

/// IEEE half bits -> f32 (exact).
pub fn f16_to_f32(h: u16) -> f32 {
    let sign = if h & 0x8000 != 0 { -1.0 } else { 1.0 };
    let exp = i32::from((h >> 10) & 0x1f);
    let mant = f32::from(h & 0x3ff);
    sign * match exp {
        0 => mant * 2f32.powi(-24),
        0x1f => f32::INFINITY,
        e => (1.0 + mant / 1024.0) * 2f32.powi(e - 15),
    }
}

impl StrokeTexture {
    /// The default stroke: a tapered pencil mark with a soft edge, heavier at the
    /// start and lifting off at the end, with a light paper grain.
    pub fn pencil() -> Self {
        let [w, h] = STROKE_SIZE;
        const SS: u32 = 4; // supersampling per axis
        let mut ink = vec![0.0f32; (w * h) as usize];
        for y in 0..h {
            for x in 0..w {
                let mut sum = 0.0;
                for sy in 0..SS {
                    for sx in 0..SS {
                        let u = (f64::from(x * SS + sx) + 0.5) / f64::from(w * SS);
                        let v = (f64::from(y * SS + sy) + 0.5) / f64::from(h * SS);
                        let pressure =
                            smoothstep(0.0, 0.12, u) * (1.0 - smoothstep(0.6, 1.0, u)).sqrt();
                        let half_width = 0.5 * (0.45 + 0.55 * pressure);
                        let across = (v - 0.5).abs();
                        let profile = 1.0 - smoothstep(0.7 * half_width, half_width, across);
                        sum += pressure.powf(0.6) * profile;
                    }
                }
                let grain = 0.82 + 0.18 * hash(x, y);
                ink[(y * w + x) as usize] = (sum / f64::from(SS * SS) * grain) as f32;
            }
        }
        Self::from_level0(StrokeLevel {
            width: w,
            height: h,
            ink,
        })
    }

    /// An artist stroke from a PNG file (a regular file of at most
    /// [`MAX_STROKE_FILE_BYTES`]): [`StrokeTexture::from_png_bytes`].
    pub fn from_png(path: &Path) -> Result<Self> {
        let name = path.display().to_string();
        let bytes = crate::util::input::read_regular_file(path, MAX_STROKE_FILE_BYTES, true)
            .map_err(|source| Error::Io {
                action: "read",
                path: name.clone(),
                source,
            })?;
        Self::from_png_bytes(&name, &bytes)
    }

    /// An artist stroke from a PNG's bytes (`name` names it in errors): ink = alpha *
    /// (1 - luminance), resampled to [`STROKE_SIZE`]. The stroke's length must run
    /// along the image's x axis. The size in the PNG's header is checked against
    /// [`MAX_STROKE_PNG_SIZE`] before anything is decoded.
    pub fn from_png_bytes(name: &str, bytes: &[u8]) -> Result<Self> {
        let image_error = |source| Error::Image {
            path: name.to_string(),
            source,
        };
        let reader = || {
            image::ImageReader::with_format(std::io::Cursor::new(bytes), image::ImageFormat::Png)
        };
        let (width, height) = reader().into_dimensions().map_err(image_error)?;
        let [max_w, max_h] = MAX_STROKE_PNG_SIZE;
        if width > max_w || height > max_h || width == 0 || height == 0 {
            return Err(Error::invalid(
                format!("stroke PNG {name}"),
                format!("{width} x {height} pixels; expected 1 x 1 to {max_w} x {max_h}"),
            ));
        }
        let mut reader = reader();
        let mut limits = image::Limits::default();
        limits.max_image_width = Some(max_w);
        limits.max_image_height = Some(max_h);
        // The decoded image at 16 bytes per pixel (RGBA f32) at most.
        limits.max_alloc = Some(u64::from(max_w) * u64::from(max_h) * 16);
        reader.limits(limits);
        let img = reader.decode().map_err(image_error)?;
        let rgba = img.to_rgba32f();
        let [w, h] = STROKE_SIZE;
        let resized = image::imageops::resize(&rgba, w, h, image::imageops::FilterType::Triangle);
        let ink = resized
            .pixels()
            .map(|p| {
                let lum = 0.2126 * p.0[0] + 0.7152 * p.0[1] + 0.0722 * p.0[2];
                (p.0[3] * (1.0 - lum)).clamp(0.0, 1.0)
            })
            .collect();
        // Image rows run top-down; stroke rows run with z.y upwards.
        let mut level = StrokeLevel {
            width: w,
            height: h,
            ink,
        };
        let row = w as usize;
        let flipped: Vec<f32> = (0..h as usize)
            .rev()
            .flat_map(|y| level.ink[y * row..(y + 1) * row].to_vec())
            .collect();
        level.ink = flipped;
        Ok(Self::from_level0(level))
    }

    /// Loads a stroke source.
    pub fn load(source: &StrokeSource) -> Result<Self> {
        match source {
            StrokeSource::Pencil => Ok(Self::pencil()),
            StrokeSource::Png(path) => Self::from_png(path),
        }
    }

    /// Builds the mip chain of `level` by 2x2 box filtering, every level rounded to f16.
    pub fn from_level0(level: StrokeLevel) -> Self {
        Self::from_levels(vec![level])
    }

    /// Completes a chain whose first levels are given (each half the size of the
    /// previous) down to 1 x 1 by 2x2 box filtering; every level rounded to f16.
    pub fn from_levels(given: Vec<StrokeLevel>) -> Self {
        let mut levels = given;
        for level in &mut levels {
            level.ink.iter_mut().for_each(|v| *v = round_to_f16(*v));
        }
        Self::complete(levels)
    }

    fn complete(mut levels: Vec<StrokeLevel>) -> Self {
        loop {
            let prev = levels.last().expect("level 0 exists");
            if prev.width == 1 && prev.height == 1 {
                break;
            }
            let (w, h) = ((prev.width / 2).max(1), (prev.height / 2).max(1));
            let mut ink = Vec::with_capacity((w * h) as usize);
            for y in 0..h {
                for x in 0..w {
                    let mut sum = 0.0f64;
                    let mut n = 0.0;
                    for (sx, sy) in [(0, 0), (1, 0), (0, 1), (1, 1)] {
                        let (px, py) = (
                            (2 * x + sx).min(prev.width - 1),
                            (2 * y + sy).min(prev.height - 1),
                        );
                        sum += f64::from(prev.ink[(py * prev.width + px) as usize]);
                        n += 1.0;
                    }
                    ink.push(round_to_f16((sum / n) as f32));
                }
            }
            levels.push(StrokeLevel {
                width: w,
                height: h,
                ink,
            });
        }
        Self { levels }
    }

    /// The bilinear lookup the GPU's sampler does (clamp to edge) at an integer
    /// mip level, in f64: the CPU reference's `strokeTex`.
    pub fn sample(&self, level: usize, z: [f64; 2]) -> f64 {
        let l = &self.levels[level.min(self.levels.len() - 1)];
        let tx = z[0] * f64::from(l.width) - 0.5;
        let ty = z[1] * f64::from(l.height) - 0.5;
        let (x0, y0) = (tx.floor(), ty.floor());
        let (fx, fy) = (tx - x0, ty - y0);
        let at = |x: f64, y: f64| {
            let xi = (x as i64).clamp(0, i64::from(l.width) - 1) as u32;
            let yi = (y as i64).clamp(0, i64::from(l.height) - 1) as u32;
            f64::from(l.ink[(yi * l.width + xi) as usize])
        };
        let top = at(x0, y0) * (1.0 - fx) + at(x0 + 1.0, y0) * fx;
        let bottom = at(x0, y0 + 1.0) * (1.0 - fx) + at(x0 + 1.0, y0 + 1.0) * fx;
        top * (1.0 - fy) + bottom * fy
    }

    /// log2 of texels per screen pixel for a stroke of `stroke_px` pixels (geometric
    /// mean of the two axes): the mip level the shading samples, before rounding.
    pub fn lod_for(stroke_px: [f64; 2]) -> f64 {
        let [w, h] = STROKE_SIZE;
        0.5 * ((f64::from(w) / stroke_px[0]).log2() + (f64::from(h) / stroke_px[1]).log2())
    }
}

/// How a [`TextureArray`] is sampled.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Sampling {
    /// Strokes: bilinear, clamp to edge, the mip level chosen by the shader (nearest).
    Stroke,
    /// Tiling textures (TAM, DST): trilinear, repeat, hardware mip selection.
    Tiled,
}

/// Same-size textures with explicit mip chains as one GPU 2D array texture (f16),
/// with its sampler: the strokes of all layers, or a baseline's tone images.
pub struct TextureArray {
    /// The array image (one layer per texture, full mip chain).
    pub image: Image,
    /// The sampler for its [`Sampling`].
    pub sampler: vk::Sampler,
}

/// The stroke textures of all layers.
pub type StrokeArray = TextureArray;

impl TextureArray {
    /// Uploads the stroke textures of a style.
    pub fn new(ctx: &Context, textures: &[StrokeTexture]) -> Result<Self> {
        Self::with_sampling(ctx, textures, Sampling::Stroke, "stroke textures")
    }

    /// Uploads `textures` (all of the size and mip count of the first) and leaves
    /// the image in `SHADER_READ_ONLY_OPTIMAL`. Submits and waits (creation time,
    /// not per frame).
    pub fn with_sampling(
        ctx: &Context,
        textures: &[StrokeTexture],
        sampling: Sampling,
        name: &str,
    ) -> Result<Self> {
        let levels = textures.first().map_or(0, |t| t.levels.len()) as u32;
        if levels == 0 {
            return Err(Error::invalid(name, "need at least one texture"));
        }
        let (w, h) = (textures[0].levels[0].width, textures[0].levels[0].height);
        if textures.iter().any(|t| {
            t.levels.len() as u32 != levels || (t.levels[0].width, t.levels[0].height) != (w, h)
        }) {
            return Err(Error::invalid(
                name,
                "all textures need the same size and mip count",
            ));
        }
        let layers = textures.len() as u32;
        let mut staging_data: Vec<u16> = Vec::new();
        let mut regions = Vec::new();
        for (layer, tex) in textures.iter().enumerate() {
            for (mip, level) in tex.levels.iter().enumerate() {
                regions.push(
                    vk::BufferImageCopy::default()
                        .buffer_offset(2 * staging_data.len() as u64)
                        .image_subresource(vk::ImageSubresourceLayers {
                            aspect_mask: vk::ImageAspectFlags::COLOR,
                            mip_level: mip as u32,
                            base_array_layer: layer as u32,
                            layer_count: 1,
                        })
                        .image_extent(vk::Extent3D {
                            width: level.width,
                            height: level.height,
                            depth: 1,
                        }),
                );
                staging_data.extend(level.ink.iter().map(|&v| f32_to_f16(v)));
                // Keep every region 4-byte aligned.
                if staging_data.len() % 2 == 1 {
                    staging_data.push(0);
                }
            }
        }
        let image = ctx.scoped(Image::upload(
            ctx,
            &ImageDesc::new_2d(STROKE_FORMAT, w, h)
                .usage(vk::ImageUsageFlags::SAMPLED)
                .array(layers, levels),
            &staging_data,
            &regions,
            name,
        )?);
        let (mip, address) = match sampling {
            Sampling::Stroke => (
                vk::SamplerMipmapMode::NEAREST,
                vk::SamplerAddressMode::CLAMP_TO_EDGE,
            ),
            Sampling::Tiled => (
                vk::SamplerMipmapMode::LINEAR,
                vk::SamplerAddressMode::REPEAT,
            ),
        };
        let info = vk::SamplerCreateInfo::default()
            .mag_filter(vk::Filter::LINEAR)
            .min_filter(vk::Filter::LINEAR)
            .mipmap_mode(mip)
            .address_mode_u(address)
            .address_mode_v(address)
            .address_mode_w(vk::SamplerAddressMode::CLAMP_TO_EDGE)
            .max_lod(vk::LOD_CLAMP_NONE);
        // SAFETY: valid create info; destroyed in `destroy`.
        let sampler = unsafe { ctx.device().create_sampler(&info, None) }.vk("vkCreateSampler")?;
        ctx.debug().name(sampler, &format!("{name} sampler"));
        Ok(Self {
            image: crate::gpu::Scoped::into_inner(image),
            sampler,
        })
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

crate::gpu::scoped::impl_destroy!(TextureArray);

#[cfg(test)]
mod tests {
    use super::*;

    fn corpus(name: &str) -> std::path::PathBuf {
        Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("tests/corpus")
            .join(name)
    }

    /// A 60 KB PNG of 22000 x 22000 pixels is refused from its header, at once.
    #[test]
    fn a_png_bomb_is_refused_before_decoding() {
        let start = std::time::Instant::now();
        let error = StrokeTexture::from_png(&corpus("stroke_bomb.png"))
            .unwrap_err()
            .to_string();
        assert!(
            error.contains("stroke_bomb.png: 22000 x 22000 pixels; expected 1 x 1 to 4096 x 4096"),
            "{error}"
        );
        assert!(start.elapsed().as_secs_f64() < 1.0, "{:?}", start.elapsed());
    }

    #[test]
    fn a_small_png_loads_and_a_non_png_fails() {
        let dir = std::env::temp_dir().join(format!("rptam-stroke-png-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let png = dir.join("stroke.png");
        // Black ink on the left half, transparent on the right.
        let img = image::RgbaImage::from_fn(64, 8, |x, _| {
            image::Rgba(if x < 32 { [0, 0, 0, 255] } else { [0, 0, 0, 0] })
        });
        img.save(&png).unwrap();
        let stroke = StrokeTexture::from_png(&png).unwrap();
        let level = &stroke.levels[0];
        assert_eq!([level.width, level.height], STROKE_SIZE);
        assert_eq!(level.ink[0], 1.0);
        assert_eq!(level.ink[STROKE_SIZE[0] as usize - 1], 0.0);
        let text = dir.join("not.png");
        std::fs::write(&text, "not an image").unwrap();
        assert!(StrokeTexture::from_png(&text).is_err());
        let _ = std::fs::remove_dir_all(&dir);
    }
}
