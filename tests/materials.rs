//! Materials in the tone: per-primitive base colour factors, `COLOR_0` vertex colours
//! and base colour textures (sampler, `KHR_texture_transform`) reach the vertices and
//! the texture array; a textured quad and a vertex-coloured quad show their colours
//! as lighter and darker hatching on the GPU and in the f64 reference; broken
//! textures are refused with clear messages.

mod common;

use common::base64;

use std::path::Path;

use glam::{DMat4, DVec3};
use rptam::camera::{Camera, Lens};
use rptam::gpu::Context;
use rptam::hatch::{HatchSettings, Renderer};
use rptam::material::{Filter, GpuBaseColor, Wrap};
use rptam::model::gltf_load::load_bytes;
use rptam::model::{LoadOptions, Model};
use rptam::reference::ReferenceMesh;
use rptam::style::Style;

const W: u32 = 160;
const H: u32 = 120;

/// A PNG of `w` x `h` grey levels from `f(x, y)`.
fn png(w: u32, h: u32, f: impl Fn(u32, u32) -> u8) -> Vec<u8> {
    let img = image::RgbaImage::from_fn(w, h, |x, y| {
        let v = f(x, y);
        image::Rgba([v, v, v, 255])
    });
    let mut bytes = Vec::new();
    img.write_to(
        &mut std::io::Cursor::new(&mut bytes),
        image::ImageFormat::Png,
    )
    .unwrap();
    bytes
}

/// Two unit quads side by side in the z = 0 plane (glTF axes), x in [0, 1] and
/// [1, 2], facing +z, with TEXCOORD_0 = (x / 2, y) and COLOR_0 from `colors` (per
/// vertex, 8 vertices) if given; primitive 0 draws the first quad with material 0,
/// primitive 1 the second with material `second_material` (both over all 8 vertices). `materials` and `extra` are
/// spliced into the JSON (`extra` after `"meshes"`, e.g. images, textures, samplers).
fn two_quads(
    colors: Option<[[f32; 3]; 8]>,
    materials: &str,
    second_material: usize,
    extra: &str,
) -> Vec<u8> {
    let mut pos = Vec::new();
    let mut uv = Vec::new();
    for q in 0..2 {
        for (x, y) in [(0.0, 0.0), (1.0, 0.0), (0.0, 1.0), (1.0, 1.0)] {
            let x = x + q as f32;
            pos.extend([x, y, 0.0f32]);
            uv.extend([x / 2.0, y]);
        }
    }
    let nrm: Vec<f32> = (0..8).flat_map(|_| [0.0, 0.0, 1.0f32]).collect();
    let col: Vec<f32> = colors.map_or(Vec::new(), |c| c.iter().flatten().copied().collect());
    let idx: Vec<u16> = vec![0, 1, 2, 2, 1, 3, 4, 5, 6, 6, 5, 7];
    let mut bin: Vec<u8> = Vec::new();
    for f in pos.iter().chain(&nrm).chain(&uv).chain(&col) {
        bin.extend(f.to_le_bytes());
    }
    for i in &idx {
        bin.extend(i.to_le_bytes());
    }
    let (p, n, t, c) = (96, 96, 64, col.len() * 4);
    let color_attr = if colors.is_some() {
        r#","COLOR_0":4"#
    } else {
        ""
    };
    let prim = |first: usize, material: usize| {
        format!(
            r#"{{"attributes":{{"POSITION":0,"NORMAL":1,"TEXCOORD_0":2{color_attr}}},"indices":{},"material":{material}}}"#,
            3 + first
        )
    };
    let color_view = if colors.is_some() {
        format!(
            r#",{{"buffer":0,"byteOffset":{},"byteLength":{c}}}"#,
            p + n + t
        )
    } else {
        String::new()
    };
    let color_accessor = if colors.is_some() {
        r#",{"bufferView":4,"componentType":5126,"count":8,"type":"VEC3"}"#
    } else {
        ""
    };
    let i0 = p + n + t + c;
    let json = format!(
        r#"{{"asset":{{"version":"2.0"}},"scene":0,"scenes":[{{"nodes":[0]}}],"nodes":[{{"mesh":0}}],
"materials":[{materials}],
"meshes":[{{"primitives":[{},{}]}}]{extra},
"buffers":[{{"byteLength":{len},"uri":"data:application/octet-stream;base64,{b64}"}}],
"bufferViews":[{{"buffer":0,"byteOffset":0,"byteLength":{p}}},{{"buffer":0,"byteOffset":{p},"byteLength":{n}}},{{"buffer":0,"byteOffset":{o2},"byteLength":{t}}},{{"buffer":0,"byteOffset":{i0},"byteLength":24}}{color_view}],
"accessors":[{{"bufferView":0,"componentType":5126,"count":8,"type":"VEC3","min":[0,0,0],"max":[2,1,0]}},{{"bufferView":1,"componentType":5126,"count":8,"type":"VEC3"}},{{"bufferView":2,"componentType":5126,"count":8,"type":"VEC2"}},{{"bufferView":3,"componentType":5123,"count":6,"type":"SCALAR"}},{{"bufferView":3,"byteOffset":12,"componentType":5123,"count":6,"type":"SCALAR"}}{color_accessor}]}}"#,
        prim(0, 0),
        prim(1, second_material),
        len = bin.len(),
        b64 = base64(&bin),
        o2 = p + n,
    );
    // The second primitive's indices accessor is 4; COLOR_0's is 5.
    json.replace(r#""COLOR_0":4"#, r#""COLOR_0":5"#)
        .into_bytes()
}

fn load(bytes: &[u8]) -> Result<Model, String> {
    load_bytes(
        "quads.gltf",
        bytes,
        false,
        Path::new("."),
        &LoadOptions::default(),
    )
    .map_err(|e| e.to_string())
}

/// A texture image: left half black, right half white, `w` texels wide.
fn halves_png(w: u32) -> String {
    base64(&png(w, 4, |x, _| if x < w / 2 { 0 } else { 255 }))
}

#[test]
fn factors_colours_and_texture_coordinates_reach_the_vertices() {
    // Two materials: each primitive keeps its own factor.
    let model = load(&two_quads(
        None,
        r#"{"pbrMetallicRoughness":{"baseColorFactor":[0.2,0.4,0.6,1]}},{"pbrMetallicRoughness":{"baseColorFactor":[1,0.5,0.25,1]}}"#,
        1,
        "",
    ))
    .unwrap();
    // Both primitives read all 8 vertices of the accessors: each adds its own copy.
    let v = &model.mesh.vertices;
    assert_eq!(v.len(), 16);
    assert!(v[..8].iter().all(|v| v.color == [0.2, 0.4, 0.6, 1.0]));
    assert!(v[8..].iter().all(|v| v.color == [1.0, 0.5, 0.25, 1.0]));
    assert!(v.iter().all(|v| v.material_uv[2] == -1.0));
    assert!(model.textures.is_none());
    // COLOR_0 times the factor.
    let mut colors = [[1.0f32; 3]; 8];
    colors[1] = [0.5, 0.25, 0.0];
    let model = load(&two_quads(
        Some(colors),
        r#"{"pbrMetallicRoughness":{"baseColorFactor":[0.5,1,1,1]}}"#,
        0,
        "",
    ))
    .unwrap();
    assert_eq!(model.mesh.vertices[1].color, [0.25, 0.25, 0.0, 1.0]);
    assert_eq!(model.mesh.vertices[0].color, [0.5, 1.0, 1.0, 1.0]);
    // A base colour texture with KHR_texture_transform (scale 2, offset (0.25, 0),
    // no rotation) and a nearest / clamp sampler.
    let extra = format!(
        r#","textures":[{{"source":0,"sampler":0}}],"samplers":[{{"magFilter":9728,"wrapS":33071,"wrapT":33648}}],
"images":[{{"uri":"data:image/png;base64,{}"}}]"#,
        halves_png(8)
    );
    let model = load(&two_quads(
        None,
        r#"{"pbrMetallicRoughness":{"baseColorTexture":{"index":0,"extensions":{"KHR_texture_transform":{"scale":[2,1],"offset":[0.25,0]}}}}}"#,
        0,
        &extra,
    ))
    .unwrap();
    let textures = model.textures.as_ref().unwrap();
    assert_eq!(textures.sizes, vec![[8, 4]]);
    assert_eq!(textures.images.len(), 1);
    assert_eq!(textures.sampling.filter, Filter::Nearest);
    assert_eq!(
        (textures.sampling.wrap_u, textures.sampling.wrap_v),
        (Wrap::ClampToEdge, Wrap::MirroredRepeat)
    );
    // Vertex 5 is (x, y) = (2, 0): TEXCOORD_0 (1, 0), transformed (2.25, 0).
    assert_eq!(model.mesh.vertices[5].material_uv, [2.25, 0.0, 0.0]);
    assert!(model.notes.is_empty());
    // The extension's own example: offset (0, 1), rotation 90 degrees, scale 0.5
    // "utilizes only the lower left quadrant of the source image": (u, v) in
    // [0, 1]^2 goes to (v / 2, 1 - u / 2).
    let model = load(&two_quads(
        None,
        r#"{"pbrMetallicRoughness":{"baseColorTexture":{"index":0,"extensions":{"KHR_texture_transform":{"offset":[0,1],"rotation":1.57079632679,"scale":[0.5,0.5]}}}}}"#,
        0,
        &extra,
    ))
    .unwrap();
    for v in &model.mesh.vertices {
        let (u, t) = (v.position[0] / 2.0, v.position[1]);
        let [mu, mv, _] = v.material_uv;
        assert!(
            (mu - t / 2.0).abs() < 1e-6 && (mv - (1.0 - u / 2.0)).abs() < 1e-6,
            "{v:?}"
        );
    }
}

#[test]
fn broken_textures_are_refused_with_clear_messages() {
    let texture = |image: &str, material: &str| {
        let extra = format!(r#","textures":[{{"source":0}}],"images":[{image}]"#);
        load(&two_quads(None, material, 0, &extra)).unwrap_err()
    };
    let textured = r#"{"pbrMetallicRoughness":{"baseColorTexture":{"index":0}}}"#;
    let error = texture(r#"{"uri":"data:image/png;base64,iVBORw0KGgo="}"#, textured);
    assert!(
        error.starts_with("quads.gltf: image 0: cannot decode the Png image"),
        "{error}"
    );
    let error = texture(r#"{"uri":"data:image/gif;base64,R0lGOD=="}"#, textured);
    assert!(
        error.contains("image 0: mimeType \"image/gif\" is not supported (PNG, JPEG and WebP are)"),
        "{error}"
    );
    let error = texture(r#"{"uri":"missing.png","name":"logo"}"#, textured);
    assert!(error.contains("image 0 (\"logo\"): cannot read"), "{error}");
    let png = format!(r#"{{"uri":"data:image/png;base64,{}"}}"#, halves_png(4));
    let error = texture(
        &png,
        r#"{"pbrMetallicRoughness":{"baseColorTexture":{"index":0,"texCoord":1}}}"#,
    );
    assert!(
        error.contains(
            "primitive 0: the material's baseColorTexture reads TEXCOORD_1, which the primitive does not have"
        ),
        "{error}"
    );
    // Required extensions other than KHR_texture_transform are still refused.
    let mut required = two_quads(None, "{}", 0, "");
    let at = required.len() - 1;
    required.splice(
        at..at,
        br#","extensionsRequired":["KHR_texture_transform","KHR_materials_variants"]"#.to_vec(),
    );
    let error = load(&required).unwrap_err();
    assert!(
        error.contains("requires extension KHR_materials_variants, which rptam does not support"),
        "{error}"
    );
}

/// Renders `model` seen head-on, GPU and f64 reference; checks they agree; returns
/// the GPU image and the mean ink over the left and the right quad.
fn render_quads(ctx: &Context, renderer: &mut Renderer, model: &Model, label: &str) -> (f64, f64) {
    quad_inks(
        &render_quads_image(ctx, renderer, model, label),
        &quads_camera(),
    )
}

/// [`render_quads`]'s GPU image (checked against the reference).
fn render_quads_image(
    ctx: &Context,
    renderer: &mut Renderer,
    model: &Model,
    label: &str,
) -> image::RgbaImage {
    let mut model = model.clone();
    model.y_up_to_z_up();
    let camera = quads_camera();
    let settings = quad_settings();
    let mesh = common::Uploaded::new(ctx, &model.mesh, model.textures.as_ref(), label);
    let draw = mesh.draw();
    let style = Style::cross_hatch(64, 4, 1).unwrap();
    let gpu = renderer
        .render(ctx, &draw, &style, &camera, &settings)
        .unwrap()
        .image;
    let reference = ReferenceMesh::new(&model.mesh, DMat4::IDENTITY)
        .unwrap()
        .with_textures(model.textures.clone())
        .render(&style, renderer.stroke_textures(), &settings, &camera);
    let cmp = common::compare_with_reference("materials", label, &gpu, &reference);
    println!("{label}: {cmp:?}");
    assert!(common::within_tolerance(&cmp), "{label}: {cmp:?}");
    gpu.save(common::artifact_dir("materials").join(format!("{label}.png")))
        .unwrap();
    gpu
}

/// The camera that sees both quads head-on, and the mean ink of `img` over the
/// middle of the left and of the right quad.
fn quads_camera() -> Camera {
    let lens = Lens {
        fov_y: 40f64.to_radians(),
        near: 0.1,
        far: 10.0,
    };
    // The quads span x in [0, 2], z in [0, 1] at y = 0 (z up), facing -y.
    let centre = DVec3::new(1.0, 0.0, 0.5);
    Camera::look_at(centre - DVec3::Y * 3.0, centre, DVec3::Z, &lens, W, H)
}

fn quad_inks(img: &image::RgbaImage, camera: &Camera) -> (f64, f64) {
    let ink = |x: f64| {
        let clip = camera.view_proj() * DVec3::new(x, 0.0, 0.5).extend(1.0);
        let (px, py) = (
            (clip.x / clip.w * 0.5 + 0.5) * f64::from(W),
            (clip.y / clip.w * 0.5 + 0.5) * f64::from(H),
        );
        let mut sum = 0.0;
        let mut n = 0.0;
        for y in (py as i32 - 12)..(py as i32 + 12) {
            for x in (px as i32 - 12)..(px as i32 + 12) {
                sum += 1.0 - f64::from(img.get_pixel(x as u32, y as u32).0[0]) / 255.0;
                n += 1.0;
            }
        }
        sum / n
    };
    (ink(0.5), ink(1.5))
}

fn quad_settings() -> HatchSettings {
    HatchSettings {
        light_dir: [0.0, -1.0, 0.0],
        ambient: 0.0,
        base_color: [1.0; 3],
        ..HatchSettings::default()
    }
}

/// The TAM baseline of `model` (z up already or not: it is turned here).
fn baseline_quads(ctx: &Context, model: &Model) -> (f64, f64) {
    use rptam::baseline::{tam::TamDesc, BaselineKind, BaselineRenderer};
    let mut model = model.clone();
    model.y_up_to_z_up();
    let camera = quads_camera();
    let mut baselines = BaselineRenderer::new(ctx, W, H, &TamDesc::default()).unwrap();
    let mesh = common::Uploaded::new(ctx, &model.mesh, model.textures.as_ref(), "tam");
    let draw = mesh.draw();
    let style = Style::cross_hatch(16, 2, 1).unwrap();
    let img = baselines
        .render(
            ctx,
            BaselineKind::Tam,
            &draw,
            &style,
            &camera,
            &quad_settings(),
        )
        .unwrap()
        .image;
    baselines.destroy(ctx);
    quad_inks(&img, &camera)
}

/// The quads span the texture's two halves (u = x / 2): the black half hatches
/// dark, the white half light. The same quads with COLOR_0 black on the left
/// quad and white on the right show the same.
#[test]
fn textures_and_vertex_colours_show_in_the_tone() {
    let ctx = common::validated_context();
    let mut renderer = Renderer::new(&ctx, W, H).unwrap();
    let extra = format!(
        r#","textures":[{{"source":0}}],"images":[{{"uri":"data:image/png;base64,{}"}}]"#,
        halves_png(64)
    );
    let textured = load(&two_quads(
        None,
        r#"{"pbrMetallicRoughness":{"baseColorTexture":{"index":0}}}"#,
        0,
        &extra,
    ))
    .unwrap();
    // Full tone: this style's strokes reach a mean ink of about 0.76 (calibrated),
    // less in a 24-pixel window.
    let (dark, light) = render_quads(&ctx, &mut renderer, &textured, "textured");
    assert!(
        dark > 0.4 && light < 0.15,
        "textured: black half ink {dark:.3}, white half {light:.3}"
    );
    // The TAM and DST baselines read the same tone (the highlight included, which
    // lightens the black half a little).
    let (dark, light) = baseline_quads(&ctx, &textured);
    assert!(
        dark > 0.4 && light < 0.15,
        "textured, TAM: black half ink {dark:.3}, white half {light:.3}"
    );
    let mut colors = [[1.0f32; 3]; 8];
    colors[..4].fill([0.0; 3]);
    let coloured = load(&two_quads(Some(colors), "{}", 0, "")).unwrap();
    let (dark, light) = render_quads(&ctx, &mut renderer, &coloured, "coloured");
    assert!(
        dark > 0.4 && light < 0.15,
        "COLOR_0: black quad ink {dark:.3}, white quad {light:.3}"
    );
    common::assert_validation_clean(&ctx);
    renderer.destroy(&ctx);
}

/// BoxTextured with its embedded PNG corrupted (bytes replaced, data cut out):
/// every load is a model or an error naming the image, never a panic.
#[test]
fn corrupted_texture_images_never_panic() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/BoxTextured.gltf");
    let text = std::fs::read(&path).unwrap();
    let marker = b"data:image/png;base64,";
    let start = text
        .windows(marker.len())
        .position(|w| w == marker)
        .unwrap()
        + marker.len();
    let end = start + text[start..].iter().position(|&b| b == b'"').unwrap();
    let (mut loaded, mut refused) = (0, 0);
    let mut check = |bytes: &[u8]| match load(bytes) {
        Ok(model) => {
            let t = model.textures.unwrap();
            assert!(t.check("corrupted").is_ok());
            loaded += 1;
        }
        Err(e) => {
            assert!(e.contains("image 0"), "{e}");
            refused += 1;
        }
    };
    let step = ((end - start) / 150).max(1);
    for at in (start..end).step_by(step) {
        for value in [b'A', b'/', b'z'] {
            let mut copy = text.clone();
            copy[at] = value;
            check(&copy);
        }
        let mut cut = text.clone();
        cut.drain(at..(at + 64).min(end));
        check(&cut);
    }
    println!("{loaded} loaded, {refused} refused");
    assert!(refused > 0, "some corruptions are refused");
}

/// More base colour images than the device's `maxImageArrayLayers` (2048 on
/// lavapipe) once needed more layers than it has; packed, 2100 images of one
/// texel each take 4201 texels (two rows of one layer). Each quad of a grid
/// shows its own image's grey, and GPU and f64 reference agree on all of them
/// (a shifted offset or a wrong row would read a neighbour's grey).
#[test]
fn more_images_than_array_layers_are_packed() {
    use rptam::material::{BaseColorTextures, Sampling};
    use rptam::mesh::{Mesh, Vertex};
    let ctx = common::validated_context();
    let n = 2100u32;
    assert!(n > ctx.info().limits.max_image_array_layers);
    let grey = |k: u32| ((k * 37) % 256) as u8;
    let textures = BaseColorTextures::uniform(
        1,
        1,
        (0..n)
            .map(|k| vec![[grey(k), grey(k), grey(k), 255]])
            .collect(),
        Sampling::default(),
    );
    // A 42 x 50 grid of unit quads in z = 0, facing +z; quad k samples image k.
    let mut mesh = Mesh {
        vertices: Vec::new(),
        indices: Vec::new(),
    };
    for k in 0..n {
        let (x, y) = ((k % 42) as f32, (k / 42) as f32);
        let base = mesh.vertices.len() as u32;
        for (dx, dy) in [(0.0, 0.0), (1.0, 0.0), (1.0, 1.0), (0.0, 1.0)] {
            mesh.vertices.push(Vertex {
                position: [x + dx, y + dy, 0.0],
                normal: [0.0, 0.0, 1.0],
                uv: [x + dx, y + dy],
                tangent_u: [1.0, 0.0, 0.0],
                tangent_v: [0.0, 1.0, 0.0],
                material_uv: [0.5, 0.5, k as f32],
                ..Vertex::default()
            });
        }
        mesh.indices.extend([0, 1, 2, 0, 2, 3].map(|i| base + i));
    }
    let lens = Lens {
        fov_y: 40f64.to_radians(),
        near: 1.0,
        far: 400.0,
    };
    let centre = DVec3::new(21.0, 25.0, 0.0);
    let camera = Camera::look_at(centre + DVec3::Z * 70.0, centre, DVec3::Y, &lens, W, H);
    let mut renderer = Renderer::new(&ctx, W, H).unwrap();
    let settings = quad_settings();
    let settings = HatchSettings {
        light_dir: [0.0, 0.0, 1.0],
        ..settings
    };
    // SAFETY (both): every submission that uses them is waited for.
    let gpu_mesh = unsafe {
        rptam::gpu::Scoped::new(
            &ctx,
            rptam::mesh::GpuMesh::new(&ctx, &mesh, "grid").unwrap(),
        )
    };
    let material = unsafe {
        rptam::gpu::Scoped::new(
            &ctx,
            GpuBaseColor::new(&ctx, &textures, "2100 images").unwrap(),
        )
    };
    let extent = material.image.desc.extent;
    assert_eq!(
        (
            extent.width,
            extent.height,
            material.image.desc.array_layers
        ),
        (4096, 2, 1),
        "1 + 2 x 2100 + 2100 texels"
    );
    let draw = rptam::hatch::Draw {
        mesh: gpu_mesh.io(),
        model: DMat4::IDENTITY,
        uv_origin: [0.0, 0.0],
        material: Some(material.io()),
    };
    let style = Style::cross_hatch(64, 4, 1).unwrap();
    let gpu = renderer
        .render(&ctx, &draw, &style, &camera, &settings)
        .unwrap()
        .image;
    let reference = ReferenceMesh::new(&mesh, DMat4::IDENTITY)
        .unwrap()
        .with_textures(Some(textures.clone()))
        .render(&style, renderer.stroke_textures(), &settings, &camera);
    let cmp = common::compare_with_reference("materials", "2100 images", &gpu, &reference);
    assert!(common::within_tolerance(&cmp), "{cmp:?}");
    // A negative control: the same grid with every image white reads differently.
    let white =
        BaseColorTextures::uniform(1, 1, vec![vec![[255; 4]]; n as usize], Sampling::default());
    let blank = ReferenceMesh::new(&mesh, DMat4::IDENTITY)
        .unwrap()
        .with_textures(Some(white))
        .render(&style, renderer.stroke_textures(), &settings, &camera);
    let cmp = rptam::reference::compare(&gpu, &blank);
    assert!(cmp.within_2 < 0.9, "the greys show: {cmp:?}");
    drop((gpu_mesh, material));
    common::assert_validation_clean(&ctx);
    renderer.destroy(&ctx);
}

/// An 8192 x 1 image next to a 1 x 8192 one (issue 27, item 18): once both were
/// padded to 8192 x 8192 layers (134217728 texels, refused); packed, they take
/// 16384 texels (five rows of 4096). The left quad shows the wide image's 16
/// stripes across u, the right one the tall image's 16 stripes across v, GPU and
/// reference in agreement.
#[test]
fn a_wide_and_a_tall_image_are_packed_without_padding() {
    let ctx = common::validated_context();
    let mut renderer = Renderer::new(&ctx, W, H).unwrap();
    let stripes = |i: u32| if (i / 512).is_multiple_of(2) { 30 } else { 225 };
    let wide = base64(&png(8192, 1, |x, _| stripes(x)));
    let tall = base64(&png(1, 8192, |_, y| stripes(y)));
    let extra = format!(
        r#","textures":[{{"source":0}},{{"source":1}}],"images":[{{"uri":"data:image/png;base64,{wide}"}},{{"uri":"data:image/png;base64,{tall}"}}]"#
    );
    let started = std::time::Instant::now();
    let model = load(&two_quads(
        None,
        r#"{"pbrMetallicRoughness":{"baseColorTexture":{"index":0}}},{"pbrMetallicRoughness":{"baseColorTexture":{"index":1}}}"#,
        1,
        &extra,
    ))
    .unwrap();
    let t = model.textures.as_ref().unwrap();
    assert_eq!(t.sizes, vec![[8192, 1], [1, 8192]]);
    assert_eq!(t.texels(), 16384);
    let material = GpuBaseColor::new(&ctx, t, "wide and tall").unwrap();
    let extent = material.image.desc.extent;
    assert_eq!(
        (
            extent.width,
            extent.height,
            material.image.desc.array_layers
        ),
        (4096, 5, 1)
    );
    // SAFETY: nothing used it.
    unsafe { material.destroy(&ctx) };
    let img = render_quads_image(&ctx, &mut renderer, &model, "wide and tall");
    println!("loaded, packed and rendered in {:?}", started.elapsed());
    // Ink along a row of the left quad alternates (stripes across u), along a
    // column it does not; the right quad the other way round.
    let camera = quads_camera();
    let at = |x: f64, z: f64| {
        let clip = camera.view_proj() * DVec3::new(x, 0.0, z).extend(1.0);
        let (px, py) = (
            (clip.x / clip.w * 0.5 + 0.5) * f64::from(W),
            (clip.y / clip.w * 0.5 + 0.5) * f64::from(H),
        );
        (px as u32, py as u32)
    };
    let ink = |(x0, y0): (u32, u32), (x1, y1): (u32, u32)| {
        let mut sum = 0.0;
        for y in y0.min(y1)..=y0.max(y1) {
            for x in x0.min(x1)..=x0.max(x1) {
                sum += 255.0 - f64::from(img.get_pixel(x, y).0[0]);
            }
        }
        sum
    };
    // Bands one stripe wide (u in [0, 1/16] on the left quad: x in [0, 1/8]).
    let left_dark = ink(at(0.02, 0.1), at(0.10, 0.9));
    let left_light = ink(at(0.15, 0.1), at(0.23, 0.9));
    let right_dark = ink(at(1.1, 0.01), at(1.9, 0.05));
    let right_light = ink(at(1.1, 0.075), at(1.9, 0.115));
    assert!(left_dark > 1.5 * left_light, "{left_dark} {left_light}");
    assert!(right_dark > 1.5 * right_light, "{right_dark} {right_light}");
    common::assert_validation_clean(&ctx);
    renderer.destroy(&ctx);
}

/// Integer `KHR_texture_transform` offsets leave a REPEAT texture as it is: the
/// offsets are reduced modulo 1 in f64 (modulo 2 for MIRRORED_REPEAT), so the
/// texture coordinates equal those of offset 0 to the bit, even at 1e7; CLAMP keeps
/// the offset (a negative control: there it changes the coordinates).
#[test]
fn integer_texture_offsets_leave_repeat_unchanged() {
    let uvs = |offset: &str, sampler: &str| {
        let extra = format!(
            r#","textures":[{{"source":0,"sampler":0}}],"samplers":[{sampler}],"images":[{{"uri":"data:image/png;base64,{}"}}]"#,
            halves_png(8)
        );
        let material = format!(
            r#"{{"pbrMetallicRoughness":{{"baseColorTexture":{{"index":0,"extensions":{{"KHR_texture_transform":{{"offset":{offset},"scale":[2,1]}}}}}}}}}}"#
        );
        load(&two_quads(None, &material, 0, &extra))
            .unwrap()
            .mesh
            .vertices
            .iter()
            .map(|v| v.material_uv)
            .collect::<Vec<_>>()
    };
    let repeat = "{}";
    let mirrored = r#"{"wrapS":33648,"wrapT":33648}"#;
    let clamp = r#"{"wrapS":33071,"wrapT":33071}"#;
    for offset in ["[1e5,-3]", "[1e7,1e7]", "[-123456789,2]"] {
        assert_eq!(uvs(offset, repeat), uvs("[0,0]", repeat), "{offset}");
    }
    assert_eq!(uvs("[1e7,4]", mirrored), uvs("[0,0]", mirrored));
    assert_eq!(uvs("[3,1]", mirrored), uvs("[1,1]", mirrored));
    assert_ne!(uvs("[3,1]", mirrored), uvs("[0,0]", mirrored));
    assert_ne!(uvs("[1e7,0]", clamp), uvs("[0,0]", clamp));
    // A fractional part stays.
    let shifted = uvs("[1e5,0.25]", repeat);
    let base = uvs("[0,0.25]", repeat);
    assert_eq!(shifted, base);
    assert_ne!(base, uvs("[0,0]", repeat));
}

/// Each image keeps its own size: a NEAREST-sampled 2 x 2 checker on the left quad
/// renders the same whether the right quad shows the checker too or a 16 x 16
/// gradient (once, every image was resized bilinearly to the largest, which blurred
/// the checker). GPU and reference agree on both.
#[test]
fn a_small_image_keeps_its_size_next_to_a_larger_one() {
    let ctx = common::validated_context();
    let mut renderer = Renderer::new(&ctx, W, H).unwrap();
    let checker = base64(&png(2, 2, |x, y| if (x + y) % 2 == 0 { 20 } else { 235 }));
    let gradient = base64(&png(16, 16, |x, y| (x * 16 + y) as u8));
    let model = |second: &str| {
        let extra = format!(
            r#","samplers":[{{"magFilter":9728}}],"textures":[{{"source":0,"sampler":0}},{{"source":1,"sampler":0}}],"images":[{{"uri":"data:image/png;base64,{checker}"}},{{"uri":"data:image/png;base64,{second}"}}]"#
        );
        load(&two_quads(
            None,
            r#"{"pbrMetallicRoughness":{"baseColorTexture":{"index":0}}},{"pbrMetallicRoughness":{"baseColorTexture":{"index":1}}}"#,
            1,
            &extra,
        ))
        .unwrap()
    };
    let alone = model(&checker);
    let mixed = model(&gradient);
    let t = mixed.textures.as_ref().unwrap();
    assert_eq!(t.sizes, vec![[2, 2], [16, 16]]);
    let a = render_quads_image(&ctx, &mut renderer, &alone, "checker alone");
    let b = render_quads_image(&ctx, &mut renderer, &mixed, "checker and gradient");
    // The left quad's pixels: x < W / 2 (the quads meet at the image's centre).
    let left = |img: &image::RgbaImage| -> Vec<[u8; 4]> {
        img.enumerate_pixels()
            .filter(|(x, _, _)| *x < W / 2 - 2)
            .map(|(_, _, p)| p.0)
            .collect()
    };
    let differ = left(&a)
        .iter()
        .zip(left(&b))
        .filter(|(p, q)| **p != *q)
        .count();
    assert_eq!(differ, 0, "{differ} pixels of the checker quad changed");
    // The right quads differ (a negative control: the comparison sees images).
    assert_ne!(a, b);
    common::assert_validation_clean(&ctx);
    renderer.destroy(&ctx);
}

/// Where a scene has no base colour texture (a draw without a material), the
/// hatcher and the baselines draw it with pipelines specialized without the
/// texture path (`SpecConstant::BaseColorTextures` false).
mod without_textures {
    use super::common;
    use super::{H, W};
    use rptam::baseline::{tam::TamDesc, BaselineKind, BaselineRenderer};
    use rptam::camera::Camera;
    use rptam::gpu::Context;
    use rptam::hatch::{Draw, HatchSettings, Renderer, ShadingPath};
    use rptam::material::{BaseColorTextures, GpuBaseColor};
    use rptam::outline::Outline;
    use rptam::scene::{Scene, SceneSource};
    use rptam::style::Style;

    /// Every image a draw makes here, named: the hatching on both paths, outlined,
    /// and the TAM and DST baselines.
    fn images(
        ctx: &Context,
        renderer: &mut Renderer,
        baselines: &mut BaselineRenderer,
        draw: &Draw,
        camera: &Camera,
        settings: &HatchSettings,
    ) -> Vec<(String, image::RgbaImage)> {
        let style = Style::cross_hatch(16, 4, 1).unwrap();
        let mut out = Vec::new();
        for (name, path, outline) in [
            ("coverage", ShadingPath::Coverage, None),
            ("brute force", ShadingPath::BruteForce, None),
            (
                "coverage outlined",
                ShadingPath::Coverage,
                Some(Outline::default()),
            ),
        ] {
            let settings = HatchSettings {
                path,
                outline,
                ..*settings
            };
            let frame = renderer
                .render(ctx, draw, &style, camera, &settings)
                .unwrap();
            out.push((name.to_string(), frame.image));
        }
        for kind in [BaselineKind::Tam, BaselineKind::Dst] {
            let frame = baselines
                .render(ctx, kind, draw, &style, camera, settings)
                .unwrap();
            out.push((format!("{kind:?}"), frame.image));
        }
        out
    }

    /// Pixels where two images differ.
    fn differing(a: &image::RgbaImage, b: &image::RgbaImage) -> usize {
        a.pixels().zip(b.pixels()).filter(|(p, q)| p != q).count()
    }

    fn scene(source: SceneSource) -> (Scene, HatchSettings) {
        let scene = Scene::load(&source).unwrap();
        let settings = HatchSettings {
            base_color: scene.base_color,
            ..HatchSettings::default()
        };
        (scene, settings)
    }

    fn gltf(name: &str) -> SceneSource {
        SceneSource::Gltf {
            path: std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
                .join("tests/data")
                .join(name),
            options: rptam::model::LoadOptions::default(),
        }
    }

    /// The untextured teapot drawn without the texture path (no material) is
    /// byte-identical to the same draw with the textured pipelines forced (a 1x1
    /// white texture that no vertex addresses).
    #[test]
    fn an_untextured_scene_draws_the_same_without_the_texture_path() {
        let ctx = common::validated_context();
        let mut renderer = Renderer::new(&ctx, W, H).unwrap();
        let mut baselines = BaselineRenderer::new(&ctx, W, H, &TamDesc::default()).unwrap();
        let (scene, settings) = scene(SceneSource::Teapot { level: 4 });
        assert!(scene.textures.is_none());
        let camera = scene.camera(W, H, 0.0, 0.0, 0.0);
        let mesh = common::Uploaded::new(&ctx, &scene.mesh, None, "teapot");
        let white = GpuBaseColor::new(&ctx, &BaseColorTextures::white(), "white").unwrap();
        // SAFETY: every submission that uses it is waited for (the renderers wait).
        let white = unsafe { rptam::gpu::Scoped::new(&ctx, white) };
        let plain = mesh.draw();
        let forced = Draw {
            material: Some(white.io()),
            ..plain
        };
        let without = images(
            &ctx,
            &mut renderer,
            &mut baselines,
            &plain,
            &camera,
            &settings,
        );
        let with = images(
            &ctx,
            &mut renderer,
            &mut baselines,
            &forced,
            &camera,
            &settings,
        );
        for ((name, a), (_, b)) in without.iter().zip(&with) {
            assert_eq!(differing(a, b), 0, "{name}: differs with the texture path");
            // Something is drawn: not a blank image that could match by accident.
            let inked = a.pixels().filter(|p| p.0[0] < 200).count();
            assert!(inked > 500, "{name}: {inked} inked pixels");
        }
        common::assert_validation_clean(&ctx);
        baselines.destroy(&ctx);
        renderer.destroy(&ctx);
    }

    /// A textured model drawn with its texture takes the texture path; the same
    /// mesh drawn without its material (so with the pipelines that lack the path)
    /// changes the image (the negative control), and equals the mesh whose
    /// vertices address no texture drawn with the textured pipelines: the variant
    /// without the path shades exactly as if there were no texture.
    fn textured_case(name: &str) {
        let ctx = common::validated_context();
        let mut renderer = Renderer::new(&ctx, W, H).unwrap();
        let mut baselines = BaselineRenderer::new(&ctx, W, H, &TamDesc::default()).unwrap();
        let (scene, settings) = scene(gltf(name));
        let textures = scene.textures.as_ref().expect("a textured sample");
        let camera = scene.camera(W, H, 0.0, 0.0, 0.0);
        let mesh = common::Uploaded::new(&ctx, &scene.mesh, Some(textures), name);
        let textured = mesh.draw();
        assert!(textured.material.is_some());
        let untextured = Draw {
            material: None,
            ..textured
        };
        let mut bare = scene.mesh.clone();
        for v in &mut bare.vertices {
            v.material_uv[2] = -1.0;
        }
        let bare = common::Uploaded::new(&ctx, &bare, None, "no texture");
        let white = GpuBaseColor::new(&ctx, &BaseColorTextures::white(), "white").unwrap();
        // SAFETY: every submission that uses it is waited for (the renderers wait).
        let white = unsafe { rptam::gpu::Scoped::new(&ctx, white) };
        let bare = Draw {
            material: Some(white.io()),
            ..bare.draw()
        };
        let with = images(
            &ctx,
            &mut renderer,
            &mut baselines,
            &textured,
            &camera,
            &settings,
        );
        let without = images(
            &ctx,
            &mut renderer,
            &mut baselines,
            &untextured,
            &camera,
            &settings,
        );
        let reference = images(
            &ctx,
            &mut renderer,
            &mut baselines,
            &bare,
            &camera,
            &settings,
        );
        for (((label, t), (_, u)), (_, r)) in with.iter().zip(&without).zip(&reference) {
            let changed = differing(t, u);
            println!("{name} {label}: {changed} pixels change without the texture path");
            assert!(
                changed > 100,
                "{name} {label}: the texture shows in {changed} pixels"
            );
            assert_eq!(
                differing(u, r),
                0,
                "{name} {label}: not the untextured shading"
            );
        }
        common::assert_validation_clean(&ctx);
        baselines.destroy(&ctx);
        renderer.destroy(&ctx);
    }

    #[test]
    fn the_duck_keeps_its_texture_path() {
        textured_case("Duck.gltf");
    }

    #[test]
    fn box_textured_keeps_its_texture_path() {
        textured_case("BoxTextured.gltf");
    }
}
