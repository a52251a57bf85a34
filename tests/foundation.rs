//! The foundation: context creation, validation, the smoke triangle and the
//! atomic-OR kernel against exact CPU expectations.

mod common;

use ash::vk;
use rptam::gpu::{Context, ContextDesc};
use rptam::smoke;

#[test]
fn triangle_matches_analytic_coverage_and_color() {
    let ctx = common::validated_context();
    let (w, h) = (97, 61); // odd sizes: row pitch (256-byte aligned rows) != width * 4
    let params = smoke::default_triangle();
    let image = smoke::render_triangle(&ctx, w, h, &params).expect("render");
    common::assert_validation_clean(&ctx);
    let inside_color = params.color.map(|c| (c * 255.0).round() as u8);
    let (mut inside, mut outside) = (0, 0);
    let mut wrong = Vec::new();
    for (x, y, p) in image.enumerate_pixels() {
        let want = match smoke::triangle_coverage(&params, w, h, x, y, 0.75) {
            Some(true) => {
                inside += 1;
                inside_color
            }
            Some(false) => {
                outside += 1;
                [255; 4]
            }
            None => continue,
        };
        if p.0 != want {
            wrong.push((x, y, p.0, want));
        }
    }
    if !wrong.is_empty() {
        let dir = common::artifact_dir("triangle");
        image.save(dir.join("actual.png")).unwrap();
    }
    assert!(
        wrong.is_empty(),
        "{} wrong pixels, first: {:?}",
        wrong.len(),
        &wrong[..wrong.len().min(5)]
    );
    // The analytic triangle covers about a third of the image; both classes must be
    // well represented for the test to mean anything.
    assert!(
        inside > 1000 && outside > 1000,
        "inside {inside}, outside {outside}"
    );
}

#[test]
fn atomic_or_matches_cpu_exactly() {
    let ctx = common::validated_context();
    // Many collisions on few words, and a word count that is not a power of two.
    for (count, words) in [(1u32, 1u32), (63, 1), (5000, 7), (100_000, 1024)] {
        let values: Vec<u32> = (0..count)
            .map(|i| i.wrapping_mul(0x9E37_79B9).rotate_left(11))
            .collect();
        let gpu = smoke::run_atomic_or(&ctx, &values, words).expect("run");
        assert_eq!(
            gpu,
            smoke::atomic_or_reference(&values, words),
            "{count} values into {words} words"
        );
    }
    common::assert_validation_clean(&ctx);
}

/// Negative control: a deliberately invalid call must be caught, so the clean
/// results above are known to come from a check that can fail.
#[test]
fn validation_catches_an_invalid_call() {
    let ctx = common::validated_context();
    let info = vk::BufferCreateInfo::default()
        .size(256)
        .usage(vk::BufferUsageFlags::empty()) // VUID-VkBufferCreateInfo-usage-requiredbitmask
        .sharing_mode(vk::SharingMode::EXCLUSIVE);
    // SAFETY: deliberately invalid usage; the driver accepts it and the buffer is
    // destroyed right away without ever being bound or used.
    unsafe {
        if let Ok(buffer) = ctx.device().create_buffer(&info, None) {
            ctx.device().destroy_buffer(buffer, None);
        }
    }
    let messages = ctx.messages().take();
    assert!(
        messages
            .iter()
            .any(|m| m.contains("VUID-VkBufferCreateInfo-usage-requiredbitmask")),
        "expected the usage VUID, got {messages:?}"
    );
    // And check_validation turns messages into an error.
    // SAFETY: as above.
    unsafe {
        if let Ok(buffer) = ctx.device().create_buffer(&info, None) {
            ctx.device().destroy_buffer(buffer, None);
        }
    }
    assert!(matches!(
        ctx.check_validation(),
        Err(rptam::Error::Validation { .. })
    ));
    assert!(ctx.messages().is_empty(), "check_validation clears the log");
}

#[test]
fn unknown_device_name_is_a_clear_error() {
    let desc = ContextDesc {
        validation: true,
        device: Some("no-such-gpu-xyz".into()),
        ..ContextDesc::from_env()
    };
    let err = Context::new(&desc).err().expect("no device should match");
    let text = err.to_string();
    assert!(
        text.contains("no-such-gpu-xyz") && text.contains("llvmpipe"),
        "{text}"
    );
}

#[test]
fn device_info_names_the_driver() {
    let ctx = common::validated_context();
    let info = ctx.info();
    assert!(!info.name.is_empty());
    assert!(info.timestamp_period_ns > 0.0);
    common::assert_validation_clean(&ctx);
}
