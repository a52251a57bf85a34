//! Buffer and image URIs: relative file paths kept inside the model's folder, `data:` URIs, base64.

use std::path::{Path, PathBuf};

use crate::util::error::quote;

/// The file a relative URI names, checked to be inside `base` (after resolving `..`
/// and symbolic links) unless `allow_outside`.
pub(super) fn resolve_uri(
    base: &Path,
    relative: &str,
    allow_outside: bool,
) -> Result<PathBuf, String> {
    // `Path::new("model.gltf").parent()` is "", which cannot be canonicalized.
    let base = if base.as_os_str().is_empty() {
        Path::new(".")
    } else {
        base
    };
    let full = base.join(relative);
    if allow_outside {
        return Ok(full);
    }
    const HOW: &str = "URIs must name files inside the model's folder (the library's \
                       LoadOptions::allow_outside_folder, the CLI's --allow-outside-uris \
                       allow others)";
    if Path::new(relative).is_absolute() {
        return Err(format!("is an absolute path; {HOW}"));
    }
    let cannot = |path: &Path, e: std::io::Error| {
        format!("cannot read {}: {e}", quote(&path.display().to_string()))
    };
    let folder = base.canonicalize().map_err(|e| cannot(base, e))?;
    let target = full.canonicalize().map_err(|e| cannot(&full, e))?;
    if !target.starts_with(&folder) {
        return Err(format!(
            "resolves to {}, outside the model's folder {}; {HOW}",
            quote(&target.display().to_string()),
            quote(&folder.display().to_string())
        ));
    }
    Ok(target)
}

/// The first `length` bytes of a `data:[<media type>];base64,<data>` URI (only
/// base64 data URIs hold binary buffers).
pub(super) fn decode_data_uri(uri: &str, length: usize) -> Result<Vec<u8>, String> {
    let rest = &uri["data:".len()..];
    let comma = rest
        .find(',')
        .ok_or_else(|| "no ',' after the media type".to_string())?;
    if !rest[..comma].ends_with(";base64") {
        return Err("only base64 data URIs are supported (\";base64,\" is missing)".into());
    }
    decode_base64(&rest.as_bytes()[comma + 1..], length)
}

/// Standard base64 (with or without `=` padding) to at most `limit` bytes; decoding
/// stops once `limit` bytes are out.
pub(in crate::scene::model) fn decode_base64(text: &[u8], limit: usize) -> Result<Vec<u8>, String> {
    pub(super) fn sextet(c: u8) -> Option<u32> {
        match c {
            b'A'..=b'Z' => Some(u32::from(c - b'A')),
            b'a'..=b'z' => Some(u32::from(c - b'a') + 26),
            b'0'..=b'9' => Some(u32::from(c - b'0') + 52),
            b'+' => Some(62),
            b'/' => Some(63),
            _ => None,
        }
    }
    let data = text
        .strip_suffix(b"==")
        .or_else(|| text.strip_suffix(b"="))
        .unwrap_or(text);
    if data.len() % 4 == 1 {
        return Err(format!(
            "{} base64 characters is not a valid length",
            text.len()
        ));
    }
    let mut out = Vec::with_capacity(limit.min(data.len() / 4 * 3 + 2));
    for (k, group) in data.chunks(4).enumerate() {
        if out.len() >= limit {
            break;
        }
        let mut bits = 0u32;
        for (i, &c) in group.iter().enumerate() {
            let v = sextet(c).ok_or_else(|| {
                format!(
                    "{} at character {} is not a base64 digit",
                    quote(&char::from(c).to_string()),
                    k * 4 + i
                )
            })?;
            bits |= v << (18 - 6 * i);
        }
        out.extend_from_slice(&bits.to_be_bytes()[1..group.len()]);
    }
    out.truncate(limit);
    Ok(out)
}

/// `%XX` escapes to bytes; `None` if the result is not UTF-8.
pub(super) fn percent_decode(s: &str) -> Option<String> {
    let b = s.as_bytes();
    let mut out = Vec::with_capacity(b.len());
    let mut i = 0;
    while i < b.len() {
        let hex = |k: usize| b.get(k).and_then(|c| char::from(*c).to_digit(16));
        match (b[i], hex(i + 1), hex(i + 2)) {
            (b'%', Some(h), Some(l)) => {
                out.push((h * 16 + l) as u8);
                i += 3;
            }
            (c, _, _) => {
                out.push(c);
                i += 1;
            }
        }
    }
    String::from_utf8(out).ok()
}
