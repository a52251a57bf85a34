//! The interactive viewer under a virtual X server: it opens a window, renders
//! frames into the swapchain validation-clean, and its screenshot shows the hatched
//! teapot. Skipped (with a message) only when Xvfb cannot be started.

mod common;

use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

struct Xvfb(Child);

impl Drop for Xvfb {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

/// Starts an X server on a free display. The tests of this file run in parallel
/// in one process: each call takes its own display numbers.
fn start_xvfb() -> Option<(Xvfb, String)> {
    static NEXT: std::sync::atomic::AtomicU32 = std::sync::atomic::AtomicU32::new(0);
    for _ in 0..20 {
        let n = NEXT.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
        let display = 60 + (std::process::id() % 200) * 8 + n;
        let socket = PathBuf::from(format!("/tmp/.X11-unix/X{display}"));
        if socket.exists() {
            continue;
        }
        let child = Command::new("Xvfb")
            .args([
                format!(":{display}"),
                "-screen".into(),
                "0".into(),
                "800x600x24".into(),
                "-nolisten".into(),
                "tcp".into(),
                // Without it the server resets when its last client leaves, and a
                // client connecting during the reset is refused: a test's second
                // viewer run after its first one closed failed that way.
                "-noreset".into(),
            ])
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .spawn()
            .ok()?;
        let mut server = Xvfb(child);
        let start = Instant::now();
        while start.elapsed() < Duration::from_secs(10) {
            // A server that exited lost the display to another one: try the next.
            if server.0.try_wait().ok().flatten().is_some() {
                break;
            }
            if socket.exists() {
                // The socket may be another server's, which ours lost to.
                std::thread::sleep(Duration::from_millis(200));
                if server.0.try_wait().ok().flatten().is_none() {
                    return Some((server, format!(":{display}")));
                }
                break;
            }
            std::thread::sleep(Duration::from_millis(50));
        }
    }
    None
}

#[test]
fn viewer_renders_the_hatched_teapot_under_xvfb() {
    let Some((_server, display)) = start_xvfb() else {
        eprintln!("SKIPPED: no X server could be started (install xvfb: scripts/setup.sh does)");
        return;
    };
    let shot = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("viewer.png");
    let _ = std::fs::remove_file(&shot);
    let out = common::succeeded(
        Command::new(env!("CARGO_BIN_EXE_rptam"))
            .args(["--validation", "view", "--width", "320", "--height", "240"])
            .args(["--frames", "6", "--screenshot"])
            .arg(&shot)
            .env("DISPLAY", &display)
            .env_remove("WAYLAND_DISPLAY"),
    );
    assert!(String::from_utf8_lossy(&out.stdout).contains("after 6 frames"));
    let img = image::open(Path::new(&shot))
        .expect("a screenshot")
        .to_rgba8();
    let dark = img.pixels().filter(|p| p.0[0] < 128).count();
    let white = img.pixels().filter(|p| p.0[0] == 255).count();
    let n = (img.width() * img.height()) as usize;
    assert!(
        dark > n / 100 && white > n / 2,
        "a hatched object on white paper ({dark} dark, {white} white of {n})"
    );
    let transitions: usize = (0..img.height())
        .map(|y| {
            (1..img.width())
                .filter(|&x| {
                    (img.get_pixel(x, y).0[0] < 128) != (img.get_pixel(x - 1, y).0[0] < 128)
                })
                .count()
        })
        .sum();
    assert!(
        transitions > 500,
        "strokes, not a flat fill ({transitions} transitions)"
    );
}

/// 100 resizes in a row, then a minimize and a restore, validation-clean, with
/// outlines (the outline surface follows the window's size); the
/// window really changed size (the viewer counts the resize events it received).
/// Dragging the orbit camera draws each moved camera's view mesh as `render`
/// does: the first frame builds it, every later one writes the moved view into
/// the buffers held (`HeldView::prepare_world`), not a rebuild; still frames
/// (no drag) draw the one there.
#[test]
fn viewer_moves_the_view_mesh_while_dragging() {
    let Some((_server, display)) = start_xvfb() else {
        eprintln!("SKIPPED: no X server could be started (install xvfb: scripts/setup.sh does)");
        return;
    };
    let run = |drag: &str| {
        let out = common::succeeded(
            Command::new(env!("CARGO_BIN_EXE_rptam"))
                .args(["--validation", "view", "--width", "160", "--height", "120"])
                .args(["--frames", "6", "--drag-test", drag])
                .env("DISPLAY", &display)
                .env_remove("WAYLAND_DISPLAY"),
        );
        String::from_utf8_lossy(&out.stdout).into_owned()
    };
    let dragged = run("20");
    assert!(
        dragged.contains("after 6 frames") && dragged.contains("view meshes: 1 built, 5 moved"),
        "{dragged}"
    );
    // Not dragged (0 pixels a frame): the camera stays, and so does its view mesh.
    let still = run("0");
    assert!(still.contains("view meshes: 1 built, 0 moved"), "{still}");
}

/// Without a window manager Xvfb does not iconify a window, so the minimize is a
/// request the viewer survives, not a real loss of the surface.
#[test]
fn viewer_survives_100_resizes_and_a_minimize_under_xvfb() {
    let Some((_server, display)) = start_xvfb() else {
        eprintln!("SKIPPED: no X server could be started (install xvfb: scripts/setup.sh does)");
        return;
    };
    let out = common::succeeded(
        Command::new(env!("CARGO_BIN_EXE_rptam"))
            .args(["--validation", "view", "--width", "160", "--height", "120"])
            .args(["--frames", "120", "--resize-test", "100"])
            // Outlined: the outline surface is made again for each new size.
            .arg("--outline")
            .env("DISPLAY", &display)
            .env_remove("WAYLAND_DISPLAY")
            .env_remove("XDG_RUNTIME_DIR"),
    );
    let (stdout, stderr) = (
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr),
    );
    // No library complains about the runtime folder: the viewer makes a private one.
    assert!(!stderr.contains("XDG_RUNTIME_DIR"), "{stderr}");
    let resizes: u32 = stdout
        .split("frames, ")
        .nth(1)
        .and_then(|s| s.split(' ').next())
        .and_then(|n| n.parse().ok())
        .unwrap_or_else(|| panic!("no resize count in {stdout:?}"));
    assert!(stdout.contains("after 120 frames"), "{stdout}");
    assert!(
        resizes >= 50,
        "only {resizes} resize events reached the viewer"
    );
}

/// The X server ends while the viewer runs (its surface and window are lost): a
/// message and exit code 1, not a panic.
#[test]
fn viewer_reports_a_lost_window_system() {
    let Some((mut server, display)) = start_xvfb() else {
        eprintln!("SKIPPED: no X server could be started (install xvfb: scripts/setup.sh does)");
        return;
    };
    let child = Command::new(env!("CARGO_BIN_EXE_rptam"))
        .args([
            "view", "--width", "160", "--height", "120", "--frames", "100000",
        ])
        .env("DISPLAY", &display)
        .env_remove("WAYLAND_DISPLAY")
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    std::thread::sleep(Duration::from_secs(4));
    let _ = server.0.kill();
    let _ = server.0.wait();
    let out = child.wait_with_output().unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{stderr}");
    assert!(
        !stderr.contains("panicked") && stderr.contains("error: "),
        "{stderr}"
    );
}

/// A frame fails as on a lost device (injected: no driver loses one on demand): the
/// viewer destroys what it made, validation-clean, and ends with the Vulkan error
/// and exit code 1, not a panic.
#[test]
fn viewer_reports_a_lost_device() {
    let Some((_server, display)) = start_xvfb() else {
        eprintln!("SKIPPED: no X server could be started (install xvfb: scripts/setup.sh does)");
        return;
    };
    let out = Command::new(env!("CARGO_BIN_EXE_rptam"))
        .args(["--validation", "view", "--width", "160", "--height", "120"])
        .args(["--frames", "100", "--lose-device-at", "3"])
        .env("DISPLAY", &display)
        .env_remove("WAYLAND_DISPLAY")
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{stderr}");
    assert!(
        stderr.contains("vkQueueSubmit2 failed")
            && stderr.contains("device has been lost")
            && stderr.contains("lost device")
            && !stderr.contains("panicked")
            && !stderr.contains("validation"),
        "{stderr}"
    );
}

/// The viewer poses an animated model (issue 25): paused at two times of its
/// "bend" animation (--time), the screenshots differ where the strip bends; an
/// unknown animation is refused.
#[test]
fn viewer_poses_an_animation_at_the_time_asked() {
    let Some((_server, display)) = start_xvfb() else {
        eprintln!("SKIPPED: no X server could be started (install xvfb: scripts/setup.sh does)");
        return;
    };
    let dir = common::artifact_dir("viewer_animation");
    let model = dir.join("rig.gltf");
    std::fs::write(
        &model,
        serde_json::to_vec(&common::rig::rig_json(|_, _| {})).unwrap(),
    )
    .unwrap();
    let shot = |time: &str| {
        let path = dir.join(format!("t{time}.png"));
        let _ = std::fs::remove_file(&path);
        common::succeeded(
            Command::new(env!("CARGO_BIN_EXE_rptam"))
                .args(["--validation", "view", "--width", "160", "--height", "120"])
                .args([
                    "--animation",
                    "bend",
                    "--time",
                    time,
                    "--frames",
                    "2",
                    "--screenshot",
                ])
                .arg(&path)
                .arg(&model)
                .env("DISPLAY", &display)
                .env_remove("WAYLAND_DISPLAY"),
        );
        image::open(&path).expect("a screenshot").to_rgba8()
    };
    let (rest, bent) = (shot("0"), shot("1"));
    let differ = rest
        .pixels()
        .zip(bent.pixels())
        .filter(|(a, b)| a.0[0].abs_diff(b.0[0]) > 64)
        .count();
    assert!(
        differ > 100,
        "only {differ} pixels differ between t 0 and t 1"
    );
    // Negative control: the same time twice gives the same picture.
    let again = shot("1");
    let same = bent
        .pixels()
        .zip(again.pixels())
        .filter(|(a, b)| a != b)
        .count();
    assert_eq!(same, 0, "t 1 twice differs in {same} pixels");
    let out = Command::new(env!("CARGO_BIN_EXE_rptam"))
        .args(["view", "--animation", "walk", "--frames", "1"])
        .arg(&model)
        .env("DISPLAY", &display)
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        !out.status.success() && stderr.contains("no animation is named or numbered"),
        "{stderr}"
    );
}

/// The viewer looks through a glTF file's cameras (issue 23, item 6): started
/// on the orthographic camera 1 (`--camera 1`) and reaching it with the `V` key
/// from the orbit camera (`V` twice: camera 0, then 1), the screenshot shows the
/// two squares where `render --camera 1` puts them (rows 30 to 89, columns 50
/// to 154 of 160x120); the orbit camera (no key: the negative control) and
/// camera 0 (one `V`: perspective, the back square narrower) put them elsewhere.
/// An index past the file's cameras is refused.
#[test]
fn viewer_switches_to_the_files_cameras() {
    let Some((_server, display)) = start_xvfb() else {
        eprintln!("SKIPPED: no X server could be started (install xvfb: scripts/setup.sh does)");
        return;
    };
    let dir = common::artifact_dir("viewer_cameras");
    let model = common::cameras::two_squares("viewer_cameras", 0.0);
    let shot = |name: &str, args: &[&str]| {
        let path = dir.join(format!("{name}.png"));
        let _ = std::fs::remove_file(&path);
        common::succeeded(
            Command::new(env!("CARGO_BIN_EXE_rptam"))
                .args(["--validation", "view", "--width", "160", "--height", "120"])
                .args(args)
                .args(["--frames", "2", "--screenshot"])
                .arg(&path)
                .arg(&model)
                .env("DISPLAY", &display)
                .env_remove("WAYLAND_DISPLAY"),
        );
        let img = image::open(&path).expect("a screenshot").to_rgba8();
        assert_eq!((img.width(), img.height()), (160, 120), "{name}");
        let inked: Vec<(u32, u32)> = img
            .enumerate_pixels()
            .filter(|(_, _, p)| p.0[0] < 250)
            .map(|(x, y, _)| (x, y))
            .collect();
        assert!(!inked.is_empty(), "{name} shows nothing");
        let (xs, ys) = (inked.iter().map(|p| p.0), inked.iter().map(|p| p.1));
        (
            ys.clone().min().unwrap(),
            ys.max().unwrap(),
            xs.clone().min().unwrap(),
            xs.max().unwrap(),
        )
    };
    let near = |(t, b, l, r): (u32, u32, u32, u32), (et, eb, el, er): (u32, u32, u32, u32)| {
        t.abs_diff(et) <= 2 && b.abs_diff(eb) <= 2 && l.abs_diff(el) <= 2 && r.abs_diff(er) <= 2
    };
    let ortho = (30, 89, 50, 154);
    let started = shot("camera1", &["--camera", "1"]);
    assert!(near(started, ortho), "--camera 1: ink in {started:?}");
    let keyed = shot("keys-vv", &["--press-keys", "vv"]);
    assert!(near(keyed, ortho), "V V: ink in {keyed:?}");
    let persp = shot("keys-v", &["--press-keys", "v"]);
    assert!(near(persp, (30, 89, 50, 117)), "V: ink in {persp:?}");
    let orbit = shot("orbit", &[]);
    assert!(
        !near(orbit, ortho) && !near(orbit, (30, 89, 50, 117)),
        "orbit: {orbit:?}"
    );
    let out = Command::new(env!("CARGO_BIN_EXE_rptam"))
        .args(["view", "--camera", "2", "--frames", "1"])
        .arg(&model)
        .env("DISPLAY", &display)
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        !out.status.success()
            && stderr.contains("invalid --camera 2: the model has 2 camera(s); expected 0 to 1"),
        "{stderr}"
    );
}
