//! Compiles the shaders of the shader table ([`MODULES`]) to SPIR-V with shaderc.
//!
//! - `#include "x.glsl"` resolves from `shaders/include/`. Two includes are
//!   generated here: `interface.glsl` from `src/gpu/layout/defs.rs` (binding numbers,
//!   workgroup sizes, GPU structs) and `pass.glsl` from `src/gpu/layout/passes.rs` (the
//!   declarations of the bindings and push constants of the module's pass, for the
//!   module's stage). Both files are compiled into the library too, so the Rust and
//!   GLSL sides cannot disagree; a shader that writes a `binding =` itself fails
//!   the build. A third, `varyings.glsl`, declares what the raster passes' vertex
//!   shader hands their fragment shaders (`shader_varyings!` in defs.rs), as
//!   outputs or inputs by the module's stage, numbered in declaration order.
//! - One source file can make several modules (variants): each table row names its
//!   source, its pass and its macro definitions. Every file in `shaders/` must
//!   appear in the table.
//! - Every entry and include file gets its own `cargo:rerun-if-changed` (no globs).
//! - Warnings are errors; failures are reported as `path:line: message`.
//! - Output goes only to `OUT_DIR`: `shaders.rs` holds each module as a `&[u32]`
//!   literal, so the words are aligned by construction (never a cast byte slice).

// Linked only for its build script, which completes the link of Debian's static shaderc.
use shaderc_debian as _;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// One compiled module: a row of the shader table.
struct Module {
    /// The Rust constant in `rptam::shaders`.
    name: &'static str,
    /// Source file in `shaders/`.
    source: &'static str,
    /// Passes whose declarations it is compiled against. A module shared by several
    /// passes (the vertex shader of every raster pass) needs the same declarations
    /// for its stage in each; the build checks that.
    passes: &'static [&'static str],
    /// Macro definitions.
    defines: &'static [(&'static str, &'static str)],
}

/// The shader table.
const MODULES: &[Module] = &[
    Module {
        name: "SMOKE_TRIANGLE_VERT",
        source: "smoke_triangle.vert",
        passes: &["SMOKE_TRIANGLE"],
        defines: &[],
    },
    Module {
        name: "SMOKE_TRIANGLE_FRAG",
        source: "smoke_triangle.frag",
        passes: &["SMOKE_TRIANGLE"],
        defines: &[],
    },
    Module {
        name: "SMOKE_OR_COMP",
        source: "smoke_or.comp",
        passes: &["SMOKE_OR"],
        defines: &[],
    },
    Module {
        name: "SEED_CHECK_COMP",
        source: "seed_check.comp",
        passes: &["SEED_CHECK"],
        defines: &[],
    },
    Module {
        name: "COVERAGE_BUILD_COMP",
        source: "coverage_build.comp",
        passes: &["COVERAGE_BUILD"],
        defines: &[],
    },
    Module {
        name: "COVERAGE_COMPACT_COMP",
        source: "coverage_compact.comp",
        passes: &["COVERAGE_COMPACT"],
        defines: &[],
    },
    Module {
        name: "HATCH_VERT",
        source: "hatch.vert",
        passes: &[
            "HATCH_BRUTE",
            "HATCH_COVERAGE",
            "HATCH_BRUTE_OUTLINED",
            "HATCH_COVERAGE_OUTLINED",
            "HATCH_PAPER",
            "BASELINE_FLOOR",
            "BASELINE_TAM",
            "BASELINE_DST",
        ],
        defines: &[("TANGENT_SIGNED", "0")],
    },
    Module {
        name: "HATCH_SIGNED_VERT",
        source: "hatch.vert",
        passes: &[
            "HATCH_BRUTE",
            "HATCH_COVERAGE",
            "HATCH_BRUTE_OUTLINED",
            "HATCH_COVERAGE_OUTLINED",
            "HATCH_PAPER",
        ],
        defines: &[("TANGENT_SIGNED", "1")],
    },
    Module {
        name: "HATCH_BRUTE_FRAG",
        source: "hatch.frag",
        passes: &["HATCH_BRUTE"],
        defines: &[
            ("HATCH_COVERAGE", "0"),
            ("HATCH_OUTLINE", "0"),
            ("TANGENT_SIGNED", "0"),
        ],
    },
    Module {
        name: "HATCH_BRUTE_SIGNED_FRAG",
        source: "hatch.frag",
        passes: &["HATCH_BRUTE"],
        defines: &[
            ("HATCH_COVERAGE", "0"),
            ("HATCH_OUTLINE", "0"),
            ("TANGENT_SIGNED", "1"),
        ],
    },
    Module {
        name: "HATCH_COVERAGE_FRAG",
        source: "hatch.frag",
        passes: &["HATCH_COVERAGE"],
        defines: &[
            ("HATCH_COVERAGE", "1"),
            ("HATCH_OUTLINE", "0"),
            ("TANGENT_SIGNED", "0"),
        ],
    },
    Module {
        name: "HATCH_COVERAGE_SIGNED_FRAG",
        source: "hatch.frag",
        passes: &["HATCH_COVERAGE"],
        defines: &[
            ("HATCH_COVERAGE", "1"),
            ("HATCH_OUTLINE", "0"),
            ("TANGENT_SIGNED", "1"),
        ],
    },
    Module {
        name: "HATCH_BRUTE_OUTLINED_FRAG",
        source: "hatch.frag",
        passes: &["HATCH_BRUTE_OUTLINED"],
        defines: &[
            ("HATCH_COVERAGE", "0"),
            ("HATCH_OUTLINE", "1"),
            ("TANGENT_SIGNED", "0"),
        ],
    },
    Module {
        name: "HATCH_BRUTE_OUTLINED_SIGNED_FRAG",
        source: "hatch.frag",
        passes: &["HATCH_BRUTE_OUTLINED"],
        defines: &[
            ("HATCH_COVERAGE", "0"),
            ("HATCH_OUTLINE", "1"),
            ("TANGENT_SIGNED", "1"),
        ],
    },
    Module {
        name: "HATCH_COVERAGE_OUTLINED_FRAG",
        source: "hatch.frag",
        passes: &["HATCH_COVERAGE_OUTLINED"],
        defines: &[
            ("HATCH_COVERAGE", "1"),
            ("HATCH_OUTLINE", "1"),
            ("TANGENT_SIGNED", "0"),
        ],
    },
    Module {
        name: "HATCH_COVERAGE_OUTLINED_SIGNED_FRAG",
        source: "hatch.frag",
        passes: &["HATCH_COVERAGE_OUTLINED"],
        defines: &[
            ("HATCH_COVERAGE", "1"),
            ("HATCH_OUTLINE", "1"),
            ("TANGENT_SIGNED", "1"),
        ],
    },
    Module {
        name: "OUTLINE_VERT",
        source: "outline.vert",
        passes: &["OUTLINE"],
        defines: &[],
    },
    Module {
        name: "OUTLINE_R1_FRAG",
        source: "outline.frag",
        passes: &["OUTLINE"],
        defines: &[("OUTLINE_REACH", "1")],
    },
    Module {
        name: "OUTLINE_R2_FRAG",
        source: "outline.frag",
        passes: &["OUTLINE"],
        defines: &[("OUTLINE_REACH", "2")],
    },
    Module {
        name: "OUTLINE_WIDE_FRAG",
        source: "outline.frag",
        passes: &["OUTLINE"],
        defines: &[("OUTLINE_REACH", "0")],
    },
    Module {
        name: "HATCH_PAPER_FRAG",
        source: "baseline_floor.frag",
        passes: &["HATCH_PAPER"],
        defines: &[("FLOOR_TONE", "1.0")],
    },
    Module {
        name: "BASELINE_FLOOR_FRAG",
        source: "baseline_floor.frag",
        passes: &["BASELINE_FLOOR"],
        defines: &[("FLOOR_TONE", "0.5")],
    },
    Module {
        name: "BASELINE_TAM_FRAG",
        source: "baseline_tam.frag",
        passes: &["BASELINE_TAM"],
        defines: &[],
    },
    Module {
        name: "BASELINE_DST_FRAG",
        source: "baseline_dst.frag",
        passes: &["BASELINE_DST"],
        defines: &[],
    },
];

// The build-script half of the interface macros: they turn the definitions into
// GLSL text instead of Rust items (the library half is in src/gpu/layout/mod.rs).
macro_rules! shader_constants {
    ($( $(#[$meta:meta])* $name:ident = $value:expr; )*) => {
        const SHADER_CONSTANTS: &[(&str, u32)] = &[ $( (stringify!($name), $value) ),* ];
        // The binding numbers the pass declarations name (the rest go to GLSL only).
        $( #[allow(dead_code)] const $name: u32 = $value; )*
    };
}

macro_rules! shader_enums {
    ($( $(#[$meta:meta])* enum $name:ident $what:literal {
        $( $(#[$vmeta:meta])* $variant:ident = $value:literal => $text:literal ),* $(,)?
    } )*) => {
        /// (enum, [(variant, value)]) of every shader enum.
        const SHADER_ENUMS: &[(&str, &[(&str, u32)])] = &[
            $( (stringify!($name), &[ $( (stringify!($variant), $value) ),* ]) ),*
        ];
    };
}

/// `LodMode` -> `LOD_MODE`.
fn screaming_snake(name: &str) -> String {
    let mut out = String::new();
    for (i, c) in name.chars().enumerate() {
        if c.is_uppercase() && i > 0 {
            out.push('_');
        }
        out.push(c.to_ascii_uppercase());
    }
    out
}

macro_rules! gpu_structs {
    ($( $(#[$meta:meta])* struct $name:ident { $( $(#[$fmeta:meta])* $field:ident : $ty:ident ),* $(,)? } )*) => {
        const GPU_STRUCTS: &[(&str, &[(&str, &str)])] = &[
            $( (stringify!($name), &[ $( (stringify!($ty), stringify!($field)) ),* ]) ),*
        ];
    };
}

macro_rules! shader_varyings {
    ($( $(#[$meta:meta])* $interpolation:ident $name:ident : $ty:ident ; )*) => {
        /// (interpolation qualifier, name, GLSL type) of every varying, in location order.
        const SHADER_VARYINGS: &[(&str, &str, &str)] = &[
            $( (stringify!($interpolation), stringify!($name), stringify!($ty)) ),*
        ];
    };
}

include!("src/gpu/layout/defs.rs");

/// The varyings' declarations seen from `stage`: outputs of a vertex shader, inputs
/// of a fragment shader, numbered in declaration order.
fn varying_declarations(stage: Stages) -> String {
    let (direction, prefix) = if stage == VERTEX {
        ("out", "out")
    } else {
        ("in", "in")
    };
    let mut glsl =
        String::from("// Generated by build.rs from src/gpu/layout/defs.rs (shader_varyings!).\n");
    for (location, (interpolation, name, ty)) in SHADER_VARYINGS.iter().enumerate() {
        let _ = writeln!(
            glsl,
            "layout(location = {location}) {interpolation} {direction} {ty} {prefix}_{name};"
        );
    }
    glsl
}

/// The pass declaration's vocabulary and interpreter, the library's
/// `gpu::layout::decl` (some of it only the library uses).
#[macro_use]
#[allow(dead_code)]
mod decl {
    include!("src/gpu/layout/decl.rs");
}
use decl::{PassInterface, PassKind, ResourceKind, Stages, Usage, COMPUTE, FRAGMENT, VERTEX};

/// Every pass's declaration, as the library's `gpu::layout::passes`.
mod passes {
    use super::decl::*;
    use super::*;

    /// The build script has the push constant structs by name only (the size
    /// is the library's concern).
    macro_rules! push_bytes {
        ($ty:ident) => {
            0
        };
    }

    include!("src/gpu/layout/passes.rs");
}

/// The stages a pass's shaders run in.
fn pass_stages(pass: &PassInterface) -> Stages {
    match pass.kind {
        PassKind::Compute => COMPUTE,
        PassKind::Raster => decl::VERTEX_FRAGMENT,
    }
}

/// The GLSL declarations of pass `name` seen from `stage`.
fn pass_declarations(name: &str, pass: &PassInterface, stage: Stages) -> String {
    let mut glsl = format!(
        "// Generated by build.rs from src/gpu/layout/passes.rs: pass {name}.\n\
         #include \"interface.glsl\"\n"
    );
    if let Some(push) = pass.push {
        let _ = writeln!(
            glsl,
            "layout(push_constant, std430) uniform Push {{ {} {}; }};",
            push.ty, push.var
        );
    }
    for r in pass.resources {
        let Some(binding) = r.binding else { continue };
        let (name, decl) = (r.name, r.glsl);
        match r.kind {
            ResourceKind::Storage(stages, usage) if stages.contains(stage) => {
                let qualifier = match usage {
                    Usage::Read => "readonly ",
                    Usage::Write => "writeonly ",
                    Usage::ReadWrite => "",
                };
                let _ = writeln!(
                    glsl,
                    "layout(std430, binding = {binding}) {qualifier}buffer Block_{name} {{ {decl}; }};"
                );
            }
            ResourceKind::Sampled(stages) | ResourceKind::Texel(stages)
                if stages.contains(stage) =>
            {
                let _ = writeln!(glsl, "layout(binding = {binding}) uniform {decl};");
            }
            ResourceKind::Uniform(stages) if stages.contains(stage) => {
                let _ = writeln!(
                    glsl,
                    "layout(std140, binding = {binding}) uniform Block_{name} {{ {decl}; }};"
                );
            }
            _ => {}
        }
    }
    glsl
}

fn generated_interface() -> String {
    let mut glsl = String::from(
        "// Generated by build.rs from src/gpu/layout/defs.rs. Do not edit.\n\
         #ifndef RPTAM_INTERFACE_GLSL\n#define RPTAM_INTERFACE_GLSL\n\n",
    );
    for (name, value) in SHADER_CONSTANTS {
        let _ = writeln!(glsl, "#define {name} {value}u");
    }
    for (name, variants) in SHADER_ENUMS {
        for (variant, value) in variants.iter() {
            let _ = writeln!(
                glsl,
                "#define {}_{} {value}u",
                screaming_snake(name),
                screaming_snake(variant)
            );
        }
    }
    for (name, fields) in GPU_STRUCTS {
        let _ = writeln!(glsl, "\nstruct {name} {{");
        for (ty, field) in fields.iter() {
            let _ = writeln!(glsl, "    {ty} {field};");
        }
        glsl.push_str("};\n");
    }
    glsl.push_str("\n#endif\n");
    glsl
}

fn shader_kind(path: &Path) -> Option<shaderc::ShaderKind> {
    match path.extension()?.to_str()? {
        "comp" => Some(shaderc::ShaderKind::Compute),
        "vert" => Some(shaderc::ShaderKind::Vertex),
        "frag" => Some(shaderc::ShaderKind::Fragment),
        _ => None,
    }
}

/// shaderc prints `file:line: error: message` with bare file names; rewrite the
/// file as a path from the crate root so a person (or an editor) can open it.
fn format_errors(text: &str) -> String {
    text.lines()
        .map(|line| match line.split_once(':') {
            Some((file, rest)) if file.ends_with(".glsl") => {
                format!("shaders/include/{file}:{rest}")
            }
            Some((file, rest)) if shader_kind(Path::new(file)).is_some() => {
                format!("shaders/{file}:{rest}")
            }
            _ => line.to_string(),
        })
        .collect::<Vec<_>>()
        .join("\n")
}

fn stage_of(path: &Path) -> Stages {
    match path.extension().and_then(|e| e.to_str()) {
        Some("comp") => COMPUTE,
        Some("vert") => VERTEX,
        _ => FRAGMENT,
    }
}

/// Fails if a shader declares a binding or push constants itself: those come only
/// from the generated `pass.glsl`.
fn check_no_hand_written_bindings(path: &Path, source: &str) -> Result<(), String> {
    for (i, line) in source.lines().enumerate() {
        let code = line.split("//").next().unwrap_or("").replace(' ', "");
        if code.contains("binding=") || code.contains("push_constant") {
            return Err(format!(
                "{}:{}: bindings and push constants are declared in src/gpu/layout/passes.rs \
                 (the shader gets them from #include \"pass.glsl\")",
                path.display(),
                i + 1
            ));
        }
    }
    Ok(())
}

fn main() {
    let root = PathBuf::from(std::env::var("CARGO_MANIFEST_DIR").unwrap());
    let out_dir = PathBuf::from(std::env::var("OUT_DIR").unwrap());
    let shader_dir = root.join("shaders");
    let include_dir = shader_dir.join("include");
    println!("cargo:rerun-if-changed=src/gpu/layout/defs.rs");
    println!("cargo:rerun-if-changed=src/gpu/layout/passes.rs");
    println!("cargo:rerun-if-changed=src/gpu/layout/decl.rs");
    println!("cargo:rerun-if-changed=shaders");
    println!("cargo:rerun-if-changed=shaders/include");

    let interface = generated_interface();
    let passes = passes::ALL_PASSES;
    let mut failures = Vec::new();

    let mut entries: Vec<PathBuf> = std::fs::read_dir(&shader_dir)
        .expect("shaders/ must exist")
        .map(|e| e.expect("readable shaders/ entry").path())
        .filter(|p| shader_kind(p).is_some())
        .collect();
    entries.sort();
    for p in &entries {
        let file = p.file_name().unwrap().to_string_lossy();
        if !MODULES.iter().any(|m| m.source == file) {
            failures.push(format!(
                "shaders/{file}: not in build.rs's shader table (MODULES)"
            ));
        }
    }
    let mut includes: Vec<PathBuf> = std::fs::read_dir(&include_dir)
        .expect("shaders/include/ must exist")
        .map(|e| e.expect("readable shaders/include/ entry").path())
        .collect();
    includes.sort();
    for p in entries.iter().chain(&includes) {
        println!("cargo:rerun-if-changed={}", p.display());
        let source = std::fs::read_to_string(p).expect("readable shader source");
        if let Err(e) = check_no_hand_written_bindings(p.strip_prefix(&root).unwrap_or(p), &source)
        {
            failures.push(e);
        }
    }

    let compiler = shaderc::Compiler::new().expect("shaderc compiler");
    let mut rust =
        String::from("// Generated by build.rs: SPIR-V of every module of the shader table.\n");
    for module in MODULES {
        let path = shader_dir.join(module.source);
        let stage = stage_of(&path);
        for name in module.passes {
            if passes
                .iter()
                .any(|(n, p)| n == name && !pass_stages(p).contains(stage))
            {
                failures.push(format!(
                    "shader table: {} is a {} shader, which pass {name} has no stage for",
                    module.name,
                    module.source.rsplit('.').next().unwrap_or("")
                ));
            }
        }
        let declarations: Vec<String> = module
            .passes
            .iter()
            .map(|name| {
                let (_, pass) = passes.iter().find(|(n, _)| n == name).unwrap_or_else(|| {
                    panic!("shader table: no pass {name} in src/gpu/layout/passes.rs")
                });
                pass_declarations(name, pass, stage)
                    .lines()
                    .skip(1)
                    .collect::<Vec<_>>()
                    .join("\n")
            })
            .collect();
        if declarations.iter().any(|d| *d != declarations[0]) {
            failures.push(format!(
                "shader table: {} is shared by passes {:?}, whose declarations differ for its stage",
                module.name, module.passes
            ));
            continue;
        }
        let pass_glsl = format!(
            "// Generated by build.rs from src/gpu/layout/passes.rs: {}.\n{}\n",
            module.passes.join(", "),
            declarations[0]
        );
        let Ok(source) = std::fs::read_to_string(&path) else {
            failures.push(format!(
                "shaders/{}: missing (named by the shader table)",
                module.source
            ));
            continue;
        };
        let mut options = shaderc::CompileOptions::new().expect("shaderc options");
        options.set_target_env(
            shaderc::TargetEnv::Vulkan,
            shaderc::EnvVersion::Vulkan1_3 as u32,
        );
        // SPIR-V 1.5: there gl_HelperInvocation is a plain input, which Mesa 22.3's
        // lavapipe compiles (1.6 makes it a volatile load it rejects).
        options.set_target_spirv(shaderc::SpirvVersion::V1_5);
        options.set_source_language(shaderc::SourceLanguage::GLSL);
        options.set_optimization_level(shaderc::OptimizationLevel::Performance);
        options.set_warnings_as_errors();
        options.set_generate_debug_info();
        for (name, value) in module.defines {
            options.add_macro_definition(name, Some(value));
        }
        options.set_include_callback(|name, _ty, _from, _depth| {
            let generated = match name {
                "interface.glsl" => Some(interface.clone()),
                "pass.glsl" => Some(pass_glsl.clone()),
                "varyings.glsl" if stage == VERTEX || stage == FRAGMENT => {
                    Some(varying_declarations(stage))
                }
                _ => None,
            };
            if let Some(content) = generated {
                return Ok(shaderc::ResolvedInclude {
                    resolved_name: name.to_string(),
                    content,
                });
            }
            let file = include_dir.join(name);
            std::fs::read_to_string(&file)
                .map(|content| shaderc::ResolvedInclude {
                    resolved_name: name.to_string(),
                    content,
                })
                .map_err(|e| format!("cannot include {}: {e}", file.display()))
        });
        match compiler.compile_into_spirv(
            &source,
            shader_kind(&path).unwrap(),
            module.source,
            "main",
            Some(&options),
        ) {
            Ok(artifact) => {
                if artifact.get_num_warnings() > 0 {
                    failures.push(format_errors(&artifact.get_warning_messages()));
                }
                let words = artifact.as_binary();
                let defines: Vec<String> = module
                    .defines
                    .iter()
                    .map(|(k, v)| format!("{k}={v}"))
                    .collect();
                let _ = writeln!(
                    rust,
                    "/// SPIR-V of `shaders/{}` {}for pass {}.\npub static {}: &[u32] = &{words:?};",
                    module.source,
                    if defines.is_empty() { String::new() } else { format!("with `{}` ", defines.join(" ")) },
                    module.passes.join(", "),
                    module.name
                );
            }
            Err(e) => failures.push(format_errors(&e.to_string())),
        }
    }
    if !failures.is_empty() {
        for f in &failures {
            eprintln!("{f}");
        }
        panic!("{} shader build failure(s) (see above)", failures.len());
    }
    std::fs::write(out_dir.join("shaders.rs"), rust).expect("write OUT_DIR/shaders.rs");
    std::fs::write(out_dir.join("interface.glsl"), &interface)
        .expect("write OUT_DIR/interface.glsl");
}
