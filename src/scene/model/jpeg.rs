//! The checks a JPEG passes before the image crate decodes it: sampling factors
//! that the decoder handles, and one decode in zune-jpeg's strict mode.
//!
//! The image crate decodes JPEG with zune-jpeg 0.4 in its lenient mode. Two kinds
//! of broken or unusual files found by the `gltf_image` fuzz target get past its
//! own checks:
//! - a progressive JPEG whose lenient path loops for ever at the end of the data
//!   (zune-image issue 294; `fuzz/known/gltf_image-progressive-jpeg-hang`): strict
//!   mode refuses it at once;
//! - a baseline JPEG whose chroma is sampled more finely than its first component
//!   (`fuzz/known/gltf_image-jpeg-sampling-panic`: components sampled 1 x 1,
//!   2 x 1 and 1 x 4): the decoder sizes its buffers from the first component and
//!   panics on an out-of-range slice, in strict mode too. The sampling factors
//!   are read from the frame header here and refused first.

/// Refuses what zune-jpeg 0.4 would loop or panic on; the pixels of a JPEG that
/// passes are the image crate's, as before. The strict decode costs the time of
/// the image crate's and no more memory than the budget already charged for it.
pub(super) fn check(bytes: &[u8], w: u32, h: u32) -> Result<(), String> {
    if let Some(components) = frame_sampling(bytes) {
        supported_sampling(&components)?;
    }
    let options = zune_jpeg::zune_core::options::DecoderOptions::default()
        .set_strict_mode(true)
        .set_max_width(w as usize)
        .set_max_height(h as usize);
    zune_jpeg::JpegDecoder::new_with_options(bytes, options)
        .decode()
        .map(drop)
        .map_err(|e| e.to_string())
}

/// Each component's horizontal and vertical sampling factors from the first
/// frame header (SOFn), or `None` when the file has none before its first scan
/// or ends early: the decoder then refuses it with its own message.
fn frame_sampling(bytes: &[u8]) -> Option<Vec<(u8, u8)>> {
    let mut at = 2; // after SOI (FF D8), which the format guess has seen
    loop {
        // Markers may be preceded by any number of FF fill bytes.
        while *bytes.get(at)? == 0xFF && *bytes.get(at + 1)? == 0xFF {
            at += 1;
        }
        if *bytes.get(at)? != 0xFF {
            return None;
        }
        let marker = *bytes.get(at + 1)?;
        // Markers without a length: TEM and the restart markers.
        if marker == 0x01 || (0xD0..=0xD7).contains(&marker) {
            at += 2;
            continue;
        }
        let length = usize::from(u16::from_be_bytes([
            *bytes.get(at + 2)?,
            *bytes.get(at + 3)?,
        ]));
        let segment = bytes.get(at + 4..at + 2 + length)?;
        match marker {
            // SOF0-3, 5-7, 9-11, 13-15 (C4 is DHT, C8 JPG, CC DAC).
            0xC0..=0xCF if !matches!(marker, 0xC4 | 0xC8 | 0xCC) => {
                // Precision, height, width, then the component count.
                let count = usize::from(*segment.get(5)?);
                let specs = segment.get(6..6 + 3 * count)?;
                return Some(
                    specs
                        .chunks_exact(3)
                        .map(|c| (c[1] >> 4, c[1] & 0x0F))
                        .collect(),
                );
            }
            // SOS or EOI before any frame header.
            0xDA | 0xD9 => return None,
            _ => at += 2 + length,
        }
    }
}

/// Sampling that zune-jpeg 0.4 decodes: factors 1 to 4, and every component after
/// the first sampled either as the first or once per MCU (1 x 1), the first being
/// the finest: 4:4:4, 4:2:2, 4:2:0, 4:4:0, 4:1:1 and grey, which is what cameras
/// and encoders write.
fn supported_sampling(components: &[(u8, u8)]) -> Result<(), String> {
    let Some(&first) = components.first() else {
        return Ok(());
    };
    for (i, &(h, v)) in components.iter().enumerate() {
        if !(1..=4).contains(&h) || !(1..=4).contains(&v) {
            return Err(format!(
                "component {} has sampling factors {h} x {v}; expected 1 to 4 (the JPEG standard)",
                i + 1
            ));
        }
        if i > 0 && (h, v) != first && (h, v) != (1, 1) {
            return Err(format!(
                "component {} is sampled {h} x {v} and component 1 {} x {}; expected each \
                 later component sampled as component 1 or 1 x 1 (rptam's JPEG decoder)",
                i + 1,
                first.0,
                first.1
            ));
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::super::gltf_load::Budget;
    use super::super::textures::decode;

    /// A valid 16 x 8 JPEG written by the image crate (4:2:0 chroma).
    fn valid_jpeg() -> Vec<u8> {
        let mut jpeg = Vec::new();
        image::RgbImage::from_fn(16, 8, |x, y| image::Rgb([x as u8 * 16, y as u8 * 32, 99]))
            .write_to(
                &mut std::io::Cursor::new(&mut jpeg),
                image::ImageFormat::Jpeg,
            )
            .unwrap();
        jpeg
    }

    /// The progressive JPEG on which the lenient decoder does not return (the
    /// fuzz input: two bytes of sampler choices, then the image file) is refused,
    /// at once; a valid JPEG still decodes.
    #[test]
    fn a_progressive_jpeg_that_hung_the_decoder_is_refused() {
        let input = include_bytes!("../../../fuzz/known/gltf_image-progressive-jpeg-hang");
        let budget = Budget::new(1 << 30);
        let start = std::time::Instant::now();
        let err = decode(&input[2..], Some("image/jpeg"), &budget).unwrap_err();
        assert!(err.starts_with("cannot decode the Jpeg image"), "{err}");
        assert!(start.elapsed().as_secs() < 10, "took {:?}", start.elapsed());
        let decoded = decode(&valid_jpeg(), Some("image/jpeg"), &budget).unwrap();
        assert_eq!(decoded.dimensions(), (16, 8));
    }

    /// The baseline JPEG whose chroma is sampled 2 x 1 and 1 x 4 under a 1 x 1 first
    /// component (the decoder panicked on it) is refused with the factors named.
    #[test]
    fn a_jpeg_with_chroma_finer_than_luma_is_refused() {
        let input = include_bytes!("../../../fuzz/known/gltf_image-jpeg-sampling-panic");
        let budget = Budget::new(1 << 30);
        let err = decode(&input[2..], Some("image/jpeg"), &budget).unwrap_err();
        assert!(
            err.contains("component 2 is sampled 2 x 1 and component 1 1 x 1"),
            "{err}"
        );
        // Control: the image crate's file (4:4:4) reads as three 1 x 1 components.
        assert_eq!(
            super::frame_sampling(&valid_jpeg()),
            Some(vec![(1, 1), (1, 1), (1, 1)])
        );
        // A frame header after fill bytes and an APP0 segment, 4:2:0.
        let header = [
            0xFF, 0xD8, 0xFF, 0xFF, 0xE0, 0x00, 0x04, 0xAB, 0xCD, // SOI, fill, APP0
            0xFF, 0xC0, 0x00, 0x11, 8, 0, 16, 0, 16, 3, // SOF0: 16 x 16, 3 components
            1, 0x22, 0, 2, 0x11, 1, 3, 0x11, 1,
        ];
        assert_eq!(
            super::frame_sampling(&header),
            Some(vec![(2, 2), (1, 1), (1, 1)])
        );
        // Cut inside the frame header: left to the decoder.
        assert_eq!(super::frame_sampling(&header[..20]), None);
    }

    #[test]
    fn sampling_rules() {
        use super::supported_sampling as ok;
        assert!(ok(&[(2, 2), (1, 1), (1, 1)]).is_ok());
        assert!(ok(&[(1, 1), (1, 1), (1, 1)]).is_ok());
        assert!(ok(&[(2, 1), (2, 1), (2, 1)]).is_ok());
        assert!(ok(&[(3, 2)]).is_ok());
        assert!(ok(&[(1, 1), (2, 1), (1, 1)]).is_err());
        assert!(ok(&[(2, 2), (2, 1), (1, 1)]).is_err());
        assert!(ok(&[(0, 1)]).unwrap_err().contains("1 to 4"));
        assert!(ok(&[(1, 5)]).is_err());
    }
}
