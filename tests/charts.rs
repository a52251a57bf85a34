//! Models without UVs: a generated corpus of UV-less shapes (box, sphere, torus, a thin
//! plate seen edge-on) and the Box sample (tests/data) load with automatic box charts,
//! render validation-clean with ink on every visible face and no speckle, and match
//! the f64 mesh reference.
//!
//! The speckle check: with the tone made uniform (ambient light 1, so every face has
//! the same tone), the hatching of each visible chart (face) is compared by a 3x3
//! median test: `speckle` is the mean |I - median3x3(I)| over the chart's interior
//! pixels. Strokes longer and wider than a pixel survive the median; the isolated
//! dots of a degenerate parameterization (the level of detail at its clamp) do not.
//! Every face must stay near a well-parameterized face under the same tone (the
//! corpus quad with its own UVs, seen head-on, or at the same grazing angle for the
//! plate's top): speckle at most 1.6 times its
//! speckle, ink within 0.1 of its ink. A negative control, the box with the old
//! planar projection (UVs collapse on two of its visible faces), must fail it.

mod common;

use common::base64;

use std::collections::BTreeMap;
use std::path::PathBuf;

use glam::{DMat4, DVec3};
use rptam::bvh::{Bvh, Triangle};
use rptam::camera::{Camera, Lens};
use rptam::gpu::Context;
use rptam::hatch::{HatchSettings, LodMode, Renderer};
use rptam::mesh::Mesh;
use rptam::model::{Charts, LoadOptions};
use rptam::reference::ReferenceMesh;
use rptam::scene::{Scene, SceneSource};
use rptam::style::Style;

const W: u32 = 160;
const H: u32 = 120;

/// A UV-less triangle mesh (glTF axes, +y up): positions, normals, indices.
struct Shape {
    name: &'static str,
    pos: Vec<[f32; 3]>,
    nrm: Vec<[f32; 3]>,
    idx: Vec<u32>,
}

/// An axis-aligned box with half extents `h`, four vertices per face.
fn cuboid(name: &'static str, h: [f32; 3]) -> Shape {
    let mut s = Shape {
        name,
        pos: Vec::new(),
        nrm: Vec::new(),
        idx: Vec::new(),
    };
    for axis in 0..3 {
        for sign in [1.0f32, -1.0] {
            let (a, b) = ((axis + 1) % 3, (axis + 2) % 3);
            let base = s.pos.len() as u32;
            for (da, db) in [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)] {
                let mut p = [0.0f32; 3];
                p[axis] = sign * h[axis];
                p[a] = da * h[a];
                p[b] = db * h[b];
                s.pos.push(p);
                let mut n = [0.0f32; 3];
                n[axis] = sign;
                s.nrm.push(n);
            }
            // Counter-clockwise seen from outside: (a, b, axis) is right-handed.
            let quad = if sign > 0.0 {
                [0, 1, 2, 0, 2, 3]
            } else {
                [0, 2, 1, 0, 3, 2]
            };
            s.idx.extend(quad.map(|k| base + k));
        }
    }
    s
}

/// A parametric surface `f(u, v)` (u, v in [0, 1]) on a `(segments + 1) x (rings + 1)`
/// vertex grid with shared vertices, normals from `f`'s normal function.
fn grid(
    name: &'static str,
    segments: u32,
    rings: u32,
    f: impl Fn(f64, f64) -> (DVec3, DVec3),
) -> Shape {
    let mut s = Shape {
        name,
        pos: Vec::new(),
        nrm: Vec::new(),
        idx: Vec::new(),
    };
    for r in 0..=rings {
        for k in 0..=segments {
            let (p, n) = f(
                f64::from(k) / f64::from(segments),
                f64::from(r) / f64::from(rings),
            );
            s.pos.push(p.as_vec3().to_array());
            s.nrm.push(n.as_vec3().to_array());
        }
    }
    for r in 0..rings {
        for k in 0..segments {
            let a = r * (segments + 1) + k;
            let (b, c, d) = (a + 1, a + segments + 2, a + segments + 1);
            s.idx.extend([a, c, b, a, d, c]);
        }
    }
    s
}

fn sphere() -> Shape {
    use std::f64::consts::{PI, TAU};
    grid("sphere", 48, 24, |u, v| {
        let (phi, theta) = (u * TAU, v * PI);
        let n = DVec3::new(
            theta.sin() * phi.cos(),
            theta.cos(),
            -theta.sin() * phi.sin(),
        );
        (n, n)
    })
}

fn torus() -> Shape {
    use std::f64::consts::TAU;
    grid("torus", 48, 24, |u, v| {
        let (phi, theta) = (u * TAU, v * TAU);
        let ring = DVec3::new(phi.cos(), 0.0, -phi.sin());
        let n = ring * theta.cos() + DVec3::Y * theta.sin();
        (ring + n * 0.4, n)
    })
}

/// The shape as a `.gltf` file with an embedded buffer: POSITION, NORMAL, indices,
/// a light grey material, and no TEXCOORD_0.
fn write_gltf(shape: &Shape) -> PathBuf {
    let mut bin: Vec<u8> = Vec::new();
    for f in shape.pos.iter().chain(&shape.nrm).flatten() {
        bin.extend(f.to_le_bytes());
    }
    for i in &shape.idx {
        bin.extend(i.to_le_bytes());
    }
    let n = shape.pos.len();
    let (lo, hi) = shape.pos.iter().fold(
        ([f32::INFINITY; 3], [f32::NEG_INFINITY; 3]),
        |(lo, hi), p| {
            (
                [0, 1, 2].map(|k| lo[k].min(p[k])),
                [0, 1, 2].map(|k| hi[k].max(p[k])),
            )
        },
    );
    let json = format!(
        r#"{{"asset":{{"version":"2.0"}},"scene":0,"scenes":[{{"nodes":[0]}}],"nodes":[{{"mesh":0}}],
"materials":[{{"pbrMetallicRoughness":{{"baseColorFactor":[0.8,0.8,0.8,1]}}}}],
"meshes":[{{"name":"{name}","primitives":[{{"attributes":{{"POSITION":0,"NORMAL":1}},"indices":2,"material":0}}]}}],
"buffers":[{{"byteLength":{len},"uri":"data:application/octet-stream;base64,{b64}"}}],
"bufferViews":[{{"buffer":0,"byteOffset":0,"byteLength":{vb}}},{{"buffer":0,"byteOffset":{vb},"byteLength":{vb}}},{{"buffer":0,"byteOffset":{ib0},"byteLength":{ib}}}],
"accessors":[{{"bufferView":0,"componentType":5126,"count":{n},"type":"VEC3","min":{lo:?},"max":{hi:?}}},{{"bufferView":1,"componentType":5126,"count":{n},"type":"VEC3"}},{{"bufferView":2,"componentType":5125,"count":{ni},"type":"SCALAR"}}]}}"#,
        name = shape.name,
        len = bin.len(),
        b64 = base64(&bin),
        vb = n * 12,
        ib0 = n * 24,
        ib = shape.idx.len() * 4,
        ni = shape.idx.len(),
    );
    let path = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join(format!("{}.gltf", shape.name));
    std::fs::write(&path, json).unwrap();
    path
}

fn load(path: PathBuf) -> Scene {
    Scene::load(&SceneSource::Gltf {
        path,
        options: LoadOptions::default(),
    })
    .unwrap()
}

fn render(
    ctx: &Context,
    renderer: &mut Renderer,
    mesh: &Mesh,
    camera: &Camera,
    settings: &HatchSettings,
) -> image::RgbaImage {
    let gpu = common::Uploaded::new(ctx, mesh, None, "shape");
    let draw = gpu.draw();
    let style = Style::cross_hatch(64, 4, 1).unwrap();
    renderer
        .render(ctx, &draw, &style, camera, settings)
        .unwrap()
        .image
}

/// Per pixel, the box chart (0 to 5, the dominant axis and sign of the face normal)
/// of the triangle the ray through the pixel centre meets first.
fn faces(mesh: &Mesh, camera: &Camera) -> Vec<Option<u8>> {
    let p = |i: u32| DVec3::from_array(mesh.vertices[i as usize].position.map(f64::from));
    let tris: Vec<[DVec3; 3]> = mesh
        .indices
        .chunks_exact(3)
        .map(|t| [p(t[0]), p(t[1]), p(t[2])])
        .collect();
    let chart: Vec<u8> = tris
        .iter()
        .map(|[a, b, c]| {
            let n = (*b - *a).cross(*c - *a);
            let axis = n.abs().max_position();
            (axis * 2 + usize::from(n[axis] < 0.0)) as u8
        })
        .collect();
    let bvh = Bvh::new(
        tris.iter()
            .map(|t| Triangle::new(t[0], t[1], t[2]))
            .collect(),
    );
    let rays = camera.rays();
    (0..camera.height)
        .flat_map(|y| (0..camera.width).map(move |x| (x, y)))
        .map(|(x, y)| {
            let (origin, dir) = rays.through(f64::from(x), f64::from(y));
            bvh.nearest(origin, dir, f64::INFINITY)
                .map(|h| chart[h.triangle as usize])
        })
        .collect()
}

/// One visible face: its interior pixels (3x3 neighbourhood on the face), their mean
/// ink and their speckle (mean |I - median3x3(I)|).
#[derive(Debug)]
struct FaceStats {
    interior: usize,
    ink: f64,
    speckle: f64,
}

fn face_stats(img: &image::RgbaImage, faces: &[Option<u8>]) -> BTreeMap<u8, FaceStats> {
    let (w, h) = (img.width() as usize, img.height() as usize);
    let value = |x: usize, y: usize| f64::from(img.get_pixel(x as u32, y as u32).0[0]) / 255.0;
    let mut acc: BTreeMap<u8, (usize, f64, f64)> = BTreeMap::new();
    for y in 1..h - 1 {
        for x in 1..w - 1 {
            let Some(face) = faces[y * w + x] else {
                continue;
            };
            let mut window = Vec::with_capacity(9);
            for (dx, dy) in (0..3).flat_map(|dy| (0..3).map(move |dx| (dx, dy))) {
                let (xx, yy) = (x + dx - 1, y + dy - 1);
                if faces[yy * w + xx] != Some(face) {
                    break;
                }
                window.push(value(xx, yy));
            }
            if window.len() < 9 {
                continue;
            }
            window.sort_by(f64::total_cmp);
            let e = acc.entry(face).or_default();
            e.0 += 1;
            e.1 += 1.0 - value(x, y);
            e.2 += (value(x, y) - window[4]).abs();
        }
    }
    acc.into_iter()
        .map(|(face, (n, ink, speckle))| {
            let nf = n as f64;
            (
                face,
                FaceStats {
                    interior: n,
                    ink: ink / nf,
                    speckle: speckle / nf,
                },
            )
        })
        .collect()
}

/// The hatching of a well-parameterized face under [`uniform_tone`]: the corpus
/// quad (its own UVs, u = x and v = y in model units, as the charts) seen from
/// `elevation_deg` above its plane (90: head-on).
fn well_parameterized(ctx: &Context, renderer: &mut Renderer, elevation_deg: f64) -> FaceStats {
    let quad =
        load(PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/corpus/good_triangle.gltf"));
    assert_eq!(quad.charted_primitives, 0);
    let lens = Lens {
        fov_y: 40f64.to_radians(),
        near: 0.1,
        far: 10.0,
    };
    // The quad spans x, z in [0, 1] at y = 0 (z up), facing -y.
    let centre = DVec3::new(0.5, 0.0, 0.5);
    let (s, c) = elevation_deg.to_radians().sin_cos();
    let eye = centre + DVec3::new(0.0, -s, c) * 2.0;
    let camera = Camera::look_at(eye, centre, DVec3::X, &lens, W, H);
    let img = render(ctx, renderer, &white(&quad.mesh), &camera, &uniform_tone());
    let stats = face_stats(&img, &faces(&quad.mesh, &camera));
    assert_eq!(stats.len(), 1, "{stats:?}");
    stats.into_values().next().unwrap()
}

/// Faces with at least `min_pixels` interior pixels. Err: the first face whose ink
/// is more than 0.1 from the well-parameterized face's, or whose speckle is more
/// than 1.6 times its speckle.
fn check_faces(
    label: &str,
    img: &image::RgbaImage,
    faces: &[Option<u8>],
    min_pixels: usize,
    good: &FaceStats,
) -> Result<usize, String> {
    let stats: Vec<(u8, FaceStats)> = face_stats(img, faces)
        .into_iter()
        .filter(|(_, s)| s.interior >= min_pixels)
        .collect();
    println!("{label}: {stats:?}");
    for (face, s) in &stats {
        if (s.ink - good.ink).abs() > 0.1 {
            return Err(format!(
                "{label}: face {face} has the wrong ink for its tone: {s:?}, a well-parameterized face {good:?}"
            ));
        }
        if s.speckle > 1.6 * good.speckle {
            return Err(format!(
                "{label}: face {face} is speckle: {s:?}, a well-parameterized face {good:?}"
            ));
        }
    }
    Ok(stats.len())
}

/// `mesh` white, without textures: with [`uniform_tone`], every face of every mesh
/// has the same tone (the Box sample is red, the corpus quad brown, BoxTextured has
/// a logo).
fn white(mesh: &Mesh) -> Mesh {
    let mut mesh = mesh.clone();
    for v in &mut mesh.vertices {
        v.color = [1.0; 4];
        v.material_uv = [0.0, 0.0, -1.0];
    }
    mesh
}

/// Uniform tone on every face (ambient 1) of white meshes: the faces differ only in
/// how they are parameterized and seen.
fn uniform_tone() -> HatchSettings {
    HatchSettings {
        ambient: 1.0,
        base_color: [0.5; 3],
        ..HatchSettings::default()
    }
}

fn artifact(label: &str, img: &image::RgbaImage) {
    img.save(common::artifact_dir("charts").join(format!("{label}.png")))
        .unwrap();
}

#[test]
fn uv_less_shapes_hatch_on_every_visible_face_without_speckle() {
    let ctx = common::validated_context();
    let mut renderer = Renderer::new(&ctx, W, H).unwrap();
    let good = well_parameterized(&ctx, &mut renderer, 90.0);
    println!("well-parameterized face: {good:?}");
    let box_sample = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/data/Box.gltf");
    let shapes = [
        ("box", write_gltf(&cuboid("box", [0.5; 3])), 3),
        ("sphere", write_gltf(&sphere()), 3),
        ("torus", write_gltf(&torus()), 3),
        ("Box.gltf sample", box_sample, 3),
    ];
    let textured = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/data/BoxTextured.gltf");
    let samples = [
        // Its own (atlas) UVs, then box charts instead: both hatch every face.
        (
            "BoxTextured.gltf sample",
            textured.clone(),
            3,
            Charts::Auto,
            0,
        ),
        (
            "BoxTextured.gltf, charts always",
            textured,
            3,
            Charts::Always,
            1,
        ),
        // The third public sample: its atlas UVs are squeezed (more than 1% of the
        // area stretched beyond 16:1, up to 10^4:1), so it gets box charts.
        (
            "Duck.gltf sample",
            PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/data/Duck.gltf"),
            3,
            Charts::Auto,
            1,
        ),
    ];
    let shapes = shapes
        .into_iter()
        .map(|(label, path, faces)| (label, path, faces, Charts::Auto, 1))
        .chain(samples);
    for (label, path, min_faces, charts, charted) in shapes {
        let scene = Scene::load(&SceneSource::Gltf {
            path,
            options: LoadOptions {
                charts,
                ..LoadOptions::default()
            },
        })
        .unwrap();
        assert_eq!(
            scene.charted_primitives, charted,
            "{label}: automatic charts used or not"
        );
        let camera = scene.camera(W, H, 0.0, 0.3, 0.1);
        for lod in [LodMode::Derivatives, LodMode::Analytic] {
            let settings = HatchSettings {
                lod,
                ..uniform_tone()
            };
            let img = render(&ctx, &mut renderer, &white(&scene.mesh), &camera, &settings);
            artifact(&format!("{label} {lod:?}"), &img);
            let faces = check_faces(label, &img, &faces(&scene.mesh, &camera), 60, &good).unwrap();
            assert!(faces >= min_faces, "{label}: {faces} faces checked");
        }
    }
    // The thin plate, 2 x 2 x 0.1, seen nearly edge-on (5 degrees above its top face).
    let plate = load(write_gltf(&cuboid("plate", [1.0, 0.05, 1.0])));
    let elevation = 5f64.to_radians();
    let eye = DVec3::new(0.3, -elevation.cos(), elevation.sin()) * 3.2;
    let lens = Lens {
        fov_y: 40f64.to_radians(),
        near: 0.1,
        far: 20.0,
    };
    let camera = Camera::look_at(eye, DVec3::ZERO, DVec3::Z, &lens, W, H);
    let img = render(
        &ctx,
        &mut renderer,
        &white(&plate.mesh),
        &camera,
        &uniform_tone(),
    );
    artifact("plate", &img);
    // The top face against the quad seen at the same grazing angle; the front edge,
    // seen nearly head-on, against the head-on quad.
    let grazing = well_parameterized(&ctx, &mut renderer, 5.0);
    println!("well-parameterized face at 5 degrees: {grazing:?}");
    let plate_faces = faces(&plate.mesh, &camera);
    let top: Vec<Option<u8>> = plate_faces.iter().map(|f| f.filter(|&f| f == 4)).collect();
    let rest: Vec<Option<u8>> = plate_faces.iter().map(|f| f.filter(|&f| f != 4)).collect();
    let faces = check_faces("plate top", &img, &top, 40, &grazing).unwrap()
        + check_faces("plate edges", &img, &rest, 40, &good).unwrap();
    assert!(faces >= 2, "plate: top and front edge checked ({faces})");
    common::assert_validation_clean(&ctx);
    renderer.destroy(&ctx);
}

/// The negative control: the box with the old planar projection (u, v = x, z: the
/// two largest axes, with a cube's ties broken by axis order) is flagged on the faces
/// where that projection collapses.
#[test]
fn the_speckle_check_flags_a_collapsed_projection() {
    let ctx = common::validated_context();
    let mut renderer = Renderer::new(&ctx, W, H).unwrap();
    let good = well_parameterized(&ctx, &mut renderer, 90.0);
    let scene = load(write_gltf(&cuboid("box-planar", [0.5; 3])));
    let mut mesh = white(&scene.mesh);
    for v in &mut mesh.vertices {
        v.uv = [v.position[0] + 0.5, v.position[2] + 0.5];
    }
    let camera = scene.camera(W, H, 0.0, 0.3, 0.1);
    let img = render(&ctx, &mut renderer, &mesh, &camera, &uniform_tone());
    artifact("box planar", &img);
    let error = check_faces("box planar", &img, &faces(&mesh, &camera), 60, &good).unwrap_err();
    assert!(error.contains("face"), "{error}");
    common::assert_validation_clean(&ctx);
    renderer.destroy(&ctx);
}

/// The charted `shape` (box, sphere, torus: one test each) matches the f64 mesh
/// reference in both level-of-detail modes (the reference reads the same charts
/// from the same mesh, and leaves the pixels at chart seams out like any UV seam).
fn charted_shape_matches_the_f64_reference(shape: Shape) {
    let ctx = common::validated_context();
    let mut renderer = Renderer::new(&ctx, W, H).unwrap();
    let style = Style::cross_hatch(64, 4, 1).unwrap();
    {
        let scene = load(write_gltf(&shape));
        let camera = scene.camera(W, H, 0.0, 0.3, 0.1);
        let reference_mesh = ReferenceMesh::new(&scene.mesh, DMat4::IDENTITY).unwrap();
        let faces = faces(&scene.mesh, &camera);
        for lod in [LodMode::Derivatives, LodMode::Analytic] {
            let settings = HatchSettings {
                lod,
                light_dir: [0.2, -1.0, 1.2],
                ambient: 0.25,
                base_color: scene.base_color,
                ..HatchSettings::default()
            };
            let label = format!("{} {lod:?}", shape.name);
            let gpu = render(&ctx, &mut renderer, &scene.mesh, &camera, &settings);
            let reference =
                reference_mesh.render(&style, renderer.stroke_textures(), &settings, &camera);
            let cmp = common::compare_with_reference("charts", &label, &gpu, &reference);
            println!("{label}: {cmp:?}");
            assert!(common::within_tolerance(&cmp), "{label}: {cmp:?}");
            assert!(cmp.pixels > cmp.covered / 2, "{label}: {cmp:?}");
            // At the seams: the decidable pixels next to another chart match too
            // (strokes end at the seam as in the reference, one chart per pixel).
            let (mut seam, mut off) = (0, 0);
            for (i, _) in seam_pixels(&faces).iter().enumerate().filter(|(_, &s)| s) {
                if reference.decidable[i] {
                    seam += 1;
                    let v = f64::from(gpu.as_raw()[4 * i]);
                    off += usize::from((v - reference.value[i] * 255.0).abs() > 2.0);
                }
            }
            println!("{label}: {seam} decidable seam pixels, {off} off by more than 2/255");
            assert!(seam > 50 && off * 200 <= seam, "{label}: {off} of {seam}");
        }
    }
    common::assert_validation_clean(&ctx);
    renderer.destroy(&ctx);
}

#[test]
fn charted_box_matches_the_f64_reference() {
    charted_shape_matches_the_f64_reference(cuboid("box", [0.5; 3]));
}

#[test]
fn charted_sphere_matches_the_f64_reference() {
    charted_shape_matches_the_f64_reference(sphere());
}

#[test]
fn charted_torus_matches_the_f64_reference() {
    charted_shape_matches_the_f64_reference(torus());
}

/// Pixels whose centre shows the surface and whose 3x3 neighbourhood shows
/// another chart too (a seam between charts; the silhouette is not one).
fn seam_pixels(faces: &[Option<u8>]) -> Vec<bool> {
    let (w, h) = (W as usize, H as usize);
    (0..w * h)
        .map(|i| {
            let (x, y) = (i % w, i / w);
            let Some(own) = faces[i] else {
                return false;
            };
            (y.saturating_sub(1)..(y + 2).min(h))
                .flat_map(|yy| (x.saturating_sub(1)..(x + 2).min(w)).map(move |xx| (xx, yy)))
                .any(|(xx, yy)| faces[yy * w + xx].is_some_and(|f| f != own))
        })
        .collect()
}

/// No cracks at chart seams: drawn in one constant colour (the floor baseline),
/// every pixel whose 3x3 neighbourhood is all surface (by f64 ray casts) is drawn,
/// at the seams too. Split vertices copy their position bits, so both sides of a
/// seam rasterize the same edge, and the rasterization rules give each pixel centre
/// to exactly one of the two triangles.
#[test]
fn chart_seams_have_no_cracks() {
    use rptam::baseline::{tam::TamDesc, BaselineKind, BaselineRenderer};
    let ctx = common::validated_context();
    let mut baselines = BaselineRenderer::new(&ctx, W, H, &TamDesc::default()).unwrap();
    let style = Style::cross_hatch(16, 2, 1).unwrap();
    for shape in [cuboid("box", [0.5; 3]), sphere(), torus()] {
        let scene = load(write_gltf(&shape));
        let camera = scene.camera(W, H, 0.0, 0.3, 0.1);
        let mesh = common::Uploaded::new(&ctx, &scene.mesh, None, "shape");
        let draw = mesh.draw();
        let settings = HatchSettings::default();
        let img = baselines
            .render(&ctx, BaselineKind::Floor, &draw, &style, &camera, &settings)
            .unwrap()
            .image;
        let faces = faces(&scene.mesh, &camera);
        let seams = seam_pixels(&faces);
        let (w, h) = (W as usize, H as usize);
        let (mut interior, mut at_seams, mut cracks) = (0, 0, 0);
        for y in 1..h - 1 {
            for x in 1..w - 1 {
                let all =
                    (y - 1..y + 2).all(|yy| (x - 1..x + 2).all(|xx| faces[yy * w + xx].is_some()));
                if !all {
                    continue;
                }
                interior += 1;
                at_seams += usize::from(seams[y * w + x]);
                cracks += usize::from(img.get_pixel(x as u32, y as u32).0[0] == 255);
            }
        }
        println!(
            "{}: {interior} interior pixels, {at_seams} at seams, {cracks} not drawn",
            shape.name
        );
        assert!(at_seams > 50, "{}: seams seen ({at_seams})", shape.name);
        assert_eq!(cracks, 0, "{}: cracks", shape.name);
    }
    common::assert_validation_clean(&ctx);
    baselines.destroy(&ctx);
}

/// `Charts::Always` replaces a model's atlas UVs (BoxTextured's) with box charts.
#[test]
fn charts_always_replaces_atlas_uvs() {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/data/BoxTextured.gltf");
    let atlas = load(path.clone());
    assert_eq!(atlas.charted_primitives, 0);
    let charted = Scene::load(&SceneSource::Gltf {
        path,
        options: LoadOptions {
            charts: Charts::Always,
            ..LoadOptions::default()
        },
    })
    .unwrap();
    assert_eq!(charted.charted_primitives, 1);
    assert_ne!(atlas.mesh.vertices, charted.mesh.vertices);
    // Box charts of a unit cube: unit tangents on every vertex.
    for v in &charted.mesh.vertices {
        let (tu, tv) = (glam::Vec3::from(v.tangent_u), glam::Vec3::from(v.tangent_v));
        assert!((tu.length() - 1.0).abs() < 1e-6 && (tv.length() - 1.0).abs() < 1e-6);
        assert!(tu.dot(tv).abs() < 1e-6);
    }
}
