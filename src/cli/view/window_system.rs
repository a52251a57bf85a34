//! The window system around the viewer: a runtime folder where none is set, and
//! the tool's own handler of a lost X connection.

use std::path::{Path, PathBuf};

/// A private runtime folder, removed on drop, set as `XDG_RUNTIME_DIR` when that is
/// unset or not a folder: the window-system libraries otherwise print "error:
/// XDG_RUNTIME_DIR is invalid" on every run.
pub(super) struct RuntimeDir(Option<PathBuf>);

impl RuntimeDir {
    pub(super) fn ensure() -> Self {
        let var = "XDG_RUNTIME_DIR";
        if std::env::var_os(var).is_some_and(|d| Path::new(&d).is_dir()) {
            return RuntimeDir(None);
        }
        let dir = std::env::temp_dir().join(format!("rptam-runtime-{}", std::process::id()));
        let mut builder = std::fs::DirBuilder::new();
        #[cfg(unix)]
        std::os::unix::fs::DirBuilderExt::mode(&mut builder, 0o700);
        if builder.create(&dir).is_err() {
            return RuntimeDir(None);
        }
        // Before any other thread exists: the viewer starts none before this.
        std::env::set_var(var, &dir);
        let _ = MADE_RUNTIME_DIR.set(dir.clone());
        RuntimeDir(Some(dir))
    }
}

/// The runtime folder [`RuntimeDir::ensure`] made, for [`lost_x_connection`],
/// which ends the process without dropping it.
static MADE_RUNTIME_DIR: std::sync::OnceLock<PathBuf> = std::sync::OnceLock::new();

/// Installs [`lost_x_connection`] as Xlib's handler of a broken connection. Xlib's
/// own one prints "X connection to :N broken" and exits from inside whichever call
/// noticed it, before winit's panic (caught by [`run_guarded`]) can report it.
#[cfg(all(unix, not(target_vendor = "apple")))]
pub(super) fn handle_lost_x_connection() {
    static XLIB: std::sync::OnceLock<Option<x11_dl::xlib::Xlib>> = std::sync::OnceLock::new();
    // Without libX11 there is no X connection to lose.
    if let Some(xlib) = XLIB.get_or_init(|| x11_dl::xlib::Xlib::open().ok()) {
        // SAFETY: the handler is a plain function that never returns, and the
        // library stays loaded (held in `XLIB`, and by winit).
        unsafe { (xlib.XSetIOErrorHandler)(Some(lost_x_connection)) };
    }
}

/// Xlib's handler of a broken connection: the tool's error message and exit code,
/// and its runtime folder removed. Xlib ends the process when a handler returns,
/// so this one exits itself. (Also after a winit panic that [`run_guarded`]
/// catches: dropping the event loop closes the display, which fires this, so its
/// message replaces winit's.)
#[cfg(all(unix, not(target_vendor = "apple")))]
unsafe extern "C" fn lost_x_connection(_display: *mut x11_dl::xlib::Display) -> std::ffi::c_int {
    use std::io::Write as _;
    let _ = writeln!(
        std::io::stderr(),
        "error: lost the connection to the window system: the X server closed it"
    );
    if let Some(dir) = MADE_RUNTIME_DIR.get() {
        let _ = std::fs::remove_dir_all(dir);
    }
    std::process::exit(1)
}

impl Drop for RuntimeDir {
    fn drop(&mut self) {
        if let Some(dir) = &self.0 {
            let _ = std::fs::remove_dir_all(dir);
        }
    }
}
