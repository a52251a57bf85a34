//! The PNG frames of `render --frames N`: written to a temporary folder beside
//! their target `<OUT without extension>-frames/`, then put in place by renames.
//!
//! rptam never deletes what it did not write. The target folder is used only if
//! it does not exist (the temporary folder is renamed to it) or if it holds
//! nothing but regular files of this animation's frame names (`0000.png` ..), which
//! rptam replaces one by one; anything else there (other files, folders, links,
//! frames past this animation's count) is refused before any rendering. Nothing is
//! ever removed recursively: clean-up removes the frame files rptam wrote, by
//! name, then the (then empty) folder.

use std::path::{Path, PathBuf};

use anyhow::{bail, Context as _};

/// The name of frame `i` (0-based).
pub fn frame_name(i: u32) -> String {
    format!("{i:04}.png")
}

/// The frames folder of the animation written to `out`.
pub fn frames_dir(out: &Path) -> PathBuf {
    PathBuf::from(format!("{}-frames", out.with_extension("").display()))
}

/// The frame index a file name stands for, if it is a frame name.
fn frame_index(name: &std::ffi::OsStr) -> Option<u32> {
    let digits = name.to_str()?.strip_suffix(".png")?;
    if digits.len() != 4 || !digits.bytes().all(|b| b.is_ascii_digit()) {
        return None;
    }
    digits.parse().ok()
}

/// Whether `dir` exists as something other than nothing; checks that rptam may
/// write the `count` frames of an animation there: it does not exist, or it is a
/// folder (not a link) holding only regular files named `0000.png` to the last
/// frame's name. Fails naming the folder, the first entry in the way and what was
/// expected.
pub fn check(dir: &Path, count: u32) -> anyhow::Result<bool> {
    let expected = format!(
        "expected no {} or a folder holding only frames {} to {} of a former run",
        dir.display(),
        frame_name(0),
        frame_name(count.saturating_sub(1))
    );
    let meta = match std::fs::symlink_metadata(dir) {
        Ok(m) => m,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(false),
        Err(e) => {
            return Err(e)
                .with_context(|| format!("cannot inspect the frames folder {}", dir.display()))
        }
    };
    if meta.file_type().is_symlink() {
        bail!(
            "cannot write the frames to {}: it is a symbolic link, which rptam would not replace ({expected})",
            dir.display()
        );
    }
    if !meta.is_dir() {
        bail!(
            "cannot write the frames to {}: it exists and is not a folder ({expected})",
            dir.display()
        );
    }
    let listing =
        std::fs::read_dir(dir).with_context(|| format!("cannot list {}", dir.display()))?;
    for entry in listing {
        let entry = entry.with_context(|| format!("cannot list {}", dir.display()))?;
        let name = entry.file_name();
        let kind = entry
            .file_type()
            .with_context(|| format!("cannot inspect {}", entry.path().display()))?;
        let ours = kind.is_file() && frame_index(&name).is_some_and(|i| i < count);
        if !ours {
            let what = if kind.is_dir() {
                "a folder"
            } else if kind.is_symlink() {
                "a symbolic link"
            } else if kind.is_file() {
                "a file"
            } else {
                "a special file"
            };
            bail!(
                "cannot write the frames to {}: it holds {what} {}, which this animation would not overwrite ({expected}); move it away or choose another --out",
                dir.display(),
                super::shorten(&name.to_string_lossy())
            );
        }
    }
    Ok(true)
}

/// Frames being written: a temporary folder beside the target, removed with the
/// frames written to it unless [`Frames::commit`] put them in place.
pub struct Frames {
    dir: PathBuf,
    tmp: PathBuf,
    count: u32,
    /// Frames 0 to `written - 1` are in `tmp`.
    written: u32,
}

impl Frames {
    /// Checks the target folder (see [`check`]) and creates the temporary folder.
    pub fn create(dir: PathBuf, count: u32) -> anyhow::Result<Self> {
        check(&dir, count)?;
        let parent = match dir.parent() {
            Some(p) if !p.as_os_str().is_empty() => p,
            _ => Path::new("."),
        };
        // A short name, so that a frames folder of any legal name works.
        let tmp = parent.join(format!(".rptam-{}-frames.tmp", std::process::id()));
        // Not create_dir_all: a missing output folder is an error, as for a still.
        std::fs::create_dir(&tmp).with_context(|| format!("cannot create {}", tmp.display()))?;
        Ok(Frames {
            dir,
            tmp,
            count,
            written: 0,
        })
    }

    /// The target folder.
    pub fn dir(&self) -> &Path {
        &self.dir
    }

    /// Writes the next frame to the temporary folder.
    pub fn write(&mut self, image: &image::RgbaImage) -> anyhow::Result<()> {
        let path = self.tmp.join(frame_name(self.written));
        // Counted first: a failed write may leave the file, which clean-up removes.
        self.written += 1;
        rptam::output::save_png(image, &path)?;
        Ok(())
    }

    /// Puts the frames in place: the temporary folder renamed to the target if
    /// that does not exist, else each frame renamed over its namesake (after
    /// checking again that the folder holds nothing else). The result undoes a
    /// new folder if the caller's next step fails.
    pub fn commit(mut self) -> anyhow::Result<Placed> {
        if self.written != self.count {
            bail!(
                "{} of {} frames written to {}",
                self.written,
                self.count,
                self.tmp.display()
            );
        }
        let placed = if check(&self.dir, self.count)? {
            for i in 0..self.count {
                let name = frame_name(i);
                std::fs::rename(self.tmp.join(&name), self.dir.join(&name))
                    .with_context(|| format!("cannot write {}", self.dir.join(&name).display()))?;
            }
            let _ = std::fs::remove_dir(&self.tmp);
            Placed {
                dir: None,
                count: 0,
            }
        } else {
            std::fs::rename(&self.tmp, &self.dir)
                .with_context(|| format!("cannot create {}", self.dir.display()))?;
            Placed {
                dir: Some(self.dir.clone()),
                count: self.count,
            }
        };
        self.written = 0;
        Ok(placed)
    }
}

impl Drop for Frames {
    fn drop(&mut self) {
        remove_frames(&self.tmp, self.count.min(self.written));
    }
}

/// Removes frames `0..count` from `dir` by name, then `dir` if it is then empty.
/// Nothing else is touched.
fn remove_frames(dir: &Path, count: u32) {
    for i in 0..count {
        let _ = std::fs::remove_file(dir.join(frame_name(i)));
    }
    // Fails, leaving it, unless empty.
    let _ = std::fs::remove_dir(dir);
}

/// Frames put in place.
pub struct Placed {
    /// The folder, when this run created it (else `None`).
    dir: Option<PathBuf>,
    count: u32,
}

impl Placed {
    /// Removes the frames folder again if this run created it: its frames by name,
    /// then the folder if it is then empty. A folder that existed keeps the new
    /// frames (they replaced only frames of the same names).
    pub fn undo(self) {
        if let Some(dir) = &self.dir {
            remove_frames(dir, self.count);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn frame_names_round_trip() {
        assert_eq!(frame_name(7), "0007.png");
        assert_eq!(frame_index("0007.png".as_ref()), Some(7));
        for bad in ["7.png", "00007.png", "000a.png", "0007.PNG", "0007.png.bak"] {
            assert_eq!(frame_index(bad.as_ref()), None, "{bad}");
        }
    }

    #[test]
    fn only_this_animations_frames_may_be_in_the_way() {
        let root = std::env::temp_dir().join(format!("rptam-frames-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&root);
        let dir = root.join("x-frames");
        assert!(!check(&dir, 3).unwrap());
        std::fs::create_dir_all(&dir).unwrap();
        std::fs::write(dir.join("0000.png"), b"old").unwrap();
        std::fs::write(dir.join("0002.png"), b"old").unwrap();
        assert!(check(&dir, 3).unwrap());
        // A frame past the count, another file, a folder: refused.
        let e = check(&dir, 2).unwrap_err().to_string();
        assert!(
            e.contains("0002.png") && e.contains("0000.png to 0001.png"),
            "{e}"
        );
        std::fs::remove_file(dir.join("0002.png")).unwrap();
        std::fs::write(dir.join("notes.txt"), b"mine").unwrap();
        let e = check(&dir, 3).unwrap_err().to_string();
        assert!(e.contains("a file notes.txt"), "{e}");
        std::fs::remove_file(dir.join("notes.txt")).unwrap();
        std::fs::create_dir(dir.join("0001.png")).unwrap();
        let e = check(&dir, 3).unwrap_err().to_string();
        assert!(e.contains("a folder 0001.png"), "{e}");
        let _ = std::fs::remove_dir_all(&root);
    }
}
