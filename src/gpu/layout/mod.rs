//! Binding numbers, workgroup sizes and GPU struct layouts, defined once.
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

// The varyings only concern the shaders: build.rs generates their declarations.
macro_rules! shader_varyings {
    ($($tokens:tt)*) => {};
}

include!("defs.rs");

/// Every pass's declaration ([`crate::gpu::interface::PassInterface`]), from
/// `passes.rs`; build.rs turns the same file into the shaders' declarations.
pub mod passes {
    use super::*;
    use crate::gpu::interface::{
        PassInterface, PassKind, PassResource, ResourceKind, Stages, Usage,
    };
    use ash::vk;

    const COMPUTE: Stages = Stages(vk::ShaderStageFlags::COMPUTE);
    const VERTEX: Stages = Stages(vk::ShaderStageFlags::VERTEX);
    const FRAGMENT: Stages = Stages(vk::ShaderStageFlags::FRAGMENT);
    const VERTEX_FRAGMENT: Stages = Stages(vk::ShaderStageFlags::from_raw(
        vk::ShaderStageFlags::VERTEX.as_raw() | vk::ShaderStageFlags::FRAGMENT.as_raw(),
    ));
    const READ: Usage = Usage::Read;
    const WRITE: Usage = Usage::Write;
    const READ_WRITE: Usage = Usage::ReadWrite;

    const fn storage(stages: Stages, usage: Usage) -> ResourceKind {
        ResourceKind::Storage(stages, usage)
    }
    const fn sampled(stages: Stages) -> ResourceKind {
        ResourceKind::Sampled(stages)
    }
    const fn uniform(stages: Stages) -> ResourceKind {
        ResourceKind::Uniform(stages)
    }
    const fn texel(stages: Stages) -> ResourceKind {
        ResourceKind::Texel(stages)
    }
    const fn fill() -> ResourceKind {
        ResourceKind::Fill
    }
    const fn vertex() -> ResourceKind {
        ResourceKind::Vertex
    }
    const fn index() -> ResourceKind {
        ResourceKind::Index
    }
    const fn color_attachment() -> ResourceKind {
        ResourceKind::ColorAttachment
    }
    const fn depth_attachment() -> ResourceKind {
        ResourceKind::DepthAttachment
    }
    const fn first(bindings: &[u32]) -> Option<u32> {
        if bindings.is_empty() {
            None
        } else {
            Some(bindings[0])
        }
    }
    // VERTEX is part of the declaration vocabulary even where no pass uses it alone.
    const _: Stages = VERTEX;

    /// True if two differently named resources of a pass share a binding number
    /// (the same name may appear twice: one resource accessed twice).
    const fn bindings_collide(resources: &[PassResource]) -> bool {
        let mut i = 0;
        while i < resources.len() {
            let mut j = i + 1;
            while j < resources.len() {
                if let (Some(a), Some(b)) = (resources[i].binding, resources[j].binding) {
                    if a == b && !str_eq(resources[i].name, resources[j].name) {
                        return true;
                    }
                }
                j += 1;
            }
            i += 1;
        }
        false
    }

    const fn str_eq(a: &str, b: &str) -> bool {
        let (a, b) = (a.as_bytes(), b.as_bytes());
        if a.len() != b.len() {
            return false;
        }
        let mut i = 0;
        while i < a.len() {
            if a[i] != b[i] {
                return false;
            }
            i += 1;
        }
        true
    }

    macro_rules! pass_interfaces {
        ($(
            $(#[$meta:meta])*
            $kind:ident pass $name:ident $label:literal $(push($pvar:ident : $pty:ident))? {
                $( $res:ident : $rkind:ident ( $($arg:ident),* ) $(@ $binding:ident = $glsl:literal)? ; )*
            }
        )*) => {
            $(
                $(#[$meta])*
                pub const $name: PassInterface = PassInterface {
                    name: $label,
                    kind: pass_kind!($kind),
                    push_constant_bytes: 0 $( + core::mem::size_of::<$pty>() as u32 )?,
                    resources: &[ $( PassResource {
                        name: stringify!($res),
                        kind: $rkind($($arg),*),
                        binding: first(&[$($binding),*]),
                    } ),* ],
                };
                const _: () = assert!(
                    !bindings_collide($name.resources),
                    concat!("two resources of pass ", stringify!($name), " share a binding number (src/gpu/layout/defs.rs)")
                );
            )*
        };
    }
    macro_rules! pass_kind {
        (compute) => {
            PassKind::Compute
        };
        (raster) => {
            PassKind::Raster
        };
    }

    include!("passes.rs");
}
