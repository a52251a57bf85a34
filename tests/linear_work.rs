//! Near-linear work on every legal mesh (issue 27, item 3), counted, not timed:
//! fans (one vertex shared by many thin triangles), slivers (near-zero area),
//! duplicated triangles, 10,000 primitives and a million triangles. The counts are
//! the BVH's nodes, depth and build work ([`rptam::bvh::BvhStats`]), the world
//! mesh's bytes, the view mesh's triangles and its overdraw estimate, and the
//! fragments the hatching shades (a precise occlusion query). Each family is
//! built at `n` and `4 n`: the work of the larger is at most about four times
//! (plus the logarithm's growth) that of the smaller.

mod common;

use glam::{DMat4, DVec3};
use rptam::hatch::{HatchSettings, Renderer};
use rptam::mesh::{Mesh, Vertex};
use rptam::scene::Scene;
use rptam::style::Style;
use rptam::view_mesh::{ViewMesh, WorldMesh};

const W: u32 = 160;
const H: u32 = 120;

/// A vertex at `p` facing +z, its UV its x and y.
fn vertex(p: [f32; 3]) -> Vertex {
    Vertex {
        position: p,
        normal: [0.0, 0.0, 1.0],
        uv: [p[0], p[1]],
        tangent_u: [1.0, 0.0, 0.0],
        tangent_v: [0.0, 1.0, 0.0],
        ..Default::default()
    }
}

/// A fan of `n` thin triangles round one vertex (a disc of radius 1 in z = 0).
fn fan(n: u32) -> Mesh {
    let mut vertices = vec![vertex([0.0; 3])];
    for k in 0..n {
        let a = std::f64::consts::TAU * f64::from(k) / f64::from(n);
        vertices.push(vertex([a.cos() as f32, a.sin() as f32, 0.0]));
    }
    let indices = (0..n).flat_map(|k| [0, 1 + k, 1 + (k + 1) % n]).collect();
    Mesh { vertices, indices }
}

/// `n` slivers: needles across the square [-1, 1]^2 in z = 0, each of area
/// about 1e-7 of the square's (its third corner 1e-7 off its long edge), at
/// scattered positions and directions.
fn slivers(n: u32) -> Mesh {
    let mut state = 0x9e37_79b9_7f4a_7c15u64;
    let mut next = move || {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        (state >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
    };
    let mut vertices = Vec::new();
    for _ in 0..n {
        let (a, b) = (
            DVec3::new(next(), next(), 0.0),
            DVec3::new(next(), next(), 0.0),
        );
        let side = (b - a).perp_z();
        let c = (a + b) * 0.5 + side * 1e-7;
        for p in [a, b, c] {
            vertices.push(vertex(p.as_vec3().to_array()));
        }
    }
    let indices = (0..3 * n).collect();
    Mesh { vertices, indices }
}

/// A cube of side 1 centred at the origin: 6 faces of 2 triangles, 4 vertices
/// each (normals and UVs per face).
fn cube() -> Mesh {
    let mut mesh = Mesh {
        vertices: Vec::new(),
        indices: Vec::new(),
    };
    for axis in 0..3 {
        for sign in [-1.0f32, 1.0] {
            let (u, v) = ((axis + 1) % 3, (axis + 2) % 3);
            let base = mesh.vertices.len() as u32;
            for (a, b) in [(-0.5f32, -0.5f32), (0.5, -0.5), (0.5, 0.5), (-0.5, 0.5)] {
                let mut p = [0.0f32; 3];
                p[axis] = 0.5 * sign;
                p[u] = a * sign;
                p[v] = b;
                let mut normal = [0.0f32; 3];
                normal[axis] = sign;
                let mut tangent_u = [0.0f32; 3];
                tangent_u[u] = sign;
                let mut tangent_v = [0.0f32; 3];
                tangent_v[v] = 1.0;
                mesh.vertices.push(Vertex {
                    position: p,
                    normal,
                    uv: [a, b],
                    tangent_u,
                    tangent_v,
                    ..Default::default()
                });
            }
            mesh.indices.extend([0, 1, 2, 0, 2, 3].map(|i| base + i));
        }
    }
    mesh
}

/// `copies` copies of a unit cube at the same place, each with its own vertices.
fn duplicated_cubes(copies: u32) -> Mesh {
    let cube = cube();
    let mut mesh = Mesh {
        vertices: Vec::new(),
        indices: Vec::new(),
    };
    for _ in 0..copies {
        let base = mesh.vertices.len() as u32;
        mesh.vertices.extend_from_slice(&cube.vertices);
        mesh.indices.extend(cube.indices.iter().map(|i| base + i));
    }
    mesh
}

/// A mesh graded towards the origin: `rings` annuli between radii `2^-k` and
/// `2^-(k+1)`, each of `per_ring` quads (two triangles), as meshes refined towards a
/// corner or a crack tip are.
fn graded(rings: u32, per_ring: u32) -> Mesh {
    let mut vertices = Vec::new();
    let mut indices = Vec::new();
    for k in 0..=rings {
        let r = (-f64::from(k)).exp2();
        for j in 0..per_ring {
            let a = std::f64::consts::TAU * f64::from(j) / f64::from(per_ring);
            vertices.push(vertex([(r * a.cos()) as f32, (r * a.sin()) as f32, 0.0]));
        }
    }
    for k in 0..rings {
        for j in 0..per_ring {
            let at = |k: u32, j: u32| k * per_ring + j % per_ring;
            let (a, b, c, d) = (at(k, j), at(k, j + 1), at(k + 1, j), at(k + 1, j + 1));
            indices.extend([a, b, d, a, d, c]);
        }
    }
    Mesh { vertices, indices }
}

trait PerpZ {
    fn perp_z(self) -> Self;
}

impl PerpZ for DVec3 {
    fn perp_z(self) -> Self {
        DVec3::new(-self.y, self.x, 0.0)
    }
}

/// [`graded`] in f64 positions, `rings` up to 1000 (radii down to 2^-1000).
fn graded_f64(rings: u32, per_ring: u32) -> WorldMesh {
    let mesh = graded(rings, per_ring);
    let mut positions = Vec::new();
    for k in 0..=rings {
        let r = (-f64::from(k)).exp2();
        for j in 0..per_ring {
            let a = std::f64::consts::TAU * f64::from(j) / f64::from(per_ring);
            positions.push(DVec3::new(r * a.cos(), r * a.sin(), 0.0));
        }
    }
    WorldMesh::with_positions(&mesh, &positions, DMat4::IDENTITY).unwrap()
}

/// A coincident stack: one triangle's indices repeated `n` times.
fn coincident(n: u32) -> Mesh {
    let mut mesh = fan(3);
    mesh.indices = (0..n).flat_map(|_| [0, 1, 2]).collect();
    mesh
}

/// The depth the build reaches at most over `n` triangles: its SAH depth cap,
/// `2 log2(n) + 8` (rounded up), and a balanced tree of leaves of 8 below it.
fn depth_bound(n: usize) -> usize {
    let bits = (usize::BITS - n.leading_zeros()) as usize;
    2 * bits + 8 + (n as f64 / 8.0).log2().ceil() as usize + 1
}

/// Asserts the linear bounds of one family's BVH at `n` and `4 n` triangles
/// (`make(k)` makes about `k`): nodes below `2 n`, the depth within
/// [`depth_bound`], the build's work at most `n (depth + 1)`, and four times the
/// triangles at most 5.5 times the work (4.7 to 5.3 measured: the logarithm
/// grows). The work grows at least as the triangles do (each is counted once
/// per level above it): the count is not stuck.
#[track_caller]
fn assert_linear_bvh(name: &str, make: impl Fn(u32) -> WorldMesh, n: u32) {
    let (small, large) = (make(n), make(4 * n));
    let counts = [small.triangles.len(), large.triangles.len()];
    let [a, b] = [small.bvh_stats(), large.bvh_stats()];
    println!("{name}: {counts:?} {a:?} {b:?}");
    for (s, t) in [(a, counts[0]), (b, counts[1])] {
        assert!(s.nodes < 2 * t, "{name}: {s:?} over {t}");
        assert!(s.depth <= depth_bound(t), "{name}: {s:?} over {t}");
        assert!(s.build_work <= (t * (s.depth + 1)) as u64, "{name}: {s:?}");
        assert!(s.build_work >= t as u64, "{name}: {s:?}");
    }
    let ratio = b.build_work as f64 / a.build_work as f64;
    let triangles = counts[1] as f64 / counts[0] as f64;
    assert!(
        ratio <= 5.5 / 4.0 * triangles && ratio >= triangles,
        "{name}: {ratio} times the work for {triangles} times the triangles"
    );
}

fn world(mesh: &Mesh) -> WorldMesh {
    WorldMesh::new(mesh, DMat4::IDENTITY).unwrap()
}

/// The BVH's work (its nodes, depth and the build's work) is near-linear on fans,
/// slivers, duplicated and coincident triangles, and on a mesh graded by powers of
/// two (whose binned SAH build was quadratic: 1053 levels over 64,000 triangles;
/// src/scene/bvh.rs's `graded_mesh_builds_in_near_linear_work` is the negative
/// control).
#[test]
fn bvh_work_is_near_linear_on_fans_slivers_and_duplicates() {
    assert_linear_bvh("fan", |n| world(&fan(n)), 4096);
    assert_linear_bvh("slivers", |n| world(&slivers(n)), 4096);
    assert_linear_bvh(
        "duplicated cubes",
        |n| world(&duplicated_cubes(n / 12)),
        4096,
    );
    assert_linear_bvh("coincident", |n| world(&coincident(n)), 4096);
    assert_linear_bvh("graded", |n| graded_f64(n / 64, 32), 16000);
}

/// The view mesh at the framing view: the triangles that reach it at most the
/// model's, each drawn as itself or, clipped, as a few pieces, their vertices at
/// most three a triangle; the overdraw estimate's area at most the image's on a
/// fan and on slivers (the fan covers its disc once; the slivers next to
/// nothing), and four times the triangles build four times the view mesh.
#[test]
fn view_mesh_work_is_linear_on_fans_slivers_and_duplicates() {
    let style = Style::cross_hatch(16, 4, 1).unwrap();
    let view = |mesh: Mesh| -> (usize, ViewMesh) {
        let n = mesh.indices.len() / 3;
        let world = world(&mesh);
        let scene = Scene::from_mesh(mesh, [0.9; 3]);
        let camera = scene.camera(W, H, 0.0, 0.3, 0.4);
        (n, world.view_mesh(&camera, &style, 12.0))
    };
    let pixels = f64::from(W * H);
    for (name, make, flat) in [
        ("fan", fan as fn(u32) -> Mesh, true),
        ("slivers", slivers, true),
        ("duplicated cubes", |n| duplicated_cubes(n / 12), false),
    ] {
        let mut drawn = Vec::new();
        for n in [4096, 16384] {
            let (n, v) = view(make(n));
            let triangles = v.mesh.indices.len() / 3;
            println!(
                "{name} {n}: {} visible, {} clipped, {triangles} drawn, {:?}",
                v.visible, v.clipped, v.overdraw
            );
            assert!(
                v.visible <= n && v.visible > n / 2,
                "{name}: {} of {n}",
                v.visible
            );
            assert!(
                triangles <= v.visible + 8 * v.clipped,
                "{name}: {triangles}"
            );
            assert!(v.mesh.vertices.len() <= 3 * triangles, "{name}");
            if flat {
                assert!(v.overdraw.fragments <= pixels, "{name}: {:?}", v.overdraw);
            }
            drawn.push(triangles as f64);
        }
        let ratio = drawn[1] / drawn[0];
        assert!((3.9..=4.1).contains(&ratio), "{name}: {drawn:?}");
    }
}

/// Renders the mesh of `world` (`scene`'s) at its framing view (turned a little)
/// through the camera-relative path, once with the pre-pass forced on or off as
/// each of `prepasses` says; returns each image and the fragments the hatching
/// shaded (a precise occlusion query: those passing the depth test, which runs
/// before the hatching shader).
fn shaded_world(
    world: &WorldMesh,
    scene: &Scene,
    prepasses: &[bool],
    width: u32,
    height: u32,
) -> Vec<(image::RgbaImage, u64)> {
    let ctx = common::validated_context();
    assert!(
        ctx.info().precise_occlusion,
        "the test device must count fragments (occlusionQueryPrecise)"
    );
    let mut renderer = Renderer::new(&ctx, width, height).unwrap();
    let style = Style::cross_hatch(16, 4, 1).unwrap();
    let camera = scene.camera(width, height, 0.0, 0.3, 0.4);
    let view = world.view_mesh(&camera, &style, HatchSettings::default().level_limit);
    let mut draw = renderer.upload_view(&ctx, &view, None).unwrap();
    // Without an overdraw estimate the settings decide.
    draw.mesh.overdraw = None;
    let frames = prepasses
        .iter()
        .map(|&prepass| {
            let settings = HatchSettings {
                depth_prepass: prepass,
                ..HatchSettings::default()
            };
            let frame = renderer
                .render(&ctx, &draw, &style, &view.camera, &settings)
                .unwrap();
            assert_eq!(frame.depth_prepass, prepass);
            (frame.image, frame.fragments_shaded.unwrap())
        })
        .collect();
    common::assert_validation_clean(&ctx);
    renderer.destroy(&ctx);
    frames
}

/// [`shaded_world`] of `mesh`, once.
fn shaded(mesh: Mesh, prepass: bool, width: u32, height: u32) -> (image::RgbaImage, u64) {
    let world = world(&mesh);
    let scene = Scene::from_mesh(mesh, [0.9; 3]);
    shaded_world(&world, &scene, &[prepass], width, height)
        .pop()
        .unwrap()
}

/// A fan shades each pixel of its disc once, however many triangles share its
/// centre: 65,536 triangles shade within 1% of what 64 do (the 64-gon is 0.16%
/// smaller than the disc), at most the image's pixels, with or without the
/// pre-pass (a fan does not overlap itself).
#[test]
fn a_fan_shades_each_pixel_once() {
    let (_, coarse) = shaded(fan(64), true, W, H);
    let (_, fine) = shaded(fan(65_536), true, W, H);
    let (_, fine_without) = shaded(fan(65_536), false, W, H);
    println!("fan: {coarse} {fine} {fine_without}");
    assert!(coarse > 2000 && coarse <= u64::from(W * H), "{coarse}");
    assert!(fine.abs_diff(coarse) * 100 <= coarse, "{fine} vs {coarse}");
    assert_eq!(fine_without, fine);
}

/// Slivers shade next to nothing: 16,384 needles of near-zero area cover few
/// pixel centres (297 on lavapipe: the rasterizer snaps the third corner to 1/256
/// of a pixel, which leaves some needles a hair wide), at most one in 32. The
/// negative control: the same needles with their third corner 0.05 off their long
/// edge instead of 1e-7 shade over 10 times as many (7423).
#[test]
fn slivers_shade_next_to_nothing() {
    let needles = slivers(16_384);
    let (_, thin) = shaded(needles.clone(), true, W, H);
    let mut fat = needles;
    for t in fat.vertices.chunks_exact_mut(3) {
        let (a, b) = (
            DVec3::from(t[0].position.map(f64::from)),
            DVec3::from(t[1].position.map(f64::from)),
        );
        let c = (a + b) * 0.5 + (b - a).perp_z() * 0.05;
        t[2].position = c.as_vec3().to_array();
    }
    let (_, wide) = shaded(fat, true, W, H);
    println!("slivers: {thin} fat: {wide}");
    assert!(thin <= 16_384 / 32, "{thin} fragments");
    assert!(wide > 10 * thin.max(100), "{wide} vs {thin}");
}

/// Duplicated triangles (2000 copies of a cube, each with its own vertices: the
/// copies of issue 27 item 7 took 68-146 s) shade what one cube does, and the
/// image is the same.
#[test]
fn duplicated_cubes_shade_as_one() {
    let (one_image, one) = shaded(duplicated_cubes(1), true, W, H);
    let (many_image, many) = shaded(duplicated_cubes(2000), true, W, H);
    println!("cubes: {one} {many}");
    assert!(one > 2000 && one <= u64::from(W * H), "{one}");
    assert_eq!(many, one);
    assert_eq!(rptam::reference::max_difference(&many_image, &one_image), 0);
}

/// A glTF of a `side` x `side` grid of unit quads (two triangles each, 0.9 wide)
/// in the file's x-z plane: as `side^2` meshes of one primitive each, each under
/// its own node translated to its cell, with its own POSITION accessor and
/// material (`split`), or as one primitive holding the same quads at the same
/// places, each with its own four vertices.
fn grid_gltf(dir: &std::path::Path, side: u32, split: bool) -> std::path::PathBuf {
    let quad = |x: f32, z: f32| {
        [
            [x, 0.0, z],
            [x + 0.9, 0.0, z],
            [x + 0.9, 0.0, z + 0.9],
            [x, 0.0, z + 0.9],
        ]
    };
    let cells: Vec<(u32, u32)> = (0..side)
        .flat_map(|i| (0..side).map(move |j| (i, j)))
        .collect();
    let mut bin = Vec::new();
    for &(i, j) in &cells {
        let (x, z) = if split {
            (0.0, 0.0)
        } else {
            (i as f32, j as f32)
        };
        for p in quad(x, z) {
            for f in p {
                bin.extend(f.to_le_bytes());
            }
        }
    }
    let positions = bin.len();
    let quads = if split { 1 } else { cells.len() as u32 };
    for k in 0..quads {
        for i in [0, 2, 1, 0, 3, 2] {
            bin.extend((4 * k + i).to_le_bytes());
        }
    }
    let bounds = |x: f32, z: f32| {
        (
            serde_json::json!([x, 0, z]),
            serde_json::json!([x + 0.9, 0, z + 0.9]),
        )
    };
    let mut doc = serde_json::json!({
        "asset": {"version": "2.0"}, "scene": 0,
        "buffers": [{"byteLength": bin.len(), "uri": "grid.bin"}],
        "bufferViews": [
            {"buffer": 0, "byteOffset": 0, "byteLength": positions},
            {"buffer": 0, "byteOffset": positions, "byteLength": bin.len() - positions},
        ],
    });
    if split {
        let (lo, hi) = bounds(0.0, 0.0);
        let mut accessors = vec![
            serde_json::json!({"bufferView": 1, "componentType": 5125, "count": 6, "type": "SCALAR"}),
        ];
        let mut meshes = Vec::new();
        let mut nodes = Vec::new();
        let mut materials = Vec::new();
        for (k, &(i, j)) in cells.iter().enumerate() {
            accessors.push(serde_json::json!({"bufferView": 0, "byteOffset": 48 * k, "componentType": 5126, "count": 4, "type": "VEC3", "min": lo, "max": hi}));
            let grey = 0.5 + 0.5 * (k % 7) as f64 / 7.0;
            materials.push(serde_json::json!({"pbrMetallicRoughness": {"baseColorFactor": [grey, grey, grey, 1.0]}}));
            meshes.push(serde_json::json!({"primitives": [{"attributes": {"POSITION": k + 1}, "indices": 0, "material": k}]}));
            nodes.push(serde_json::json!({"mesh": k, "translation": [i, 0, j]}));
        }
        doc["accessors"] = accessors.into();
        doc["meshes"] = meshes.into();
        doc["materials"] = materials.into();
        doc["scenes"] = serde_json::json!([{"nodes": (0..cells.len()).collect::<Vec<_>>()}]);
        doc["nodes"] = nodes.into();
    } else {
        let (lo, _) = bounds(0.0, 0.0);
        let (_, hi) = bounds((side - 1) as f32, (side - 1) as f32);
        doc["accessors"] = serde_json::json!([
            {"bufferView": 0, "componentType": 5126, "count": 4 * cells.len(), "type": "VEC3", "min": lo, "max": hi},
            {"bufferView": 1, "componentType": 5125, "count": 6 * cells.len(), "type": "SCALAR"},
        ]);
        doc["meshes"] =
            serde_json::json!([{"primitives": [{"attributes": {"POSITION": 0}, "indices": 1}]}]);
        doc["scenes"] = serde_json::json!([{"nodes": [0]}]);
        doc["nodes"] = serde_json::json!([{"mesh": 0}]);
    }
    std::fs::write(dir.join("grid.bin"), &bin).unwrap();
    let path = dir.join("grid.gltf");
    std::fs::write(&path, doc.to_string()).unwrap();
    path
}

/// 10,000 primitives (a 100 x 100 grid of quads, each its own mesh, node,
/// POSITION accessor and material) load into one mesh of their 40,000 vertices and
/// 20,000 triangles and render as one draw: the view mesh and the fragments
/// shaded at 64 x 64 are those of the same quads as one primitive (no per-primitive
/// GPU object or draw), the fragments at most the image's pixels.
#[test]
fn ten_thousand_primitives_render_as_one_mesh() {
    let report = |split: bool| -> serde_json::Value {
        let dir = common::artifact_dir(if split {
            "linear-work-split"
        } else {
            "linear-work-one"
        });
        let model = grid_gltf(&dir, 100, split);
        let loaded = rptam::model::load(&model, &Default::default()).unwrap();
        assert_eq!(loaded.triangle_primitives, if split { 10_000 } else { 1 });
        assert_eq!(loaded.mesh.vertices.len(), 40_000);
        assert_eq!(loaded.mesh.indices.len(), 60_000);
        assert!(loaded.textures.is_none());
        let out = common::succeeded(
            common::rptam()
                .args([
                    "render",
                    "--width",
                    "64",
                    "--height",
                    "64",
                    "--json",
                    "--depth-prepass",
                    "true",
                    "--pitch",
                    "30",
                ])
                .arg("--model")
                .arg(&model)
                .arg("--out")
                .arg(dir.join("grid.png")),
        );
        serde_json::from_slice(&out.stdout).unwrap()
    };
    let (split, one) = (report(true), report(false));
    println!("split {split}\none {one}");
    assert_eq!(split["primitives"], 10_000);
    assert_eq!(split["view_mesh"], one["view_mesh"]);
    assert_eq!(split["fragments_shaded"], one["fragments_shaded"]);
    assert_eq!(split["clusters"]["clusters"], one["clusters"]["clusters"]);
    let fragments = split["fragments_shaded"].as_u64().unwrap();
    assert!(fragments > 500 && fragments <= 64 * 64, "{fragments}");
    let triangles = split["view_mesh"]["triangles"].as_u64().unwrap();
    assert!(
        triangles > 5000
            && triangles <= 20_000 + 8 * split["view_mesh"]["clipped"].as_u64().unwrap()
    );
}

/// A million triangles (the torus at level 128: 1,048,576), counted: the BVH's
/// nodes below two a triangle, its depth and build work those of a balanced tree
/// (within `depth_bound`), the world mesh at most 110 bytes a triangle, the view
/// mesh at 64 x 64 the triangles in view (no more), and the hatching's fragments
/// at most the image's pixels with the pre-pass, at most three times them
/// without (the torus hides its far half, drawn in BVH order).
#[test]
fn a_million_triangles_take_linear_work() {
    let mesh = rptam::model::torus::torus(128).unwrap();
    let n = mesh.indices.len() / 3;
    assert_eq!(n, 1 << 20);
    let world = world(&mesh);
    let s = world.bvh_stats();
    let bytes = world.heap_bytes();
    println!("{n}: {s:?} {bytes:?}");
    assert!(s.nodes < 2 * n, "{s:?}");
    assert!(s.depth <= depth_bound(n), "{s:?}");
    assert!(s.build_work <= (n * (s.depth + 1)) as u64, "{s:?}");
    assert!(bytes.total() <= 110 * n, "{bytes:?}");
    let style = Style::cross_hatch(16, 4, 1).unwrap();
    let scene = Scene::from_mesh(mesh, [0.9; 3]);
    let camera = scene.camera(64, 64, 0.0, 0.3, 0.4);
    let view = world.view_mesh(&camera, &style, 12.0);
    let drawn = view.mesh.indices.len() / 3;
    println!(
        "{} visible, {} clipped, {drawn} drawn",
        view.visible, view.clipped
    );
    assert!(
        view.visible <= n && view.visible > n / 2,
        "{}",
        view.visible
    );
    assert!(drawn <= view.visible + 8 * view.clipped, "{drawn}");
    drop(view);
    let frames = shaded_world(&world, &scene, &[true, false], 64, 64);
    let (with, without) = (frames[0].1, frames[1].1);
    println!("fragments: {with} with the pre-pass, {without} without");
    assert!(with > 500 && with <= 64 * 64, "{with}");
    assert!(without >= with && without <= 3 * 64 * 64, "{without}");
}
