//! glTF 2.0 loading: `.gltf` (external or embedded `data:` buffers) and `.glb`.
//!
//! The loader never panics: it parses the container and the JSON itself, refuses
//! every extension in `extensionsRequired` but those it implements (`KHR_texture_transform`,
//! `KHR_mesh_quantization`, `EXT_meshopt_compression`, `EXT_texture_webp`) before looking at
//! anything else, runs gltf-json's schema validation less what glTF 2.0 allows and
//! it refuses (docs/gltf.md), checks the memory the scene needs from its counts,
//! loads each buffer itself when an accessor or image first reads it, and checks
//! every accessor against its buffer view and buffer before reading a byte. Only the
//! images of base colour textures are read (PNG, JPEG or WebP, at most 8192 texels a
//! side, into one texture array, each at its own size); cameras, animations and
//! `extras` are ignored (and not validated).
//!
//! A model file is untrusted input. A buffer reads at most its declared
//! `byteLength` (from the GLB chunk, a `data:` URI or a file); a file URI must name a
//! regular file inside the model's folder (after resolving `..` and symbolic links)
//! unless [`LoadOptions::allow_outside_folder`] says otherwise. Error messages repeat
//! at most 200 characters of any string from the file.

use std::borrow::Cow;
use std::collections::{HashMap, HashSet};
use std::path::{Path, PathBuf};

use ::gltf::accessor::{DataType, Dimensions};
use ::gltf::mesh::{Mode, Semantic};
use glam::{DMat3, DMat4, DVec2, DVec3};

use super::placement::{self, LocalTransform, Placement};
use super::{charts, meshopt_views, textures, ModelError};
use crate::scene::material::{BaseColorTextures, Sampling};
use crate::scene::mesh::{Mesh, Vertex};
use crate::util::error::{quote, shorten};
use crate::util::input::read_regular_file;

/// Where a primitive's stroke parameterization (the UVs the hatching uses) comes from.
///
/// Box charts: each triangle goes to the chart of the axis its face normal is
/// closest to (with its sign, six charts) and gets its position projected on that
/// chart's plane as UV, in model units (divided by the power of two nearest the
/// primitive's radius where that is beyond 2^20 or below 2^-20 units); vertices are
/// split where charts meet. Side
/// charts have v up; every chart is oriented and stretches by at most sqrt(3)
/// (`docs/hatching.md`, "Models without UVs, materials").
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum Charts {
    /// `TEXCOORD_0` where the primitive has it and it is usable for strokes,
    /// automatic box charts where it has none or where more than 1% of its area
    /// has UVs that are degenerate or stretched beyond 16:1 (a texture atlas with
    /// squeezed islands).
    #[default]
    Auto,
    /// Box charts for every primitive, also those with `TEXCOORD_0` (for models
    /// whose UVs are a texture atlas rather than a parameterization meant for
    /// strokes).
    Always,
}

crate::util::names::named!(Charts, "charts", {
    Auto => "auto",
    Always => "always",
});

/// How to load a glTF file.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct LoadOptions {
    /// Which primitives get automatic box charts.
    pub charts: Charts,
    /// Let buffer URIs name files outside the model's folder (absolute paths, `..`,
    /// symbolic links that leave it). When false (the default), such a URI is an
    /// error: a model file is untrusted input.
    pub allow_outside_folder: bool,
    /// Most bytes the load may allocate: the model's vertices and indices (every
    /// instance through the nodes), the work arrays of its largest primitive, the
    /// buffers it reads and the decoded images. Checked from the file's counts and
    /// sizes before the work (and each image from its header before decoding);
    /// [`DEFAULT_MEMORY_LIMIT`] by default.
    pub memory_limit: u64,
}

/// The default [`LoadOptions::memory_limit`]: 2 GiB.
pub const DEFAULT_MEMORY_LIMIT: u64 = 2 << 30;

impl Default for LoadOptions {
    fn default() -> Self {
        Self {
            charts: Charts::default(),
            allow_outside_folder: false,
            memory_limit: DEFAULT_MEMORY_LIMIT,
        }
    }
}

/// What a load may still allocate ([`LoadOptions::memory_limit`]).
pub(crate) struct Budget {
    limit: u64,
    used: std::cell::Cell<u64>,
}

impl Budget {
    pub(crate) fn new(limit: u64) -> Self {
        Self {
            limit,
            used: std::cell::Cell::new(0),
        }
    }

    /// Takes `bytes` from the budget, or says what (`what()`) would exceed it.
    pub(crate) fn charge(&self, bytes: u64, what: impl FnOnce() -> String) -> Result<(), String> {
        let used = self.used.get().saturating_add(bytes);
        if used > self.limit {
            return Err(format!(
                "{} needs {bytes} bytes ({} already taken), more than the memory limit of {} bytes (LoadOptions::memory_limit)",
                what(),
                self.used.get(),
                self.limit
            ));
        }
        self.used.set(used);
        Ok(())
    }
}

/// Bytes per output vertex and per output index of the model, and the work arrays
/// (f64 attributes, transformed copies, tangents, charts) per vertex and per index
/// of the primitive being read.
const VERTEX_BYTES: u64 = std::mem::size_of::<Vertex>() as u64;
const INDEX_BYTES: u64 = 4;
const WORK_BYTES_PER_VERTEX: u64 = 320;
const WORK_BYTES_PER_INDEX: u64 = 40;

/// The memory the scene's triangle primitives need (every instance through the
/// nodes), checked against the budget before any attribute is read; also the vertex
/// count against [`MAX_VERTICES`].
fn estimate(
    file: &str,
    doc: &::gltf::Document,
    charts: Charts,
    budget: &Budget,
) -> Result<(), ModelError> {
    let too_large = |detail: String| ModelError::TooLarge {
        file: file.to_string(),
        detail,
    };
    // How often each mesh is drawn, by the same scene choice as `Loader::run`; a
    // node seen twice (which the traversal refuses) is counted once.
    let mut instances = vec![0u64; doc.meshes().len()];
    let scenes: Vec<::gltf::Scene> = match doc.default_scene() {
        Some(scene) => vec![scene],
        None => doc.scenes().collect(),
    };
    if scenes.is_empty() {
        instances.fill(1);
    }
    for scene in &scenes {
        let mut seen = HashSet::new();
        let mut stack: Vec<::gltf::Node> = scene.nodes().collect();
        while let Some(node) = stack.pop() {
            if !seen.insert(node.index()) {
                continue;
            }
            if let Some(mesh) = node.mesh() {
                instances[mesh.index()] += 1;
            }
            stack.extend(node.children());
        }
    }
    let (mut vertices, mut indices, mut work) = (0u64, 0u64, 0u64);
    let mut largest = String::new();
    for mesh in doc.meshes() {
        let n = instances[mesh.index()];
        if n == 0 {
            continue;
        }
        for primitive in mesh.primitives() {
            if !matches!(
                primitive.mode(),
                Mode::Triangles | Mode::TriangleStrip | Mode::TriangleFan
            ) {
                continue;
            }
            let Some(position) = primitive.get(&Semantic::Positions) else {
                continue;
            };
            let v = position.count() as u64;
            let i = primitive.indices().map_or(v, |a| a.count() as u64);
            // Box charts split vertices: up to one per index.
            let charted =
                charts == Charts::Always || primitive.get(&Semantic::TexCoords(0)).is_none();
            let out = if charted { v.max(i) } else { v };
            vertices = vertices.saturating_add(n.saturating_mul(out));
            indices = indices.saturating_add(n.saturating_mul(i));
            let w = out
                .saturating_mul(WORK_BYTES_PER_VERTEX)
                .saturating_add(i.saturating_mul(WORK_BYTES_PER_INDEX));
            if w > work {
                work = w;
                largest = format!(
                    "mesh {} primitive {} ({v} vertices, {i} indices)",
                    mesh.index(),
                    primitive.index()
                );
            }
        }
    }
    if vertices > MAX_VERTICES as u64 {
        return Err(too_large(format!(
            "the scene has {vertices} vertices (every mesh instance through the nodes), more than rptam's limit of {MAX_VERTICES}"
        )));
    }
    let bytes = vertices
        .saturating_mul(VERTEX_BYTES)
        .saturating_add(indices.saturating_mul(INDEX_BYTES))
        .saturating_add(work);
    budget
        .charge(bytes, || {
            format!(
                "the scene's {vertices} vertices and {indices} indices (every mesh instance through the nodes; the largest primitive {largest})"
            )
        })
        .map_err(too_large)
}

/// A loaded model: every triangle of the scene in one mesh, in the file's units and
/// axes (glTF is +y up; [`Model::y_up_to_z_up`] turns it to rptam's +z up).
#[derive(Clone, Debug, PartialEq)]
pub struct Model {
    /// All triangle primitives of all mesh nodes, node transforms applied, in the
    /// model frame (relative to `origin`); positions rounded to f32 (see
    /// `positions`).
    pub mesh: Mesh,
    /// The vertices' positions in f64, in the model frame: each node's transform
    /// from the JSON's doubles (composed with double-double translations) times the
    /// accessor's position, less `origin`. The camera-relative path, the reference
    /// and the framing take these, so a model far from the file's origin is drawn
    /// as precisely as at it.
    pub positions: Vec<DVec3>,
    /// The model frame's origin in the file's world coordinates: the translation of
    /// the first mesh node reached (zero without scenes). A model whose nodes are
    /// translated by 6.4e6 (Earth-centred coordinates) has vertices near zero and
    /// this near 6.4e6.
    pub origin: [f64; 3],
    /// The base colour textures of the primitives' materials, one layer per image
    /// (the vertices' `material_uv` address them); `None` if no primitive has one.
    /// Each primitive's base colour factor times its `COLOR_0` is in the vertices'
    /// `color`.
    pub textures: Option<BaseColorTextures>,
    /// What the loader could not honour exactly (for instance two textures with
    /// different samplers sharing the first one's), one sentence each.
    pub notes: Vec<String>,
    /// The axis-aligned bounding box `(min, max)` of `positions` (model frame).
    pub bounds: ([f64; 3], [f64; 3]),
    /// How many triangle primitives got automatic box charts (no `TEXCOORD_0`,
    /// overstretched UVs, or [`Charts::Always`]).
    pub charted_primitives: usize,
    /// How many triangle primitives the model has.
    pub triangle_primitives: usize,
}

impl Model {
    /// Turns glTF's +y-up axes into rptam's +z-up ones (the teapot's, and
    /// [`frame_camera`](super::frame_camera)'s): a rotation by +90 degrees about x,
    /// `(x, y, z) -> (x, -z, y)`, applied to positions, normals, tangents, bounds and the origin.
    pub fn y_up_to_z_up(&mut self) {
        let r = |v: [f32; 3]| [v[0], -v[2], v[1]];
        for v in &mut self.mesh.vertices {
            v.position = r(v.position);
            v.normal = r(v.normal);
            v.tangent_u = r(v.tangent_u);
            v.tangent_v = r(v.tangent_v);
        }
        for p in &mut self.positions {
            *p = DVec3::new(p.x, -p.z, p.y);
        }
        let o = self.origin;
        self.origin = [o[0], -o[2], o[1]];
        let (lo, hi) = self.bounds;
        self.bounds = ([lo[0], -hi[2], lo[1]], [hi[0], -lo[2], hi[1]]);
    }
}

/// The extensions rptam implements, so a file may require them.
const SUPPORTED_EXTENSIONS: &[&str] = &[
    "KHR_texture_transform",
    "EXT_texture_webp",
    "KHR_mesh_quantization",
    "EXT_meshopt_compression",
];

/// Most elements one accessor may have (guards against huge zero-filled accessors).
const MAX_ACCESSOR_ELEMENTS: usize = 1 << 26;
/// Most vertices of a whole model.
const MAX_VERTICES: usize = 1 << 28;
/// Largest model file (`.gltf` or `.glb`) and largest buffer, in bytes.
pub const MAX_FILE_BYTES: u64 = 1 << 31;

/// Loads every triangle primitive of the file's scene.
///
/// Scene selection: the default scene's nodes; without a default scene, the nodes of
/// every scene; without scenes, every mesh once with the identity transform. Node
/// transforms are applied (positions by the matrix, normals by its inverse transpose,
/// tangents by the matrix: they are computed after the transform). TRIANGLES,
/// TRIANGLE_STRIP and TRIANGLE_FAN are triangulated (triangles with a repeated index
/// are dropped); POINTS and LINES primitives are skipped. Normals come from `NORMAL`
/// or, without it, from the area-weighted face normals. The tangent frame (dP/du,
/// dP/dv) is solved per triangle from positions and UVs and averaged per vertex with
/// the triangles' UV areas as weights; triangles with a degenerate UV mapping
/// contribute nothing (a vertex with no other triangle gets zero tangents).
pub fn load(path: &Path, options: &LoadOptions) -> Result<Model, ModelError> {
    let file = path.display().to_string();
    let bytes = read_regular_file(path, MAX_FILE_BYTES, true).map_err(|source| ModelError::Io {
        file: file.clone(),
        source,
    })?;
    let glb_extension = path
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("glb"));
    let base = path.parent().unwrap_or_else(|| Path::new("."));
    load_bytes(&file, &bytes, glb_extension, base, options)
}

/// [`load`] on the file's contents (a GLB if they start with `glTF` or
/// `glb_extension`); `file` names it in errors, `base` is the folder that relative
/// buffer URIs are resolved against.
pub fn load_bytes(
    file: &str,
    bytes: &[u8],
    glb_extension: bool,
    base: &Path,
    options: &LoadOptions,
) -> Result<Model, ModelError> {
    let (json, bin) = if bytes.starts_with(b"glTF") || glb_extension {
        split_glb(bytes).map_err(|detail| ModelError::Malformed {
            file: file.to_string(),
            detail,
        })?
    } else {
        (bytes, None)
    };
    let (doc, compressed, webp_sources) = parse_document(file, json)?;
    // The nodes' transforms as the JSON's doubles (gltf-json reads them as f32),
    // from the JSON parse_document has validated.
    let transforms = serde_json::from_slice::<serde_json::Value>(json)
        .ok()
        .and_then(|v| v.get("nodes").map(placement::local_transforms))
        .unwrap_or_default();
    let budget = Budget::new(options.memory_limit);
    budget
        .charge(bytes.len() as u64, || "the file itself".to_string())
        .map_err(|detail| ModelError::TooLarge {
            file: file.to_string(),
            detail,
        })?;
    estimate(file, &doc, options.charts, &budget)?;
    let buffers = Buffers::new(file, &doc, base, bin, options, &budget, compressed);
    Loader {
        file,
        base,
        buffers: &buffers,
        webp_sources,
        budget: &budget,
        options,
        transforms: &transforms,
        anchor: None,
        out: Output::default(),
    }
    .run(&doc)
}

/// Splits a GLB container into its JSON chunk and optional BIN chunk.
fn split_glb(bytes: &[u8]) -> Result<(&[u8], Option<&[u8]>), String> {
    let u32_at = |at: usize| -> Option<usize> {
        let b: [u8; 4] = bytes.get(at..at + 4)?.try_into().ok()?;
        usize::try_from(u32::from_le_bytes(b)).ok()
    };
    if bytes.len() < 12 {
        return Err(format!(
            "truncated GLB: {} bytes, shorter than the 12-byte header",
            bytes.len()
        ));
    }
    if &bytes[..4] != b"glTF" {
        return Err(format!(
            "not a GLB file: bad magic \"{}\" (expected \"glTF\")",
            bytes[..4].escape_ascii()
        ));
    }
    let version = u32_at(4).unwrap_or(0);
    if version != 2 {
        return Err(format!(
            "malformed GLB: unsupported container version {version} (expected 2)"
        ));
    }
    let length = u32_at(8).unwrap_or(0);
    if length > bytes.len() {
        return Err(format!(
            "truncated GLB: the header says {length} bytes, the file has {}",
            bytes.len()
        ));
    }
    if length < 12 {
        return Err(format!(
            "malformed GLB: the header's length {length} is shorter than the header"
        ));
    }
    let mut at = 12;
    let mut json = None;
    let mut bin = None;
    let mut chunk = 0;
    while at < length {
        let (Some(chunk_len), Some(kind)) = (u32_at(at), bytes.get(at + 4..at + 8)) else {
            return Err(format!(
                "truncated GLB: chunk {chunk} header at byte {at} is cut off"
            ));
        };
        let start = at + 8;
        let end = start
            .checked_add(chunk_len)
            .filter(|&e| e <= length)
            .ok_or_else(|| {
                format!(
                    "truncated GLB: chunk {chunk} (\"{}\") says {chunk_len} bytes, {} remain",
                    kind.escape_ascii(),
                    length.saturating_sub(start)
                )
            })?;
        match (chunk, kind) {
            (0, b"JSON") => json = Some(&bytes[start..end]),
            (0, _) => {
                return Err(format!(
                    "malformed GLB: the first chunk is \"{}\", not JSON",
                    kind.escape_ascii()
                ))
            }
            (1, b"BIN\0") => bin = Some(&bytes[start..end]),
            _ => {} // unknown chunks are to be ignored
        }
        // Chunks are 4-byte aligned.
        at = end.saturating_add(3) & !3;
        chunk += 1;
    }
    let json = json.ok_or_else(|| "malformed GLB: no JSON chunk".to_string())?;
    Ok((json, bin))
}

/// JSON syntax, then required extensions, then the schema.
/// Per texture, the image its `EXT_texture_webp` extension names.
type WebpSources = Vec<Option<usize>>;

fn parse_document(
    file: &str,
    json: &[u8],
) -> Result<
    (
        ::gltf::Document,
        Vec<Option<meshopt_views::MeshoptView>>,
        WebpSources,
    ),
    ModelError,
> {
    let value: serde_json::Value =
        serde_json::from_slice(json).map_err(|e| ModelError::Malformed {
            file: file.to_string(),
            detail: format!("malformed glTF JSON: {}", shorten(&e.to_string())),
        })?;
    if let Some(required) = value.get("extensionsRequired").and_then(|r| r.as_array()) {
        if let Some(extension) = required
            .iter()
            .filter_map(|e| e.as_str())
            .find(|e| !SUPPORTED_EXTENSIONS.contains(e))
        {
            return Err(ModelError::UnsupportedExtension {
                file: file.to_string(),
                extension: crate::util::error::clip(
                    extension,
                    crate::util::error::MAX_QUOTED_CHARS,
                ),
            });
        }
    }
    let invalid = |detail: String| ModelError::Invalid {
        file: file.to_string(),
        detail,
    };
    if let Some(version) = value
        .get("asset")
        .and_then(|a| a.get("version"))
        .and_then(|v| v.as_str())
    {
        if !version.starts_with("2.") && version != "2" {
            return Err(invalid(format!(
                "glTF version {} is not supported (rptam reads 2.x)",
                quote(version)
            )));
        }
    }
    // rptam ignores cameras and animations, so their schema errors must not reject a
    // model (Khronos' Duck.gltf has a camera without the required `type`): each camera
    // becomes a valid placeholder (node references stay valid), animations are dropped.
    let mut value = value;
    // `extras` may hold any JSON; gltf-json without its `extras` feature only takes
    // objects there, and rptam reads none of them.
    remove_extras(&mut value);
    if let Some(object) = value.as_object_mut() {
        object.remove("animations");
        if let Some(cameras) = object.get_mut("cameras").and_then(|c| c.as_array_mut()) {
            for camera in cameras {
                *camera = serde_json::json!({"type": "perspective", "perspective": {"yfov": 1.0, "znear": 0.1}});
            }
        }
    }
    // JSON has one number type: `1.0` is as much an integer as `1` (counts, indices,
    // enums), which gltf-json's typed fields would refuse.
    integral_floats_to_integers(&mut value);
    let compressed = meshopt_views::parse(&value).map_err(invalid)?;
    let webp_sources = webp_sources(&value).map_err(invalid)?;
    let root: ::gltf::json::Root =
        serde_json::from_value(value).map_err(|e| invalid(shorten(&e.to_string())))?;
    // gltf-json's own validation indexes `accessors` with POSITION unchecked (a panic).
    for (m, mesh) in root.meshes.iter().enumerate() {
        for (p, primitive) in mesh.primitives.iter().enumerate() {
            let position = primitive
                .attributes
                .get(&::gltf::json::validation::Checked::Valid(
                    Semantic::Positions,
                ));
            if let Some(index) = position.filter(|i| i.value() >= root.accessors.len()) {
                return Err(invalid(format!(
                    "meshes[{m}].primitives[{p}].attributes[\"POSITION\"]: accessor {} does not exist ({} accessors)",
                    index.value(),
                    root.accessors.len()
                )));
            }
        }
    }
    // gltf-json's validation, less what it refuses and the specification allows: an
    // accessor without `bufferView` (zeros, or its sparse values), and required
    // extensions it does not know (checked above against rptam's own list).
    let mut errors = Vec::new();
    {
        use ::gltf::json::validation::{Error, Validate};
        root.validate(&root, ::gltf::json::Path::new, &mut |path, error| {
            let path = path().to_string();
            let allowed = match error {
                Error::Missing => path.starts_with("accessors[") && path.ends_with("].bufferView"),
                Error::Unsupported => path.starts_with("extensionsRequired"),
                _ => false,
            };
            if !allowed {
                errors.push((path, error));
            }
        });
    }
    if !errors.is_empty() {
        let mut text: Vec<String> = errors
            .iter()
            .take(8)
            .map(|(path, err)| shorten(&format!("{path}: {err}")))
            .collect();
        if errors.len() > 8 {
            text.push(format!("and {} more", errors.len() - 8));
        }
        return Err(invalid(text.join("; ")));
    }
    check_images(&root).map_err(invalid)?;
    if let Some((k, m)) = compressed
        .iter()
        .enumerate()
        .find_map(|(k, m)| m.as_ref().map(|m| (k, m)))
        .filter(|(_, m)| m.buffer >= root.buffers.len())
    {
        return Err(invalid(format!(
            "bufferViews[{k}].extensions.EXT_meshopt_compression.buffer: buffer {} does not exist ({} buffers)",
            m.buffer,
            root.buffers.len()
        )));
    }
    if let Some((k, image)) = webp_sources
        .iter()
        .enumerate()
        .find_map(|(k, s)| s.map(|s| (k, s)))
        .filter(|&(_, s)| s >= root.images.len())
    {
        return Err(invalid(format!(
            "textures[{k}].extensions.EXT_texture_webp.source: image {image} does not exist ({} images)",
            root.images.len()
        )));
    }
    Ok((
        ::gltf::Document::from_json_without_validation(root),
        compressed,
        webp_sources,
    ))
}

/// Per texture of the raw document, the `source` of its `EXT_texture_webp` object.
fn webp_sources(root: &serde_json::Value) -> Result<WebpSources, String> {
    let Some(textures) = root.get("textures").and_then(|t| t.as_array()) else {
        return Ok(Vec::new());
    };
    textures
        .iter()
        .enumerate()
        .map(|(k, t)| {
            let Some(ext) = t.get("extensions").and_then(|e| e.get("EXT_texture_webp")) else {
                return Ok(None);
            };
            ext.get("source")
                .and_then(|s| s.as_u64())
                .and_then(|s| usize::try_from(s).ok())
                .map(Some)
                .ok_or_else(|| {
                    format!(
                        "textures[{k}].extensions.EXT_texture_webp.source: missing or not an image index"
                    )
                })
        })
        .collect()
}

/// Every image has a source the loader can read: a `uri`, or a `bufferView` with its
/// `mimeType` (the specification requires one of the two, and `mimeType` with a
/// buffer view); the gltf crate assumes as much when asked for the source.
fn check_images(root: &::gltf::json::Root) -> Result<(), String> {
    for (k, image) in root.images.iter().enumerate() {
        match (&image.uri, &image.buffer_view, &image.mime_type) {
            (Some(_), None, _) | (None, Some(_), Some(_)) => {}
            (Some(_), Some(_), _) => {
                return Err(format!(
                    "images[{k}]: has both uri and bufferView (expected exactly one)"
                ))
            }
            (None, Some(_), None) => {
                return Err(format!(
                    "images[{k}].mimeType: missing (an image in a bufferView needs one: \"image/png\" or \"image/jpeg\")"
                ))
            }
            (None, None, _) => {
                return Err(format!(
                    "images[{k}]: has neither uri nor bufferView (expected one of them)"
                ))
            }
        }
    }
    Ok(())
}

/// Rewrites every number that is an integer written with a fraction or exponent
/// (`1.0`, `4e2`) as an integer, at any depth. Float fields read integers as well,
/// so only the JSON's spelling changes.
fn integral_floats_to_integers(value: &mut serde_json::Value) {
    match value {
        serde_json::Value::Number(n) if n.is_f64() => {
            let x = n.as_f64().unwrap_or(f64::NAN);
            // Beyond 2^53 not every integer is a double; those stay as they are.
            if x.fract() == 0.0 && x.abs() <= 9007199254740992.0 {
                *value = if x < 0.0 {
                    serde_json::Value::from(x as i64)
                } else {
                    serde_json::Value::from(x as u64)
                };
            }
        }
        serde_json::Value::Object(object) => {
            object.values_mut().for_each(integral_floats_to_integers)
        }
        serde_json::Value::Array(array) => array.iter_mut().for_each(integral_floats_to_integers),
        _ => {}
    }
}

/// Removes every `extras` member, at any depth (serde_json limits the depth to 128).
fn remove_extras(value: &mut serde_json::Value) {
    match value {
        serde_json::Value::Object(object) => {
            object.remove("extras");
            object.values_mut().for_each(remove_extras);
        }
        serde_json::Value::Array(array) => array.iter_mut().for_each(remove_extras),
        _ => {}
    }
}

/// The file's buffers, each read the first time an accessor or an image reads it:
/// a buffer nothing reads is never loaded (nor its file opened), and a GLB without
/// a BIN chunk, or with a shorter one, is fine as long as nothing reads past it.
struct Buffers<'a> {
    file: &'a str,
    doc: &'a ::gltf::Document,
    base: &'a Path,
    bin: Option<&'a [u8]>,
    options: &'a LoadOptions,
    budget: &'a Budget,
    loaded: Vec<std::cell::OnceCell<Cow<'a, [u8]>>>,
    /// Per buffer view, its `EXT_meshopt_compression` source, and the decoded bytes
    /// once read.
    compressed: Vec<Option<meshopt_views::MeshoptView>>,
    decoded: Vec<std::cell::OnceCell<Vec<u8>>>,
}

impl<'a> Buffers<'a> {
    fn new(
        file: &'a str,
        doc: &'a ::gltf::Document,
        base: &'a Path,
        bin: Option<&'a [u8]>,
        options: &'a LoadOptions,
        budget: &'a Budget,
        compressed: Vec<Option<meshopt_views::MeshoptView>>,
    ) -> Self {
        Self {
            file,
            doc,
            base,
            bin,
            options,
            budget,
            loaded: (0..doc.buffers().len())
                .map(|_| std::cell::OnceCell::new())
                .collect(),
            decoded: (0..compressed.len())
                .map(|_| std::cell::OnceCell::new())
                .collect(),
            compressed,
        }
    }

    /// The decoded bytes of a buffer view that `EXT_meshopt_compression` compresses
    /// (decoded the first time), or `None` for a plain one.
    fn decoded_view(
        &self,
        view: &::gltf::buffer::View,
        oob: &dyn Fn(String) -> ModelError,
    ) -> Result<Option<&[u8]>, ModelError> {
        let (Some(Some(m)), Some(cell)) = (
            self.compressed.get(view.index()),
            self.decoded.get(view.index()),
        ) else {
            return Ok(None);
        };
        if let Some(data) = cell.get() {
            return Ok(Some(data));
        }
        let what = || format!("buffer view {} (EXT_meshopt_compression)", view.index());
        let fail = |detail: String| oob(format!("{}: {detail}", what()));
        let size = m
            .count
            .checked_mul(m.stride)
            .filter(|&n| n as u64 <= MAX_FILE_BYTES)
            .ok_or_else(|| {
                fail(format!(
                    "{} elements of {} bytes are more than rptam's limit of {MAX_FILE_BYTES} bytes",
                    m.count, m.stride
                ))
            })?;
        if size < view.length() {
            return Err(fail(format!(
                "decodes to {} elements of {} bytes ({size} bytes), less than its byteLength {}",
                m.count,
                m.stride,
                view.length()
            )));
        }
        self.budget
            .charge(size as u64, what)
            .map_err(|detail| ModelError::TooLarge {
                file: self.file.to_string(),
                detail,
            })?;
        let Some(source) = self.doc.buffers().nth(m.buffer) else {
            return Err(fail(format!("buffer {} does not exist", m.buffer)));
        };
        let data = self.get(&source)?;
        let data = &data[..source.length().min(data.len())];
        let encoded = m
            .offset
            .checked_add(m.length)
            .filter(|&end| end <= data.len())
            .map(|end| &data[m.offset..end])
            .ok_or_else(|| {
                fail(format!(
                    "its compressed bytes {} to {} extend past the end of buffer {} ({} bytes)",
                    m.offset,
                    m.offset.saturating_add(m.length),
                    m.buffer,
                    data.len()
                ))
            })?;
        let mut decoded = meshopt_views::decode(m, encoded).map_err(fail)?;
        decoded.truncate(view.length());
        Ok(Some(cell.get_or_init(|| decoded)))
    }

    /// The buffer's first `byteLength` bytes, read now if they were not yet.
    fn get(&self, buffer: &::gltf::Buffer) -> Result<&[u8], ModelError> {
        let Some(cell) = self.loaded.get(buffer.index()) else {
            // The document was validated: every buffer view names a buffer.
            return Ok(&[]);
        };
        if let Some(data) = cell.get() {
            return Ok(data);
        }
        let data = self.load(buffer)?;
        Ok(cell.get_or_init(|| data))
    }

    fn load(&self, buffer: &::gltf::Buffer) -> Result<Cow<'a, [u8]>, ModelError> {
        let (file, base, bin, options) = (self.file, self.base, self.bin, self.options);
        let uri = match buffer.source() {
            ::gltf::buffer::Source::Uri(uri) => Some(uri),
            ::gltf::buffer::Source::Bin => None,
        };
        let error = |detail: String| ModelError::Buffer {
            file: file.to_string(),
            buffer: buffer.index(),
            name: match uri {
                Some(u) if !u.starts_with("data:") => format!(" ({})", quote(u)),
                Some(_) => " (data URI)".to_string(),
                None => " (GLB binary chunk)".to_string(),
            },
            detail,
        };
        let length = buffer.length();
        if length as u64 > MAX_FILE_BYTES {
            return Err(error(format!(
                "byteLength {length} is larger than rptam's limit of {MAX_FILE_BYTES} bytes"
            )));
        }
        let data: Cow<'a, [u8]> = match uri {
            None => Cow::Borrowed(bin.map(|b| &b[..length.min(b.len())]).ok_or_else(|| {
                error("the file has no GLB binary chunk to refer to".to_string())
            })?),
            Some(uri) => {
                self.budget
                    .charge(length as u64, || format!("buffer {}", buffer.index()))
                    .map_err(|e| ModelError::TooLarge {
                        file: file.to_string(),
                        detail: e,
                    })?;
                Cow::Owned(if uri.starts_with("data:") {
                    decode_data_uri(uri, length).map_err(|e| error(format!("bad data URI: {e}")))?
                } else if uri.contains(':') {
                    return Err(error(
                        "unsupported URI scheme (only relative paths and data URIs)".to_string(),
                    ));
                } else {
                    let relative = percent_decode(uri).ok_or_else(|| {
                        error("the URI is not valid UTF-8 after percent-decoding".to_string())
                    })?;
                    let full = resolve_uri(base, &relative, options.allow_outside_folder)
                        .map_err(error)?;
                    read_regular_file(&full, length as u64, false).map_err(|e| {
                        error(format!(
                            "cannot read {}: {e}",
                            quote(&full.display().to_string())
                        ))
                    })?
                })
            }
        };
        // A GLB's BIN chunk may be shorter than its byteLength: views past its end
        // are refused when read (`view_bytes`).
        if data.len() < length && uri.is_some() {
            return Err(error(format!(
                "has {} bytes, but its byteLength is {length}",
                data.len(),
            )));
        }
        Ok(data)
    }
}

/// The file a relative URI names, checked to be inside `base` (after resolving `..`
/// and symbolic links) unless `allow_outside`.
fn resolve_uri(base: &Path, relative: &str, allow_outside: bool) -> Result<PathBuf, String> {
    // `Path::new("model.gltf").parent()` is "", which cannot be canonicalized.
    let base = if base.as_os_str().is_empty() {
        Path::new(".")
    } else {
        base
    };
    let full = base.join(relative);
    if allow_outside {
        return Ok(full);
    }
    const HOW: &str = "URIs must name files inside the model's folder (the library's \
                       LoadOptions::allow_outside_folder, the CLI's --allow-outside-uris \
                       allow others)";
    if Path::new(relative).is_absolute() {
        return Err(format!("is an absolute path; {HOW}"));
    }
    let cannot = |path: &Path, e: std::io::Error| {
        format!("cannot read {}: {e}", quote(&path.display().to_string()))
    };
    let folder = base.canonicalize().map_err(|e| cannot(base, e))?;
    let target = full.canonicalize().map_err(|e| cannot(&full, e))?;
    if !target.starts_with(&folder) {
        return Err(format!(
            "resolves to {}, outside the model's folder {}; {HOW}",
            quote(&target.display().to_string()),
            quote(&folder.display().to_string())
        ));
    }
    Ok(target)
}

/// The first `length` bytes of a `data:[<media type>];base64,<data>` URI (only
/// base64 data URIs hold binary buffers).
fn decode_data_uri(uri: &str, length: usize) -> Result<Vec<u8>, String> {
    let rest = &uri["data:".len()..];
    let comma = rest
        .find(',')
        .ok_or_else(|| "no ',' after the media type".to_string())?;
    if !rest[..comma].ends_with(";base64") {
        return Err("only base64 data URIs are supported (\";base64,\" is missing)".into());
    }
    decode_base64(&rest.as_bytes()[comma + 1..], length)
}

/// Standard base64 (with or without `=` padding) to at most `limit` bytes; decoding
/// stops once `limit` bytes are out.
pub(super) fn decode_base64(text: &[u8], limit: usize) -> Result<Vec<u8>, String> {
    fn sextet(c: u8) -> Option<u32> {
        match c {
            b'A'..=b'Z' => Some(u32::from(c - b'A')),
            b'a'..=b'z' => Some(u32::from(c - b'a') + 26),
            b'0'..=b'9' => Some(u32::from(c - b'0') + 52),
            b'+' => Some(62),
            b'/' => Some(63),
            _ => None,
        }
    }
    let data = text
        .strip_suffix(b"==")
        .or_else(|| text.strip_suffix(b"="))
        .unwrap_or(text);
    if data.len() % 4 == 1 {
        return Err(format!(
            "{} base64 characters is not a valid length",
            text.len()
        ));
    }
    let mut out = Vec::with_capacity(limit.min(data.len() / 4 * 3 + 2));
    for (k, group) in data.chunks(4).enumerate() {
        if out.len() >= limit {
            break;
        }
        let mut bits = 0u32;
        for (i, &c) in group.iter().enumerate() {
            let v = sextet(c).ok_or_else(|| {
                format!(
                    "{} at character {} is not a base64 digit",
                    quote(&char::from(c).to_string()),
                    k * 4 + i
                )
            })?;
            bits |= v << (18 - 6 * i);
        }
        out.extend_from_slice(&bits.to_be_bytes()[1..group.len()]);
    }
    out.truncate(limit);
    Ok(out)
}

/// `%XX` escapes to bytes; `None` if the result is not UTF-8.
fn percent_decode(s: &str) -> Option<String> {
    let b = s.as_bytes();
    let mut out = Vec::with_capacity(b.len());
    let mut i = 0;
    while i < b.len() {
        let hex = |k: usize| b.get(k).and_then(|c| char::from(*c).to_digit(16));
        match (b[i], hex(i + 1), hex(i + 2)) {
            (b'%', Some(h), Some(l)) => {
                out.push((h * 16 + l) as u8);
                i += 3;
            }
            (c, _, _) => {
                out.push(c);
                i += 1;
            }
        }
    }
    String::from_utf8(out).ok()
}

#[derive(Default)]
struct Output {
    vertices: Vec<Vertex>,
    /// The vertices' positions in f64, relative to the anchor.
    positions: Vec<DVec3>,
    indices: Vec<u32>,
    area_sum: f64,
    /// Per glTF image used as a base colour texture, its layer.
    image_layers: HashMap<usize, usize>,
    images: Vec<image::RgbaImage>,
    /// The first base colour texture's sampler, and whether others differ.
    sampling: Option<Sampling>,
    samplers_differ: bool,
    /// Base colour textures without `source`, by index.
    sourceless_textures: std::collections::BTreeSet<usize>,
    triangle_primitives: usize,
    charted_primitives: usize,
    skipped_primitives: usize,
}

struct Loader<'a> {
    file: &'a str,
    /// The folder relative URIs resolve against.
    base: &'a Path,
    buffers: &'a Buffers<'a>,
    /// Per texture, its `EXT_texture_webp` image.
    webp_sources: WebpSources,
    /// What the load may still allocate.
    budget: &'a Budget,
    options: &'a LoadOptions,
    /// Each node's transform from the JSON's doubles.
    transforms: &'a [LocalTransform],
    /// The model frame's origin in the file's world: the translation of the first
    /// mesh node reached (see [`placement`]).
    anchor: Option<DVec3>,
    out: Output,
}

impl Loader<'_> {
    fn run(mut self, doc: &::gltf::Document) -> Result<Model, ModelError> {
        if doc.meshes().len() == 0 {
            return Err(ModelError::NoMeshes {
                file: self.file.to_string(),
            });
        }
        let scenes: Vec<::gltf::Scene> = match doc.default_scene() {
            Some(scene) => vec![scene],
            None => doc.scenes().collect(),
        };
        if scenes.is_empty() {
            for mesh in doc.meshes() {
                self.mesh(&mesh, DMat4::IDENTITY)?;
            }
        }
        for scene in &scenes {
            let mut seen = HashSet::new();
            // Depth first, in file order (the stack pops the last pushed first).
            let mut stack: Vec<(::gltf::Node, Placement)> =
                scene.nodes().map(|n| (n, Placement::IDENTITY)).collect();
            stack.reverse();
            while let Some((node, parent)) = stack.pop() {
                let node_error = |detail: &str| ModelError::Node {
                    file: self.file.to_string(),
                    node: node.index(),
                    detail: detail.to_string(),
                };
                if !seen.insert(node.index()) {
                    return Err(node_error(
                        "is reached twice (a cycle, or a node with two parents)",
                    ));
                }
                let local = self
                    .transforms
                    .get(node.index())
                    .copied()
                    .unwrap_or_default();
                let world = parent.then(&local);
                if !world.is_finite() {
                    return Err(node_error("its transform is not finite"));
                }
                if let Some(mesh) = node.mesh() {
                    let anchor = *self.anchor.get_or_insert(world.translation());
                    self.mesh(&mesh, world.relative_to(anchor))?;
                }
                let first = stack.len();
                stack.extend(node.children().map(|c| (c, world)));
                stack[first..].reverse();
            }
        }
        self.finish()
    }

    fn finish(self) -> Result<Model, ModelError> {
        let file = self.file.to_string();
        let out = self.out;
        if out.triangle_primitives == 0 && out.skipped_primitives == 0 {
            // The file has meshes (checked first): none of them is drawn.
            return Err(ModelError::NoTriangles {
                file,
                detail: "no primitive to draw: the meshes have none, or no node of the scene uses a mesh".into(),
            });
        }
        if out.indices.is_empty() {
            let detail = if out.triangle_primitives == 0 {
                "only points/lines"
            } else {
                "every triangle is degenerate"
            };
            return Err(ModelError::NoTriangles {
                file,
                detail: detail.to_string(),
            });
        }
        if out.area_sum.is_nan() || out.area_sum <= 0.0 {
            return Err(ModelError::NoTriangles {
                file,
                detail: "every triangle has zero area after the node transforms (a zero or \
                         singular matrix, or all positions equal)"
                    .to_string(),
            });
        }
        let (mut lo, mut hi) = (DVec3::INFINITY, DVec3::NEG_INFINITY);
        for &p in &out.positions {
            lo = lo.min(p);
            hi = hi.max(p);
        }
        let mut notes = Vec::new();
        if out.skipped_primitives > 0 {
            notes.push(format!(
                "{} of {} primitives are points or lines, which rptam does not draw (it hatches triangles only)",
                out.skipped_primitives,
                out.skipped_primitives + out.triangle_primitives
            ));
        }
        if !out.sourceless_textures.is_empty() {
            let list: Vec<String> = out
                .sourceless_textures
                .iter()
                .map(|k| k.to_string())
                .collect();
            notes.push(format!(
                "textures {} have no source (their image comes from an extension rptam does not read): the primitives using them as base colour texture get none",
                list.join(", ")
            ));
        }
        if out.samplers_differ {
            notes.push(
                "the base colour textures have different samplers: all are sampled with the first one's wrap and filter modes".to_string(),
            );
        }
        let textures = if out.images.is_empty() {
            None
        } else {
            let sampling = out.sampling.unwrap_or_default();
            Some(
                textures::array(out.images, sampling)
                    .map_err(|detail| ModelError::TooLarge { file, detail })?,
            )
        };
        Ok(Model {
            mesh: Mesh {
                vertices: out.vertices,
                indices: out.indices,
            },
            positions: out.positions,
            origin: self.anchor.unwrap_or(DVec3::ZERO).to_array(),
            textures,
            notes,
            bounds: (lo.to_array(), hi.to_array()),
            charted_primitives: out.charted_primitives,
            triangle_primitives: out.triangle_primitives,
        })
    }

    fn mesh(&mut self, mesh: &::gltf::Mesh, world: DMat4) -> Result<(), ModelError> {
        for primitive in mesh.primitives() {
            let name = mesh
                .name()
                .map(|n| format!(" ({})", quote(n)))
                .unwrap_or_default();
            let location = format!(
                "mesh {}{name} primitive {}",
                mesh.index(),
                primitive.index()
            );
            self.primitive(&primitive, &location, world)?;
        }
        Ok(())
    }

    fn primitive(
        &mut self,
        primitive: &::gltf::Primitive,
        location: &str,
        world: DMat4,
    ) -> Result<(), ModelError> {
        let file = self.file;
        let fail = |detail: String| ModelError::Primitive {
            file: file.to_string(),
            location: location.to_string(),
            detail,
        };
        match primitive.mode() {
            Mode::Triangles | Mode::TriangleStrip | Mode::TriangleFan => {}
            Mode::Points | Mode::Lines | Mode::LineLoop | Mode::LineStrip => {
                self.out.skipped_primitives += 1;
                return Ok(());
            }
        }
        self.out.triangle_primitives += 1;
        let position_accessor = primitive
            .get(&Semantic::Positions)
            .ok_or_else(|| fail("no POSITION attribute".into()))?;
        let positions = self.read(&position_accessor, location, "POSITION", Dimensions::Vec3)?;
        let count = positions.len() / 3;
        let positions: Vec<DVec3> = positions.chunks_exact(3).map(DVec3::from_slice).collect();
        self.check_finite(
            &positions.iter().map(|p| p.is_finite()).collect::<Vec<_>>(),
            location,
            "POSITION",
        )?;

        let read_attribute = |semantic: Semantic,
                              label: &str,
                              dims: Dimensions|
         -> Result<Option<Vec<f64>>, ModelError> {
            let Some(accessor) = primitive.get(&semantic) else {
                return Ok(None);
            };
            if accessor.count() != count {
                return Err(fail(format!(
                    "{label} has {} elements, POSITION has {count}",
                    accessor.count()
                )));
            }
            Ok(Some(self.read(&accessor, location, label, dims)?))
        };
        let normals = read_attribute(Semantic::Normals, "NORMAL", Dimensions::Vec3)?
            .map(|n| n.chunks_exact(3).map(DVec3::from_slice).collect::<Vec<_>>());
        let texcoords = read_attribute(Semantic::TexCoords(0), "TEXCOORD_0", Dimensions::Vec2)?
            .map(|t| t.chunks_exact(2).map(DVec2::from_slice).collect::<Vec<_>>());
        if let Some(n) = &normals {
            self.check_finite(
                &n.iter().map(|x| x.is_finite()).collect::<Vec<_>>(),
                location,
                "NORMAL",
            )?;
        }
        if let Some(t) = &texcoords {
            self.check_finite(
                &t.iter().map(|x| x.is_finite()).collect::<Vec<_>>(),
                location,
                "TEXCOORD_0",
            )?;
        }
        let colors = self.vertex_colors(primitive, location, count)?;
        let material_uvs = self.material_uvs(primitive, location, count)?;

        // Indices.
        let indices: Vec<usize> = match primitive.indices() {
            Some(accessor) => {
                if !matches!(
                    accessor.data_type(),
                    DataType::U8 | DataType::U16 | DataType::U32
                ) {
                    return Err(fail(format!(
                        "indices accessor {} has component type {:?}, expected an unsigned integer",
                        accessor.index(),
                        accessor.data_type()
                    )));
                }
                let raw = self.read(&accessor, location, "indices", Dimensions::Scalar)?;
                raw.iter()
                    .enumerate()
                    .map(|(position, &i)| {
                        // Unsigned integers read exactly into f64.
                        let index = i as u64;
                        usize::try_from(index).ok().filter(|&i| i < count).ok_or(
                            ModelError::IndexOutOfRange {
                                file: file.to_string(),
                                location: location.to_string(),
                                position,
                                index,
                                vertex_count: count,
                            },
                        )
                    })
                    .collect::<Result<_, _>>()?
            }
            None => (0..count).collect(),
        };
        if primitive.mode() == Mode::Triangles && indices.len() % 3 != 0 {
            return Err(fail(format!(
                "{} indices do not make whole triangles (TRIANGLES needs a multiple of 3)",
                indices.len()
            )));
        }
        let triangles = triangulate(primitive.mode(), &indices);

        // Transform.
        let positions: Vec<DVec3> = positions
            .iter()
            .map(|&p| world.transform_point3(p))
            .collect();
        let transformed_ok: Vec<bool> = positions
            .iter()
            .map(|p| p.is_finite() && p.as_vec3().is_finite())
            .collect();
        self.check_finite(
            &transformed_ok,
            location,
            "POSITION after the node transform",
        )?;
        let linear = DMat3::from_mat4(world);
        let det = linear.determinant();
        let normal_matrix = (det.abs() > 1e-300)
            .then(|| linear.inverse().transpose())
            .filter(|m| m.is_finite());

        let face_normals = || {
            let mut acc = vec![DVec3::ZERO; count];
            for t in &triangles {
                let [a, b, c] = t.map(|k| positions[k]);
                // Mirroring transforms reverse the winding.
                let n = (b - a).cross(c - a) * det.signum();
                for &k in t {
                    acc[k] += n;
                }
            }
            acc
        };
        let normals: Vec<DVec3> = match (normals, normal_matrix) {
            (Some(n), Some(m)) => {
                let mut out: Vec<DVec3> = n.iter().map(|&x| m * x).collect();
                if out
                    .iter()
                    .any(|x| x.length_squared() == 0.0 || !x.is_finite())
                {
                    let faces = face_normals();
                    for (o, f) in out.iter_mut().zip(faces) {
                        if o.length_squared() == 0.0 || !o.is_finite() {
                            *o = f;
                        }
                    }
                }
                out
            }
            _ => face_normals(),
        };
        let normals: Vec<DVec3> = normals
            .iter()
            .map(|n| n.try_normalize().unwrap_or(DVec3::Z))
            .collect();

        // Own UVs, unless charts are forced or more than 1% of the area has UVs
        // that are degenerate or stretched past what strokes can follow.
        let usable = |t: &Vec<DVec2>| {
            self.options.charts == Charts::Auto
                && charts::overstretched_area(&positions, t, &triangles) <= 0.01
        };
        let (uvs, triangles, source) = match texcoords {
            Some(t) if usable(&t) => (t, triangles, None),
            _ => {
                self.out.charted_primitives += 1;
                let charted = charts::box_charts(&positions, &triangles, det < 0.0);
                (charted.uvs, charted.triangles, Some(charted.source))
            }
        };
        // Vertices split at chart borders copy their source vertex's attributes.
        fn pick<T: Copy>(source: &Option<Vec<usize>>, v: Vec<T>) -> Vec<T> {
            match source {
                Some(s) => s.iter().map(|&k| v[k]).collect(),
                None => v,
            }
        }
        let positions = pick(&source, positions);
        let normals = pick(&source, normals);
        let colors = pick(&source, colors);
        let material_uvs = pick(&source, material_uvs);
        let count = positions.len();
        let (tangent_u, tangent_v) = tangent_frame(&positions, &uvs, &triangles);

        let area: f64 = triangles
            .iter()
            .map(|t| {
                let [a, b, c] = t.map(|k| positions[k]);
                0.5 * (b - a).cross(c - a).length()
            })
            .filter(|a| a.is_finite())
            .sum();
        if area.is_finite() {
            self.out.area_sum += area;
        }

        // Append.
        let base = self.out.vertices.len();
        if base + count > MAX_VERTICES {
            return Err(ModelError::TooLarge {
                file: file.to_string(),
                detail: format!("more than {MAX_VERTICES} vertices"),
            });
        }
        let f3 = |v: DVec3| {
            let f = v.as_vec3();
            if f.is_finite() {
                f.to_array()
            } else {
                [0.0; 3]
            }
        };
        self.out.positions.extend_from_slice(&positions);
        self.out.vertices.extend((0..count).map(|k| Vertex {
            position: positions[k].as_vec3().to_array(),
            normal: f3(normals[k]),
            uv: uvs[k].as_vec2().to_array(),
            tangent_u: f3(tangent_u[k]),
            tangent_v: f3(tangent_v[k]),
            color: colors[k],
            material_uv: material_uvs[k],
            uv_origin: [0.0; 4],
        }));
        // base + k < MAX_VERTICES < u32::MAX.
        self.out
            .indices
            .extend(triangles.iter().flatten().map(|&k| (base + k) as u32));
        Ok(())
    }

    /// Per vertex, the material's base colour factor times `COLOR_0` (VEC3 or VEC4,
    /// float or normalized integers; without it, white), linear RGBA in [0, 1].
    fn vertex_colors(
        &self,
        primitive: &::gltf::Primitive,
        location: &str,
        count: usize,
    ) -> Result<Vec<[f32; 4]>, ModelError> {
        let factor = primitive
            .material()
            .pbr_metallic_roughness()
            .base_color_factor()
            .map(|c| {
                if c.is_finite() {
                    c.clamp(0.0, 1.0)
                } else {
                    1.0
                }
            });
        let Some(accessor) = primitive.get(&Semantic::Colors(0)) else {
            return Ok(vec![factor; count]);
        };
        let fail = |detail: String| ModelError::Primitive {
            file: self.file.to_string(),
            location: location.to_string(),
            detail,
        };
        let dims = match accessor.dimensions() {
            d @ (Dimensions::Vec3 | Dimensions::Vec4) => d,
            other => {
                return Err(fail(format!(
                    "COLOR_0 accessor {} is {other:?}, expected Vec3 or Vec4",
                    accessor.index()
                )))
            }
        };
        // glTF 2.0, meshes: COLOR_n is float, normalized unsigned byte or normalized
        // unsigned short.
        let allowed = match accessor.data_type() {
            DataType::F32 => true,
            DataType::U8 | DataType::U16 => accessor.normalized(),
            _ => false,
        };
        if !allowed {
            return Err(fail(format!(
                "COLOR_0 accessor {} has component type {}; expected float, normalized unsigned byte or normalized unsigned short",
                accessor.index(),
                component_name(accessor.data_type(), accessor.normalized())
            )));
        }
        if accessor.count() != count {
            return Err(fail(format!(
                "COLOR_0 has {} elements, POSITION has {count}",
                accessor.count()
            )));
        }
        let values = self.read(&accessor, location, "COLOR_0", dims)?;
        self.check_finite(
            &values
                .chunks_exact(dims.multiplicity())
                .map(|c| c.iter().all(|v| v.is_finite()))
                .collect::<Vec<_>>(),
            location,
            "COLOR_0",
        )?;
        Ok(values
            .chunks_exact(dims.multiplicity())
            .map(|c| {
                let mut rgba = factor;
                for (k, v) in c.iter().enumerate() {
                    rgba[k] = (factor[k] * *v as f32).clamp(0.0, 1.0);
                }
                rgba
            })
            .collect())
    }

    /// Per vertex, the base colour texture's coordinates (its `texCoord` set, with
    /// `KHR_texture_transform` applied) and layer; `[0, 0, -1]` (no texture) for a
    /// material without one.
    fn material_uvs(
        &mut self,
        primitive: &::gltf::Primitive,
        location: &str,
        count: usize,
    ) -> Result<Vec<[f32; 3]>, ModelError> {
        let Some(info) = primitive
            .material()
            .pbr_metallic_roughness()
            .base_color_texture()
        else {
            return Ok(vec![[0.0, 0.0, -1.0]; count]);
        };
        let transform = info.texture_transform();
        let set = transform
            .as_ref()
            .and_then(|t| t.tex_coord())
            .unwrap_or(info.tex_coord());
        let semantic = format!("TEXCOORD_{set}");
        let fail = |detail: String| ModelError::Primitive {
            file: self.file.to_string(),
            location: location.to_string(),
            detail,
        };
        let accessor = primitive.get(&Semantic::TexCoords(set)).ok_or_else(|| {
            fail(format!(
                "the material's baseColorTexture reads {semantic}, which the primitive does not have"
            ))
        })?;
        if accessor.count() != count {
            return Err(fail(format!(
                "{semantic} has {} elements, POSITION has {count}",
                accessor.count()
            )));
        }
        let Some(layer) = self.texture_layer(&info.texture())? else {
            return Ok(vec![[0.0, 0.0, -1.0]; count]);
        };
        let layer = layer as f32;
        let values = self.read(&accessor, location, &semantic, Dimensions::Vec2)?;
        self.check_finite(
            &values.iter().map(|v| v.is_finite()).collect::<Vec<_>>(),
            location,
            &semantic,
        )
        .map_err(|e| match e {
            // `values` holds two numbers per vertex.
            ModelError::NonFinite {
                file,
                location,
                attribute,
                vertex,
            } => ModelError::NonFinite {
                file,
                location,
                attribute,
                vertex: vertex / 2,
            },
            other => other,
        })?;
        // The wrap modes the texture array is sampled with (the first texture's).
        let sampling = self.out.sampling.unwrap_or_default();
        let uvs: Vec<[f32; 3]> = values
            .chunks_exact(2)
            .map(|t| {
                let uv = DVec2::new(t[0], t[1]);
                let uv = match &transform {
                    Some(tr) => textures::transform(tr, uv, sampling),
                    None => uv,
                };
                [uv.x as f32, uv.y as f32, layer]
            })
            .collect();
        if let (Some(vertex), Some(tr)) = (
            uvs.iter().position(|c| !c.iter().all(|v| v.is_finite())),
            &transform,
        ) {
            return Err(fail(format!(
                "{semantic} of vertex {vertex} overflows under the base colour texture's KHR_texture_transform (offset {:?}, rotation {}, scale {:?}): the result is beyond the range of 32-bit floats (expected a transform that keeps texture coordinates finite)",
                tr.offset(),
                tr.rotation(),
                tr.scale()
            )));
        }
        Ok(uvs)
    }

    /// The array layer of a texture's image, decoding the image the first time;
    /// `None` for a texture without `source` (its image comes from an extension
    /// rptam does not read: the primitive gets no base colour texture, with a note).
    fn texture_layer(&mut self, texture: &::gltf::Texture) -> Result<Option<usize>, ModelError> {
        // EXT_texture_webp's image first (`source` is then a fallback, or absent).
        let webp = self
            .webp_sources
            .get(texture.index())
            .copied()
            .flatten()
            .and_then(|k| self.buffers.doc.images().nth(k));
        let Some(image) = webp.or_else(|| texture.source()) else {
            self.out.sourceless_textures.insert(texture.index());
            return Ok(None);
        };
        let sampling = textures::sampling(&texture.sampler());
        match self.out.sampling {
            None => self.out.sampling = Some(sampling),
            Some(first) => self.out.samplers_differ |= first != sampling,
        }
        if let Some(&layer) = self.out.image_layers.get(&image.index()) {
            return Ok(Some(layer));
        }
        let error = |detail: String| ModelError::Image {
            file: self.file.to_string(),
            image: image.index(),
            name: image
                .name()
                .map(|n| format!(" ({})", quote(n)))
                .unwrap_or_default(),
            detail,
        };
        // `check_images` made sure that each image has a uri or a buffer view with
        // a mimeType (the gltf crate's `Image::source` panics otherwise).
        let decoded = match image.source() {
            ::gltf::image::Source::View { view, mime_type } => {
                let bytes = self.view_bytes(&view, &error)?;
                textures::decode(bytes, Some(mime_type), self.budget)
            }
            ::gltf::image::Source::Uri { uri, mime_type } => {
                let bytes = if uri.starts_with("data:") {
                    decode_data_uri(uri, MAX_FILE_BYTES as usize)
                        .map_err(|e| error(format!("bad data URI: {e}")))?
                } else if uri.contains(':') {
                    return Err(error(
                        "unsupported URI scheme (only relative paths and data URIs)".to_string(),
                    ));
                } else {
                    let relative = percent_decode(uri).ok_or_else(|| {
                        error("the URI is not valid UTF-8 after percent-decoding".to_string())
                    })?;
                    let full = resolve_uri(self.base, &relative, self.options.allow_outside_folder)
                        .map_err(error)?;
                    read_regular_file(&full, MAX_FILE_BYTES, false).map_err(|e| {
                        error(format!(
                            "cannot read {}: {e}",
                            quote(&full.display().to_string())
                        ))
                    })?
                };
                let mime = mime_type.or_else(|| {
                    uri.strip_prefix("data:")
                        .and_then(|r| r.split([';', ',']).next())
                        .filter(|m| m.starts_with("image/"))
                });
                textures::decode(&bytes, mime, self.budget)
            }
        }
        .map_err(error)?;
        let layer = self.out.images.len();
        self.out.images.push(decoded);
        self.out.image_layers.insert(image.index(), layer);
        Ok(Some(layer))
    }

    fn check_finite(&self, ok: &[bool], location: &str, attribute: &str) -> Result<(), ModelError> {
        match ok.iter().position(|ok| !ok) {
            Some(vertex) => Err(ModelError::NonFinite {
                file: self.file.to_string(),
                location: location.to_string(),
                attribute: attribute.to_string(),
                vertex,
            }),
            None => Ok(()),
        }
    }

    /// Reads an accessor as `count * dims` f64 values, bounds-checked, with sparse
    /// substitution and normalized integers mapped to [0, 1] or [-1, 1].
    fn read(
        &self,
        accessor: &::gltf::Accessor,
        location: &str,
        semantic: &str,
        expected: Dimensions,
    ) -> Result<Vec<f64>, ModelError> {
        let oob = |detail: String| ModelError::AccessorOutOfBounds {
            file: self.file.to_string(),
            location: location.to_string(),
            accessor: accessor.index(),
            semantic: semantic.to_string(),
            detail,
        };
        let fail = |detail: String| ModelError::Primitive {
            file: self.file.to_string(),
            location: location.to_string(),
            detail: format!("{semantic} accessor {}: {detail}", accessor.index()),
        };
        if accessor.dimensions() != expected {
            return Err(fail(format!(
                "is {:?}, expected {expected:?}",
                accessor.dimensions()
            )));
        }
        let dims = expected.multiplicity();
        let count = accessor.count();
        if count > MAX_ACCESSOR_ELEMENTS {
            return Err(ModelError::TooLarge {
                file: self.file.to_string(),
                detail: format!(
                    "{location}: {semantic} accessor {} has {count} elements",
                    accessor.index()
                ),
            });
        }
        let ty = accessor.data_type();
        if let Err(expected) = attribute_type(semantic, ty, accessor.normalized()) {
            return Err(fail(format!(
                "has component type {}; expected {expected}",
                component_name(ty, accessor.normalized())
            )));
        }
        let size = ty.size();
        let element = size * dims;
        let mut values = vec![0.0f64; count * dims];
        if let Some(view) = accessor.view() {
            let stride = view.stride().unwrap_or(element);
            if stride < element {
                return Err(fail(format!(
                    "byteStride {stride} is smaller than an element ({element} bytes)"
                )));
            }
            let bytes = self.view_bytes(&view, &oob)?;
            let end = if count == 0 {
                Some(accessor.offset())
            } else {
                (count - 1)
                    .checked_mul(stride)
                    .and_then(|x| x.checked_add(accessor.offset()))
                    .and_then(|x| x.checked_add(element))
            };
            match end {
                Some(end) if end <= bytes.len() => {}
                _ => {
                    return Err(oob(format!(
                        "{count} elements of {element} bytes at offset {} with stride {stride} do not fit in buffer view {} ({} bytes)",
                        accessor.offset(),
                        view.index(),
                        bytes.len()
                    )))
                }
            }
            for (k, slot) in values.chunks_exact_mut(dims).enumerate() {
                let at = accessor.offset() + k * stride;
                for (c, v) in slot.iter_mut().enumerate() {
                    *v = component(&bytes[at + c * size..], ty, accessor.normalized());
                }
            }
        }
        if let Some(sparse) = accessor.sparse() {
            let n = sparse.count();
            if n > count {
                return Err(fail(format!(
                    "has {n} sparse values but only {count} elements"
                )));
            }
            let indices = sparse.indices();
            let index_ty = match indices.index_type() {
                ::gltf::accessor::sparse::IndexType::U8 => DataType::U8,
                ::gltf::accessor::sparse::IndexType::U16 => DataType::U16,
                ::gltf::accessor::sparse::IndexType::U32 => DataType::U32,
            };
            let index_bytes = self.view_bytes(&indices.view(), &oob)?;
            let value_bytes = self.view_bytes(&sparse.values().view(), &oob)?;
            let fits = |bytes: &[u8], offset: usize, each: usize| {
                n.checked_mul(each)
                    .and_then(|x| x.checked_add(offset))
                    .is_some_and(|end| end <= bytes.len())
            };
            if !fits(index_bytes, indices.offset(), index_ty.size())
                || !fits(value_bytes, sparse.values().offset(), element)
            {
                return Err(oob(format!(
                    "{n} sparse indices or values do not fit in their buffer views"
                )));
            }
            for k in 0..n {
                let at = indices.offset() + k * index_ty.size();
                let target = component(&index_bytes[at..], index_ty, false) as usize;
                if target >= count {
                    return Err(fail(format!(
                        "sparse index {target} is past the element count {count}"
                    )));
                }
                let from = sparse.values().offset() + k * element;
                for c in 0..dims {
                    values[target * dims + c] =
                        component(&value_bytes[from + c * size..], ty, accessor.normalized());
                }
            }
        }
        Ok(values)
    }

    /// The bytes of a buffer view, checked against its buffer.
    fn view_bytes<'b>(
        &'b self,
        view: &::gltf::buffer::View,
        oob: &dyn Fn(String) -> ModelError,
    ) -> Result<&'b [u8], ModelError> {
        if let Some(data) = self.buffers.decoded_view(view, oob)? {
            return Ok(data);
        }
        let buffer = view.buffer();
        let declared = buffer.length();
        let data = self.buffers.get(&buffer)?;
        let data = &data[..declared.min(data.len())];
        let end = view.offset().checked_add(view.length());
        match end {
            Some(end) if end <= data.len() => Ok(&data[view.offset()..end]),
            _ => Err(oob(format!(
                "buffer view {} (bytes {} to {}) extends past the end of buffer {} ({} bytes)",
                view.index(),
                view.offset(),
                view.offset().saturating_add(view.length()),
                buffer.index(),
                data.len()
            ))),
        }
    }
}

/// Whether a vertex attribute may have this component type: glTF 2.0's float (and
/// normalized unsigned byte and short for texture coordinates), and what
/// `KHR_mesh_quantization` adds (integers, plain or normalized, for positions and
/// texture coordinates; normalized signed ones for normals). The others (indices,
/// `COLOR_0`) are checked where they are read. `Err` says what is expected.
fn attribute_type(semantic: &str, ty: DataType, normalized: bool) -> Result<(), &'static str> {
    let ok = match (semantic, ty) {
        (_, DataType::F32) => true,
        ("POSITION", DataType::U32) => false,
        ("POSITION", _) => true,
        ("NORMAL", DataType::I8 | DataType::I16) => normalized,
        ("NORMAL", _) => false,
        (t, DataType::U32) if t.starts_with("TEXCOORD_") => false,
        (t, DataType::U8 | DataType::U16) if t.starts_with("TEXCOORD_") => true,
        (t, DataType::I8 | DataType::I16) if t.starts_with("TEXCOORD_") => true,
        _ => true,
    };
    if ok {
        return Ok(());
    }
    Err(match semantic {
        "POSITION" => "float, or with KHR_mesh_quantization a byte or short (signed or unsigned, normalized or not)",
        "NORMAL" => "float, or with KHR_mesh_quantization a normalized signed byte or short",
        _ => "float, a normalized unsigned byte or short, or with KHR_mesh_quantization a byte or short (signed or unsigned, normalized or not)",
    })
}

/// A component type as the specification names it (`normalized unsigned byte`).
fn component_name(ty: DataType, normalized: bool) -> String {
    let name = match ty {
        DataType::I8 => "signed byte",
        DataType::U8 => "unsigned byte",
        DataType::I16 => "signed short",
        DataType::U16 => "unsigned short",
        DataType::U32 => "unsigned int",
        DataType::F32 => "float",
    };
    if normalized {
        format!("normalized {name}")
    } else {
        name.to_string()
    }
}

/// One little-endian component at the start of `b` (the caller checked the length).
fn component(b: &[u8], ty: DataType, normalized: bool) -> f64 {
    fn take<const N: usize>(b: &[u8]) -> [u8; N] {
        let mut out = [0u8; N];
        for (o, i) in out.iter_mut().zip(b) {
            *o = *i;
        }
        out
    }
    match (ty, normalized) {
        (DataType::F32, _) => f64::from(f32::from_le_bytes(take(b))),
        (DataType::U8, false) => f64::from(u8::from_le_bytes(take(b))),
        (DataType::U8, true) => f64::from(u8::from_le_bytes(take(b))) / 255.0,
        (DataType::I8, false) => f64::from(i8::from_le_bytes(take(b))),
        (DataType::I8, true) => (f64::from(i8::from_le_bytes(take(b))) / 127.0).max(-1.0),
        (DataType::U16, false) => f64::from(u16::from_le_bytes(take(b))),
        (DataType::U16, true) => f64::from(u16::from_le_bytes(take(b))) / 65535.0,
        (DataType::I16, false) => f64::from(i16::from_le_bytes(take(b))),
        (DataType::I16, true) => (f64::from(i16::from_le_bytes(take(b))) / 32767.0).max(-1.0),
        (DataType::U32, false) => f64::from(u32::from_le_bytes(take(b))),
        (DataType::U32, true) => f64::from(u32::from_le_bytes(take(b))) / 4294967295.0,
    }
}

/// Triangle list from TRIANGLES / TRIANGLE_STRIP / TRIANGLE_FAN indices; triangles
/// with a repeated index (degenerate, e.g. strip restarts) are dropped.
fn triangulate(mode: Mode, indices: &[usize]) -> Vec<[usize; 3]> {
    let n = indices.len();
    let tris: Vec<[usize; 3]> = match mode {
        Mode::Triangles => indices
            .chunks_exact(3)
            .map(|t| [t[0], t[1], t[2]])
            .collect(),
        Mode::TriangleStrip => (0..n.saturating_sub(2))
            .map(|i| {
                if i % 2 == 0 {
                    [indices[i], indices[i + 1], indices[i + 2]]
                } else {
                    [indices[i + 1], indices[i], indices[i + 2]]
                }
            })
            .collect(),
        Mode::TriangleFan => (1..n.saturating_sub(1))
            .map(|i| [indices[i], indices[i + 1], indices[0]])
            .collect(),
        _ => Vec::new(),
    };
    tris.into_iter()
        .filter(|[a, b, c]| a != b && b != c && a != c)
        .collect()
}

/// Per-vertex dP/du and dP/dv: each triangle's solution of
/// `[e1 e2] = [dP/du dP/dv] [[du1 du2] [dv1 dv2]]`, averaged with the triangle's UV
/// area as weight. Triangles with a (near) singular UV mapping are left out.
fn tangent_frame(
    positions: &[DVec3],
    uvs: &[DVec2],
    triangles: &[[usize; 3]],
) -> (Vec<DVec3>, Vec<DVec3>) {
    let n = positions.len();
    let (mut su, mut sv, mut sw) = (vec![DVec3::ZERO; n], vec![DVec3::ZERO; n], vec![0.0f64; n]);
    for t in triangles {
        let [p0, p1, p2] = t.map(|k| positions[k]);
        let [t0, t1, t2] = t.map(|k| uvs[k]);
        let (e1, e2, d1, d2) = (p1 - p0, p2 - p0, t1 - t0, t2 - t0);
        let det = d1.x * d2.y - d2.x * d1.y;
        let scale = (d1.x.abs() + d2.x.abs()) * (d1.y.abs() + d2.y.abs());
        if !(det.abs() > 1e-9 * scale && det.abs() > 1e-300) {
            continue;
        }
        // Weighted by |det|: w * dP/du = sign(det) (e1 dv2 - e2 dv1).
        let s = det.signum();
        let du = (e1 * d2.y - e2 * d1.y) * s;
        let dv = (e2 * d1.x - e1 * d2.x) * s;
        if !(du.is_finite() && dv.is_finite()) {
            continue;
        }
        for &k in t {
            su[k] += du;
            sv[k] += dv;
            sw[k] += det.abs();
        }
    }
    let finish = |s: Vec<DVec3>| -> Vec<DVec3> {
        s.into_iter()
            .zip(&sw)
            .map(|(v, &w)| if w > 0.0 { v / w } else { DVec3::ZERO })
            .map(|v| if v.is_finite() { v } else { DVec3::ZERO })
            .collect()
    };
    (finish(su), finish(sv))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tangent_frame_of_a_mapped_quad() {
        // P = (2u, 3v, 0) over two triangles.
        let positions = [
            DVec3::ZERO,
            DVec3::new(2.0, 0.0, 0.0),
            DVec3::new(0.0, 3.0, 0.0),
            DVec3::new(2.0, 3.0, 0.0),
        ];
        let uvs = [DVec2::ZERO, DVec2::X, DVec2::Y, DVec2::ONE];
        let (tu, tv) = tangent_frame(&positions, &uvs, &[[0, 1, 2], [2, 1, 3]]);
        for k in 0..4 {
            assert!(
                (tu[k] - DVec3::new(2.0, 0.0, 0.0)).length() < 1e-12,
                "{tu:?}"
            );
            assert!(
                (tv[k] - DVec3::new(0.0, 3.0, 0.0)).length() < 1e-12,
                "{tv:?}"
            );
        }
        // Degenerate UVs: zero, not NaN.
        let (tu, tv) = tangent_frame(&positions, &[DVec2::ZERO; 4], &[[0, 1, 2]]);
        assert!(tu.iter().chain(&tv).all(|v| *v == DVec3::ZERO));
    }

    #[test]
    fn strips_and_fans() {
        assert_eq!(
            triangulate(Mode::TriangleStrip, &[0, 1, 2, 3]),
            vec![[0, 1, 2], [2, 1, 3]]
        );
        assert_eq!(
            triangulate(Mode::TriangleFan, &[0, 1, 2, 3]),
            vec![[1, 2, 0], [2, 3, 0]]
        );
        assert_eq!(triangulate(Mode::Triangles, &[0, 1, 2, 3]), vec![[0, 1, 2]]);
        assert_eq!(
            triangulate(Mode::TriangleStrip, &[0, 1, 1, 2]),
            Vec::<[usize; 3]>::new()
        );
        assert!(triangulate(Mode::TriangleStrip, &[0]).is_empty());
    }

    #[test]
    fn glb_container_errors() {
        assert!(split_glb(b"glTF").unwrap_err().contains("truncated GLB"));
        assert!(split_glb(b"glTX\x02\0\0\0\x0c\0\0\0")
            .unwrap_err()
            .contains("bad magic"));
        assert!(split_glb(b"glTF\x01\0\0\0\x0c\0\0\0")
            .unwrap_err()
            .contains("version 1"));
        assert!(split_glb(b"glTF\x02\0\0\0\x04\0\0\0")
            .unwrap_err()
            .contains("shorter than the header"));
        assert!(split_glb(b"glTF\x02\0\0\0\x0c\0\0\0")
            .unwrap_err()
            .contains("no JSON chunk"));
        let mut glb = b"glTF\x02\0\0\0\x18\0\0\0\xff\xff\xff\xffJSON".to_vec();
        glb.extend_from_slice(b"{}  ");
        assert!(split_glb(&glb).unwrap_err().contains("chunk 0"));
        assert_eq!(percent_decode("a%20b.bin").as_deref(), Some("a b.bin"));
        assert_eq!(percent_decode("%FF"), None);
        assert_eq!(percent_decode("100%").as_deref(), Some("100%"));
    }
}
