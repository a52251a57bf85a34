//! Issue 27's reliability items on the tool: outputs never delete what rptam did not
//! write, every handled signal cleans up, every input read with a bound, memory
//! budgets checked from the arguments, options that would change nothing refused,
//! checks before the work. Inputs are generated here; each failure must name the
//! input, the limit and what was expected, exit non-zero and leave nothing behind.

mod common;

use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

use common::rptam;

/// A fresh, empty folder for one test.
fn fresh_dir(name: &str) -> PathBuf {
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR"))
        .join("reliability")
        .join(name);
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// The names in `dir`, sorted.
fn entries(dir: &Path) -> Vec<String> {
    let mut names: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    names
}

fn stderr(out: &Output) -> String {
    String::from_utf8_lossy(&out.stderr).into_owned()
}

/// Asserts a clean refusal: a non-zero exit code (not a signal), no panic, and
/// every one of `words` in the message.
#[track_caller]
fn assert_refused(out: &Output, words: &[&str]) {
    let err = stderr(out);
    assert!(!out.status.success(), "expected a failure:\n{err}");
    assert!(out.status.code().is_some(), "ended by a signal: {err}");
    assert!(
        !err.contains("panicked") && !err.contains("memory allocation"),
        "{err}"
    );
    for w in words {
        assert!(err.contains(w), "{w:?} missing from: {err}");
    }
}

/// Runs `cmd` and returns its output and how long it took.
fn timed(cmd: &mut Command) -> (Output, Duration) {
    let started = Instant::now();
    let out = cmd.output().unwrap();
    (out, started.elapsed())
}

const ANIM: [&str; 9] = [
    "render", "--width", "24", "--height", "16", "--frames", "3", "--zoom", "0:1",
];

/// A frames folder that holds anything this animation would not overwrite is
/// refused before rendering, and nothing in it (nor the folder) is touched.
#[test]
fn frames_never_replace_what_rptam_did_not_write() {
    let dir = fresh_dir("frames-foreign");
    let frames = dir.join("a-frames");
    std::fs::create_dir_all(frames.join("sub")).unwrap();
    std::fs::write(frames.join("sub").join("keep.txt"), b"mine").unwrap();
    std::fs::write(frames.join("notes.txt"), b"mine").unwrap();
    let (out, took) = timed(rptam().args(ANIM).arg("--out").arg(dir.join("a.gif")));
    assert_refused(
        &out,
        &["a-frames", "would not overwrite", "0000.png to 0002.png"],
    );
    assert!(took < Duration::from_secs(5), "refused after {took:?}");
    assert_eq!(entries(&dir), ["a-frames"]);
    assert_eq!(entries(&frames), ["notes.txt", "sub"]);
    assert_eq!(entries(&frames.join("sub")), ["keep.txt"]);

    // A frame of a longer former run is not one this run writes: refused too.
    std::fs::remove_dir_all(&frames).unwrap();
    std::fs::create_dir(&frames).unwrap();
    std::fs::write(frames.join("0003.png"), b"old").unwrap();
    let out = rptam()
        .args(ANIM)
        .arg("--out")
        .arg(dir.join("a.gif"))
        .output()
        .unwrap();
    assert_refused(&out, &["a file 0003.png", "would not overwrite"]);
    assert_eq!(entries(&frames), ["0003.png"]);

    // A symbolic link as the frames folder is not followed.
    std::fs::remove_dir_all(&frames).unwrap();
    let elsewhere = dir.join("elsewhere");
    std::fs::create_dir(&elsewhere).unwrap();
    std::os::unix::fs::symlink(&elsewhere, &frames).unwrap();
    let out = rptam()
        .args(ANIM)
        .arg("--out")
        .arg(dir.join("a.gif"))
        .output()
        .unwrap();
    assert_refused(&out, &["a-frames", "symbolic link"]);
    assert!(entries(&elsewhere).is_empty());
}

/// The folder a command runs in, named as the frames folder from inside it, is
/// refused (it held the command's own working folder).
#[test]
fn frames_never_remove_the_working_folder() {
    let dir = fresh_dir("frames-cwd");
    let inner = dir.join("cwd-frames").join("inner");
    std::fs::create_dir_all(&inner).unwrap();
    let out = rptam()
        .args(ANIM)
        .args(["--out", "../../cwd.gif"])
        .current_dir(&inner)
        .output()
        .unwrap();
    assert_refused(&out, &["cwd-frames", "a folder inner"]);
    assert!(inner.is_dir());
    assert_eq!(entries(&dir), ["cwd-frames"]);
}

/// Frames of a former run of the same count are replaced; a fresh folder holds
/// exactly the frames (the negative control of the refusals above).
#[test]
fn frames_of_a_former_run_are_replaced() {
    let dir = fresh_dir("frames-rerun");
    let frames = dir.join("a-frames");
    common::succeeded(rptam().args(ANIM).arg("--out").arg(dir.join("a.gif")));
    assert_eq!(entries(&dir), ["a-frames", "a.gif"]);
    assert_eq!(entries(&frames), ["0000.png", "0001.png", "0002.png"]);
    std::fs::write(frames.join("0001.png"), b"old").unwrap();
    std::fs::remove_file(frames.join("0002.png")).unwrap();
    common::succeeded(rptam().args(ANIM).arg("--out").arg(dir.join("a.gif")));
    assert_eq!(entries(&dir), ["a-frames", "a.gif"]);
    assert_eq!(entries(&frames), ["0000.png", "0001.png", "0002.png"]);
    let replaced = image::open(frames.join("0001.png")).unwrap();
    assert_eq!((replaced.width(), replaced.height()), (24, 16));
}

/// Starts an animation, waits until some frames are on disk, sends `signal`.
fn interrupt_animation(dir: &Path, signal: &str) -> Output {
    let child = rptam()
        .args([
            "render", "--width", "48", "--height", "32", "--frames", "2000",
        ])
        .args(["--zoom", "0:4", "--out"])
        .arg(dir.join("anim.gif"))
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let started = Instant::now();
    let frames_on_disk = || {
        std::fs::read_dir(dir)
            .unwrap()
            .filter_map(|e| e.ok())
            .filter(|e| e.path().is_dir())
            .map(|e| std::fs::read_dir(e.path()).map_or(0, |d| d.count()))
            .sum::<usize>()
    };
    while frames_on_disk() < 5 {
        assert!(
            started.elapsed() < Duration::from_secs(120),
            "no frames appeared"
        );
        std::thread::sleep(Duration::from_millis(20));
    }
    let sent = Command::new("kill")
        .args([signal, &child.id().to_string()])
        .status()
        .unwrap();
    assert!(sent.success());
    child.wait_with_output().unwrap()
}

/// Every catchable signal that would end the process cleans up the frames' folder
/// (SIGINT and SIGTERM are in tests/robustness.rs).
#[test]
fn other_signals_clean_up_an_animation() {
    for (signal, name, number) in [
        ("-HUP", "SIGHUP", 1),
        ("-QUIT", "SIGQUIT", 3),
        ("-USR1", "SIGUSR1", 10),
        ("-ALRM", "SIGALRM", 14),
    ] {
        let dir = fresh_dir(&format!("interrupt{signal}"));
        let out = interrupt_animation(&dir, signal);
        let err = stderr(&out);
        assert_eq!(out.status.code(), Some(128 + number), "{signal}: {err}");
        assert!(err.contains(&format!("interrupted by {name}")), "{err}");
        assert!(
            entries(&dir).is_empty(),
            "{signal} left {:?}",
            entries(&dir)
        );
    }
}
