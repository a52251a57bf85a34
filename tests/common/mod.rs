//! Shared test helpers: every GPU test runs under the Khronos validation layer with
//! synchronization validation, and fails on any message.

#![allow(dead_code)]

use std::path::PathBuf;

use rptam::gpu::{Context, ContextDesc};

/// A context with validation and synchronization validation on. Fails the test if
/// the layer is missing: a GPU test without validation is not a valid run.
pub fn validated_context() -> Context {
    match Context::new(&ContextDesc::validated()) {
        Ok(ctx) => ctx,
        Err(e) => panic!("cannot create a validated Vulkan context: {e}"),
    }
}

/// Asserts that the validation layer reported nothing (and clears the log).
pub fn assert_validation_clean(ctx: &Context) {
    let messages = ctx.messages().take();
    assert!(
        messages.is_empty(),
        "{} validation message(s):\n{}",
        messages.len(),
        messages.join("\n")
    );
}

/// A folder under target/ for images that tests write on failure.
pub fn artifact_dir(test: &str) -> PathBuf {
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join(test);
    std::fs::create_dir_all(&dir).expect("create the test artifact folder");
    dir
}
