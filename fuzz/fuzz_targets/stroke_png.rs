//! The stroke PNG loader on arbitrary bytes: errors, never a panic; a loaded stroke
//! has the stroke size and ink in [0, 1].
#![no_main]

use libfuzzer_sys::fuzz_target;
use rptam::stroke::{StrokeTexture, STROKE_SIZE};

fuzz_target!(|data: &[u8]| {
    if let Ok(stroke) = StrokeTexture::from_png_bytes("fuzz.png", data) {
        let level = &stroke.levels[0];
        assert_eq!([level.width, level.height], STROKE_SIZE);
        assert!(level.ink.iter().all(|x| (0.0..=1.0).contains(x)));
    }
});
