//! Every scene's default `render --reference` meets the comparison's stated
//! tolerance (99.9% of the compared pixels within 2/255, mean at most 0.5/255):
//! the reference follows `--lod` (default: derivatives) on the plane as on models.
//! Small images (160 x 120) and the tool's other defaults.

mod common;

use std::path::Path;

/// Runs `render` with `args` at 160 x 120 into `dir`, writing `out` and the
/// reference `reference`; returns the JSON report.
fn render(dir: &Path, args: &[&str], out: &str, reference: &str) -> serde_json::Value {
    let output = common::succeeded(
        common::rptam()
            .args(["render", "--width", "160", "--height", "120", "--json"])
            .args(args)
            .arg("--out")
            .arg(dir.join(out))
            .arg("--reference")
            .arg(dir.join(reference)),
    );
    serde_json::from_slice(&output.stdout).expect("render --json prints JSON")
}

fn assert_meets_tolerance(label: &str, report: &serde_json::Value) {
    let cmp = &report["reference"];
    assert_eq!(report["lod"], "derivatives", "{label}: the default LOD");
    let (within, mean, pixels) = (
        cmp["within_2"].as_f64().unwrap(),
        cmp["mean_abs"].as_f64().unwrap(),
        cmp["pixels"].as_u64().unwrap(),
    );
    println!("{label}: {cmp}");
    assert!(
        pixels >= 160 * 120 / 10,
        "{label}: {pixels} pixels compared"
    );
    assert!(within >= 0.999 && mean <= 0.5, "{label}: {cmp}");
}

#[test]
fn plane_default_reference_meets_its_tolerance() {
    let dir = common::artifact_dir("default_reference_plane");
    let report = render(&dir, &["--scene", "plane"], "gpu.png", "reference.png");
    assert_meets_tolerance("plane", &report);
    // Negative control: the analytic reference (what the plane's reference was)
    // against the default GPU image (derivatives) is outside the tolerance.
    render(
        &dir,
        &["--scene", "plane", "--lod", "analytic"],
        "gpu-analytic.png",
        "reference-analytic.png",
    );
    let gpu = image::open(dir.join("gpu.png")).unwrap().to_luma8();
    let analytic = image::open(dir.join("reference-analytic.png"))
        .unwrap()
        .to_luma8();
    let close = gpu
        .pixels()
        .zip(analytic.pixels())
        .filter(|(a, b)| a.0[0].abs_diff(b.0[0]) <= 2)
        .count() as f64
        / f64::from(160 * 120);
    println!("derivative GPU image vs analytic reference: {close} within 2/255");
    assert!(close < 0.999, "{close}");
}

#[test]
fn teapot_default_reference_meets_its_tolerance() {
    let dir = common::artifact_dir("default_reference_teapot");
    let report = render(&dir, &[], "gpu.png", "reference.png");
    assert_meets_tolerance("teapot", &report);
}

#[test]
fn gltf_default_reference_meets_its_tolerance() {
    let dir = common::artifact_dir("default_reference_duck");
    let duck = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/Duck.gltf");
    let report = render(
        &dir,
        &["--model", duck.to_str().unwrap()],
        "gpu.png",
        "reference.png",
    );
    assert_meets_tolerance("duck", &report);
}
