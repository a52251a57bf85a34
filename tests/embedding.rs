//! The embedding example (examples/host_engine.rs) runs validation-clean: rptam's
//! passes recorded into a host engine's own command buffer, with the host's own
//! validation callback.

#[path = "../examples/host_engine.rs"]
mod host_engine;

#[test]
fn host_engine_example_is_validation_clean() {
    let out = std::path::PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("host_engine.png");
    let messages = host_engine::run(&out).expect("the example runs");
    assert!(
        messages.is_empty(),
        "validation messages:\n{}",
        messages.join("\n")
    );
    let img = image::open(&out).expect("a PNG").to_rgba8();
    // Hatching happened between the host's clear and its overlay.
    let dark = img.pixels().filter(|p| p.0[0] < 100).count();
    assert!(dark > 2000, "strokes are visible ({dark} dark pixels)");
}
