//! JPEG decoding: the checks a JPEG passes first, its marker structure (one frame
//! header, sampling factors the decoder handles, tables defined before the scans
//! that use them), and then one decode in zune-jpeg's strict mode, whose pixels
//! are the image's.
//!
//! The image crate decodes JPEG with the same zune-jpeg 0.4, in its lenient mode.
//! Three kinds of broken or unusual files found by the `gltf_image` fuzz target
//! get past that mode's own checks:
//! - a progressive JPEG whose lenient path loops for ever at the end of the data
//!   (zune-image issue 294; `fuzz/known/gltf_image-progressive-jpeg-hang`): strict
//!   mode refuses it at once;
//! - a baseline JPEG whose chroma is sampled more finely than its first component
//!   (`fuzz/known/gltf_image-jpeg-sampling-panic`: components sampled 1 x 1,
//!   2 x 1 and 1 x 4): the decoder sizes its buffers from the first component and
//!   panics on an out-of-range slice, in strict mode too. The sampling factors
//!   are read from the frame header here and refused first;
//! - a scan that uses a Huffman table never defined
//!   (`fuzz/known/gltf_image-jpeg-undefined-table-panic`), which the decoder
//!   unwraps: the walk over the markers refuses it.

/// Decodes a JPEG of `w` x `h` texels (its header's) to RGBA8, once, in
/// zune-jpeg's strict mode, after refusing what zune-jpeg 0.4 would loop or panic
/// on. The pixels are those the image crate's decoder gives (the same decoder,
/// whose output colour space is RGB, or luma for a one-component file, and which
/// in lenient mode only accepts more broken files; `tests` compares the two on
/// colour and grey JPEGs), expanded to RGBA as the image crate does. The decoded
/// bytes are those the budget already charged for.
pub(super) fn decode(bytes: &[u8], w: u32, h: u32) -> Result<image::RgbaImage, String> {
    use zune_jpeg::zune_core::colorspace::ColorSpace;
    structure(bytes)?;
    let options = zune_jpeg::zune_core::options::DecoderOptions::default()
        .set_strict_mode(true)
        .set_max_width(w as usize)
        .set_max_height(h as usize);
    let mut decoder = zune_jpeg::JpegDecoder::new_with_options(bytes, options);
    let pixels = decoder.decode().map_err(|e| e.to_string())?;
    let unexpected = || format!("decoded to other than the {w} x {h} texels its header claims");
    if decoder.dimensions() != Some((w as usize, h as usize)) {
        return Err(unexpected());
    }
    let image = match decoder.get_output_colorspace() {
        Some(ColorSpace::RGB) => {
            image::RgbImage::from_raw(w, h, pixels).map(image::DynamicImage::from)
        }
        Some(ColorSpace::Luma) => {
            image::GrayImage::from_raw(w, h, pixels).map(image::DynamicImage::from)
        }
        other => {
            return Err(format!(
                "decoded to the colour space {other:?}; expected RGB or luma"
            ))
        }
    };
    Ok(image.ok_or_else(unexpected)?.to_rgba8())
}

/// A frame component: its identifier, sampling factors and quantization table.
struct Component {
    id: u8,
    sampling: (u8, u8),
    table: u8,
}

/// Walks the file's marker segments as the JPEG standard (ITU T.81, annex B)
/// lays them out and refuses what the decoder would trust unchecked: one frame
/// header, of a kind it decodes (baseline, extended or progressive Huffman), with
/// 1 to 4 components sampled as [`supported_sampling`] says; every scan after the
/// frame header, naming the frame's components, with each Huffman and
/// quantization table it uses defined before it. The entropy-coded data between
/// markers, and stray bytes before a marker, are skipped (`FF 00` is a stuffed
/// byte, `FF D0`-`D7` a restart); a file
/// that ends early or has no end marker is left to the decoder, which refuses it.
/// A scan of a sequential (baseline or extended) frame must have both its tables
/// whatever spectral selection it claims: the sequential decoder reads both, and
/// ignores the selection (which T.81 fixes at 0 to 63 there). A progressive scan
/// uses the DC table where it starts at coefficient 0 and the AC table where it
/// ends above it. The fuzz target found two scans whose tables were never
/// defined, and the decoder unwrapped them:
/// `fuzz/known/gltf_image-jpeg-undefined-table-panic` (a DC table) and
/// `fuzz/known/gltf_image-jpeg-baseline-spectral-panic` (a baseline scan claiming
/// coefficients 10 to 0, so neither table by the progressive rule).
fn structure(bytes: &[u8]) -> Result<(), String> {
    let byte = |at: usize| bytes.get(at).copied();
    let truncated = || Ok(());
    let mut at = 2; // after SOI (FF D8), which the format guess has seen
                    // The frame's components, and whether it is progressive (FF C2).
    let mut frame: Option<(Vec<Component>, bool)> = None;
    let (mut dc, mut ac, mut quant) = ([false; 4], [false; 4], [false; 4]);
    loop {
        // A marker, after any number of FF fill bytes. Bytes between a segment and
        // the next marker are skipped, as decoders do ("extraneous bytes").
        while byte(at).is_some_and(|b| b != 0xFF) {
            at += 1;
        }
        if byte(at).is_none() {
            return truncated();
        }
        while byte(at + 1) == Some(0xFF) {
            at += 1;
        }
        let Some(marker) = byte(at + 1) else {
            return truncated();
        };
        match marker {
            0xD9 => return Ok(()),
            0x01 | 0xD0..=0xD7 => {
                at += 2;
                continue;
            }
            0x00 | 0xD8 => {
                return Err(format!("byte {at}: marker FF {marker:02X} out of place"));
            }
            _ => {}
        }
        let (Some(hi), Some(lo)) = (byte(at + 2), byte(at + 3)) else {
            return truncated();
        };
        let length = usize::from(u16::from_be_bytes([hi, lo]));
        if length < 2 {
            return Err(format!(
                "byte {at}: a segment of length {length}; expected at least 2"
            ));
        }
        let Some(segment) = bytes.get(at + 4..at + 2 + length) else {
            return truncated();
        };
        let short = || format!("byte {at}: the FF {marker:02X} segment is too short");
        match marker {
            0xDB => {
                let mut rest = segment;
                while let [pq_tq, tail @ ..] = rest {
                    let size = if pq_tq >> 4 == 0 { 64 } else { 128 };
                    let table = usize::from(pq_tq & 0x0F);
                    if table > 3 || tail.len() < size {
                        return Err(format!(
                            "byte {at}: quantization table {table} of {} bytes; \
                             expected tables 0 to 3 of {size} bytes",
                            tail.len()
                        ));
                    }
                    quant[table] = true;
                    rest = &tail[size..];
                }
            }
            0xC4 => {
                let mut rest = segment;
                while let [tc_th, tail @ ..] = rest {
                    let (class, table) = (tc_th >> 4, usize::from(tc_th & 0x0F));
                    let counts = tail.get(..16).ok_or_else(short)?;
                    let values: usize = counts.iter().map(|&c| usize::from(c)).sum();
                    if class > 1 || table > 3 || tail.len() < 16 + values {
                        return Err(format!(
                            "byte {at}: Huffman table class {class} number {table}; \
                             expected class 0 or 1, number 0 to 3, and its {values} values"
                        ));
                    }
                    if class == 0 {
                        dc[table] = true
                    } else {
                        ac[table] = true
                    }
                    rest = &tail[16 + values..];
                }
            }
            0xC0..=0xC2 => {
                if frame.is_some() {
                    return Err(format!("byte {at}: a second frame header; expected one"));
                }
                let count = usize::from(*segment.get(5).ok_or_else(short)?);
                let specs = segment.get(6..6 + 3 * count).ok_or_else(short)?;
                if !(1..=4).contains(&count) {
                    return Err(format!("the frame has {count} components; expected 1 to 4"));
                }
                let components: Vec<Component> = specs
                    .chunks_exact(3)
                    .map(|c| Component {
                        id: c[0],
                        sampling: (c[1] >> 4, c[1] & 0x0F),
                        table: c[2],
                    })
                    .collect();
                let sampling: Vec<(u8, u8)> = components.iter().map(|c| c.sampling).collect();
                supported_sampling(&sampling)?;
                frame = Some((components, marker == 0xC2));
            }
            0xC3 | 0xC5..=0xC7 | 0xC9..=0xCB | 0xCD..=0xCF => {
                return Err(format!(
                    "frame type FF {marker:02X} (lossless, hierarchical or arithmetic-coded); \
                     expected baseline, extended or progressive Huffman JPEG"
                ));
            }
            0xDA => {
                let (frame, progressive) = frame
                    .as_ref()
                    .ok_or_else(|| format!("byte {at}: a scan before the frame header"))?;
                let count = usize::from(*segment.first().ok_or_else(short)?);
                let specs = segment.get(1..1 + 2 * count).ok_or_else(short)?;
                let spectrum = segment
                    .get(1 + 2 * count..3 + 2 * count)
                    .ok_or_else(short)?;
                if !(1..=4).contains(&count) {
                    return Err(format!(
                        "byte {at}: a scan of {count} components; expected 1 to 4"
                    ));
                }
                for spec in specs.chunks_exact(2) {
                    let component = frame.iter().find(|c| c.id == spec[0]).ok_or_else(|| {
                        format!(
                            "byte {at}: a scan names component {}, which the frame has not",
                            spec[0]
                        )
                    })?;
                    let (td, ta) = (usize::from(spec[1] >> 4), usize::from(spec[1] & 0x0F));
                    let defined =
                        |tables: &[bool; 4], t: usize| tables.get(t).copied().unwrap_or(false);
                    let (uses_dc, uses_ac) = if *progressive {
                        (spectrum[0] == 0, spectrum[1] > 0)
                    } else {
                        (true, true)
                    };
                    let missing = if uses_dc && !defined(&dc, td) {
                        Some(format!("DC Huffman table {td}"))
                    } else if uses_ac && !defined(&ac, ta) {
                        Some(format!("AC Huffman table {ta}"))
                    } else if !defined(&quant, usize::from(component.table)) {
                        Some(format!("quantization table {}", component.table))
                    } else {
                        None
                    };
                    if let Some(table) = missing {
                        return Err(format!(
                            "byte {at}: a scan of component {} uses {table}, \
                             which is not defined before it",
                            component.id
                        ));
                    }
                }
                // The entropy-coded data, up to the next marker.
                at += 2 + length;
                while let Some(b) = byte(at) {
                    if b == 0xFF && !matches!(byte(at + 1), Some(0x00 | 0xD0..=0xD7)) {
                        break;
                    }
                    at += 1;
                }
                continue;
            }
            _ => {}
        }
        at += 2 + length;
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

    /// The one strict decode gives the image crate's pixels, to the byte: colour
    /// (4:2:0 chroma, sides that are no multiple of the 16-texel block) and grey.
    /// Control: another quality changes them, so the comparison sees the pixels.
    #[test]
    fn the_strict_decode_gives_the_image_crates_pixels() {
        let encode = |image: image::DynamicImage, quality: u8| {
            let mut jpeg = Vec::new();
            image::codecs::jpeg::JpegEncoder::new_with_quality(&mut jpeg, quality)
                .encode_image(&image)
                .unwrap();
            jpeg
        };
        let colour = image::RgbImage::from_fn(37, 23, |x, y| {
            image::Rgb([(x * 7) as u8, (y * 11) as u8, ((x * y) % 251) as u8])
        });
        let grey =
            image::GrayImage::from_fn(19, 41, |x, y| image::Luma([((x * 13 + y * 5) % 256) as u8]));
        let budget = Budget::new(1 << 30);
        for image in [
            image::DynamicImage::from(colour),
            image::DynamicImage::from(grey),
        ] {
            let jpeg = encode(image.clone(), 75);
            let theirs = image::load_from_memory_with_format(&jpeg, image::ImageFormat::Jpeg)
                .unwrap()
                .to_rgba8();
            let ours = decode(&jpeg, Some("image/jpeg"), &budget).unwrap();
            assert_eq!(ours.dimensions(), (image.width(), image.height()));
            assert!(ours.as_raw() == theirs.as_raw(), "the pixels differ");
            let other = decode(&encode(image, 40), Some("image/jpeg"), &budget).unwrap();
            assert!(other.as_raw() != theirs.as_raw());
        }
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
        // Control: the image crate's file (4:4:4) passes the walk, and so does a
        // 4:2:0 frame header after fill bytes and an APP0 segment.
        assert_eq!(super::structure(&valid_jpeg()), Ok(()));
        let header = [
            0xFF, 0xD8, 0xFF, 0xFF, 0xE0, 0x00, 0x04, 0xAB, 0xCD, // SOI, fill, APP0
            0xFF, 0xC0, 0x00, 0x11, 8, 0, 16, 0, 16, 3, // SOF0: 16 x 16, 3 components
            1, 0x22, 0, 2, 0x11, 1, 3, 0x11, 1,
        ];
        assert_eq!(super::structure(&header), Ok(()));
        let mut chroma_finer = header;
        chroma_finer[23] = 0x22;
        chroma_finer[20] = 0x11;
        assert!(super::structure(&chroma_finer).is_err());
    }

    /// The baseline JPEG whose second scan claims coefficients 10 to 0 and uses a
    /// DC table never defined (the sequential decoder reads both tables whatever the
    /// selection, and unwrapped the missing one) is refused with the table named.
    /// Control: the same file with DC table 1 defined too passes the walk.
    #[test]
    fn a_baseline_scan_needs_both_tables_whatever_its_spectral_selection() {
        let input = include_bytes!("../../../fuzz/known/gltf_image-jpeg-baseline-spectral-panic");
        let budget = Budget::new(1 << 30);
        let err = decode(&input[2..], Some("image/jpeg"), &budget).unwrap_err();
        assert!(
            err.contains("uses DC Huffman table 1, which is not defined before it"),
            "{err}"
        );
        // Its first DHT segment defines DC table 0: make it table 1 as well by
        // appending a copy that names table 1 (1 code of length 1, value 0).
        let jpeg = &input[2..];
        let dht = jpeg.windows(2).position(|w| w == [0xFF, 0xC4]).unwrap();
        let mut fixed = jpeg[..dht].to_vec();
        fixed.extend_from_slice(&[0xFF, 0xC4, 0x00, 0x14, 0x01, 1]);
        fixed.extend_from_slice(&[0; 15]);
        fixed.push(0);
        fixed.extend_from_slice(&jpeg[dht..]);
        assert_eq!(super::structure(&fixed), Ok(()));
    }

    /// The baseline JPEG whose scan uses a Huffman table never defined (the decoder
    /// unwrapped the missing table) is refused with the table named; so are a
    /// valid file with its tables renamed away, a second frame header and a scan
    /// before the frame header.
    #[test]
    fn a_jpeg_scan_with_an_undefined_table_is_refused() {
        let input = include_bytes!("../../../fuzz/known/gltf_image-jpeg-undefined-table-panic");
        let budget = Budget::new(1 << 30);
        let err = decode(&input[2..], Some("image/jpeg"), &budget).unwrap_err();
        assert!(
            err.contains("uses AC Huffman table 1, which is not defined before it"),
            "{err}"
        );
        // A valid file whose DHT segments are renamed to COM (comments): its scan
        // uses tables never defined.
        let mut jpeg = valid_jpeg();
        for i in 0..jpeg.len() - 1 {
            if jpeg[i] == 0xFF && jpeg[i + 1] == 0xC4 {
                jpeg[i + 1] = 0xFE;
            }
        }
        let err = super::structure(&jpeg).unwrap_err();
        assert!(
            err.contains("Huffman table 0, which is not defined before it"),
            "{err}"
        );
        // The input's own second frame header, with its first scan's tables there.
        let mut twice = valid_jpeg();
        let sof = (0..twice.len())
            .find(|&i| twice[i] == 0xFF && twice[i + 1] == 0xC0)
            .unwrap();
        let length = usize::from(twice[sof + 3]) + 2;
        let header = twice[sof..sof + length].to_vec();
        twice.splice(sof..sof, header);
        assert!(super::structure(&twice)
            .unwrap_err()
            .contains("a second frame header"));
        // And a scan before any frame header.
        let scan_first = [0xFF, 0xD8, 0xFF, 0xDA, 0x00, 0x08, 1, 1, 0, 0, 63, 0];
        assert!(super::structure(&scan_first)
            .unwrap_err()
            .contains("before the frame header"));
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
