//! The command-line tool: exit codes, messages and outputs.

mod common;

use std::process::Command;

use common::rptam;

#[test]
fn selftest_passes_validation_clean() {
    let out = common::succeeded(rptam().args(["selftest", "--json"]));
    let doc: serde_json::Value = serde_json::from_slice(&out.stdout).expect("JSON on stdout");
    assert_eq!(doc["triangle_wrong_pixels"], 0);
    assert_eq!(doc["atomic_or_wrong_words"], 0);
}

#[test]
fn unknown_device_exits_nonzero_with_message() {
    let out = rptam()
        .args(["--device", "no-such-gpu-xyz", "selftest"])
        .output()
        .unwrap();
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("no-such-gpu-xyz") && !err.contains("panicked"),
        "{err}"
    );
}

#[test]
fn render_writes_a_png_and_refuses_unwritable_paths() {
    let dir = std::path::PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("cli-render");
    std::fs::create_dir_all(&dir).unwrap();
    let png = dir.join("out.png");
    let _ = std::fs::remove_file(&png);
    common::succeeded(
        rptam()
            .args(["render", "--width", "64", "--height", "32", "--out"])
            .arg(&png),
    );
    let img = image::open(&png).expect("a readable PNG");
    assert_eq!((img.width(), img.height()), (64, 32));

    let bad = dir.join("no-such-dir").join("out.png");
    let out = rptam()
        .args(["render", "--width", "8", "--height", "8", "--out"])
        .arg(&bad)
        .output()
        .unwrap();
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("no-such-dir") && !err.contains("panicked"),
        "{err}"
    );
    assert!(!bad.exists());
}

#[test]
fn readme_and_ci_run_the_same_test_command() {
    let readme =
        std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/README.md")).unwrap();
    let ci = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/.ci/run")).unwrap();
    let command = ci
        .lines()
        .find(|l| l.contains("cargo test"))
        .expect(".ci/run runs cargo test")
        .trim();
    assert!(
        readme.contains(command),
        "README must show the test command of .ci/run: {command}"
    );
}

#[test]
fn missing_driver_says_what_to_install() {
    let out = Command::new(env!("CARGO_BIN_EXE_rptam"))
        .arg("selftest")
        .env("VK_ICD_FILENAMES", "/nonexistent-icd.json")
        .env("VK_DRIVER_FILES", "/nonexistent-icd.json")
        .output()
        .unwrap();
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("mesa-vulkan-drivers") && !err.contains("panicked"),
        "{err}"
    );
}

/// The tone options of `render` reach the image: each of them changes it.
#[test]
fn tone_options_change_the_render() {
    let dir = std::path::PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("cli-tone");
    std::fs::create_dir_all(&dir).unwrap();
    let render = |name: &str, extra: &[&str]| {
        let png = dir.join(format!("{name}.png"));
        common::succeeded(
            rptam()
                .args(["render", "--width", "96", "--height", "72"])
                .args(extra)
                .arg("--out")
                .arg(&png),
        );
        image::open(&png).unwrap().to_luma8().into_raw()
    };
    let default = render("default", &[]);
    for (name, extra) in [
        ("raw", &["--tone-curve", "raw"][..]),
        ("no-highlight", &["--specular", "0"][..]),
        ("interleave-all", &["--interleave", "1"][..]),
    ] {
        assert_ne!(render(name, extra), default, "{name} changes nothing");
    }
    // The sparse preset's fill shades its dark side; without it the side is lighter.
    let sparse = render("sparse", &["--preset", "sparse"]);
    let unfilled = render("sparse-no-fill", &["--preset", "sparse", "--fill", "false"]);
    let ink = |img: &[u8]| img.iter().map(|&v| 255.0 - f64::from(v)).sum::<f64>();
    assert!(ink(&sparse) > ink(&unfilled), "the fill adds ink");
}
