//! The GLB container: its JSON and BIN chunks.

/// Splits a GLB container into its JSON chunk and optional BIN chunk.
pub(super) fn split_glb(bytes: &[u8]) -> Result<(&[u8], Option<&[u8]>), String> {
    let u32_at = |at: usize| -> Option<usize> {
        let b: [u8; 4] = bytes.get(at..at + 4)?.try_into().ok()?;
        usize::try_from(u32::from_le_bytes(b)).ok()
    };
    if bytes.len() < 12 {
        return Err(format!(
            "truncated GLB: {} bytes, shorter than the 12-byte header",
            bytes.len()
        ));
    }
    if &bytes[..4] != b"glTF" {
        return Err(format!(
            "not a GLB file: bad magic \"{}\" (expected \"glTF\")",
            bytes[..4].escape_ascii()
        ));
    }
    let version = u32_at(4).unwrap_or(0);
    if version != 2 {
        return Err(format!(
            "malformed GLB: unsupported container version {version} (expected 2)"
        ));
    }
    let length = u32_at(8).unwrap_or(0);
    if length > bytes.len() {
        return Err(format!(
            "truncated GLB: the header says {length} bytes, the file has {}",
            bytes.len()
        ));
    }
    if length < 12 {
        return Err(format!(
            "malformed GLB: the header's length {length} is shorter than the header"
        ));
    }
    let mut at = 12;
    let mut json = None;
    let mut bin = None;
    let mut chunk = 0;
    while at < length {
        let (Some(chunk_len), Some(kind)) = (u32_at(at), bytes.get(at + 4..at + 8)) else {
            return Err(format!(
                "truncated GLB: chunk {chunk} header at byte {at} is cut off"
            ));
        };
        let start = at + 8;
        let end = start
            .checked_add(chunk_len)
            .filter(|&e| e <= length)
            .ok_or_else(|| {
                format!(
                    "truncated GLB: chunk {chunk} (\"{}\") says {chunk_len} bytes, {} remain",
                    kind.escape_ascii(),
                    length.saturating_sub(start)
                )
            })?;
        match (chunk, kind) {
            (0, b"JSON") => json = Some(&bytes[start..end]),
            (0, _) => {
                return Err(format!(
                    "malformed GLB: the first chunk is \"{}\", not JSON",
                    kind.escape_ascii()
                ))
            }
            (1, b"BIN\0") => bin = Some(&bytes[start..end]),
            _ => {} // unknown chunks are to be ignored
        }
        // Chunks are 4-byte aligned.
        at = end.saturating_add(3) & !3;
        chunk += 1;
    }
    let json = json.ok_or_else(|| "malformed GLB: no JSON chunk".to_string())?;
    Ok((json, bin))
}
