//! Embedding contracts.
//!
//! - The example (examples/host_engine.rs) runs validation-clean: a host engine
//!   with its own device, formats, vertex buffers and two frames in flight, with
//!   rptam's `Hatcher` recording into its command buffers.
//! - A host with a render graph places every barrier from the passes' exported
//!   accesses ([`PassInterface::accesses`]) and nothing hand-written; two frames
//!   (coverage rebuilt in each) run under synchronization validation with zero
//!   messages, and the image equals rptam's own headless renderer; the same for
//!   the outlined hatching and the outline pass (the surface goes from attachment
//!   to sampled image and the color attachment from one rendering to the next by
//!   the graph's barriers alone).

mod common;

#[path = "../examples/host_engine.rs"]
mod host_engine;

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::collections::HashMap;

use ash::vk;
use rptam::coverage::{CoverageBuildPass, CoverageCompactPass, CoverageDesc};
use rptam::gpu::interface::PassInterface;
use rptam::gpu::{barrier, target, Access, Attachments, Buffer, BufferDesc, Image, ImageDesc};
use rptam::hatch::{frame_params, HatchPass, HatchSettings, Renderer, ShadingPath, StyleResources};
use rptam::material::{BaseColorTextures, GpuBaseColor};
use rptam::mesh::GpuMesh;
use rptam::outline::{Outline, OutlineIo, OutlinePass};
use rptam::plane::PlaneView;
use rptam::style::Style;

/// Counts this thread's heap allocations, to check that recording allocates nothing.
struct CountingAllocator;

thread_local! {
    static ALLOCATIONS: Cell<usize> = const { Cell::new(0) };
}

fn count_allocation() {
    let _ = ALLOCATIONS.try_with(|c| c.set(c.get() + 1));
}

// SAFETY: every call forwards to the system allocator unchanged.
unsafe impl GlobalAlloc for CountingAllocator {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        count_allocation();
        // SAFETY: forwarded with the caller's guarantees.
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: forwarded with the caller's guarantees.
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        count_allocation();
        // SAFETY: forwarded with the caller's guarantees.
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static ALLOCATOR: CountingAllocator = CountingAllocator;

/// Runs `f` and returns its result with the number of heap allocations it made.
fn allocations<T>(f: impl FnOnce() -> T) -> (T, usize) {
    let before = ALLOCATIONS.with(Cell::get);
    let value = f();
    (value, ALLOCATIONS.with(Cell::get) - before)
}

#[test]
fn host_engine_example_is_validation_clean() {
    let out = std::path::PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("host_engine.png");
    let messages = host_engine::run(&out).expect("the example runs");
    assert!(
        messages.is_empty(),
        "validation messages:\n{}",
        messages.join("\n")
    );
    let img = image::open(&out).expect("a PNG").to_rgba8();
    // Hatching happened between the host's clear and its overlay.
    let dark = img.pixels().filter(|p| p.0[0] < 100).count();
    assert!(dark > 2000, "strokes are visible ({dark} dark pixels)");
}

/// What a host's render graph knows of one resource: its last access.
#[derive(Clone, Copy)]
struct State {
    access: Access,
    layout: Option<vk::ImageLayout>,
    writes: bool,
}

/// A minimal render graph: barriers come only from declared accesses.
struct Graph {
    state: HashMap<&'static str, State>,
    images: HashMap<&'static str, (vk::Image, vk::ImageAspectFlags)>,
    barriers: usize,
}

impl Graph {
    /// Before a pass: for each resource, order its earlier access before the pass's
    /// first access of it; then remember the pass's last access.
    fn before(&mut self, device: &ash::Device, cmd: vk::CommandBuffer, pass: &PassInterface) {
        let accesses: Vec<_> = pass.accesses().collect();
        for (i, a) in accesses.iter().enumerate() {
            if accesses[..i].iter().any(|b| b.resource == a.resource) {
                continue; // the pass orders its own repeated accesses
            }
            self.order(device, cmd, a.resource, a.access, a.layout, a.writes);
        }
        for a in &accesses {
            self.state.insert(
                a.resource,
                State {
                    access: a.access,
                    layout: a.layout,
                    writes: a.writes,
                },
            );
        }
    }

    /// Orders the last access of `resource` before `access` (always for images
    /// whose layout changes; for buffers when either side writes).
    fn order(
        &mut self,
        device: &ash::Device,
        cmd: vk::CommandBuffer,
        resource: &'static str,
        access: Access,
        layout: Option<vk::ImageLayout>,
        writes: bool,
    ) {
        let a = State {
            access,
            layout,
            writes,
        };
        let prev = self.state.get(resource).copied();
        if let Some(&(image, aspect)) = self.images.get(resource) {
            let (src, old) = prev.map_or((Access::NONE, vk::ImageLayout::UNDEFINED), |p| {
                (p.access, p.layout.unwrap_or(vk::ImageLayout::UNDEFINED))
            });
            let new = a.layout.expect("images have layouts");
            if prev.is_some_and(|p| !p.writes && !a.writes && old == new) {
                return;
            }
            let range = vk::ImageSubresourceRange {
                aspect_mask: aspect,
                base_mip_level: 0,
                level_count: vk::REMAINING_MIP_LEVELS,
                base_array_layer: 0,
                layer_count: vk::REMAINING_ARRAY_LAYERS,
            };
            // SAFETY: recording outside rendering; the image is live.
            unsafe { barrier::image_barrier(device, cmd, image, range, src, old, a.access, new) };
            self.barriers += 1;
        } else if let Some(p) = prev {
            if p.writes || a.writes {
                // SAFETY: recording outside rendering.
                unsafe { barrier::memory_barrier(device, cmd, p.access, a.access) };
                self.barriers += 1;
            }
        }
    }
}

#[test]
fn barriers_from_exported_accesses_only_are_sync_clean() {
    let ctx = common::validated_context();
    let device = ctx.device();
    let (w, h) = (160u32, 120u32);
    let style = Style::cross_hatch(64, 4, 7).unwrap();
    let settings = HatchSettings::default();
    let view = PlaneView {
        tilt_deg: 40.0,
        ..PlaneView::default()
    };
    let camera = view.camera(w, h);
    let mesh = GpuMesh::new(&ctx, &view.mesh(), "plane").unwrap();
    let draw = common::draw(mesh.io(), view.uv_origin());
    // The host's own material: a 2 x 2 checker (the plane's vertices have no
    // texture layer, so it is bound but reads as white).
    let checker = BaseColorTextures {
        images: vec![vec![
            [255; 4],
            [40, 40, 40, 255],
            [40, 40, 40, 255],
            [255; 4],
        ]],
        sizes: vec![[2, 2]],
        sampling: Default::default(),
    };
    let material = GpuBaseColor::new(&ctx, &checker, "host material").unwrap();
    let mut res = StyleResources::new(&ctx, &style, &settings).unwrap();
    res.set_coverage(&ctx, &CoverageDesc::default()).unwrap();
    let params = frame_params(&camera, draw.model, draw.uv_origin, &style, &settings);
    let frame = Buffer::with_data(
        &ctx,
        &[params],
        vk::BufferUsageFlags::UNIFORM_BUFFER,
        "graph frame",
    )
    .unwrap();
    let build = CoverageBuildPass::new(&ctx).unwrap();
    let compact = CoverageCompactPass::new(&ctx).unwrap();
    let hatch = HatchPass::new(
        &ctx,
        ShadingPath::Coverage,
        false,
        target::COLOR_FORMAT,
        target::DEPTH_FORMAT,
    )
    .unwrap();
    let color = Image::new(
        &ctx,
        &ImageDesc::new_2d(target::COLOR_FORMAT, w, h)
            .usage(vk::ImageUsageFlags::COLOR_ATTACHMENT | vk::ImageUsageFlags::TRANSFER_SRC),
        "graph color",
    )
    .unwrap();
    let depth = Image::new(
        &ctx,
        &ImageDesc::new_2d(target::DEPTH_FORMAT, w, h)
            .usage(vk::ImageUsageFlags::DEPTH_STENCIL_ATTACHMENT),
        "graph depth",
    )
    .unwrap();
    let readbacks: Vec<Buffer> = (0..2)
        .map(|i| {
            Buffer::new(
                &ctx,
                &BufferDesc::readback(u64::from(w * h * 4)),
                &format!("graph readback {i}"),
            )
            .unwrap()
        })
        .collect();
    let (_, coverage) = res.coverage().unwrap();
    let attachments = Attachments::new(&color, &depth);
    let mut graph = Graph {
        state: HashMap::new(),
        images: HashMap::from([
            ("color", (color.raw, vk::ImageAspectFlags::COLOR)),
            ("depth", (depth.raw, vk::ImageAspectFlags::DEPTH)),
            (
                "strokes",
                (res.strokes.image.raw, vk::ImageAspectFlags::COLOR),
            ),
            (
                "base_color_texture",
                (material.image.raw, vk::ImageAspectFlags::COLOR),
            ),
        ]),
        barriers: 0,
    };
    // The stroke array and the material were left in SHADER_READ_ONLY_OPTIMAL by
    // their uploads, which were waited for: the graph starts from that state.
    for name in ["strokes", "base_color_texture"] {
        graph.state.insert(
            name,
            State {
                access: Access::NONE,
                layout: Some(vk::ImageLayout::SHADER_READ_ONLY_OPTIMAL),
                writes: false,
            },
        );
    }
    let submitter = rptam::gpu::Submitter::new(&ctx, "graph").unwrap();
    let mut record_allocations = 0;
    assert_eq!(
        allocations(|| Vec::<u8>::with_capacity(8)).1,
        1,
        "the counter counts"
    );
    submitter
        .run(&ctx, |cmd| {
            for readback in &readbacks {
                // SAFETY: `cmd` is recording; every barrier comes from the graph.
                unsafe {
                    graph.before(device, cmd, CoverageBuildPass::INTERFACE);
                    let io = coverage.build_io(&res.seeds, coverage.all_layers());
                    let (r, n) = allocations(|| build.record(&ctx, cmd, &io));
                    r?;
                    record_allocations += n;
                    graph.before(device, cmd, CoverageCompactPass::INTERFACE);
                    let io = coverage.compact_io(coverage.all_layers());
                    let (r, n) = allocations(|| compact.record(&ctx, cmd, &io));
                    r?;
                    record_allocations += n;
                    graph.before(
                        device,
                        cmd,
                        HatchPass::interface(ShadingPath::Coverage, false),
                    );
                    attachments.begin_rendering_in_layout(device, cmd, [1.0; 4]);
                    let io =
                        res.hatch_io(frame.raw, draw.mesh, material.io(), ShadingPath::Coverage);
                    let (r, n) = allocations(|| hatch.record(&ctx, cmd, &io));
                    r?;
                    record_allocations += n;
                    device.cmd_end_rendering(cmd);
                    // The host's own readback: its graph orders the color image's
                    // last declared access before the copy.
                    let src = vk::ImageLayout::TRANSFER_SRC_OPTIMAL;
                    graph.order(
                        device,
                        cmd,
                        "color",
                        Access::TRANSFER_READ,
                        Some(src),
                        false,
                    );
                    graph.state.insert(
                        "color",
                        State {
                            access: Access::TRANSFER_READ,
                            layout: Some(src),
                            writes: false,
                        },
                    );
                    target::copy_color_to_host(
                        device,
                        cmd,
                        color.raw,
                        attachments.extent,
                        0,
                        readback.raw,
                    );
                }
            }
            Ok(())
        })
        .unwrap();
    common::assert_validation_clean(&ctx);
    assert!(
        graph.barriers > 8,
        "the graph placed {} barriers",
        graph.barriers
    );
    let images: Vec<Vec<u8>> = readbacks.iter().map(|r| r.read().unwrap()).collect();
    assert_eq!(images[0], images[1], "both frames render the same image");

    // The same scene through rptam's own renderer gives the same pixels.
    let mut renderer = Renderer::new(&ctx, w, h).unwrap();
    let own = renderer
        .render(&ctx, &draw, &style, &camera, &settings)
        .unwrap();
    assert_eq!(
        own.image.as_raw(),
        &images[0],
        "the host's frame equals Renderer's"
    );
    common::assert_validation_clean(&ctx);

    renderer.destroy(&ctx);
    submitter.destroy(&ctx);
    for b in readbacks {
        // SAFETY: every submission that used it was waited for.
        unsafe { b.destroy(&ctx) };
    }
    // SAFETY: every submission that used it was waited for.
    unsafe { color.destroy(&ctx) };
    // SAFETY: every submission that used it was waited for.
    unsafe { depth.destroy(&ctx) };
    // SAFETY: every submission that used it was waited for.
    unsafe { hatch.destroy(&ctx) };
    // SAFETY: every submission that used it was waited for.
    unsafe { build.destroy(&ctx) };
    // SAFETY: every submission that used it was waited for.
    unsafe { compact.destroy(&ctx) };
    // SAFETY: every submission that used it was waited for.
    unsafe { frame.destroy(&ctx) };
    // SAFETY: the submission was waited for.
    unsafe { res.destroy(&ctx) };
    // SAFETY: the submission was waited for.
    unsafe { material.destroy(&ctx) };
    // SAFETY: every submission that used it was waited for.
    unsafe { mesh.destroy(&ctx) };
}

#[test]
fn outline_pass_barriers_from_exported_accesses_only_are_sync_clean() {
    let ctx = common::validated_context();
    let device = ctx.device();
    let (w, h) = (96u32, 72u32);
    let style = Style::cross_hatch(16, 2, 7).unwrap();
    let outline = Outline::default();
    let settings = HatchSettings {
        path: ShadingPath::BruteForce,
        outline: Some(outline),
        ..HatchSettings::default()
    };
    let scene = rptam::scene::Scene::load(&rptam::scene::SceneSource::Teapot { level: 4 }).unwrap();
    let camera = scene.camera(w, h, 0.0, 0.3, 0.0);
    let mesh = GpuMesh::new(&ctx, &scene.mesh, "teapot").unwrap();
    let draw = common::draw(mesh.io(), [0.0, 0.0]);
    // The host binds its own (white) base colour texture.
    let material = GpuBaseColor::new(&ctx, &BaseColorTextures::white(), "host white").unwrap();
    let res = StyleResources::new(&ctx, &style, &settings).unwrap();
    let params = frame_params(&camera, draw.model, draw.uv_origin, &style, &settings);
    let frame = Buffer::with_data(
        &ctx,
        &[params],
        vk::BufferUsageFlags::UNIFORM_BUFFER,
        "graph frame",
    )
    .unwrap();
    let hatch = HatchPass::new(
        &ctx,
        ShadingPath::BruteForce,
        true,
        target::COLOR_FORMAT,
        target::DEPTH_FORMAT,
    )
    .unwrap();
    let outline_pass = OutlinePass::new(&ctx, target::COLOR_FORMAT, &outline).unwrap();
    let color = Image::new(
        &ctx,
        &ImageDesc::new_2d(target::COLOR_FORMAT, w, h)
            .usage(vk::ImageUsageFlags::COLOR_ATTACHMENT | vk::ImageUsageFlags::TRANSFER_SRC),
        "graph color",
    )
    .unwrap();
    let depth = Image::new(
        &ctx,
        &ImageDesc::new_2d(target::DEPTH_FORMAT, w, h)
            .usage(vk::ImageUsageFlags::DEPTH_STENCIL_ATTACHMENT),
        "graph depth",
    )
    .unwrap();
    let surface = rptam::outline::surface_image(&ctx, w, h, "graph surface").unwrap();
    let readbacks: Vec<Buffer> = (0..2)
        .map(|i| {
            Buffer::new(
                &ctx,
                &BufferDesc::readback(u64::from(w * h * 4)),
                &format!("graph readback {i}"),
            )
            .unwrap()
        })
        .collect();
    let attachments = Attachments::new(&color, &depth).with_surface(&surface);
    let mut graph = Graph {
        state: HashMap::new(),
        images: HashMap::from([
            ("color", (color.raw, vk::ImageAspectFlags::COLOR)),
            ("depth", (depth.raw, vk::ImageAspectFlags::DEPTH)),
            ("surface", (surface.raw, vk::ImageAspectFlags::COLOR)),
            (
                "strokes",
                (res.strokes.image.raw, vk::ImageAspectFlags::COLOR),
            ),
            (
                "base_color_texture",
                (material.image.raw, vk::ImageAspectFlags::COLOR),
            ),
        ]),
        barriers: 0,
    };
    for name in ["strokes", "base_color_texture"] {
        graph.state.insert(
            name,
            State {
                access: Access::NONE,
                layout: Some(vk::ImageLayout::SHADER_READ_ONLY_OPTIMAL),
                writes: false,
            },
        );
    }
    let submitter = rptam::gpu::Submitter::new(&ctx, "graph").unwrap();
    let mut record_allocations = 0;
    submitter
        .run(&ctx, |cmd| {
            for readback in &readbacks {
                // SAFETY: `cmd` is recording; every barrier comes from the graph.
                unsafe {
                    graph.before(
                        device,
                        cmd,
                        HatchPass::interface(ShadingPath::BruteForce, true),
                    );
                    attachments.begin_rendering_in_layout(device, cmd, [1.0; 4]);
                    let io =
                        res.hatch_io(frame.raw, draw.mesh, material.io(), ShadingPath::BruteForce);
                    let (r, n) = allocations(|| hatch.record(&ctx, cmd, &io));
                    r?;
                    record_allocations += n;
                    device.cmd_end_rendering(cmd);
                    graph.before(device, cmd, OutlinePass::interface());
                    attachments.begin_outline_rendering_in_layout(device, cmd);
                    let io = OutlineIo {
                        surface: surface.view,
                    };
                    let (r, n) = allocations(|| outline_pass.record(&ctx, cmd, &io, &outline));
                    r?;
                    record_allocations += n;
                    device.cmd_end_rendering(cmd);
                    let src = vk::ImageLayout::TRANSFER_SRC_OPTIMAL;
                    graph.order(
                        device,
                        cmd,
                        "color",
                        Access::TRANSFER_READ,
                        Some(src),
                        false,
                    );
                    graph.state.insert(
                        "color",
                        State {
                            access: Access::TRANSFER_READ,
                            layout: Some(src),
                            writes: false,
                        },
                    );
                    target::copy_color_to_host(
                        device,
                        cmd,
                        color.raw,
                        attachments.extent,
                        0,
                        readback.raw,
                    );
                }
            }
            Ok(())
        })
        .unwrap();
    common::assert_validation_clean(&ctx);
    assert_eq!(record_allocations, 0, "recording allocated");
    let images: Vec<Vec<u8>> = readbacks.iter().map(|r| r.read().unwrap()).collect();
    assert_eq!(images[0], images[1], "both frames render the same image");

    // The same scene through rptam's own renderer gives the same pixels, and the
    // outline darkened it.
    let mut renderer = Renderer::new(&ctx, w, h).unwrap();
    let own = renderer
        .render(&ctx, &draw, &style, &camera, &settings)
        .unwrap();
    assert!(own.timings.outline_ms.is_some());
    assert_eq!(
        own.image.as_raw(),
        &images[0],
        "the host's frame equals Renderer's"
    );
    let plain = renderer
        .render(
            &ctx,
            &draw,
            &style,
            &camera,
            &HatchSettings {
                outline: None,
                ..settings
            },
        )
        .unwrap();
    assert!(plain.timings.outline_ms.is_none());
    let darker = own
        .image
        .as_raw()
        .iter()
        .zip(plain.image.as_raw())
        .filter(|(o, p)| o < p)
        .count();
    assert!(
        darker > 300,
        "{darker} channel values darkened by the outline"
    );
    common::assert_validation_clean(&ctx);

    renderer.destroy(&ctx);
    submitter.destroy(&ctx);
    for b in readbacks {
        // SAFETY: every submission that used it was waited for.
        unsafe { b.destroy(&ctx) };
    }
    // SAFETY (all below): every submission that used them was waited for.
    unsafe {
        color.destroy(&ctx);
        depth.destroy(&ctx);
        surface.destroy(&ctx);
        hatch.destroy(&ctx);
        outline_pass.destroy(&ctx);
        frame.destroy(&ctx);
        res.destroy(&ctx);
        material.destroy(&ctx);
        mesh.destroy(&ctx);
    }
}

/// A draw with a base colour texture recorded after a `prepare` of the same mesh
/// without one is refused, before anything is recorded (the prepared pipelines
/// lack the texture path, `SpecConstant::BaseColorTextures`); prepared with its
/// texture, the same draw records.
#[test]
fn a_textured_draw_needs_a_textured_prepare() {
    use rptam::gpu::target::Headless;
    use rptam::hatch::{Draw, Hatcher, HatcherDesc};
    use rptam::scene::{Scene, SceneSource};
    const W: u32 = 64;
    const H: u32 = 48;
    let ctx = common::validated_context();
    let scene = Scene::load(&SceneSource::Teapot { level: 2 }).unwrap();
    let mesh = common::Uploaded::new(&ctx, &scene.mesh, None, "teapot");
    let white = GpuBaseColor::new(&ctx, &BaseColorTextures::white(), "white").unwrap();
    // SAFETY: every submission that uses it is waited for (`run` waits).
    let white = unsafe { rptam::gpu::Scoped::new(&ctx, white) };
    let plain = mesh.draw();
    let textured = Draw {
        material: Some(white.io()),
        ..plain
    };
    let desc = HatcherDesc {
        color_format: target::COLOR_FORMAT,
        depth_format: target::DEPTH_FORMAT,
        frames_in_flight: 1,
    };
    let mut hatcher = Hatcher::new(&ctx, &desc).unwrap();
    let headless = Headless::new(&ctx, W, H, 1, "textured prepare").unwrap();
    let camera = scene.camera(W, H, 0.0, 0.0, 0.0);
    let style = Style::cross_hatch(16, 4, 1).unwrap();
    let settings = HatchSettings {
        path: ShadingPath::BruteForce,
        ..HatchSettings::default()
    };
    for (prepared_with, refused) in [(&plain, true), (&textured, false)] {
        // SAFETY: slot 0's last frame was waited for (`run` waits).
        let prepared =
            unsafe { hatcher.prepare(&ctx, 0, prepared_with, &style, &camera, &settings) }.unwrap();
        let result = headless.run(
            &ctx,
            0,
            |_| Ok(()),
            // SAFETY: inside the headless target's rendering, of the hatcher's
            // formats; every resource is live.
            |cmd| unsafe { hatcher.record_draw(&ctx, cmd, &prepared, &textured) },
        );
        match result {
            Err(e) if refused => {
                let message = e.to_string();
                assert!(message.contains("base colour texture"), "{message}");
            }
            Ok(_) if !refused => {}
            other => panic!("refused {refused}: {:?}", other.map(|_| ())),
        }
    }
    common::assert_validation_clean(&ctx);
    headless.destroy(&ctx);
    // SAFETY: every frame it recorded was waited for.
    unsafe { hatcher.destroy(&ctx) };
}
