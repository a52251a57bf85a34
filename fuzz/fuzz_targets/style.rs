//! The style file parser on arbitrary text: every count, range and field is checked
//! without building seed sets; errors, never a panic, and short messages.
#![no_main]

use libfuzzer_sys::fuzz_target;
use rptam::style::StyleFile;

fuzz_target!(|data: &[u8]| {
    if let Ok(text) = std::str::from_utf8(data) {
        if let Err(e) = StyleFile::parse(text, "fuzz.json") {
            assert!(e.to_string().len() < 3000);
        }
    }
});
