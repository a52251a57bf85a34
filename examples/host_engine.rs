//! Embedding rptam in an existing Vulkan engine.
//!
//! This program plays the host engine. Everything is the host's own: instance
//! (with the validation layer, synchronization validation and its own message
//! callback), device, queue, attachment formats, vertex and index buffers in the
//! engine's own 48-byte vertex ([`EngineVertex`]: position, normal, UV and a glTF
//! tangent with sign, described to rptam by a `VertexFormat`), and two frames in
//! flight, each with its own render target, command buffer and fence.
//! rptam borrows the device through `Context::from_raw`, and its [`Hatcher`]
//! records the coverage and hatching passes into the host's command buffers between
//! the host's own work (a clear, and an overlay drawn after the hatching). The host
//! submits, changes the style on frame 2 while frame 1 is still in flight, and
//! writes the last frame to `host_engine.png` (or the path given as the first
//! argument).
//!
//! The rptam-specific code is in the blocks that start with a `// rptam:` comment
//! (53 lines in all, comments and markers included); the rest is what any Vulkan host
//! already has.
//!
//! Run: `cargo run --example host_engine [OUT.png]`

use std::ffi::{c_void, CStr};
use std::sync::Mutex;

use anyhow::{bail, Context as _};
use ash::vk;
use glam::DMat4;
use rptam::engine::{Hatcher, HatcherDesc};
use rptam::gpu::layout::LodMode;
use rptam::gpu::{Context, Requirements};
use rptam::method::settings::HatchSettings;
use rptam::method::style::Style;
use rptam::scene::mesh::{Draw, MeshIo, VertexFormat};
use rptam::scene::plane::PlaneView;

const WIDTH: u32 = 480;
const HEIGHT: u32 = 320;
const FORMAT: vk::Format = vk::Format::R8G8B8A8_UNORM;
const DEPTH: vk::Format = vk::Format::D32_SFLOAT;
/// Frames the host records ahead of the GPU.
const FRAMES_IN_FLIGHT: usize = 2;
/// Frames the host renders (the style changes at frame 2).
const FRAMES: usize = 4;

/// The engine's vertex, as glTF keeps it: 48 bytes.
#[repr(C)]
#[derive(Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
pub struct EngineVertex {
    /// Object-space position.
    pub position: [f32; 3],
    /// Object-space normal.
    pub normal: [f32; 3],
    /// Texture coordinates.
    pub uv: [f32; 2],
    /// Unit tangent along +u; w: the bitangent's sign.
    pub tangent: [f32; 4],
}

/// The host's own validation message log.
static MESSAGES: Mutex<Vec<String>> = Mutex::new(Vec::new());

unsafe extern "system" fn on_message(
    _severity: vk::DebugUtilsMessageSeverityFlagsEXT,
    _types: vk::DebugUtilsMessageTypeFlagsEXT,
    data: *const vk::DebugUtilsMessengerCallbackDataEXT<'_>,
    _user: *mut c_void,
) -> vk::Bool32 {
    // SAFETY: the layer passes valid data whose message is a NUL-terminated string.
    let text = unsafe {
        data.as_ref()
            .and_then(|d| d.message_as_c_str())
            .map(CStr::to_string_lossy)
    };
    MESSAGES
        .lock()
        .unwrap_or_else(|e| e.into_inner())
        .push(text.unwrap_or_default().into_owned());
    vk::FALSE
}

fn memory_type(
    instance: &ash::Instance,
    physical: vk::PhysicalDevice,
    bits: u32,
    flags: vk::MemoryPropertyFlags,
) -> anyhow::Result<u32> {
    // SAFETY: plain query.
    let props = unsafe { instance.get_physical_device_memory_properties(physical) };
    (0..props.memory_type_count)
        .find(|&i| {
            bits & (1 << i) != 0
                && props.memory_types[i as usize]
                    .property_flags
                    .contains(flags)
        })
        .context("no suitable memory type")
}

/// A host-owned buffer with dedicated host-visible memory.
struct HostBuffer {
    buffer: vk::Buffer,
    memory: vk::DeviceMemory,
    size: u64,
}

fn host_buffer(
    instance: &ash::Instance,
    physical: vk::PhysicalDevice,
    device: &ash::Device,
    usage: vk::BufferUsageFlags,
    bytes: &[u8],
    size: u64,
) -> anyhow::Result<HostBuffer> {
    // SAFETY: valid create infos; the mapping covers the allocation; objects are
    // destroyed at the end of `run`.
    unsafe {
        let buffer = device.create_buffer(
            &vk::BufferCreateInfo::default().size(size).usage(usage),
            None,
        )?;
        let req = device.get_buffer_memory_requirements(buffer);
        let alloc = vk::MemoryAllocateInfo::default()
            .allocation_size(req.size)
            .memory_type_index(memory_type(
                instance,
                physical,
                req.memory_type_bits,
                vk::MemoryPropertyFlags::HOST_VISIBLE | vk::MemoryPropertyFlags::HOST_COHERENT,
            )?);
        let memory = device.allocate_memory(&alloc, None)?;
        device.bind_buffer_memory(buffer, memory, 0)?;
        if !bytes.is_empty() {
            let ptr = device.map_memory(memory, 0, size, vk::MemoryMapFlags::empty())?;
            std::ptr::copy_nonoverlapping(bytes.as_ptr(), ptr.cast::<u8>(), bytes.len());
            device.unmap_memory(memory);
        }
        Ok(HostBuffer {
            buffer,
            memory,
            size,
        })
    }
}

/// A host-owned image with dedicated memory.
struct HostImage {
    image: vk::Image,
    view: vk::ImageView,
    memory: vk::DeviceMemory,
}

fn host_image(
    instance: &ash::Instance,
    physical: vk::PhysicalDevice,
    device: &ash::Device,
    format: vk::Format,
    usage: vk::ImageUsageFlags,
    aspect: vk::ImageAspectFlags,
) -> anyhow::Result<HostImage> {
    let info = vk::ImageCreateInfo::default()
        .image_type(vk::ImageType::TYPE_2D)
        .format(format)
        .extent(vk::Extent3D {
            width: WIDTH,
            height: HEIGHT,
            depth: 1,
        })
        .mip_levels(1)
        .array_layers(1)
        .samples(vk::SampleCountFlags::TYPE_1)
        .tiling(vk::ImageTiling::OPTIMAL)
        .usage(usage);
    // SAFETY: valid create infos; objects are destroyed at the end of `run`.
    unsafe {
        let image = device.create_image(&info, None)?;
        let req = device.get_image_memory_requirements(image);
        let alloc = vk::MemoryAllocateInfo::default()
            .allocation_size(req.size)
            .memory_type_index(memory_type(
                instance,
                physical,
                req.memory_type_bits,
                vk::MemoryPropertyFlags::DEVICE_LOCAL,
            )?);
        let memory = device.allocate_memory(&alloc, None)?;
        device.bind_image_memory(image, memory, 0)?;
        let view = device.create_image_view(
            &vk::ImageViewCreateInfo::default()
                .image(image)
                .view_type(vk::ImageViewType::TYPE_2D)
                .format(format)
                .subresource_range(range(aspect)),
            None,
        )?;
        Ok(HostImage {
            image,
            view,
            memory,
        })
    }
}

/// The host's own layout transition.
fn transition(
    device: &ash::Device,
    cmd: vk::CommandBuffer,
    image: vk::Image,
    aspect: vk::ImageAspectFlags,
    (src_stage, src_access, old): (vk::PipelineStageFlags2, vk::AccessFlags2, vk::ImageLayout),
    (dst_stage, dst_access, new): (vk::PipelineStageFlags2, vk::AccessFlags2, vk::ImageLayout),
) {
    let barrier = [vk::ImageMemoryBarrier2::default()
        .src_stage_mask(src_stage)
        .src_access_mask(src_access)
        .dst_stage_mask(dst_stage)
        .dst_access_mask(dst_access)
        .old_layout(old)
        .new_layout(new)
        .image(image)
        .subresource_range(range(aspect))];
    // SAFETY: `cmd` is recording outside rendering; `image` is live.
    unsafe {
        device.cmd_pipeline_barrier2(
            cmd,
            &vk::DependencyInfo::default().image_memory_barriers(&barrier),
        )
    };
}

/// One frame in flight: the host's target, readback, commands and fence.
struct Slot {
    color: HostImage,
    depth: HostImage,
    readback: HostBuffer,
    cmd: vk::CommandBuffer,
    fence: vk::Fence,
}

fn range(aspect: vk::ImageAspectFlags) -> vk::ImageSubresourceRange {
    vk::ImageSubresourceRange {
        aspect_mask: aspect,
        base_mip_level: 0,
        level_count: 1,
        base_array_layer: 0,
        layer_count: 1,
    }
}

/// Runs the host; returns the validation messages its own callback received.
pub fn run(out: &std::path::Path) -> anyhow::Result<Vec<String>> {
    // --- The host's own instance, device and queue. ---
    // SAFETY: loading the system Vulkan loader.
    let entry = unsafe { ash::Entry::load() }.context("no Vulkan loader")?;
    let layers = [c"VK_LAYER_KHRONOS_validation".as_ptr()];
    let extensions = [
        ash::ext::debug_utils::NAME.as_ptr(),
        ash::ext::validation_features::NAME.as_ptr(),
    ];
    let enables = [vk::ValidationFeatureEnableEXT::SYNCHRONIZATION_VALIDATION];
    let mut features = vk::ValidationFeaturesEXT::default().enabled_validation_features(&enables);
    let app = vk::ApplicationInfo::default().api_version(Requirements::API_VERSION);
    let messenger_info = vk::DebugUtilsMessengerCreateInfoEXT::default()
        .message_severity(
            vk::DebugUtilsMessageSeverityFlagsEXT::WARNING
                | vk::DebugUtilsMessageSeverityFlagsEXT::ERROR,
        )
        .message_type(
            vk::DebugUtilsMessageTypeFlagsEXT::VALIDATION
                | vk::DebugUtilsMessageTypeFlagsEXT::PERFORMANCE,
        )
        .pfn_user_callback(Some(on_message));
    let info = vk::InstanceCreateInfo::default()
        .application_info(&app)
        .enabled_layer_names(&layers)
        .enabled_extension_names(&extensions)
        .push_next(&mut features);
    // SAFETY: the create info and its chain live for the call.
    let instance = unsafe { entry.create_instance(&info, None) }
        .context("vkCreateInstance (is vulkan-validationlayers installed?)")?;
    let utils = ash::ext::debug_utils::Instance::new(&entry, &instance);
    // SAFETY: valid create info; destroyed at the end.
    let messenger = unsafe { utils.create_debug_utils_messenger(&messenger_info, None) }?;
    // SAFETY: plain queries.
    let physical = *unsafe { instance.enumerate_physical_devices() }?
        .first()
        .context("no Vulkan device")?;
    // SAFETY: as above.
    let family = unsafe { instance.get_physical_device_queue_family_properties(physical) }
        .iter()
        .position(|f| {
            f.queue_flags
                .contains(vk::QueueFlags::GRAPHICS | vk::QueueFlags::COMPUTE)
        })
        .context("no graphics queue")? as u32;
    let priorities = [1.0];
    let queues = [vk::DeviceQueueCreateInfo::default()
        .queue_family_index(family)
        .queue_priorities(&priorities)];
    // rptam: the host enables what rptam says it needs.
    let mut f13 = Requirements::features13();
    let device_exts: Vec<_> = Requirements::DEVICE_EXTENSIONS
        .iter()
        .map(|e| e.as_ptr())
        .collect();
    // rptam: (end)
    // rptam: (end)
    let device_info = vk::DeviceCreateInfo::default()
        .queue_create_infos(&queues)
        .enabled_extension_names(&device_exts)
        .push_next(&mut f13);
    // SAFETY: the features and extensions were named by rptam and lavapipe has them.
    let device = unsafe { instance.create_device(physical, &device_info, None) }?;
    // SAFETY: family and index were used to create the device.
    let queue = unsafe { device.get_device_queue(family, 0) };

    // --- The host's own frames in flight and geometry. ---
    let host =
        |usage, aspect, format| host_image(&instance, physical, &device, format, usage, aspect);
    // SAFETY: valid create info; destroyed at the end.
    let pool = unsafe {
        device.create_command_pool(
            &vk::CommandPoolCreateInfo::default()
                .queue_family_index(family)
                .flags(vk::CommandPoolCreateFlags::RESET_COMMAND_BUFFER),
            None,
        )
    }?;
    // SAFETY: as above.
    let cmds = unsafe {
        device.allocate_command_buffers(
            &vk::CommandBufferAllocateInfo::default()
                .command_pool(pool)
                .command_buffer_count(FRAMES_IN_FLIGHT as u32),
        )
    }?;
    let mut slots = Vec::new();
    for cmd in cmds {
        slots.push(Slot {
            color: host(
                vk::ImageUsageFlags::COLOR_ATTACHMENT | vk::ImageUsageFlags::TRANSFER_SRC,
                vk::ImageAspectFlags::COLOR,
                FORMAT,
            )?,
            depth: host(
                vk::ImageUsageFlags::DEPTH_STENCIL_ATTACHMENT,
                vk::ImageAspectFlags::DEPTH,
                DEPTH,
            )?,
            readback: host_buffer(
                &instance,
                physical,
                &device,
                vk::BufferUsageFlags::TRANSFER_DST,
                &[],
                u64::from(WIDTH * HEIGHT * 4),
            )?,
            cmd,
            // SAFETY: valid create info; signalled, as if its last frame were done.
            fence: unsafe {
                device.create_fence(
                    &vk::FenceCreateInfo::default().flags(vk::FenceCreateFlags::SIGNALED),
                    None,
                )
            }?,
        });
    }
    let view = PlaneView {
        tilt_deg: 55.0,
        roll_deg: 15.0,
        ..PlaneView::default()
    };
    // The engine's ground plane in its own vertices (made here from rptam's
    // analytic plane, whose u runs along world x: tangent +x, bitangent +y).
    let plane = view.mesh();
    let vertices: Vec<EngineVertex> = plane
        .vertices
        .iter()
        .map(|v| EngineVertex {
            position: v.position,
            normal: v.normal,
            uv: v.uv,
            tangent: [1.0, 0.0, 0.0, 1.0],
        })
        .collect();
    let vertex_buffer = host_buffer(
        &instance,
        physical,
        &device,
        vk::BufferUsageFlags::VERTEX_BUFFER,
        bytemuck::cast_slice(&vertices),
        std::mem::size_of_val(vertices.as_slice()) as u64,
    )?;
    let index_buffer = host_buffer(
        &instance,
        physical,
        &device,
        vk::BufferUsageFlags::INDEX_BUFFER,
        bytemuck::cast_slice(&plane.indices),
        std::mem::size_of_val(plane.indices.as_slice()) as u64,
    )?;

    // rptam: borrow the host's device, then hatch into the host's frames.
    let (inst, dev) = (instance.clone(), device.clone());
    // SAFETY: all objects are live, created with rptam's requirements, and outlive `ctx`.
    let ctx = unsafe { Context::from_raw(&entry, inst, physical, dev, family, queue, true) }?;
    let desc = HatcherDesc {
        color_format: FORMAT,
        depth_format: DEPTH,
        frames_in_flight: FRAMES_IN_FLIGHT as u32,
    };
    let mut hatcher = Hatcher::new(&ctx, &desc)?;
    let n = plane.indices.len() as u32;
    // Where the engine's vertex keeps each attribute (no vertex colour, texture or
    // UV origin: rptam reads its defaults for those).
    let format = VertexFormat::gltf(
        std::mem::size_of::<EngineVertex>() as u32,
        std::mem::offset_of!(EngineVertex, position) as u32,
        std::mem::offset_of!(EngineVertex, normal) as u32,
        std::mem::offset_of!(EngineVertex, uv) as u32,
        std::mem::offset_of!(EngineVertex, tangent) as u32,
    );
    let draw = Draw {
        mesh: MeshIo::u32(vertex_buffer.buffer, index_buffer.buffer, n).with_format(format),
        model: DMat4::IDENTITY,
        uv_origin: view.uv_origin(),
        material: None,
    };
    // The analytic level of detail reads the tangent frame.
    let settings = HatchSettings {
        lod: LodMode::Analytic,
        ..HatchSettings::default()
    };
    let camera = view.camera(WIDTH, HEIGHT);
    let styles = [Style::cross_hatch(64, 4, 7)?, Style::cross_hatch(64, 3, 9)?];
    // rptam: (more in the frame loop and the teardown)

    // --- The host's frame loop: frames 0 and 1 in flight together. ---
    for frame in 0..FRAMES {
        let (i, style) = (frame % FRAMES_IN_FLIGHT, &styles[frame / 2]);
        let slot = &slots[i];
        // SAFETY: the fence guards the slot's previous frame; every handle is live;
        // the draw is recorded inside the host's rendering.
        unsafe {
            device.wait_for_fences(&[slot.fence], true, u64::MAX)?;
            device.reset_fences(&[slot.fence])?;
            device.begin_command_buffer(slot.cmd, &vk::CommandBufferBeginInfo::default())?;
            // rptam: one frame.
            let prepared = hatcher.prepare(&ctx, i, &draw, style, &camera, &settings)?;
            hatcher.record_coverage(&ctx, slot.cmd, &prepared, None)?;
            host_begin_rendering(&device, slot);
            hatcher.record_draw(&ctx, slot.cmd, &prepared, &draw)?;
            // rptam: (end of the frame)
            host_overlay_and_readback(&device, slot);
            device.end_command_buffer(slot.cmd)?;
            let cmds = [vk::CommandBufferSubmitInfo::default().command_buffer(slot.cmd)];
            device.queue_submit2(
                queue,
                &[vk::SubmitInfo2::default().command_buffer_infos(&cmds)],
                slot.fence,
            )?;
        }
    }
    let fences: Vec<_> = slots.iter().map(|s| s.fence).collect();
    // SAFETY: plain wait.
    unsafe { device.wait_for_fences(&fences, true, u64::MAX) }?;
    let last = &slots[(FRAMES - 1) % FRAMES_IN_FLIGHT];
    // SAFETY: the host-coherent readback is idle and as large as the image.
    let pixels = unsafe {
        let ptr = device.map_memory(
            last.readback.memory,
            0,
            last.readback.size,
            vk::MemoryMapFlags::empty(),
        )?;
        let pixels =
            std::slice::from_raw_parts(ptr.cast::<u8>(), last.readback.size as usize).to_vec();
        device.unmap_memory(last.readback.memory);
        pixels
    };
    let image = image::RgbaImage::from_raw(WIDTH, HEIGHT, pixels).context("readback size")?;
    rptam::output::save_png(&image, out)?;
    if image.get_pixel(20, 20).0[..3] != [204, 26, 26] {
        bail!("the host's overlay is missing");
    }

    // rptam: teardown (the GPU is idle: every fence was waited for).
    // SAFETY: no frame in flight uses the hatcher any more.
    unsafe { hatcher.destroy(&ctx) };
    drop(ctx);
    // rptam: (end of the teardown)

    // --- The host's teardown; the device and instance were only borrowed. ---
    // SAFETY: the GPU is idle and rptam's objects are gone.
    unsafe {
        for slot in slots {
            device.destroy_fence(slot.fence, None);
            for img in [slot.color, slot.depth] {
                device.destroy_image_view(img.view, None);
                device.destroy_image(img.image, None);
                device.free_memory(img.memory, None);
            }
            device.destroy_buffer(slot.readback.buffer, None);
            device.free_memory(slot.readback.memory, None);
        }
        for b in [vertex_buffer, index_buffer] {
            device.destroy_buffer(b.buffer, None);
            device.free_memory(b.memory, None);
        }
        device.destroy_command_pool(pool, None);
        device.destroy_device(None);
        utils.destroy_debug_utils_messenger(messenger, None);
        instance.destroy_instance(None);
    }
    Ok(std::mem::take(
        &mut *MESSAGES.lock().unwrap_or_else(|e| e.into_inner()),
    ))
}

/// The host's pass: its attachments into rendering, cleared to a warm paper tone.
///
/// # Safety
/// `slot.cmd` is recording outside rendering; the slot's images are live.
unsafe fn host_begin_rendering(device: &ash::Device, slot: &Slot) {
    use vk::{AccessFlags2 as A, ImageLayout as L, PipelineStageFlags2 as P};
    let cmd = slot.cmd;
    transition(
        device,
        cmd,
        slot.color.image,
        vk::ImageAspectFlags::COLOR,
        (P::ALL_TRANSFER, A::NONE, L::UNDEFINED),
        (
            P::COLOR_ATTACHMENT_OUTPUT,
            A::COLOR_ATTACHMENT_WRITE,
            L::COLOR_ATTACHMENT_OPTIMAL,
        ),
    );
    let depth_stages = P::EARLY_FRAGMENT_TESTS | P::LATE_FRAGMENT_TESTS;
    transition(
        device,
        cmd,
        slot.depth.image,
        vk::ImageAspectFlags::DEPTH,
        (
            depth_stages,
            A::DEPTH_STENCIL_ATTACHMENT_WRITE,
            L::UNDEFINED,
        ),
        (
            depth_stages,
            A::DEPTH_STENCIL_ATTACHMENT_READ | A::DEPTH_STENCIL_ATTACHMENT_WRITE,
            L::DEPTH_ATTACHMENT_OPTIMAL,
        ),
    );
    let color_att = [vk::RenderingAttachmentInfo::default()
        .image_view(slot.color.view)
        .image_layout(L::COLOR_ATTACHMENT_OPTIMAL)
        .load_op(vk::AttachmentLoadOp::CLEAR)
        .store_op(vk::AttachmentStoreOp::STORE)
        .clear_value(vk::ClearValue {
            color: vk::ClearColorValue {
                float32: [0.95, 0.92, 0.85, 1.0],
            },
        })];
    let depth_att = vk::RenderingAttachmentInfo::default()
        .image_view(slot.depth.view)
        .image_layout(L::DEPTH_ATTACHMENT_OPTIMAL)
        .load_op(vk::AttachmentLoadOp::CLEAR)
        .store_op(vk::AttachmentStoreOp::DONT_CARE)
        .clear_value(vk::ClearValue {
            depth_stencil: vk::ClearDepthStencilValue {
                depth: 1.0,
                stencil: 0,
            },
        });
    let area = vk::Rect2D {
        offset: vk::Offset2D::default(),
        extent: vk::Extent2D {
            width: WIDTH,
            height: HEIGHT,
        },
    };
    // SAFETY: guaranteed by the caller.
    unsafe {
        device.cmd_begin_rendering(
            cmd,
            &vk::RenderingInfo::default()
                .render_area(area)
                .layer_count(1)
                .color_attachments(&color_att)
                .depth_attachment(&depth_att),
        );
        device.cmd_set_viewport(
            cmd,
            0,
            &[vk::Viewport {
                x: 0.0,
                y: 0.0,
                width: WIDTH as f32,
                height: HEIGHT as f32,
                min_depth: 0.0,
                max_depth: 1.0,
            }],
        );
        device.cmd_set_scissor(cmd, 0, &[area]);
    }
}

/// The host's overlay after the hatching (a red HUD box), the end of its
/// rendering, and the copy of the image to the slot's readback buffer.
///
/// # Safety
/// `slot.cmd` is recording inside the rendering begun by [`host_begin_rendering`].
unsafe fn host_overlay_and_readback(device: &ash::Device, slot: &Slot) {
    use vk::{AccessFlags2 as A, ImageLayout as L, PipelineStageFlags2 as P};
    let cmd = slot.cmd;
    let clear = [vk::ClearAttachment {
        aspect_mask: vk::ImageAspectFlags::COLOR,
        color_attachment: 0,
        clear_value: vk::ClearValue {
            color: vk::ClearColorValue {
                float32: [0.8, 0.1, 0.1, 1.0],
            },
        },
    }];
    let rect = [vk::ClearRect {
        rect: vk::Rect2D {
            offset: vk::Offset2D { x: 16, y: 16 },
            extent: vk::Extent2D {
                width: 96,
                height: 24,
            },
        },
        base_array_layer: 0,
        layer_count: 1,
    }];
    let region = [vk::BufferImageCopy::default()
        .image_subresource(vk::ImageSubresourceLayers {
            aspect_mask: vk::ImageAspectFlags::COLOR,
            mip_level: 0,
            base_array_layer: 0,
            layer_count: 1,
        })
        .image_extent(vk::Extent3D {
            width: WIDTH,
            height: HEIGHT,
            depth: 1,
        })];
    // SAFETY: guaranteed by the caller.
    unsafe {
        device.cmd_clear_attachments(cmd, &clear, &rect);
        device.cmd_end_rendering(cmd);
        transition(
            device,
            cmd,
            slot.color.image,
            vk::ImageAspectFlags::COLOR,
            (
                P::COLOR_ATTACHMENT_OUTPUT,
                A::COLOR_ATTACHMENT_WRITE,
                L::COLOR_ATTACHMENT_OPTIMAL,
            ),
            (P::ALL_TRANSFER, A::TRANSFER_READ, L::TRANSFER_SRC_OPTIMAL),
        );
        device.cmd_copy_image_to_buffer(
            cmd,
            slot.color.image,
            L::TRANSFER_SRC_OPTIMAL,
            slot.readback.buffer,
            &region,
        );
        let to_host = [vk::MemoryBarrier2::default()
            .src_stage_mask(P::ALL_TRANSFER)
            .src_access_mask(A::TRANSFER_WRITE)
            .dst_stage_mask(P::HOST)
            .dst_access_mask(A::HOST_READ)];
        device.cmd_pipeline_barrier2(
            cmd,
            &vk::DependencyInfo::default().memory_barriers(&to_host),
        );
    }
}

#[allow(dead_code)] // `main` is unused when the test suite includes this file.
fn main() -> anyhow::Result<()> {
    let out = std::env::args()
        .nth(1)
        .unwrap_or_else(|| "host_engine.png".into());
    let messages = run(std::path::Path::new(&out))?;
    if !messages.is_empty() {
        bail!(
            "{} validation message(s), the first: {}",
            messages.len(),
            messages[0]
        );
    }
    println!(
        "wrote {out}: {FRAMES} frames, {FRAMES_IN_FLIGHT} in flight, rptam's passes recorded \
         into the host's command buffers, validation clean"
    );
    Ok(())
}
