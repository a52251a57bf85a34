//! Base colour textures of glTF materials: decoding the images (PNG, JPEG; bounded),
//! the glTF sampler, `KHR_texture_transform`, and the one set of images the model's
//! primitives share.

use glam::DVec2;

use crate::scene::material::{BaseColorTextures, Filter, Sampling, Wrap};
use crate::scene::material::{MAX_IMAGE_SIDE, MAX_TEXELS};

/// Most decoded bytes per byte of a PNG file: deflate's largest ratio (two bits for
/// a 258-byte match, 1032:1) and some slack.
const PNG_MAX_RATIO: u64 = 1040;
/// Most pixels per byte of a JPEG file: every 8 x 8 block of a scan takes at least
/// one bit (a DC code), 512 pixels per byte.
const JPEG_MAX_PIXELS_PER_BYTE: u64 = 512;

/// Decodes a PNG, JPEG or WebP image (`mime` from the file, else sniffed) to RGBA8.
///
/// Before decoding, from the header: each side at most [`MAX_IMAGE_SIDE`], a size
/// that the file's bytes can hold (a header may claim 8000 x 8000 texels in 700
/// bytes), and the decoded bytes against `budget`.
pub(super) fn decode(
    bytes: &[u8],
    mime: Option<&str>,
    budget: &super::gltf_load::Budget,
) -> Result<image::RgbaImage, String> {
    use image::ImageDecoder;
    let format = match mime {
        Some("image/png") => image::ImageFormat::Png,
        Some("image/jpeg") => image::ImageFormat::Jpeg,
        Some("image/webp") => image::ImageFormat::WebP,
        Some(other) => {
            return Err(format!(
                "mimeType {} is not supported (PNG, JPEG and WebP are)",
                crate::util::error::quote(other)
            ))
        }
        None => match image::guess_format(bytes) {
            Ok(
                f @ (image::ImageFormat::Png | image::ImageFormat::Jpeg | image::ImageFormat::WebP),
            ) => f,
            _ => return Err("is not a PNG, JPEG or WebP image".to_string()),
        },
    };
    let cannot = |e: image::ImageError| format!("cannot decode the {format:?} image: {e}");
    let mut reader = image::ImageReader::with_format(std::io::Cursor::new(bytes), format);
    // Our own checks below come first; these are the decoder's backstop.
    let mut limits = image::Limits::default();
    limits.max_image_width = Some(MAX_IMAGE_SIDE);
    limits.max_image_height = Some(MAX_IMAGE_SIDE);
    limits.max_alloc = Some(8 * u64::from(MAX_IMAGE_SIDE) * u64::from(MAX_IMAGE_SIDE));
    let mut header_limits = limits.clone();
    header_limits.max_image_width = None;
    header_limits.max_image_height = None;
    reader.limits(header_limits);
    let mut decoder = reader.into_decoder().map_err(cannot)?;
    let (w, h) = decoder.dimensions();
    if w == 0 || h == 0 {
        return Err("is an empty image".to_string());
    }
    if w > MAX_IMAGE_SIDE || h > MAX_IMAGE_SIDE {
        return Err(format!(
            "is {w} x {h} texels; expected at most {MAX_IMAGE_SIDE} a side"
        ));
    }
    let (w64, h64, n) = (u64::from(w), u64::from(h), bytes.len() as u64);
    let short = match format {
        image::ImageFormat::Png => {
            let bits = u64::from(decoder.original_color_type().bits_per_pixel());
            // Each row: a filter byte and its packed pixels.
            let raw = h64 * (1 + (w64 * bits).div_ceil(8));
            (raw > PNG_MAX_RATIO * n + 4096).then(|| {
                format!("{raw} bytes of rows, and deflate packs at most 1032 bytes in one")
            })
        }
        image::ImageFormat::Jpeg => (w64 * h64 > JPEG_MAX_PIXELS_PER_BYTE * n)
            .then(|| "and a JPEG needs at least a bit per 8 x 8 block".to_string()),
        // WebP's arithmetic coder has no such bound: the memory limit alone.
        _ => None,
    };
    if let Some(why) = short {
        return Err(format!(
            "its header claims {w} x {h} texels, more than its {n} bytes can hold ({why})"
        ));
    }
    // The decoder's buffer and the RGBA8 copy.
    let decoded = decoder.total_bytes();
    budget.charge(decoded.saturating_add(4 * w64 * h64), || {
        format!("decoding the {w} x {h} {format:?} image")
    })?;
    if format == image::ImageFormat::Jpeg {
        return super::jpeg::decode(bytes, w, h)
            .map_err(|e| format!("cannot decode the {format:?} image: {e}"));
    }
    decoder.set_limits(limits).map_err(cannot)?;
    let image = image::DynamicImage::from_decoder(decoder).map_err(cannot)?;
    Ok(image.to_rgba8())
}

/// The sampler's wrap modes and filter (glTF defaults: repeat, linear).
pub(super) fn sampling(sampler: &::gltf::texture::Sampler) -> Sampling {
    use ::gltf::texture::{MagFilter, WrappingMode};
    let wrap = |w: WrappingMode| match w {
        WrappingMode::Repeat => Wrap::Repeat,
        WrappingMode::ClampToEdge => Wrap::ClampToEdge,
        WrappingMode::MirroredRepeat => Wrap::MirroredRepeat,
    };
    Sampling {
        wrap_u: wrap(sampler.wrap_s()),
        wrap_v: wrap(sampler.wrap_t()),
        filter: match sampler.mag_filter() {
            Some(MagFilter::Nearest) => Filter::Nearest,
            _ => Filter::Linear,
        },
    }
}

/// `KHR_texture_transform`: `uv' = T R S uv` (offset, rotation, scale), in f64.
///
/// Along an axis that wraps with `REPEAT` the offset is taken modulo 1 (modulo 2
/// with `MIRRORED_REPEAT`) before the result goes to f32: the sampled texture is
/// the same, and an offset of 1e7 no longer eats the coordinates' precision.
pub(super) fn transform(
    t: &::gltf::texture::TextureTransform,
    uv: DVec2,
    sampling: Sampling,
) -> DVec2 {
    let period = |w: Wrap, o: f64| match w {
        Wrap::Repeat => o.rem_euclid(1.0),
        Wrap::MirroredRepeat => o.rem_euclid(2.0),
        Wrap::ClampToEdge => o,
    };
    let [sx, sy] = t.scale().map(f64::from);
    let [ox, oy] = t.offset().map(f64::from);
    let (ox, oy) = (period(sampling.wrap_u, ox), period(sampling.wrap_v, oy));
    let (s, c) = f64::from(t.rotation()).sin_cos();
    let scaled = DVec2::new(uv.x * sx, uv.y * sy);
    DVec2::new(
        c * scaled.x + s * scaled.y + ox,
        -s * scaled.x + c * scaled.y + oy,
    )
}

/// The decoded images, each of its own size (the GPU packs them without padding,
/// [`crate::scene::material::GpuBaseColor::new`]), at most [`MAX_TEXELS`] in all.
pub(super) fn array(
    images: Vec<image::RgbaImage>,
    sampling: Sampling,
) -> Result<BaseColorTextures, String> {
    let texels: u64 = images
        .iter()
        .map(|i| u64::from(i.width()) * u64::from(i.height()))
        .sum();
    if texels > MAX_TEXELS {
        return Err(format!(
            "{} base colour images of {texels} texels in all; expected at most {MAX_TEXELS} (rptam's limit)",
            images.len()
        ));
    }
    let sizes = images.iter().map(|i| [i.width(), i.height()]).collect();
    let images = images
        .into_iter()
        .map(|img| img.pixels().map(|p| p.0).collect())
        .collect();
    Ok(BaseColorTextures {
        images,
        sizes,
        sampling,
    })
}
