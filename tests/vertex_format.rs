//! Engines keep their vertex format (src/scene/mesh/format.rs): a mesh drawn from a
//! host's own 48-byte vertex (position, normal, UV, glTF tangent with sign; no
//! material inputs) through its `VertexFormat` gives the image rptam's own 100-byte
//! `Vertex` gives.
//!
//! - Derivative level of detail (the default; it reads no tangent): the same
//!   pixels, byte for byte, on the teapot and on the plane, both shading paths,
//!   with and without the depth pre-pass (the paper pass reads the format too).
//! - Analytic level of detail on the plane: the glTF tangent's frame (directions
//!   from the vertices, lengths from the triangle) against rptam's dP/du, dP/dv:
//!   within the project's reference tolerance of the f64 reference, as rptam's
//!   own vertex is.
//! - Negative controls: a wrong offset inside the stride draws a visibly different
//!   image (derivative and analytic: the normal and the tangent are read); one past
//!   the stride, or an integer format, is refused, naming the attribute.

mod common;

use ash::vk;
use glam::{DMat4, DVec3};
use rptam::camera::Camera;
use rptam::gpu::{Buffer, Context};
use rptam::hatch::{Draw, HatchSettings, LodMode, Renderer, ShadingPath};
use rptam::mesh::{Attribute, GpuMesh, Mesh, MeshIo, Tangent, VertexFormat};
use rptam::plane::PlaneView;
use rptam::reference;
use rptam::scene::{Scene, SceneSource};
use rptam::style::Style;

const W: u32 = 160;
const H: u32 = 120;

/// A host engine's vertex: 48 bytes, glTF's attributes.
#[repr(C)]
#[derive(Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
struct HostVertex {
    position: [f32; 3],
    normal: [f32; 3],
    uv: [f32; 2],
    /// Unit tangent along +u; w: the bitangent's sign.
    tangent: [f32; 4],
}

const HOST: VertexFormat = VertexFormat::gltf(
    std::mem::size_of::<HostVertex>() as u32,
    std::mem::offset_of!(HostVertex, position) as u32,
    std::mem::offset_of!(HostVertex, normal) as u32,
    std::mem::offset_of!(HostVertex, uv) as u32,
    std::mem::offset_of!(HostVertex, tangent) as u32,
);

/// `mesh`'s vertices as the host keeps them: the tangent is dP/du made unit and
/// orthogonal to the normal, w the side dP/dv lies on (as glTF's MikkTSpace).
fn host_vertices(mesh: &Mesh) -> Vec<HostVertex> {
    mesh.vertices
        .iter()
        .map(|v| {
            let n = DVec3::from(v.normal.map(f64::from));
            let tu = DVec3::from(v.tangent_u.map(f64::from));
            let tv = DVec3::from(v.tangent_v.map(f64::from));
            let n1 = n.normalize_or_zero();
            let t = (tu - n1 * n1.dot(tu)).normalize_or_zero();
            let w = if n.cross(t).dot(tv) < 0.0 { -1.0 } else { 1.0 };
            HostVertex {
                position: v.position,
                normal: v.normal,
                uv: v.uv,
                tangent: [t.x as f32, t.y as f32, t.z as f32, w],
            }
        })
        .collect()
}

/// A mesh uploaded twice: as rptam's vertices and as the host's.
struct Twin {
    rptam: GpuMesh,
    host: Buffer,
    camera: Camera,
    uv_origin: [f64; 2],
}

impl Twin {
    fn new(ctx: &Context, mesh: &Mesh, camera: Camera, uv_origin: [f64; 2]) -> Self {
        // The defaults the host format reads for what it lacks.
        assert!(mesh
            .vertices
            .iter()
            .all(|v| v.color == [1.0; 4] && v.material_uv[2] < 0.0 && v.uv_origin == [0.0; 4]));
        Self {
            rptam: GpuMesh::new(ctx, mesh, "rptam vertices").unwrap(),
            host: Buffer::with_data(
                ctx,
                &host_vertices(mesh),
                vk::BufferUsageFlags::VERTEX_BUFFER,
                "host vertices",
            )
            .unwrap(),
            camera,
            uv_origin,
        }
    }

    fn plane() -> (Mesh, Camera, [f64; 2]) {
        let view = PlaneView {
            tilt_deg: 60.0,
            roll_deg: 20.0,
            ..PlaneView::default()
        };
        (view.mesh(), view.camera(W, H), view.uv_origin())
    }

    /// rptam's draw (without vertex bounds, as the host's) or the host's in `format`.
    fn draw(&self, host: Option<VertexFormat>) -> Draw {
        let io = self.rptam.io().with_bounds(None);
        Draw {
            mesh: match host {
                None => io,
                Some(format) => MeshIo {
                    vertices: self.host.raw,
                    ..io
                }
                .with_format(format),
            },
            model: DMat4::IDENTITY,
            uv_origin: self.uv_origin,
            material: None,
        }
    }

    fn render(
        &self,
        ctx: &Context,
        renderer: &mut Renderer,
        host: Option<VertexFormat>,
        settings: &HatchSettings,
    ) -> rptam::Result<image::RgbaImage> {
        let style = Style::cross_hatch(64, 4, 5).unwrap();
        renderer
            .render(ctx, &self.draw(host), &style, &self.camera, settings)
            .map(|f| f.image)
    }

    fn destroy(self, ctx: &Context) {
        // SAFETY: every submission that used them was waited for.
        unsafe {
            self.rptam.destroy(ctx);
            self.host.destroy(ctx);
        }
    }
}

fn settings(path: ShadingPath, lod: LodMode, depth_prepass: bool) -> HatchSettings {
    HatchSettings {
        path,
        lod,
        depth_prepass,
        light_dir: [0.3, -1.0, 1.0],
        ..HatchSettings::default()
    }
}

/// Pixels whose red channels differ by more than 2/255.
fn differing(a: &image::RgbaImage, b: &image::RgbaImage) -> usize {
    a.pixels()
        .zip(b.pixels())
        .filter(|(p, q)| p.0[0].abs_diff(q.0[0]) > 2)
        .count()
}

#[test]
fn host_vertices_draw_the_same_pixels_as_rptam_vertices() {
    let ctx = common::validated_context();
    let mut renderer = Renderer::new(&ctx, W, H).unwrap();
    let scene = Scene::load(&SceneSource::Teapot { level: 6 }).unwrap();
    let teapot = Twin::new(
        &ctx,
        &scene.mesh,
        scene.camera(W, H, 0.0, 0.0, 0.0),
        [0.0; 2],
    );
    let (mesh, camera, origin) = Twin::plane();
    let plane = Twin::new(&ctx, &mesh, camera, origin);
    for (name, twin) in [("teapot", &teapot), ("plane", &plane)] {
        for (path, prepass) in [
            (ShadingPath::Coverage, false),
            (ShadingPath::BruteForce, true),
        ] {
            let s = settings(path, LodMode::Derivatives, prepass);
            let ours = twin.render(&ctx, &mut renderer, None, &s).unwrap();
            let host = twin.render(&ctx, &mut renderer, Some(HOST), &s).unwrap();
            let inked = ours.pixels().filter(|p| p.0[0] < 128).count();
            assert!(inked > 500, "{name} {path:?}: {inked} inked pixels");
            assert!(
                ours.as_raw() == host.as_raw(),
                "{name} {path:?}: {} pixels differ",
                ours.pixels()
                    .zip(host.pixels())
                    .filter(|(p, q)| p != q)
                    .count()
            );
            // Negative control: the normal read from the UV's offset (in range).
            let wrong = VertexFormat {
                normal: Attribute::new(vk::Format::R32G32B32_SFLOAT, 24),
                ..HOST
            };
            let bad = twin.render(&ctx, &mut renderer, Some(wrong), &s).unwrap();
            let d = differing(&ours, &bad);
            println!("{name} {path:?}: a wrong normal offset changes {d} pixels");
            assert!(
                d > 1000,
                "{name} {path:?}: a wrong normal offset changes {d} pixels"
            );
        }
    }
    common::assert_validation_clean(&ctx);
    teapot.destroy(&ctx);
    plane.destroy(&ctx);
    renderer.destroy(&ctx);
}

#[test]
fn gltf_tangents_give_the_analytic_level_of_detail() {
    let ctx = common::validated_context();
    let mut renderer = Renderer::new(&ctx, W, H).unwrap();
    let view = PlaneView {
        tilt_deg: 60.0,
        roll_deg: 20.0,
        ..PlaneView::default()
    };
    let plane = Twin::new(&ctx, &view.mesh(), view.camera(W, H), view.uv_origin());
    let style = Style::cross_hatch(64, 4, 5).unwrap();
    for path in [ShadingPath::Coverage, ShadingPath::BruteForce] {
        let s = settings(path, LodMode::Analytic, false);
        let ours = plane.render(&ctx, &mut renderer, None, &s).unwrap();
        let host = plane.render(&ctx, &mut renderer, Some(HOST), &s).unwrap();
        let f64_reference =
            reference::render_plane(&view, &style, renderer.stroke_textures(), &s, W, H);
        for (label, image) in [("rptam vertex", &ours), ("host vertex", &host)] {
            let cmp = common::compare_with_reference(
                "vertex_format",
                &format!("{path:?} {label}"),
                image,
                &f64_reference,
            );
            println!("{path:?} {label}: {cmp:?}");
            assert!(common::within_tolerance(&cmp), "{path:?} {label}: {cmp:?}");
        }
        let d = differing(&ours, &host);
        let any = ours
            .pixels()
            .zip(host.pixels())
            .filter(|(p, q)| p != q)
            .count();
        println!("{path:?}: {d} pixels differ by more than 2/255, {any} at all");
        assert!(d <= (W * H / 1000) as usize, "{path:?}: {d} pixels differ");
        // Negative control: the tangent read from the normal's offset: the frame's
        // directions are wrong, and so are the levels.
        let wrong = VertexFormat {
            tangent: Tangent::Signed(Attribute::new(vk::Format::R32G32B32A32_SFLOAT, 12)),
            ..HOST
        };
        let bad = plane.render(&ctx, &mut renderer, Some(wrong), &s).unwrap();
        let d = differing(&ours, &bad);
        println!("{path:?}: a wrong tangent offset changes {d} pixels");
        assert!(
            d > 1000,
            "{path:?}: a wrong tangent offset changes {d} pixels"
        );
    }
    common::assert_validation_clean(&ctx);
    plane.destroy(&ctx);
    renderer.destroy(&ctx);
}

#[test]
fn bad_vertex_formats_are_refused_naming_the_attribute() {
    let ctx = common::validated_context();
    let mut renderer = Renderer::new(&ctx, W, H).unwrap();
    let (mesh, camera, origin) = Twin::plane();
    let plane = Twin::new(&ctx, &mesh, camera, origin);
    let s = settings(ShadingPath::Coverage, LodMode::Derivatives, false);
    let past = VertexFormat {
        uv: Attribute::new(vk::Format::R32G32_SFLOAT, 44),
        ..HOST
    };
    let e = plane
        .render(&ctx, &mut renderer, Some(past), &s)
        .unwrap_err()
        .to_string();
    assert!(e.contains("uv") && e.contains("past the stride 48"), "{e}");
    let integer = VertexFormat {
        position: Attribute::new(vk::Format::R32G32B32_UINT, 0),
        ..HOST
    };
    let e = plane
        .render(&ctx, &mut renderer, Some(integer), &s)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("position") && e.contains("R32G32B32_UINT"),
        "{e}"
    );
    // The renderer still draws after the refusals.
    plane.render(&ctx, &mut renderer, Some(HOST), &s).unwrap();
    common::assert_validation_clean(&ctx);
    plane.destroy(&ctx);
    renderer.destroy(&ctx);
}
