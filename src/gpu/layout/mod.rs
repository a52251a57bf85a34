//! Workgroup sizes, table sizes, vertex inputs and GPU struct layouts, defined
//! once; the pass declarations (binding numbers in their order) in `passes.rs`.
//!
//! The definitions live in `defs.rs`, which build.rs also includes to generate the
//! shaders' `interface.glsl`. Here they become Rust constants and `#[repr(C)]`,
//! [`bytemuck::Pod`] structs; each field's offset is checked at compile time against
//! its std430 alignment, so the Rust and GLSL layouts cannot drift apart.

/// GLSL types as Rust types, with their std430 alignment.
pub mod glsl {
    #![allow(non_camel_case_types, missing_docs)]
    pub type uint = u32;
    pub type float = f32;
    pub type vec2 = [f32; 2];
    pub type vec4 = [f32; 4];
    pub type uvec4 = [u32; 4];
    pub type mat4 = [[f32; 4]; 4];

    /// A type usable as a field of a GPU struct.
    pub trait Std430: Copy {
        /// Base alignment under std430 rules.
        const ALIGN: usize;
    }
    impl Std430 for u32 {
        const ALIGN: usize = 4;
    }
    impl Std430 for f32 {
        const ALIGN: usize = 4;
    }
    impl Std430 for [f32; 2] {
        const ALIGN: usize = 8;
    }
    impl Std430 for [f32; 4] {
        const ALIGN: usize = 16;
    }
    impl Std430 for [u32; 4] {
        const ALIGN: usize = 16;
    }
    impl Std430 for [[f32; 4]; 4] {
        const ALIGN: usize = 16;
    }
}

macro_rules! shader_constants {
    ($( $(#[$meta:meta])* $name:ident = $value:expr; )*) => {
        $( $(#[$meta])* pub const $name: u32 = $value; )*
    };
}

macro_rules! gpu_structs {
    ($( $(#[$meta:meta])* struct $name:ident { $( $(#[$fmeta:meta])* $field:ident : $ty:ident ),* $(,)? } )*) => {
        $(
            $(#[$meta])*
            #[allow(missing_docs)] // padding fields
            #[repr(C)]
            #[derive(Clone, Copy, Debug, Default, PartialEq, bytemuck::Pod, bytemuck::Zeroable)]
            pub struct $name {
                $( $(#[$fmeta])* pub $field: glsl::$ty, )*
            }
            const _: () = {
                use glsl::Std430;
                $( assert!(
                    core::mem::offset_of!($name, $field) % <glsl::$ty as Std430>::ALIGN == 0,
                    concat!(stringify!($name), ".", stringify!($field), " is not std430-aligned: add padding before it"),
                ); )*
                assert!(
                    core::mem::size_of::<$name>() % 16 == 0,
                    concat!(stringify!($name), " must be padded to a multiple of 16 bytes"),
                );
            };
        )*
    };
}

macro_rules! shader_enums {
    ($( $(#[$meta:meta])* enum $name:ident $what:literal {
        $( $(#[$vmeta:meta])* $variant:ident = $value:literal => $text:literal ),* $(,)?
    } )*) => {
        $(
            $(#[$meta])*
            #[repr(u32)]
            #[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
            pub enum $name {
                $( $(#[$vmeta])* #[serde(rename = $text)] $variant = $value ),*
            }

            impl $name {
                /// The value the shaders compare against.
                pub const fn shader_value(self) -> u32 {
                    self as u32
                }
            }

            crate::util::names::named!($name, $what, { $( $variant => $text ),* });
        )*
    };
}

macro_rules! shader_vertex_inputs {
    ($( $(#[$meta:meta])* $name:ident : $ty:ident $( | $cond:ident $( $alt:ident : $alt_ty:ident )? )? ; )*) => {
        /// The raster passes' vertex shader inputs (`shader_vertex_inputs!` in
        /// defs.rs, from which build.rs writes their GLSL declarations), numbered
        /// in declaration order: the attribute location of each.
        #[repr(u32)]
        #[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
        pub enum VertexLocation {
            $( $(#[$meta])* $name ),*
        }

        impl VertexLocation {
            /// Its attribute location.
            pub const fn location(self) -> u32 {
                self as u32
            }
        }
    };
}

macro_rules! shader_specializations {
    ($( $(#[$meta:meta])* $name:ident : bool = $default:literal ; )*) => {
        /// The shaders' specialization constants (`shader_specializations!` in
        /// defs.rs, from which build.rs writes their GLSL declarations), numbered
        /// in declaration order: the `constant_id` of each.
        #[repr(u32)]
        #[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
        pub enum SpecConstant {
            $( $(#[$meta])* $name ),*
        }

        impl SpecConstant {
            /// Its `constant_id`.
            pub const fn id(self) -> u32 {
                self as u32
            }

            /// Its value in a pipeline made without specializing it.
            pub const fn default_value(self) -> bool {
                match self {
                    $( Self::$name => $default ),*
                }
            }
        }
    };
}

// The varyings only concern the shaders: build.rs generates their declarations.
macro_rules! shader_varyings {
    ($($tokens:tt)*) => {};
}

include!("defs.rs");

#[macro_use]
pub(crate) mod decl;

/// Every pass's declaration ([`crate::gpu::interface::PassInterface`]), from
/// `passes.rs` by the interpreter in `decl.rs`, which build.rs also includes to
/// write the shaders' declarations from the same constants.
pub mod passes {
    use super::decl::*;
    use super::*;

    /// The push constants' size: the library has the GPU structs.
    macro_rules! push_bytes {
        ($ty:ident) => {
            core::mem::size_of::<$ty>() as u32
        };
    }

    include!("passes.rs");
}

#[cfg(test)]
mod tests {
    use super::passes;

    #[test]
    fn bindings_follow_declaration_order() {
        // The mask buffer is filled (no descriptor), then bound: one binding.
        let build: Vec<_> = passes::COVERAGE_BUILD
            .resources
            .iter()
            .map(|r| (r.name, r.binding))
            .collect();
        assert_eq!(
            build,
            [
                ("seed_words", Some(0)),
                ("seed_strings", Some(1)),
                ("coverage_layers", Some(2)),
                ("masks", None),
                ("masks", Some(3)),
            ]
        );
        // Every pass: descriptors numbered 0, 1, ... in order, nothing else bound.
        for (name, pass) in passes::ALL_PASSES {
            let bindings: Vec<u32> = pass.descriptors().map(|(_, b)| b).collect();
            let expected: Vec<u32> = (0..bindings.len() as u32).collect();
            assert_eq!(bindings, expected, "{name}");
            for r in pass.resources {
                assert_eq!(r.binding.is_some(), r.kind.stages().is_some(), "{name}");
            }
        }
    }
}
