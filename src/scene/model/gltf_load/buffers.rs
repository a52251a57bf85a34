//! The file's buffers, loaded lazily and bounded, and their views (plain or meshopt-compressed).

use std::borrow::Cow;
use std::path::Path;

use super::*;
use crate::scene::model::{meshopt_views, ModelError};
use crate::util::error::quote;
use crate::util::input::read_regular_file;

/// The file's buffers, each read the first time an accessor or an image reads it:
/// a buffer nothing reads is never loaded (nor its file opened), and a GLB without
/// a BIN chunk, or with a shorter one, is fine as long as nothing reads past it.
pub(super) struct Buffers<'a> {
    pub(super) file: &'a str,
    pub(super) doc: &'a ::gltf::Document,
    pub(super) base: &'a Path,
    pub(super) bin: Option<&'a [u8]>,
    pub(super) options: &'a LoadOptions,
    pub(super) budget: &'a Budget,
    pub(super) loaded: Vec<std::cell::OnceCell<Cow<'a, [u8]>>>,
    /// Per buffer view, its `EXT_meshopt_compression` source, and the decoded bytes
    /// once read.
    pub(super) compressed: Vec<Option<meshopt_views::MeshoptView>>,
    pub(super) decoded: Vec<std::cell::OnceCell<Vec<u8>>>,
}

impl<'a> Buffers<'a> {
    pub(super) fn new(
        file: &'a str,
        doc: &'a ::gltf::Document,
        base: &'a Path,
        bin: Option<&'a [u8]>,
        options: &'a LoadOptions,
        budget: &'a Budget,
        compressed: Vec<Option<meshopt_views::MeshoptView>>,
    ) -> Self {
        Self {
            file,
            doc,
            base,
            bin,
            options,
            budget,
            loaded: (0..doc.buffers().len())
                .map(|_| std::cell::OnceCell::new())
                .collect(),
            decoded: (0..compressed.len())
                .map(|_| std::cell::OnceCell::new())
                .collect(),
            compressed,
        }
    }

    /// The decoded bytes of a buffer view that `EXT_meshopt_compression` compresses
    /// (decoded the first time), or `None` for a plain one.
    pub(super) fn decoded_view(
        &self,
        view: &::gltf::buffer::View,
        oob: &dyn Fn(String) -> ModelError,
    ) -> Result<Option<&[u8]>, ModelError> {
        let (Some(Some(m)), Some(cell)) = (
            self.compressed.get(view.index()),
            self.decoded.get(view.index()),
        ) else {
            return Ok(None);
        };
        if let Some(data) = cell.get() {
            return Ok(Some(data));
        }
        let what = || format!("buffer view {} (EXT_meshopt_compression)", view.index());
        let fail = |detail: String| oob(format!("{}: {detail}", what()));
        let size = m
            .count
            .checked_mul(m.stride)
            .filter(|&n| n as u64 <= MAX_FILE_BYTES)
            .ok_or_else(|| {
                fail(format!(
                    "{} elements of {} bytes are more than rptam's limit of {MAX_FILE_BYTES} bytes",
                    m.count, m.stride
                ))
            })?;
        if size < view.length() {
            return Err(fail(format!(
                "decodes to {} elements of {} bytes ({size} bytes), less than its byteLength {}",
                m.count,
                m.stride,
                view.length()
            )));
        }
        self.budget
            .charge(size as u64, what)
            .map_err(|detail| ModelError::TooLarge {
                file: self.file.to_string(),
                detail,
            })?;
        let Some(source) = self.doc.buffers().nth(m.buffer) else {
            return Err(fail(format!("buffer {} does not exist", m.buffer)));
        };
        let data = self.get(&source)?;
        let data = &data[..source.length().min(data.len())];
        let encoded = m
            .offset
            .checked_add(m.length)
            .filter(|&end| end <= data.len())
            .map(|end| &data[m.offset..end])
            .ok_or_else(|| {
                fail(format!(
                    "its compressed bytes {} to {} extend past the end of buffer {} ({} bytes)",
                    m.offset,
                    m.offset.saturating_add(m.length),
                    m.buffer,
                    data.len()
                ))
            })?;
        let mut decoded = meshopt_views::decode(m, encoded).map_err(fail)?;
        decoded.truncate(view.length());
        Ok(Some(cell.get_or_init(|| decoded)))
    }

    /// The buffer's first `byteLength` bytes, read now if they were not yet.
    pub(super) fn get(&self, buffer: &::gltf::Buffer) -> Result<&[u8], ModelError> {
        let Some(cell) = self.loaded.get(buffer.index()) else {
            // The document was validated: every buffer view names a buffer.
            return Ok(&[]);
        };
        if let Some(data) = cell.get() {
            return Ok(data);
        }
        let data = self.load(buffer)?;
        Ok(cell.get_or_init(|| data))
    }

    pub(super) fn load(&self, buffer: &::gltf::Buffer) -> Result<Cow<'a, [u8]>, ModelError> {
        let (file, base, bin, options) = (self.file, self.base, self.bin, self.options);
        let uri = match buffer.source() {
            ::gltf::buffer::Source::Uri(uri) => Some(uri),
            ::gltf::buffer::Source::Bin => None,
        };
        let error = |detail: String| ModelError::Buffer {
            file: file.to_string(),
            buffer: buffer.index(),
            name: match uri {
                Some(u) if !u.starts_with("data:") => format!(" ({})", quote(u)),
                Some(_) => " (data URI)".to_string(),
                None => " (GLB binary chunk)".to_string(),
            },
            detail,
        };
        let length = buffer.length();
        if length as u64 > MAX_FILE_BYTES {
            return Err(error(format!(
                "byteLength {length} is larger than rptam's limit of {MAX_FILE_BYTES} bytes"
            )));
        }
        let data: Cow<'a, [u8]> = match uri {
            None => Cow::Borrowed(bin.map(|b| &b[..length.min(b.len())]).ok_or_else(|| {
                error("the file has no GLB binary chunk to refer to".to_string())
            })?),
            Some(uri) => {
                self.budget
                    .charge(length as u64, || format!("buffer {}", buffer.index()))
                    .map_err(|e| ModelError::TooLarge {
                        file: file.to_string(),
                        detail: e,
                    })?;
                Cow::Owned(if uri.starts_with("data:") {
                    decode_data_uri(uri, length).map_err(|e| error(format!("bad data URI: {e}")))?
                } else if uri.contains(':') {
                    return Err(error(
                        "unsupported URI scheme (only relative paths and data URIs)".to_string(),
                    ));
                } else {
                    let relative = percent_decode(uri).ok_or_else(|| {
                        error("the URI is not valid UTF-8 after percent-decoding".to_string())
                    })?;
                    let full = resolve_uri(base, &relative, options.allow_outside_folder)
                        .map_err(error)?;
                    read_regular_file(&full, length as u64, false).map_err(|e| {
                        error(format!(
                            "cannot read {}: {e}",
                            quote(&full.display().to_string())
                        ))
                    })?
                })
            }
        };
        // A GLB's BIN chunk may be shorter than its byteLength: views past its end
        // are refused when read (`view_bytes`).
        if data.len() < length && uri.is_some() {
            return Err(error(format!(
                "has {} bytes, but its byteLength is {length}",
                data.len(),
            )));
        }
        Ok(data)
    }
}
