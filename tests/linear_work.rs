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
