//! `EXT_meshopt_compression`: buffer views whose bytes are meshoptimizer-encoded in
//! another buffer (vertex attributes, triangle indices, index sequences, with the
//! octahedral, quaternion and exponential filters), decoded by the `meshopt` crate
//! (the meshoptimizer library, whose decoders are safe on untrusted input). Every
//! parameter the decoders assert on is checked here first.

/// What a buffer view's `EXT_meshopt_compression` object says.
#[derive(Clone, Debug, PartialEq, Eq)]
pub(super) struct MeshoptView {
    /// The buffer holding the compressed bytes.
    pub buffer: usize,
    /// Their offset in it.
    pub offset: usize,
    /// Their length.
    pub length: usize,
    /// Bytes per decoded element.
    pub stride: usize,
    /// Decoded elements.
    pub count: usize,
    /// How the bytes were encoded.
    pub mode: Mode,
    /// The filter applied after decoding.
    pub filter: Filter,
}

/// `mode`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum Mode {
    Attributes,
    Triangles,
    Indices,
}

/// `filter`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum Filter {
    None,
    Octahedral,
    Quaternion,
    Exponential,
}

/// Per buffer view of the (raw) document, its `EXT_meshopt_compression` object, or a
/// message naming the field that is wrong.
pub(super) fn parse(root: &serde_json::Value) -> Result<Vec<Option<MeshoptView>>, String> {
    let Some(views) = root.get("bufferViews").and_then(|v| v.as_array()) else {
        return Ok(Vec::new());
    };
    views
        .iter()
        .enumerate()
        .map(|(k, view)| {
            let Some(ext) = view
                .get("extensions")
                .and_then(|e| e.get("EXT_meshopt_compression"))
            else {
                return Ok(None);
            };
            let path = format!("bufferViews[{k}].extensions.EXT_meshopt_compression");
            let number = |field: &str, default: Option<u64>| -> Result<usize, String> {
                match ext.get(field) {
                    None => default.map(|d| d as usize).ok_or_else(|| {
                        format!("{path}.{field}: missing (expected a whole number)")
                    }),
                    Some(v) => v
                        .as_u64()
                        .and_then(|n| usize::try_from(n).ok())
                        .ok_or_else(|| {
                            format!(
                                "{path}.{field}: {} is not a whole number of at least 0",
                                crate::util::error::clip(&v.to_string(), 40)
                            )
                        }),
                }
            };
            let word = |field: &str, default: Option<&'static str>| -> Result<String, String> {
                match ext.get(field) {
                    None => default
                        .map(str::to_string)
                        .ok_or_else(|| format!("{path}.{field}: missing")),
                    Some(v) => v
                        .as_str()
                        .map(str::to_string)
                        .ok_or_else(|| format!("{path}.{field}: expected a string")),
                }
            };
            let mode = match word("mode", None)?.as_str() {
                "ATTRIBUTES" => Mode::Attributes,
                "TRIANGLES" => Mode::Triangles,
                "INDICES" => Mode::Indices,
                other => {
                    return Err(format!(
                        "{path}.mode: {} (expected ATTRIBUTES, TRIANGLES or INDICES)",
                        crate::util::error::quote(other)
                    ))
                }
            };
            let filter = match word("filter", Some("NONE"))?.as_str() {
                "NONE" => Filter::None,
                "OCTAHEDRAL" => Filter::Octahedral,
                "QUATERNION" => Filter::Quaternion,
                "EXPONENTIAL" => Filter::Exponential,
                other => {
                    return Err(format!(
                        "{path}.filter: {} (expected NONE, OCTAHEDRAL, QUATERNION or EXPONENTIAL)",
                        crate::util::error::quote(other)
                    ))
                }
            };
            Ok(Some(MeshoptView {
                buffer: number("buffer", None)?,
                offset: number("byteOffset", Some(0))?,
                length: number("byteLength", None)?,
                stride: number("byteStride", None)?,
                count: number("count", None)?,
                mode,
                filter,
            }))
        })
        .collect()
}

/// Decodes `encoded` to `m.count * m.stride` bytes, or says why it cannot.
pub(super) fn decode(m: &MeshoptView, encoded: &[u8]) -> Result<Vec<u8>, String> {
    let (count, stride) = (m.count, m.stride);
    match m.mode {
        Mode::Attributes if stride == 0 || stride % 4 != 0 || stride > 256 => {
            return Err(format!(
                "byteStride {stride}; expected a multiple of 4 from 4 to 256 for ATTRIBUTES"
            ))
        }
        Mode::Triangles | Mode::Indices if stride != 2 && stride != 4 => {
            return Err(format!(
                "byteStride {stride}; expected 2 or 4 for {:?} indices",
                m.mode
            ))
        }
        Mode::Triangles if count % 3 != 0 => {
            return Err(format!(
                "count {count} is not a whole number of triangles (TRIANGLES needs a multiple of 3)"
            ))
        }
        _ => {}
    }
    match (m.mode, m.filter) {
        (_, Filter::None) => {}
        (Mode::Attributes, Filter::Octahedral) if stride == 4 || stride == 8 => {}
        (Mode::Attributes, Filter::Quaternion) if stride == 8 => {}
        (Mode::Attributes, Filter::Exponential) => {}
        (mode, filter) => {
            return Err(format!(
                "filter {filter:?} with mode {mode:?} and byteStride {stride}; expected OCTAHEDRAL with ATTRIBUTES of 4 or 8 bytes, QUATERNION with 8, EXPONENTIAL with ATTRIBUTES, or NONE"
            ))
        }
    }
    let size = count
        .checked_mul(stride)
        .ok_or_else(|| format!("{count} elements of {stride} bytes overflow"))?;
    let mut out = vec![0u8; size];
    let decode = match m.mode {
        Mode::Attributes => meshopt::ffi::meshopt_decodeVertexBuffer,
        Mode::Triangles => meshopt::ffi::meshopt_decodeIndexBuffer,
        Mode::Indices => meshopt::ffi::meshopt_decodeIndexSequence,
    };
    // SAFETY: `out` holds `count` elements of `stride` bytes, the size the decoder
    // writes; `encoded` is a live slice of its stated length; the stride and count
    // meet the decoder's preconditions (checked above).
    let code = unsafe {
        decode(
            out.as_mut_ptr().cast(),
            count,
            stride,
            encoded.as_ptr(),
            encoded.len(),
        )
    };
    if code != 0 {
        return Err(format!(
            "the compressed bytes do not decode to {count} elements of {stride} bytes (meshoptimizer error {code})"
        ));
    }
    let filter = match m.filter {
        Filter::None => return Ok(out),
        Filter::Octahedral => meshopt::ffi::meshopt_decodeFilterOct,
        Filter::Quaternion => meshopt::ffi::meshopt_decodeFilterQuat,
        Filter::Exponential => meshopt::ffi::meshopt_decodeFilterExp,
    };
    // SAFETY: `out` holds `count` elements of `stride` bytes; the stride suits the
    // filter (checked above).
    unsafe { filter(out.as_mut_ptr().cast(), count, stride) };
    Ok(out)
}
