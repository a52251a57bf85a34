//! CPU-side model loading: the Utah teapot from its Bezier patches, glTF 2.0 files
//! (`.gltf` with external or embedded buffers, `.glb`), and a camera that frames a model.
//!
//! Every loader returns a [`Mesh`](crate::scene::mesh::Mesh) whose vertices carry position,
//! normal, UV and the unnormalized tangent frame (dP/du, dP/dv). glTF primitives
//! without `TEXCOORD_0` get automatic box charts ([`Charts`]). No loader panics on
//! any input: every failure is a [`ModelError`] whose message names the file and, where
//! it applies, the mesh, the primitive and the problem.

pub mod animation;
pub mod cameras;
mod charts;
pub mod framing;
pub mod gltf_load;
mod jpeg;
mod meshopt_views;
mod placement;
pub mod teapot;
mod textures;
pub mod torus;

#[cfg(test)]
mod tests;

pub use framing::frame_camera;
pub use gltf_load::{load, Charts, LoadOptions, Model};

/// Everything that can go wrong while building or loading a model.
///
/// `file` is the path as the caller gave it; `location` reads like
/// `mesh 0 ("LOD3spShape") primitive 0`.
#[derive(Debug, thiserror::Error)]
pub enum ModelError {
    /// The model file itself (not a buffer it refers to) cannot be read.
    #[error("{file}: cannot read: {source}")]
    Io {
        /// The file.
        file: String,
        /// The underlying error.
        #[source]
        source: std::io::Error,
    },
    /// Not a glTF file: malformed or truncated JSON, or a broken GLB container.
    #[error("{file}: {detail}")]
    Malformed {
        /// The file.
        file: String,
        /// What is wrong, with the parser's own message.
        detail: String,
    },
    /// The file lists an extension in `extensionsRequired` that rptam does not implement.
    #[error("{file}: requires extension {extension}, which rptam does not support")]
    UnsupportedExtension {
        /// The file.
        file: String,
        /// The extension's name.
        extension: String,
    },
    /// The JSON is well formed but breaks the glTF schema (bad references, enums, ...).
    #[error("{file}: invalid glTF: {detail}")]
    Invalid {
        /// The file.
        file: String,
        /// The validator's findings.
        detail: String,
    },
    /// A buffer cannot be loaded (missing external file, bad data URI, too short).
    #[error("{file}: buffer {buffer}{name}: {detail}")]
    Buffer {
        /// The file.
        file: String,
        /// The buffer's index.
        buffer: usize,
        /// ` ("uri")` or empty.
        name: String,
        /// What went wrong.
        detail: String,
    },
    /// An accessor would read past the end of its buffer view or buffer.
    #[error("{file}: {location}: accessor {accessor} ({semantic}) out of bounds: {detail}")]
    AccessorOutOfBounds {
        /// The file.
        file: String,
        /// Mesh and primitive.
        location: String,
        /// The accessor's index.
        accessor: usize,
        /// Which attribute, or `indices`.
        semantic: String,
        /// The offending numbers.
        detail: String,
    },
    /// A base colour texture's image cannot be read or decoded.
    #[error("{file}: image {image}{name}: {detail}")]
    Image {
        /// The file.
        file: String,
        /// The image's index.
        image: usize,
        /// ` ("name")` or empty.
        name: String,
        /// What went wrong.
        detail: String,
    },
    /// An index refers to a vertex that does not exist.
    #[error(
        "{file}: {location}: index {index} (at position {position}) is past the vertex count {vertex_count}"
    )]
    IndexOutOfRange {
        /// The file.
        file: String,
        /// Mesh and primitive.
        location: String,
        /// Position in the index list.
        position: usize,
        /// The index value.
        index: u64,
        /// Number of vertices of the primitive.
        vertex_count: usize,
    },
    /// A NaN or infinite attribute value.
    #[error("{file}: {location}: {attribute} of vertex {vertex} is not finite (NaN or Inf)")]
    NonFinite {
        /// The file.
        file: String,
        /// Mesh and primitive (and the node, for transformed positions).
        location: String,
        /// `POSITION`, `NORMAL`, `TEXCOORD_0`, or `POSITION after the node transform`.
        attribute: String,
        /// The vertex index inside the primitive.
        vertex: usize,
    },
    /// Any other problem with one primitive (missing POSITION, wrong accessor type, ...).
    #[error("{file}: {location}: {detail}")]
    Primitive {
        /// The file.
        file: String,
        /// Mesh and primitive.
        location: String,
        /// What is wrong.
        detail: String,
    },
    /// Broken animation or skin data: non-increasing key times, a joint past its
    /// skin, an output of the wrong size, ...
    #[error("{file}: {location}: {detail}")]
    Animation {
        /// The file.
        file: String,
        /// The animation, sampler and accessor, or the skin, mesh and primitive.
        location: String,
        /// What is wrong and what is expected.
        detail: String,
    },
    /// A problem with the node hierarchy (cycle, shared node, too deep).
    #[error("{file}: node {node}: {detail}")]
    Node {
        /// The file.
        file: String,
        /// The node's index.
        node: usize,
        /// What is wrong.
        detail: String,
    },
    /// Nothing to draw: the file (or its scene) has no meshes.
    #[error("{file}: no meshes")]
    NoMeshes {
        /// The file.
        file: String,
    },
    /// Meshes exist but yield no triangle: every primitive is points or lines
    /// (`detail` = `only points/lines`), or every triangle is degenerate.
    #[error("{file}: no triangles ({detail})")]
    NoTriangles {
        /// The file.
        file: String,
        /// Why.
        detail: String,
    },
    /// The model is too large for 32-bit indices or for rptam's limits.
    #[error("{file}: too large: {detail}")]
    TooLarge {
        /// The file.
        file: String,
        /// What overflowed.
        detail: String,
    },
    /// A Bezier patch file (`.bpt`) is malformed.
    #[error("Bezier patch file, line {line}: {detail}")]
    Bpt {
        /// 1-based line number (one past the last line for a missing line).
        line: usize,
        /// What was expected and what was found.
        detail: String,
    },
    /// A tessellation level outside `1..=256`.
    #[error("teapot: tessellation level {level} is out of range (1 to 256)")]
    TessellationLevel {
        /// The level asked for.
        level: u32,
    },
}
