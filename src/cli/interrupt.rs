//! Ctrl-C (SIGINT), SIGTERM and the other signals whose default action ends the
//! process and that a program may catch: SIGHUP (the terminal closed), SIGQUIT
//! (Ctrl-\\), SIGUSR1, SIGUSR2, SIGALRM, SIGVTALRM, SIGXCPU (a CPU time limit) and
//! SIGXFSZ (a file size limit; the write then fails with an error instead).
//! SIGKILL cannot be caught; SIGPIPE keeps its default (see [`install`]).
//!
//! A signal ends the process at once with exit code 128 + the signal (130 for
//! Ctrl-C), which leaves nothing behind as long as no output is being written.
//! While one is (a [`Section`]: the frames of an animation, the write of any
//! file), the signal is only recorded; the work polls [`Section::check`] between
//! steps, removes what it wrote, and the command exits with the same code. A second
//! signal ends the process at once in any case.
//!
//! The handler only touches atomics and calls `_exit`, both async-signal-safe.

use std::sync::atomic::{AtomicI32, AtomicUsize, Ordering};

/// The signals handled, with their names for messages.
#[cfg(unix)]
const SIGNALS: [(i32, &str); 10] = [
    (libc::SIGINT, "SIGINT (Ctrl-C)"),
    (libc::SIGTERM, "SIGTERM"),
    (libc::SIGHUP, "SIGHUP"),
    (libc::SIGQUIT, "SIGQUIT"),
    (libc::SIGUSR1, "SIGUSR1"),
    (libc::SIGUSR2, "SIGUSR2"),
    (libc::SIGALRM, "SIGALRM"),
    (libc::SIGVTALRM, "SIGVTALRM"),
    (libc::SIGXCPU, "SIGXCPU"),
    (libc::SIGXFSZ, "SIGXFSZ"),
];

/// The first signal received (0: none).
static RECEIVED: AtomicI32 = AtomicI32::new(0);
/// How many sections are open.
static SECTIONS: AtomicUsize = AtomicUsize::new(0);

#[cfg(unix)]
extern "C" fn on_signal(sig: i32) {
    let first = RECEIVED
        .compare_exchange(0, sig, Ordering::SeqCst, Ordering::SeqCst)
        .is_ok();
    if !first || SECTIONS.load(Ordering::SeqCst) == 0 {
        // SAFETY: _exit(2) is async-signal-safe and ends the process without
        // running any code of this program.
        unsafe { libc::_exit(128 + sig) }
    }
}

/// Installs the handler for the signals of the module documentation, and restores the default SIGPIPE
/// action so that `rptam seeds | head` ends quietly like any Unix tool instead of
/// failing on the closed pipe. Call first thing in `main`.
pub fn install() {
    #[cfg(unix)]
    for (sig, _) in SIGNALS {
        // SAFETY: `on_signal` is async-signal-safe (atomics and _exit only); this
        // runs before any other thread exists.
        unsafe {
            libc::signal(sig, on_signal as extern "C" fn(i32) as libc::sighandler_t);
        }
    }
    // SAFETY: SIG_DFL installs no handler code; this runs before any other thread
    // exists.
    #[cfg(unix)]
    unsafe {
        libc::signal(libc::SIGPIPE, libc::SIG_DFL);
    }
}

/// The exit code for the signal received, if one was.
pub fn exit_code() -> Option<u8> {
    match RECEIVED.load(Ordering::SeqCst) {
        0 => None,
        sig => u8::try_from(128 + sig).ok(),
    }
}

/// The error of work stopped by a signal.
#[derive(Debug)]
pub struct Interrupted(i32);

impl std::fmt::Display for Interrupted {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        #[cfg(unix)]
        let name = SIGNALS
            .iter()
            .find(|(sig, _)| *sig == self.0)
            .map_or("a signal", |(_, name)| name);
        #[cfg(not(unix))]
        let name = "a signal";
        write!(f, "interrupted by {name}; partial outputs were removed")
    }
}

impl std::error::Error for Interrupted {}

/// While one is alive, a signal is recorded instead of ending the process.
pub struct Section(());

impl Section {
    pub fn open() -> Self {
        SECTIONS.fetch_add(1, Ordering::SeqCst);
        Section(())
    }

    /// Fails with [`Interrupted`] once a signal has been received.
    pub fn check(&self) -> Result<(), Interrupted> {
        match RECEIVED.load(Ordering::SeqCst) {
            0 => Ok(()),
            sig => Err(Interrupted(sig)),
        }
    }
}

impl Drop for Section {
    fn drop(&mut self) {
        SECTIONS.fetch_sub(1, Ordering::SeqCst);
    }
}

/// [`rptam::output::write_atomic`] inside a section.
pub fn write(path: &std::path::Path, bytes: &[u8]) -> anyhow::Result<()> {
    let section = Section::open();
    rptam::output::write_atomic(path, bytes)?;
    Ok(section.check()?)
}

/// [`rptam::output::save_png`] inside a section.
pub fn save_png<P, C>(
    image: &image::ImageBuffer<P, C>,
    path: &std::path::Path,
) -> anyhow::Result<()>
where
    P: image::PixelWithColorType,
    [P::Subpixel]: image::EncodableLayout,
    C: std::ops::Deref<Target = [P::Subpixel]>,
{
    let section = Section::open();
    rptam::output::save_png(image, path)?;
    Ok(section.check()?)
}
