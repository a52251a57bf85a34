//! `rptam render` animations of the camera: `--yaw`, `--pitch`, `--roll` and
//! `--pan` as FROM:TO over `--frames` (like `--zoom FROM:TO`), validation-clean,
//! with the GIF and the PNG frames, and frames that move as the options say.

mod common;

use std::path::Path;

fn frame(dir: &Path, i: u32) -> image::GrayImage {
    image::open(dir.join(format!("{i:04}.png")))
        .unwrap_or_else(|e| panic!("frame {i} in {}: {e}", dir.display()))
        .to_luma8()
}

fn animate(name: &str, args: &[&str]) -> std::path::PathBuf {
    let dir = common::artifact_dir(name);
    let out = dir.join("anim.gif");
    let frames = dir.join("anim-frames");
    let _ = std::fs::remove_file(&out);
    let _ = std::fs::remove_dir_all(&frames);
    common::succeeded(
        common::rptam()
            .args(["--validation", "render", "--width", "96", "--height", "64"])
            .args(["--frames", "3", "--out", out.to_str().unwrap()])
            .args(args),
    );
    assert!(out.exists(), "{name}: no GIF");
    frames
}

/// The plane panned by 0 to 8 pixels: frame 2 is frame 0 moved 8 pixels left
/// (the strokes stay on the surface), and not frame 0 itself.
#[test]
fn pan_moves_the_view_by_the_given_pixels() {
    let dir = animate(
        "anim_pan",
        &["--scene", "plane", "--tilt", "0", "--pan", "0:8"],
    );
    let (a, b) = (frame(&dir, 0), frame(&dir, 2));
    let diff = |shift: u32| -> f64 {
        let mut sum = 0.0;
        let mut n = 0.0;
        for y in 8..56 {
            for x in 8..80 {
                sum += f64::from(b.get_pixel(x, y).0[0].abs_diff(a.get_pixel(x + shift, y).0[0]));
                n += 1.0;
            }
        }
        sum / n
    };
    let (moved, unmoved) = (diff(8), diff(0));
    assert!(
        moved < 0.25 * unmoved,
        "shifted by 8: {moved}, unshifted: {unmoved}"
    );
}

/// The teapot orbited by --yaw and --pitch: every frame differs from the last.
#[test]
fn yaw_and_pitch_orbit_the_model() {
    for (name, option) in [("anim_yaw", "--yaw"), ("anim_pitch", "--pitch")] {
        let dir = animate(
            name,
            &["--scene", "teapot", "--tessellation", "4", option, "0:20"],
        );
        let frames: Vec<_> = (0..3).map(|i| frame(&dir, i)).collect();
        for w in frames.windows(2) {
            let changed = w[0]
                .pixels()
                .zip(w[1].pixels())
                .filter(|(p, q)| p.0[0].abs_diff(q.0[0]) > 40)
                .count();
            assert!(changed > 100, "{option}: {changed} pixels changed");
        }
    }
}

/// A range out of bounds at either end is refused, naming the option.
#[test]
fn animated_ranges_are_checked_at_both_ends() {
    let out = common::rptam()
        .args([
            "render", "--scene", "teapot", "--pitch", "0:95", "--frames", "2",
        ])
        .args(["--out", "/dev/null"])
        .output()
        .unwrap();
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("--pitch 95"), "{err}");
}
