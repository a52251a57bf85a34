//! Completes the link of Debian 12's static shaderc.
//!
//! rptam's build script compiles its shaders with the `shaderc` crate, which links
//! `libshaderc_combined.a` when it finds one (feature `prefer-static-linking`).
//! Debian's `libshaderc-dev` ships that archive without glslang and SPIRV-Tools,
//! and `glslang-dev` and `spirv-tools` ship those as separate static archives. When
//! all of them are present in the folder shaderc-sys searches (`SHADERC_LIB_DIR`, else
//! `/usr/lib/<arch>-linux-gnu`), this adds them to the link, and the build takes
//! seconds. When they are not, it adds nothing: shaderc-sys then finds no library
//! and builds shaderc from source (cmake, ninja, python3 and a C++ compiler, about
//! ten minutes), which carries its own glslang.

use std::path::PathBuf;

/// The archives `libshaderc_combined.a` needs, in link order.
const ARCHIVES: &[&str] = &[
    "glslang",
    "MachineIndependent",
    "GenericCodeGen",
    "OSDependent",
    "OGLCompiler",
    "HLSL",
    "SPIRV",
    "SPIRV-Tools-opt",
    "SPIRV-Tools",
    "glslang-default-resource-limits",
];

fn search_dir() -> PathBuf {
    if let Ok(dir) = std::env::var("SHADERC_LIB_DIR") {
        return PathBuf::from(dir);
    }
    let arch = std::env::var("CARGO_CFG_TARGET_ARCH").unwrap_or_default();
    let arch = if arch == "x86" { "i386".to_string() } else { arch };
    PathBuf::from(format!("/usr/lib/{arch}-linux-gnu"))
}

fn main() {
    println!("cargo:rerun-if-env-changed=SHADERC_LIB_DIR");
    let dir = search_dir();
    let combined = dir.join("libshaderc_combined.a");
    println!("cargo:rerun-if-changed={}", combined.display());
    let missing: Vec<&str> = ARCHIVES
        .iter()
        .copied()
        .filter(|name| !dir.join(format!("lib{name}.a")).is_file())
        .collect();
    if !combined.is_file() || !missing.is_empty() {
        println!(
            "cargo:warning=Debian's static shaderc is incomplete in {} (install libshaderc-dev, \
             glslang-dev and spirv-tools): shaderc is built from source, about ten minutes",
            dir.display()
        );
        return;
    }
    println!("cargo:rustc-link-search=native={}", dir.display());
    for name in ARCHIVES {
        println!("cargo:rustc-link-lib=static={name}");
    }
}
