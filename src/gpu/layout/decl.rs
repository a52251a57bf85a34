// The pass declaration's vocabulary and its one interpreter, `pass_interfaces!`.
//
// This file is used twice, as the same Rust: as the library's module
// `gpu::layout::decl` (where `gpu::interface` adds the Vulkan side: descriptor
// types, stage flags, accesses, set layouts) and `include!`d by build.rs (which
// writes each pass's GLSL declarations, `pass.glsl`, and its typed bindings
// struct, `gpu::bindings`, from the same constants). So both read one
// `PassInterface` per pass, built by one macro from passes.rs, and there is one
// kind enum. A pass's body is a list of resource lines and `..GROUP;` lines:
// `resource_groups!` makes each group of passes.rs a constant slice of its
// (unnumbered) resources, `resource_parts!` turns a body into the slices of its
// lines, and `concat_resources` joins them, so a group expands in place; only
// then does `number_bindings` number the pass's descriptors, in that order.
// Nothing here names Vulkan or the rest of the crate: the build script has
// neither. The invoker defines `push_bytes!` (the size of a push constant
// struct: the library has the structs, the build script only their names).

/// Shader stages a descriptor is visible to: Vulkan's `VkShaderStageFlagBits`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct Stages(pub u32);

/// The compute stage.
pub const COMPUTE: Stages = Stages(0x20);
/// The vertex stage.
pub const VERTEX: Stages = Stages(0x1);
/// The fragment stage.
pub const FRAGMENT: Stages = Stages(0x10);
/// The vertex and fragment stages.
pub const VERTEX_FRAGMENT: Stages = Stages(VERTEX.0 | FRAGMENT.0);

impl Stages {
    /// True if it includes every stage of `other`.
    pub const fn contains(self, other: Stages) -> bool {
        self.0 & other.0 == other.0
    }
}

/// How a shader uses a storage buffer.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Usage {
    /// `readonly`.
    Read,
    /// `writeonly`.
    Write,
    /// Read and written (atomics included).
    ReadWrite,
}

/// `readonly` storage.
pub const READ: Usage = Usage::Read;
/// `writeonly` storage.
pub const WRITE: Usage = Usage::Write;
/// Read and written storage.
pub const READ_WRITE: Usage = Usage::ReadWrite;

/// What a pass does with one resource.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum ResourceKind {
    /// A storage buffer descriptor.
    Storage(Stages, Usage),
    /// A combined image sampler descriptor, in `SHADER_READ_ONLY_OPTIMAL`.
    Sampled(Stages),
    /// A uniform buffer descriptor (read only). On lavapipe a uniform buffer is
    /// gathered with plain loads, where a storage buffer in a fragment shader is
    /// read one lane at a time: small tables read per pixel belong here.
    Uniform(Stages),
    /// A uniform texel buffer descriptor (read only, through the buffer's view,
    /// `BufferDesc::texel_view`). On lavapipe `texelFetch` of a 32-bit texel
    /// format is a vector gather: lists read per pixel belong here.
    Texel(Stages),
    /// `vkCmdFillBuffer` (a transfer write) before the pass's shader access.
    Fill,
    /// Vertex buffer reads.
    Vertex,
    /// Index buffer reads.
    Index,
    /// The color attachment of the caller's dynamic rendering (read by blending and
    /// load ops, written).
    ColorAttachment,
    /// The depth attachment of the caller's dynamic rendering (tested and written).
    DepthAttachment,
}

impl ResourceKind {
    /// The stages that see it, for descriptors.
    pub const fn stages(self) -> Option<Stages> {
        match self {
            Self::Storage(s, _) | Self::Sampled(s) | Self::Uniform(s) | Self::Texel(s) => Some(s),
            _ => None,
        }
    }
}

/// A storage buffer seen by `stages`, used as `usage`.
pub const fn storage(stages: Stages, usage: Usage) -> ResourceKind {
    ResourceKind::Storage(stages, usage)
}
/// A combined image sampler seen by `stages`.
pub const fn sampled(stages: Stages) -> ResourceKind {
    ResourceKind::Sampled(stages)
}
/// A uniform buffer seen by `stages`.
pub const fn uniform(stages: Stages) -> ResourceKind {
    ResourceKind::Uniform(stages)
}
/// A uniform texel buffer seen by `stages`.
pub const fn texel(stages: Stages) -> ResourceKind {
    ResourceKind::Texel(stages)
}
/// A `vkCmdFillBuffer` before the shader access.
pub const fn fill() -> ResourceKind {
    ResourceKind::Fill
}
/// Vertex buffer reads.
pub const fn vertex() -> ResourceKind {
    ResourceKind::Vertex
}
/// Index buffer reads.
pub const fn index() -> ResourceKind {
    ResourceKind::Index
}
/// The color attachment.
pub const fn color_attachment() -> ResourceKind {
    ResourceKind::ColorAttachment
}
/// The depth attachment.
pub const fn depth_attachment() -> ResourceKind {
    ResourceKind::DepthAttachment
}

/// One resource of a pass.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct PassResource {
    /// Its name: for a descriptor, the field of the pass's generated bindings
    /// struct (`gpu::bindings`) that holds it; the same name in every pass that
    /// touches the same resource.
    pub name: &'static str,
    /// How the pass uses it.
    pub kind: ResourceKind,
    /// The descriptor binding, for descriptors: the pass's descriptors are
    /// numbered in declaration order from 0 (a name declared twice keeps its
    /// first number).
    pub binding: Option<u32>,
    /// What the shaders declare for a descriptor (a block's contents, a sampler's
    /// type and name); empty for the others.
    pub glsl: &'static str,
}

/// Whether a pass is a compute dispatch or a draw.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum PassKind {
    /// Recorded outside rendering.
    Compute,
    /// Recorded inside the caller's dynamic rendering.
    Raster,
}

/// The push constants of a pass: the variable the shaders see, its struct and
/// the stages that see it.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct PushConstants {
    /// The GLSL variable.
    pub var: &'static str,
    /// The GPU struct (src/gpu/layout/defs.rs).
    pub ty: &'static str,
    /// The stages that see it (`push(var: Struct in STAGES)`); `None`: every
    /// stage of the pass. A raster pass's push constants seen by its fragment
    /// stage alone leave its vertex shader's declarations those of the passes
    /// that share that module.
    pub stages: Option<Stages>,
}

/// The declaration of one pass.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct PassInterface {
    /// Debug name (pipeline names and command-buffer labels).
    pub name: &'static str,
    /// Compute or raster.
    pub kind: PassKind,
    /// Push-constant bytes (0: none).
    pub push_constant_bytes: u32,
    /// The push constants, if any.
    pub push: Option<PushConstants>,
    /// Every resource, in the order the pass accesses them.
    pub resources: &'static [PassResource],
    /// The shader modules compiled against its declarations (names of the
    /// module table, `SHADER_MODULES`: the handles of `gpu::shaders`).
    pub modules: &'static [&'static str],
}

/// One compiled shader module: a handle of `gpu::shaders`, built from a source
/// file of `shaders/` with macro definitions (its variant).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct ShaderModule {
    /// The constant's name.
    pub name: &'static str,
    /// Source file in `shaders/`.
    pub source: &'static str,
    /// Macro definitions `(name, value)`.
    pub defines: &'static [(&'static str, &'static str)],
}

/// `resources` with their descriptors numbered in declaration order (a name
/// already numbered keeps its number): the binding numbers of a pass.
pub const fn number_bindings<const N: usize>(
    mut resources: [PassResource; N],
) -> [PassResource; N] {
    let mut next = 0;
    let mut i = 0;
    while i < N {
        if resources[i].kind.stages().is_some() {
            let mut j = 0;
            let mut earlier = None;
            while j < i {
                if resources[j].binding.is_some() && str_eq(resources[j].name, resources[i].name) {
                    earlier = resources[j].binding;
                }
                j += 1;
            }
            resources[i].binding = match earlier {
                Some(b) => Some(b),
                None => {
                    next += 1;
                    Some(next - 1)
                }
            };
        }
        i += 1;
    }
    resources
}

/// The first of zero or one stage lists, else `None`.
pub const fn first_stages(stages: &[Stages]) -> Option<Stages> {
    if stages.is_empty() {
        None
    } else {
        Some(stages[0])
    }
}

/// The first of zero or one push constant declarations.
pub const fn first_push(push: &[PushConstants]) -> Option<PushConstants> {
    if push.is_empty() {
        None
    } else {
        Some(push[0])
    }
}

/// The first of zero or one GLSL declarations, else "".
pub const fn first_glsl(glsl: &[&'static str]) -> &'static str {
    if glsl.is_empty() {
        ""
    } else {
        glsl[0]
    }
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

/// A resource slot before `concat_resources` fills it.
const NO_RESOURCE: PassResource = PassResource {
    name: "",
    kind: ResourceKind::Fill,
    binding: None,
    glsl: "",
};

/// How many resources `parts` hold together.
pub const fn total_len(parts: &[&[PassResource]]) -> usize {
    let mut n = 0;
    let mut p = 0;
    while p < parts.len() {
        n += parts[p].len();
        p += 1;
    }
    n
}

/// `parts` one after the other, in order (`N` is their `total_len`): a pass's or a
/// group's resources with the groups it names spliced in where it names them.
pub const fn concat_resources<const N: usize>(parts: &[&[PassResource]]) -> [PassResource; N] {
    let mut out = [NO_RESOURCE; N];
    let mut n = 0;
    let mut p = 0;
    while p < parts.len() {
        let mut i = 0;
        while i < parts[p].len() {
            out[n] = parts[p][i];
            n += 1;
            i += 1;
        }
        p += 1;
    }
    assert!(n == N, "concat_resources: N is not the parts' total length");
    out
}

/// The resources of a pass body or a group body, in order: a
/// `&[&[PassResource]]` of one slice per line, where `..GROUP;` is the group's
/// slice and `name: kind(args) = "glsl";` a slice of that one resource (not yet
/// numbered). Any other line is a compile error at its first wrong token.
macro_rules! resource_parts {
    (@parts [$($done:expr,)*]) => {
        &[$($done,)*]
    };
    (@parts [$($done:expr,)*] .. $group:ident ; $($rest:tt)*) => {
        resource_parts!(@parts [$($done,)* $group,] $($rest)*)
    };
    (@parts [$($done:expr,)*]
        $res:ident : $rkind:ident ( $($arg:ident),* ) $(= $glsl:literal)? ; $($rest:tt)*) => {
        resource_parts!(@parts [$($done,)* &[PassResource {
            name: stringify!($res),
            kind: $rkind($($arg),*),
            binding: None,
            glsl: first_glsl(&[$($glsl)?]),
        }],] $($rest)*)
    };
}

/// The interpreter of passes.rs's groups: each group becomes a constant slice
/// of its resources (the groups it names spliced in), which a pass or another
/// group names as `..GROUP;` to get them in place. A group only saves writing
/// a block out again: a pass's resources, and so its binding numbers, are the
/// same as with the group's lines written out where it is named.
macro_rules! resource_groups {
    ($( $(#[$meta:meta])* group $name:ident { $($body:tt)* } )*) => {
        $(
            $(#[$meta])*
            const $name: &[PassResource] = {
                const PARTS: &[&[PassResource]] = resource_parts!(@parts [] $($body)*);
                const RESOURCES: [PassResource; total_len(PARTS)] = concat_resources(PARTS);
                &RESOURCES
            };
        )*
    };
}

/// The interpreter of passes.rs's passes: each pass becomes a `PassInterface`
/// constant, its groups expanded in place and its descriptors numbered in
/// declaration order, and `ALL_PASSES` lists them with their names.
macro_rules! pass_interfaces {
    ($(
        $(#[$meta:meta])*
        $kind:ident pass $name:ident $label:literal
            $(push($pvar:ident : $pty:ident $(in $pstages:ident)?))?
            shaders($($module:ident),* $(,)?) {
            $($body:tt)*
        }
    )*) => {
        $(
            $(#[$meta])*
            pub const $name: PassInterface = PassInterface {
                name: $label,
                kind: pass_kind!($kind),
                push_constant_bytes: 0 $( + push_bytes!($pty) )?,
                push: first_push(&[$( PushConstants {
                    var: stringify!($pvar),
                    ty: stringify!($pty),
                    stages: first_stages(&[$($pstages)?]),
                } )?]),
                resources: {
                    const PARTS: &[&[PassResource]] = resource_parts!(@parts [] $($body)*);
                    const RESOURCES: [PassResource; total_len(PARTS)] =
                        number_bindings(concat_resources(PARTS));
                    &RESOURCES
                },
                modules: &[ $( stringify!($module) ),* ],
            };
        )*
        /// Every pass, with the name of its constant.
        pub const ALL_PASSES: &[(&str, &PassInterface)] = &[ $( (stringify!($name), &$name) ),* ];
    };
}

/// The interpreter of the shader module table: `SHADER_MODULES`, in order.
macro_rules! shader_modules {
    ($( $(#[$meta:meta])* $name:ident = $source:literal $( ( $($def:ident = $val:literal),+ $(,)? ) )? ; )*) => {
        /// Every shader module, in build order.
        pub const SHADER_MODULES: &[ShaderModule] = &[ $( ShaderModule {
            name: stringify!($name),
            source: $source,
            defines: &[ $( $( (stringify!($def), $val) ),+ )? ],
        } ),* ];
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
