//! Reading untrusted input files with a bound: regular files only (a device, FIFO
//! or folder is refused before it is opened, so a FIFO cannot block the reader and
//! `/dev/zero` is never read), at most a stated number of bytes, checked against
//! the file's size before anything is read.
//!
//! This is the one way rptam reads an input file: models and their buffers and
//! images (src/model/), style files, stroke PNGs, and the tool's bench JSON
//! (`bench --summarize`, `--replot`). [`read_regular_file`] gives the bytes,
//! [`read_text`] UTF-8 text; both leave naming the file to the caller's message.

use std::io::{Error, ErrorKind, Read};
use std::path::Path;

/// At most `limit` bytes of the regular file at `path`. With `whole`, a longer file
/// is an error; without, only its first `limit` bytes are read (the caller checks
/// for short files).
pub fn read_regular_file(path: &Path, limit: u64, whole: bool) -> std::io::Result<Vec<u8>> {
    // Checked before opening (a FIFO's open blocks until a writer comes) and again on
    // the open file (the path may have been replaced in between).
    check_regular(&std::fs::metadata(path)?)?;
    let file = std::fs::File::open(path)?;
    let meta = file.metadata()?;
    check_regular(&meta)?;
    if whole && meta.len() > limit {
        return Err(Error::new(
            ErrorKind::InvalidInput,
            format!(
                "{} bytes, larger than rptam's limit of {limit} bytes",
                meta.len()
            ),
        ));
    }
    let mut data = Vec::with_capacity(meta.len().min(limit) as usize);
    // `take`: the file may grow between the check and the read.
    file.take(limit).read_to_end(&mut data)?;
    Ok(data)
}

/// The whole regular file at `path` as UTF-8 text, at most `limit` bytes (a longer
/// file is refused before reading, naming its size and the limit).
pub fn read_text(path: &Path, limit: u64) -> std::io::Result<String> {
    let bytes = read_regular_file(path, limit, true)?;
    String::from_utf8(bytes).map_err(|e| {
        Error::new(
            ErrorKind::InvalidData,
            format!(
                "not UTF-8 text (byte {} is not valid UTF-8)",
                e.utf8_error().valid_up_to()
            ),
        )
    })
}

fn check_regular(meta: &std::fs::Metadata) -> std::io::Result<()> {
    if meta.is_file() {
        Ok(())
    } else {
        Err(Error::new(
            ErrorKind::InvalidInput,
            format!("not a regular file ({})", file_kind(&meta.file_type())),
        ))
    }
}

/// What kind of non-regular file `kind` is, for messages.
fn file_kind(kind: &std::fs::FileType) -> &'static str {
    #[cfg(unix)]
    {
        use std::os::unix::fs::FileTypeExt;
        if kind.is_char_device() {
            return "a character device";
        }
        if kind.is_block_device() {
            return "a block device";
        }
        if kind.is_fifo() {
            return "a FIFO";
        }
        if kind.is_socket() {
            return "a socket";
        }
    }
    if kind.is_dir() {
        "a folder"
    } else {
        "not a file"
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A FIFO is refused at once (opening it would wait for a writer).
    #[cfg(unix)]
    #[test]
    fn a_fifo_is_refused_without_blocking() {
        let dir = std::env::temp_dir().join(format!("rptam-fifo-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let fifo = dir.join("buffer.bin");
        let made = std::process::Command::new("mkfifo").arg(&fifo).status();
        if made.is_ok_and(|s| s.success()) {
            let error = read_regular_file(&fifo, 100, false).unwrap_err();
            assert_eq!(error.to_string(), "not a regular file (a FIFO)");
        }
        let error = read_regular_file(&dir, 100, false).unwrap_err();
        assert_eq!(error.to_string(), "not a regular file (a folder)");
        let file = dir.join("long");
        std::fs::write(&file, [7u8; 50]).unwrap();
        assert_eq!(read_regular_file(&file, 20, false).unwrap(), [7u8; 20]);
        let error = read_regular_file(&file, 20, true).unwrap_err();
        assert_eq!(
            error.to_string(),
            "50 bytes, larger than rptam's limit of 20 bytes"
        );
        std::fs::write(&file, b"ok\xff").unwrap();
        let error = read_text(&file, 20).unwrap_err();
        assert_eq!(
            error.to_string(),
            "not UTF-8 text (byte 2 is not valid UTF-8)"
        );
        std::fs::write(&file, b"text").unwrap();
        assert_eq!(read_text(&file, 20).unwrap(), "text");
        let error = read_text(Path::new("/dev/zero"), 20).unwrap_err();
        assert_eq!(error.to_string(), "not a regular file (a character device)");
        let _ = std::fs::remove_dir_all(&dir);
    }
}
