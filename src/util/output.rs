//! Writing output files all-or-nothing: to a temporary file beside the target,
//! then renamed over it, so a failure never leaves a half-written file.
//!
//! What an output path may name:
//!
//! - a regular file, or nothing yet: replaced atomically (temporary file, rename);
//! - a symbolic link: written through to the file it points at, which is replaced
//!   atomically; the link itself stays. A link to nothing is refused;
//! - a character device (`/dev/null`, `/dev/stdout` on a terminal): written in
//!   place, never replaced, since a device cannot be renamed over;
//! - a FIFO, socket, block device or folder: refused, with what was expected.
//!   Writing to a FIFO would wait for a reader, a block device is a disk.
//!
//! Temporary names are short (`.rptam-PID-N.tmp`), so an output name of any legal
//! length works, and are created exclusively, so an existing file or link of that
//! name is never written through. Every error path removes the temporary file.

use std::io::Write as _;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU32, Ordering};

use crate::util::error::{Error, Result};

/// Where the bytes of an output go.
#[derive(Debug)]
enum Destination {
    /// A regular file (or none yet) at this path: replaced by a rename.
    Replace(PathBuf),
    /// A character device: opened and written in place.
    InPlace,
}

fn refuse(path: &Path, why: &str) -> Error {
    Error::invalid(format!("output {}", path.display()), why)
}

/// Classifies a path that exists and is not a symbolic link (or the file a link
/// points at: `meta` is then the target's).
fn classify(
    path: &Path,
    meta: &std::fs::Metadata,
    real: impl FnOnce() -> Result<PathBuf>,
) -> Result<Destination> {
    let kind = meta.file_type();
    if kind.is_file() {
        return Ok(Destination::Replace(real()?));
    }
    if kind.is_dir() {
        return Err(refuse(path, "is a folder: expected a file name"));
    }
    #[cfg(unix)]
    {
        use std::os::unix::fs::FileTypeExt as _;
        if kind.is_char_device() {
            return Ok(Destination::InPlace);
        }
        if kind.is_fifo() {
            return Err(refuse(
                path,
                "is a FIFO (named pipe): writing would wait for a reader; expected a regular file",
            ));
        }
        if kind.is_socket() {
            return Err(refuse(path, "is a socket: expected a regular file"));
        }
        if kind.is_block_device() {
            return Err(refuse(
                path,
                "is a block device (a disk): expected a regular file",
            ));
        }
    }
    Err(refuse(path, "is not a regular file"))
}

fn resolve(path: &Path) -> Result<Destination> {
    let inspect = |source| Error::Io {
        action: "inspect",
        path: path.display().to_string(),
        source,
    };
    if path.file_name().is_none() {
        return Err(refuse(path, "names no file"));
    }
    let meta = match std::fs::symlink_metadata(path) {
        Ok(m) => m,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => {
            return Ok(Destination::Replace(path.to_path_buf()))
        }
        Err(e) => return Err(inspect(e)),
    };
    if !meta.file_type().is_symlink() {
        return classify(path, &meta, || Ok(path.to_path_buf()));
    }
    match std::fs::metadata(path) {
        Ok(target) => classify(path, &target, || {
            std::fs::canonicalize(path).map_err(inspect)
        }),
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => Err(refuse(
            path,
            "is a symbolic link to nothing: expected a link to an existing file, or a file name",
        )),
        Err(e) => Err(inspect(e)),
    }
}

/// Checks, before any work, that `path` can name an output: what it names is
/// accepted (see the module documentation) and its folder exists.
pub fn check(path: &Path) -> Result<()> {
    if let Destination::Replace(real) = resolve(path)? {
        let dir = parent_dir(&real);
        if !dir.is_dir() {
            return Err(refuse(
                path,
                &format!("its folder {} does not exist", dir.display()),
            ));
        }
        // Writable: a temporary file can be made there (and is removed at once), so
        // that a read-only folder is found before the work, not after it.
        match create_temp(dir) {
            Ok((tmp, file)) => {
                drop(file);
                let _ = std::fs::remove_file(tmp);
            }
            Err(e) => {
                return Err(refuse(
                    path,
                    &format!(
                        "its folder {} is not writable ({e}): expected a folder rptam may create files in",
                        dir.display()
                    ),
                ))
            }
        }
    }
    Ok(())
}

/// Whether `path` is written in place (a character device such as `/dev/null`)
/// rather than replaced.
pub fn is_device(path: &Path) -> bool {
    matches!(resolve(path), Ok(Destination::InPlace))
}

fn parent_dir(path: &Path) -> &Path {
    match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => Path::new("."),
    }
}

/// Bytes written but not yet in place: [`Staged::commit`] puts them there, and
/// dropping it instead removes every trace (the temporary file).
#[derive(Debug)]
#[must_use = "a staged output is removed unless committed"]
pub struct Staged<'a> {
    path: PathBuf,
    pending: Pending<'a>,
}

#[derive(Debug)]
enum Pending<'a> {
    /// The temporary file and the file it replaces.
    Temp { tmp: PathBuf, target: PathBuf },
    /// A device, written at commit.
    InPlace(&'a [u8]),
    /// Committed or cleaned up.
    Done,
}

impl Staged<'_> {
    /// Renames the temporary file over the target (or writes the device).
    pub fn commit(mut self) -> Result<()> {
        let pending = std::mem::replace(&mut self.pending, Pending::Done);
        let io = |source| Error::Io {
            action: "write",
            path: self.path.display().to_string(),
            source,
        };
        match pending {
            Pending::Temp { tmp, target } => std::fs::rename(&tmp, &target).map_err(|e| {
                let _ = std::fs::remove_file(&tmp);
                io(e)
            }),
            Pending::InPlace(bytes) => std::fs::OpenOptions::new()
                .write(true)
                .open(&self.path)
                .and_then(|mut f| f.write_all(bytes))
                .map_err(io),
            Pending::Done => Ok(()),
        }
    }
}

impl Drop for Staged<'_> {
    fn drop(&mut self) {
        if let Pending::Temp { tmp, .. } = &self.pending {
            let _ = std::fs::remove_file(tmp);
        }
    }
}

/// A short, unused temporary name in `dir`, created exclusively.
fn create_temp(dir: &Path) -> std::io::Result<(PathBuf, std::fs::File)> {
    static NEXT: AtomicU32 = AtomicU32::new(0);
    loop {
        let n = NEXT.fetch_add(1, Ordering::Relaxed);
        let tmp = dir.join(format!(".rptam-{}-{n}.tmp", std::process::id()));
        match std::fs::OpenOptions::new()
            .write(true)
            .create_new(true)
            .open(&tmp)
        {
            Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists && n < u32::MAX => continue,
            r => return r.map(|f| (tmp, f)),
        }
    }
}

/// Writes `bytes` beside `path` without replacing it yet.
pub fn stage<'a>(path: &Path, bytes: &'a [u8]) -> Result<Staged<'a>> {
    let io = |source| Error::Io {
        action: "write",
        path: path.display().to_string(),
        source,
    };
    let target = match resolve(path)? {
        Destination::InPlace => {
            return Ok(Staged {
                path: path.to_path_buf(),
                pending: Pending::InPlace(bytes),
            })
        }
        Destination::Replace(target) => target,
    };
    let (tmp, mut file) = create_temp(parent_dir(&target)).map_err(io)?;
    // From here on the temporary file is removed on every path (Drop).
    let staged = Staged {
        path: path.to_path_buf(),
        pending: Pending::Temp { tmp, target },
    };
    file.write_all(bytes)
        .and_then(|()| file.flush())
        .map_err(io)?;
    Ok(staged)
}

/// Writes `bytes` to `path` atomically.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<()> {
    stage(path, bytes)?.commit()
}

/// Encodes `image` as PNG.
fn encode_png<P, C>(image: &image::ImageBuffer<P, C>, path: &Path) -> Result<Vec<u8>>
where
    P: image::PixelWithColorType,
    [P::Subpixel]: image::EncodableLayout,
    C: std::ops::Deref<Target = [P::Subpixel]>,
{
    let mut bytes = Vec::new();
    image
        .write_to(
            &mut std::io::Cursor::new(&mut bytes),
            image::ImageFormat::Png,
        )
        .map_err(|source| Error::Image {
            path: path.display().to_string(),
            source,
        })?;
    Ok(bytes)
}

/// Encodes `image` as PNG and writes it atomically.
pub fn save_png<P, C>(image: &image::ImageBuffer<P, C>, path: &Path) -> Result<()>
where
    P: image::PixelWithColorType,
    [P::Subpixel]: image::EncodableLayout,
    C: std::ops::Deref<Target = [P::Subpixel]>,
{
    write_atomic(path, &encode_png(image, path)?)
}
