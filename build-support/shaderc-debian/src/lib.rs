//! Build-time helper of rptam: nothing to call. Its build script adds Debian's
//! static glslang and SPIRV-Tools archives to the link of whatever depends on it
//! (rptam's build script), which completes Debian's `libshaderc_combined.a`. See
//! `build.rs` beside this file.
