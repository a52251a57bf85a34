//! Base colour textures of glTF materials: decoding the images (PNG, JPEG; bounded),
//! the glTF sampler, `KHR_texture_transform`, and the one texture array the model's
//! primitives share.

use glam::DVec2;

use crate::scene::material::{BaseColorTextures, Filter, Sampling, Wrap};

/// Largest width or height of a base colour image.
pub const MAX_IMAGE_SIDE: u32 = 8192;
/// Most texels of a model's base colour array (all layers).
pub const MAX_TEXELS: u64 = 1 << 26;

/// Decodes a PNG or JPEG image (`mime` from the file, else sniffed) to RGBA8.
pub(super) fn decode(bytes: &[u8], mime: Option<&str>) -> Result<image::RgbaImage, String> {
    let format = match mime {
        Some("image/png") => image::ImageFormat::Png,
        Some("image/jpeg") => image::ImageFormat::Jpeg,
        Some(other) => {
            return Err(format!(
                "mimeType {} is not supported (PNG and JPEG are)",
                crate::util::error::quote(other)
            ))
        }
        None => match image::guess_format(bytes) {
            Ok(f @ (image::ImageFormat::Png | image::ImageFormat::Jpeg)) => f,
            _ => return Err("is neither a PNG nor a JPEG image".to_string()),
        },
    };
    let mut reader = image::ImageReader::with_format(std::io::Cursor::new(bytes), format);
    let mut limits = image::Limits::default();
    limits.max_image_width = Some(MAX_IMAGE_SIDE);
    limits.max_image_height = Some(MAX_IMAGE_SIDE);
    limits.max_alloc = Some(4 * u64::from(MAX_IMAGE_SIDE) * u64::from(MAX_IMAGE_SIDE));
    reader.limits(limits);
    let decoded = reader
        .decode()
        .map_err(|e| format!("cannot decode the {format:?} image: {e}"))?;
    if decoded.width() == 0 || decoded.height() == 0 {
        return Err("is an empty image".to_string());
    }
    Ok(decoded.to_rgba8())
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

/// `KHR_texture_transform`: `uv' = T R S uv` (offset, rotation, scale).
pub(super) fn transform(t: &::gltf::texture::TextureTransform, uv: DVec2) -> DVec2 {
    let [sx, sy] = t.scale().map(f64::from);
    let [ox, oy] = t.offset().map(f64::from);
    let (s, c) = f64::from(t.rotation()).sin_cos();
    let scaled = DVec2::new(uv.x * sx, uv.y * sy);
    DVec2::new(
        c * scaled.x + s * scaled.y + ox,
        -s * scaled.x + c * scaled.y + oy,
    )
}

/// One array of the decoded images: all resized (bilinear) to the largest width and
/// height among them, so that one sampler and one binding serve every layer.
pub(super) fn array(
    images: Vec<image::RgbaImage>,
    sampling: Sampling,
) -> Result<BaseColorTextures, String> {
    let width = images.iter().map(|i| i.width()).max().unwrap_or(1);
    let height = images.iter().map(|i| i.height()).max().unwrap_or(1);
    let texels = u64::from(width) * u64::from(height) * images.len() as u64;
    if texels > MAX_TEXELS {
        return Err(format!(
            "{} base colour images of up to {width} x {height} are {texels} texels, more than rptam's limit of {MAX_TEXELS}",
            images.len()
        ));
    }
    let layers = images
        .into_iter()
        .map(|img| {
            let img = if img.dimensions() == (width, height) {
                img
            } else {
                image::imageops::resize(&img, width, height, image::imageops::FilterType::Triangle)
            };
            img.pixels().map(|p| p.0).collect()
        })
        .collect();
    Ok(BaseColorTextures {
        width,
        height,
        layers,
        sampling,
    })
}
