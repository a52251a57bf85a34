//! The tool against hostile but realistic use (issue 15): special files as outputs,
//! sizes and values out of range, a full disk, Ctrl-C. Every failure must be a
//! clear message naming the input and what was expected, a non-zero exit, no panic,
//! and nothing left behind.

mod common;

use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

use common::{interrupt_animation, rptam};

/// A fresh, empty folder for one test.
fn fresh_dir(name: &str) -> PathBuf {
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR"))
        .join("robustness")
        .join(name);
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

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

/// Asserts a clean refusal: exit code 1 (not a signal, not clap's 2 unless
/// `clap`), no panic, and every one of `words` in the message.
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

const SMALL: [&str; 5] = ["render", "--width", "32", "--height", "24"];

#[test]
fn special_files_are_never_replaced() {
    use std::os::unix::fs::FileTypeExt as _;
    let dir = fresh_dir("special");

    // A character device is written in place and stays a device.
    common::succeeded(rptam().args(SMALL).args(["--out", "/dev/null"]));
    let meta = std::fs::symlink_metadata("/dev/null").unwrap();
    assert!(meta.file_type().is_char_device(), "/dev/null was replaced");

    // A full device fails with the OS error and stays a device (as root, it was
    // once replaced by a regular file).
    let out = rptam()
        .args(SMALL)
        .args(["--out", "/dev/full"])
        .output()
        .unwrap();
    assert_refused(&out, &["/dev/full", "No space left"]);
    let meta = std::fs::symlink_metadata("/dev/full").unwrap();
    assert!(meta.file_type().is_char_device(), "/dev/full was replaced");

    // A FIFO is refused (writing would wait for a reader) and stays a FIFO.
    let fifo = dir.join("pipe.png");
    let made = Command::new("mkfifo").arg(&fifo).status().unwrap();
    assert!(made.success());
    for args in [
        vec!["render", "--width", "8", "--height", "8", "--out"],
        vec!["seeds", "--png"],
        vec!["coverage", "--png"],
    ] {
        let out = rptam().args(&args).arg(&fifo).output().unwrap();
        assert_refused(&out, &["pipe.png", "FIFO", "expected a regular file"]);
        let kind = std::fs::symlink_metadata(&fifo).unwrap().file_type();
        assert!(kind.is_fifo(), "{args:?} replaced the FIFO");
    }
    // The viewer checks its screenshot before it opens a window.
    let out = rptam()
        .args(["view", "--frames", "1", "--screenshot"])
        .arg(&fifo)
        .env_remove("DISPLAY")
        .env_remove("WAYLAND_DISPLAY")
        .output()
        .unwrap();
    assert_refused(&out, &["--screenshot", "FIFO"]);

    // A symbolic link is written through: the link stays, its target is the PNG.
    let target = dir.join("real.png");
    std::fs::write(&target, b"old").unwrap();
    let link = dir.join("link.png");
    std::os::unix::fs::symlink("real.png", &link).unwrap();
    common::succeeded(rptam().args(SMALL).arg("--out").arg(&link));
    assert!(std::fs::symlink_metadata(&link)
        .unwrap()
        .file_type()
        .is_symlink());
    let img = image::open(&target).expect("the link's target is the PNG");
    assert_eq!((img.width(), img.height()), (32, 24));

    // A link to nothing is refused.
    let dangling = dir.join("dangling.png");
    std::os::unix::fs::symlink("missing/nothing.png", &dangling).unwrap();
    let out = rptam()
        .args(SMALL)
        .arg("--out")
        .arg(&dangling)
        .output()
        .unwrap();
    assert_refused(&out, &["dangling.png", "symbolic link to nothing"]);

    assert_eq!(
        entries(&dir),
        ["dangling.png", "link.png", "pipe.png", "real.png"]
    );
}

#[test]
fn sizes_are_checked_before_any_work() {
    let dir = fresh_dir("sizes");
    let png = dir.join("s.png");
    let cases: Vec<(Vec<&str>, Vec<&str>)> = vec![
        (
            vec!["seeds", "--png-size", "100000"],
            vec!["--png-size 100000", "64 to 8192"],
        ),
        (
            vec!["seeds", "--png-size", "0"],
            vec!["--png-size 0", "64 to 8192"],
        ),
        (
            vec!["seeds", "--layers", "100000"],
            vec!["--layers 100000", "1 to 8"],
        ),
        (
            vec!["seeds", "--candidates", "4000000000"],
            vec!["--candidates 4000000000", "1 to 64"],
        ),
        (
            vec!["coverage", "--layers", "100000"],
            vec!["--layers 100000", "1 to 8"],
        ),
        (
            vec!["render", "--width", "100000"],
            vec!["--width 100000", "1 to 16384"],
        ),
        (
            vec!["render", "--height", "0"],
            vec!["--height 0", "1 to 16384"],
        ),
        (
            vec![
                "render", "--width", "16384", "--height", "16384", "--frames", "100", "--zoom",
                "0:1",
            ],
            vec!["--frames 100 at 16384x16384", "at most"],
        ),
        (
            vec!["render", "--frames", "20000"],
            vec!["--frames 20000", "1 to 10000"],
        ),
    ];
    for (args, words) in cases {
        let started = Instant::now();
        let mut cmd = rptam();
        cmd.args(&args);
        if args[0] == "seeds" || args[0] == "coverage" {
            cmd.arg("--png").arg(&png);
        } else {
            cmd.arg("--out")
                .arg(dir.join(if args.contains(&"--frames") {
                    "a.gif"
                } else {
                    "a.png"
                }));
        }
        let out = cmd.output().unwrap();
        assert_refused(&out, &words);
        assert!(
            started.elapsed() < Duration::from_secs(20),
            "{args:?} did work first"
        );
    }
    // The viewer refuses bad window sizes before it connects to a window system.
    for (args, word) in [
        (["view", "--width", "0"], "--width 0"),
        (["view", "--width", "100000"], "--width 100000"),
        (["view", "--height", "0"], "--height 0"),
        (["view", "--frames", "0"], "--frames 0"),
    ] {
        let out = rptam()
            .args(args)
            .env_remove("DISPLAY")
            .env_remove("WAYLAND_DISPLAY")
            .output()
            .unwrap();
        assert_refused(&out, &[word, "expected"]);
    }
    assert!(entries(&dir).is_empty(), "{:?}", entries(&dir));
}

#[test]
fn non_finite_and_out_of_range_values_are_refused() {
    let dir = fresh_dir("values");
    let out_png = dir.join("v.png");
    let cases: &[(&[&str], &[&str])] = &[
        (
            &["--scene", "plane", "--tilt", "nan"],
            &["--tilt", "not a finite number"],
        ),
        (
            &["--scene", "plane", "--roll", "nan"],
            &["--roll", "not a finite number"],
        ),
        (&["--yaw", "nan"], &["--yaw", "not a finite number"]),
        (&["--yaw", "inf"], &["--yaw", "not a finite number"]),
        (&["--pitch", "nan"], &["--pitch", "not a finite number"]),
        (
            &["--scene", "plane", "--uv-scale", "nan"],
            &["--uv-scale", "not a finite number"],
        ),
        (
            &["--scene", "plane", "--uv-scale", "0"],
            &["--uv-scale 0", "expected"],
        ),
        (&["--zoom", "1000"], &["--zoom 1000", "-24 to 40"]),
        (
            &["--scene", "plane", "--zoom", "1000"],
            &["--zoom 1000", "-64 to 120"],
        ),
        (&["--zoom", "0:1000", "--frames", "2"], &["--zoom 1000"]),
        (
            &["--scene", "plane", "--zoom=-65"],
            &["--zoom -65", "-64 to 120"],
        ),
        (
            &["--scene", "plane", "--tilt", "90"],
            &["--tilt 90", "-89 to 89"],
        ),
        (&["--pitch", "100"], &["--pitch 100", "-90 to 90"]),
        (
            &["--scene", "plane", "--distance", "0"],
            &["--distance 0", "positive"],
        ),
    ];
    for (args, words) in cases {
        let out_path = if args.contains(&"--frames") {
            dir.join("v.gif")
        } else {
            out_png.clone()
        };
        let out = rptam()
            .args(["render", "--width", "16", "--height", "16"])
            .args(*args)
            .arg("--out")
            .arg(&out_path)
            .output()
            .unwrap();
        assert_refused(&out, words);
    }
    assert!(entries(&dir).is_empty(), "{:?}", entries(&dir));
}

#[test]
fn negative_angles_parse() {
    let dir = fresh_dir("negative");
    common::succeeded(
        rptam()
            .args(SMALL)
            .args([
                "--scene", "plane", "--tilt", "-30", "--roll", "-30", "--out",
            ])
            .arg(dir.join("n.png")),
    );
    common::succeeded(
        rptam()
            .args(SMALL)
            .args(["--yaw", "-30", "--pitch", "-10", "--zoom", "-1", "--out"])
            .arg(dir.join("m.png")),
    );
}

#[test]
fn output_names_must_match_the_format() {
    let dir = fresh_dir("extensions");
    for (name, frames, want) in [
        ("x.jpg", "1", ".png"),
        ("x.gif", "1", ".png"),
        ("x", "1", ".png"),
        ("x.png", "2", ".gif"),
    ] {
        let out = rptam()
            .args(SMALL)
            .args(["--frames", frames, "--out"])
            .arg(dir.join(name))
            .output()
            .unwrap();
        assert_refused(&out, &[name, want]);
    }
    for args in [
        ["seeds", "--png"],
        ["bench", "--plot"],
        ["coverage", "--png"],
    ] {
        let out = rptam()
            .args(args)
            .arg(dir.join("fig.jpg"))
            .args(if args[0] == "bench" {
                &["--sweep"][..]
            } else {
                &[][..]
            })
            .output()
            .unwrap();
        assert_refused(&out, &["fig.jpg", ".png"]);
    }
    assert!(entries(&dir).is_empty(), "{:?}", entries(&dir));
}

#[test]
fn nothing_is_silently_clamped_or_ignored() {
    let dir = fresh_dir("ignored");
    let png = dir.join("a.png");
    let style = dir.join("style.json");
    std::fs::write(
        &style,
        r#"{"density": 1.0, "light_dir": [0, 0, 0],
            "layers": [{"seeds": 16, "angle_deg": 45, "stroke_px": [30, 3], "tone_range": [0.0, 1.0]}]}"#,
    )
    .unwrap();
    let good_style = concat!(env!("CARGO_MANIFEST_DIR"), "/styles/cross-hatch.json");
    let p = png.to_str().unwrap();
    let s = style.to_str().unwrap();
    let cases: Vec<(Vec<&str>, Vec<&str>)> = vec![
        (
            vec!["render", "--repeat", "0", "--out", p],
            vec!["--repeat 0", "1 to"],
        ),
        (
            vec!["bench", "--frames", "0"],
            vec!["--frames 0", "1 to 1000"],
        ),
        (
            vec!["coverage", "--repeat", "0"],
            vec!["--repeat 0", "1 to 1000"],
        ),
        (
            vec![
                "render",
                "--frames",
                "3",
                "--reference",
                "r.png",
                "--out",
                "a.gif",
            ],
            vec!["--reference"],
        ),
        (
            vec!["render", "--out", p, "--reference", p],
            vec!["--out and --reference", "a.png"],
        ),
        (
            vec!["render", "--style", good_style, "--seeds", "16", "--out", p],
            vec!["--seeds and --layers", "--style"],
        ),
        (
            vec!["render", "--style", good_style, "--layers", "2", "--out", p],
            vec!["--seeds and --layers", "--style"],
        ),
        (
            vec!["render", "--style", s, "--out", p],
            vec!["style.json", "light_dir", "non-zero"],
        ),
        (
            vec!["view", "--screenshot", p],
            vec!["--screenshot", "--frames"],
        ),
    ];
    for (args, words) in cases {
        let out = rptam()
            .args(&args)
            .current_dir(&dir)
            .env_remove("DISPLAY")
            .env_remove("WAYLAND_DISPLAY")
            .output()
            .unwrap();
        assert_refused(&out, &words);
    }
    let out = rptam()
        .args(["selftest"])
        .env("RPTAM_VALIDATION", "yes")
        .output()
        .unwrap();
    assert_refused(
        &out,
        &["RPTAM_VALIDATION", "\"yes\"", "expected 1 (on) or 0 (off)"],
    );
    assert_eq!(entries(&dir), ["style.json"]);
}

#[test]
fn messages_say_what_is_wrong() {
    let dir = fresh_dir("messages");
    // An empty driver manifest is not "no driver installed".
    let icd = dir.join("empty-icd.json");
    std::fs::write(&icd, "").unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_rptam"))
        .arg("selftest")
        .env("VK_ICD_FILENAMES", &icd)
        .env("VK_DRIVER_FILES", &icd)
        .output()
        .unwrap();
    assert_refused(&out, &["empty-icd.json", "valid ICD manifest"]);

    // A legal 254-byte file name works (the temporary name is short).
    let name = format!("{}.png", "n".repeat(250));
    common::succeeded(rptam().args(SMALL).arg("--out").arg(dir.join(&name)));

    // A mesh without primitives is not "no meshes".
    let gltf = dir.join("no-primitives.gltf");
    std::fs::write(
        &gltf,
        r#"{"asset":{"version":"2.0"},"scene":0,"scenes":[{"nodes":[0]}],"nodes":[{"mesh":0}],"meshes":[{"primitives":[]}]}"#,
    )
    .unwrap();
    let out = rptam()
        .args(SMALL)
        .arg("--model")
        .arg(&gltf)
        .arg("--out")
        .arg(dir.join("m.png"))
        .output()
        .unwrap();
    assert_refused(&out, &["no-primitives.gltf", "no primitive to draw"]);

    // A missing output folder is an error for an animation as for a still.
    for (frames, name) in [("1", "a.png"), ("2", "a.gif")] {
        let out = rptam()
            .args(SMALL)
            .args(["--frames", frames, "--zoom", "0:1", "--out"])
            .arg(dir.join("missing").join(name))
            .output()
            .unwrap();
        assert_refused(&out, &["missing", "does not exist"]);
    }
    let mut want = vec![name, "empty-icd.json".into(), "no-primitives.gltf".into()];
    want.sort();
    assert_eq!(entries(&dir), want);
}

/// A tmpfs of `size`, unmounted on drop; `None` where mounting is not allowed.
struct Tmpfs(PathBuf);

impl Tmpfs {
    fn mount(dir: &Path, size: &str) -> Option<Self> {
        let ok = Command::new("mount")
            .args(["-t", "tmpfs", "-o", &format!("size={size}"), "tmpfs"])
            .arg(dir)
            .stderr(Stdio::null())
            .status()
            .is_ok_and(|s| s.success());
        ok.then(|| Tmpfs(dir.to_path_buf()))
    }
}

impl Drop for Tmpfs {
    fn drop(&mut self) {
        let _ = Command::new("umount").arg(&self.0).status();
    }
}

/// Bytes of the files under `dir`, each rounded up to 4 KiB pages (tmpfs).
fn tmpfs_bytes(dir: &Path) -> u64 {
    std::fs::read_dir(dir)
        .unwrap()
        .map(|e| {
            let e = e.unwrap();
            let meta = e.metadata().unwrap();
            if meta.is_dir() {
                tmpfs_bytes(&e.path()) + 4096
            } else {
                meta.len().div_ceil(4096) * 4096
            }
        })
        .sum()
}

#[test]
fn a_full_disk_leaves_nothing_behind() {
    let dir = fresh_dir("disk-full");
    let (dry, still, anim) = (dir.join("dry"), dir.join("still"), dir.join("anim"));
    for d in [&dry, &still, &anim] {
        std::fs::create_dir_all(d).unwrap();
    }
    // The outputs' sizes, from a dry run on the real disk: the disks below are
    // sized from them, so the test holds whatever the images compress to.
    let still_args = ["render", "--width", "512", "--height", "512", "--out"];
    let anim_args = [
        "render", "--width", "160", "--height", "120", "--frames", "6", "--zoom", "0:2", "--out",
    ];
    assert!(rptam()
        .args(still_args)
        .arg(dry.join("big.png"))
        .status()
        .unwrap()
        .success());
    let still_size = tmpfs_bytes(&dry);
    std::fs::remove_dir_all(&dry).unwrap();
    std::fs::create_dir_all(&dry).unwrap();
    assert!(rptam()
        .args(anim_args)
        .arg(dry.join("anim.gif"))
        .status()
        .unwrap()
        .success());
    let gif_size = std::fs::metadata(dry.join("anim.gif"))
        .unwrap()
        .len()
        .div_ceil(4096)
        * 4096;
    let frames_size = tmpfs_bytes(&dry) - gif_size;
    // A still larger than the disk (half its size).
    let Some(fs) = Tmpfs::mount(&still, &format!("{}k", still_size / 2048)) else {
        eprintln!("SKIPPED: cannot mount a tmpfs (needs root)");
        return;
    };
    let out = rptam()
        .args(still_args)
        .arg(still.join("big.png"))
        .output()
        .unwrap();
    assert_refused(&out, &["big.png", "No space left"]);
    assert!(entries(&still).is_empty(), "{:?}", entries(&still));
    drop(fs);
    // An animation whose frames fit but whose GIF does not (the disk holds the
    // frames and half the GIF): the GIF fails before the frames folder is put in
    // place.
    let size = (frames_size + gif_size / 2) / 1024;
    let _fs = Tmpfs::mount(&anim, &format!("{size}k")).expect("mounted once already");
    let out = rptam()
        .args(anim_args)
        .arg(anim.join("anim.gif"))
        .output()
        .unwrap();
    assert_refused(&out, &["anim.gif", "No space left"]);
    assert!(entries(&anim).is_empty(), "{:?}", entries(&anim));
}

#[test]
fn ctrl_c_and_sigterm_clean_up_an_animation() {
    for (signal, code) in [("-INT", 130), ("-TERM", 143)] {
        let dir = fresh_dir(&format!("interrupt{signal}"));
        let out = interrupt_animation(&dir, signal);
        let err = stderr(&out);
        assert_eq!(out.status.code(), Some(code), "{err}");
        assert!(
            err.contains("interrupted") && !err.contains("panicked"),
            "{err}"
        );
        assert!(
            entries(&dir).is_empty(),
            "{signal} left {:?}",
            entries(&dir)
        );
    }
}

#[test]
fn ctrl_c_ends_bench_and_seeds_with_130_and_no_output() {
    for args in [
        &["bench", "--json", "out.json"][..],
        &[
            "seeds",
            "--seeds",
            "1024",
            "--layers",
            "8",
            "--candidates",
            "64",
            "--json",
            "out.json",
        ],
    ] {
        let dir = fresh_dir(&format!("interrupt-{}", args[0]));
        let child = rptam()
            .args(args)
            .current_dir(&dir)
            .stdout(Stdio::null())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap();
        std::thread::sleep(Duration::from_millis(1500));
        let sent = Command::new("kill")
            .args(["-INT", &child.id().to_string()])
            .status()
            .unwrap();
        assert!(sent.success());
        let out = child.wait_with_output().unwrap();
        assert_eq!(out.status.code(), Some(130), "{args:?}: {}", stderr(&out));
        assert!(
            entries(&dir).is_empty(),
            "{args:?} left {:?}",
            entries(&dir)
        );
    }
}

/// Zoomed out, the plane quad (64 camera distances wide) was built for the
/// unzoomed camera: its edge showed as white paper. It matches the f64 reference.
#[test]
fn zoomed_out_plane_fills_the_view() {
    let dir = fresh_dir("zoom-out");
    let out = common::succeeded(
        rptam()
            .args([
                "render", "--scene", "plane", "--width", "64", "--height", "48",
            ])
            .args(["--seeds", "16", "--lod", "analytic", "--zoom=-8", "--json"])
            .arg("--out")
            .arg(dir.join("gpu.png"))
            .arg("--reference")
            .arg(dir.join("ref.png")),
    );
    let report: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let within = report["reference"]["within_2"].as_f64().unwrap();
    assert!(within >= 0.999, "{}", report["reference"]);
}
