//! Embedding rptam in an existing Vulkan engine.
//!
//! This program plays the host engine. It creates its own instance (with the
//! validation layer and its own message callback), device, queue, render target,
//! command pool and fence; hands the instance, device and queue to rptam through
//! `Context::from_raw`; and records rptam's coverage and hatching passes into its
//! own command buffer between its own work (a clear, and an overlay drawn after the
//! hatching), with the barriers the passes document. It submits itself and writes
//! `host_engine.png` (or the path given as the first argument).
//!
//! Run: `cargo run --example host_engine [OUT.png]`

use std::ffi::{c_void, CStr};
use std::sync::Mutex;

use anyhow::{bail, Context as _};
use ash::vk;
use glam::DMat4;
use rptam::coverage::{
    CoverageBuildPass, CoverageCompactPass, CoverageDesc, CoveragePlan, CoverageTexture,
};
use rptam::gpu::{barrier, Access, Buffer, BufferDesc, Context, Requirements};
use rptam::hatch::{self, HatchCoverageIo, HatchIo, HatchPass, HatchSettings, ShadingPath};
use rptam::mesh::GpuMesh;
use rptam::plane::PlaneView;
use rptam::seed_gpu::{PackedSeeds, SeedBuffers};
use rptam::stroke::{StrokeArray, StrokeTexture};
use rptam::style::Style;

const WIDTH: u32 = 480;
const HEIGHT: u32 = 320;
const FORMAT: vk::Format = vk::Format::R8G8B8A8_UNORM;
const DEPTH: vk::Format = vk::Format::D32_SFLOAT;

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
    // The host enables what rptam says it needs.
    let mut f13 = Requirements::features13();
    let device_exts: Vec<_> = Requirements::DEVICE_EXTENSIONS
        .iter()
        .map(|e| e.as_ptr())
        .collect();
    let device_info = vk::DeviceCreateInfo::default()
        .queue_create_infos(&queues)
        .enabled_extension_names(&device_exts)
        .push_next(&mut f13);
    // SAFETY: the features and extensions were named by rptam and lavapipe has them.
    let device = unsafe { instance.create_device(physical, &device_info, None) }?;
    // SAFETY: family and index were used to create the device.
    let queue = unsafe { device.get_device_queue(family, 0) };

    // --- Hand them to rptam. ---
    // SAFETY: all objects are live, created with rptam's requirements, and outlive `ctx`.
    let ctx = unsafe {
        Context::from_raw(
            &entry,
            instance.clone(),
            physical,
            device.clone(),
            family,
            queue,
            true,
        )
    }?;

    // --- The host's own render target and commands. ---
    let color = host_image(
        &instance,
        physical,
        &device,
        FORMAT,
        vk::ImageUsageFlags::COLOR_ATTACHMENT | vk::ImageUsageFlags::TRANSFER_SRC,
        vk::ImageAspectFlags::COLOR,
    )?;
    let depth = host_image(
        &instance,
        physical,
        &device,
        DEPTH,
        vk::ImageUsageFlags::DEPTH_STENCIL_ATTACHMENT,
        vk::ImageAspectFlags::DEPTH,
    )?;
    let readback = Buffer::new(
        &ctx,
        &BufferDesc::readback(u64::from(WIDTH * HEIGHT * 4)),
        "host readback",
    )?;
    // SAFETY: valid create infos.
    let (pool, cmd, fence) = unsafe {
        let pool = device.create_command_pool(
            &vk::CommandPoolCreateInfo::default().queue_family_index(family),
            None,
        )?;
        let cmd = device.allocate_command_buffers(
            &vk::CommandBufferAllocateInfo::default()
                .command_pool(pool)
                .command_buffer_count(1),
        )?[0];
        (
            pool,
            cmd,
            device.create_fence(&vk::FenceCreateInfo::default(), None)?,
        )
    };

    // --- rptam's objects: created once, outside any recording. ---
    let style = Style::cross_hatch(64, 4, 7)?;
    let settings = HatchSettings {
        path: ShadingPath::Coverage,
        coverage: CoverageDesc::default(),
        ..HatchSettings::default()
    };
    let view = PlaneView {
        tilt_deg: 55.0,
        roll_deg: 15.0,
        ..PlaneView::default()
    };
    let camera = view.camera(WIDTH, HEIGHT);
    let mesh = GpuMesh::new(&ctx, &view.mesh(), "plane")?;
    let plan = CoveragePlan::new(&style, &settings.coverage)?;
    let seeds = SeedBuffers::new(
        &ctx,
        &PackedSeeds::new(
            &style
                .layers
                .iter()
                .map(|l| l.seeds.clone())
                .collect::<Vec<_>>(),
        ),
    )?;
    let textures = style
        .layers
        .iter()
        .map(|l| StrokeTexture::load(&l.stroke))
        .collect::<Result<Vec<_>, _>>()?;
    let strokes = StrokeArray::new(&ctx, &textures)?;
    let coverage = CoverageTexture::new(&ctx, plan)?;
    let build = CoverageBuildPass::new(&ctx)?;
    let compact = CoverageCompactPass::new(&ctx)?;
    let pass = HatchPass::new(&ctx, ShadingPath::Coverage, FORMAT, DEPTH)?;
    let storage = vk::BufferUsageFlags::STORAGE_BUFFER;
    let frame = Buffer::with_data(
        &ctx,
        &[hatch::frame_params(
            &camera,
            DMat4::IDENTITY,
            view.uv_origin(),
            &style,
            &settings,
        )],
        storage,
        "host frame",
    )?;
    let layers = Buffer::with_data(&ctx, &hatch::layer_params(&style), storage, "host layers")?;

    // --- Record the host's frame with rptam's passes inside it. ---
    // SAFETY: every handle is live; the barriers below are those the passes
    // document (`ACCESSES`): coverage writes -> fragment reads (inside
    // `CoverageTexture::record`), attachments -> transfer -> host.
    unsafe {
        device.begin_command_buffer(cmd, &vk::CommandBufferBeginInfo::default())?;
        coverage.record(&ctx, cmd, &seeds, &build, &compact, None);
        barrier::image_barrier(
            &device,
            cmd,
            color.image,
            range(vk::ImageAspectFlags::COLOR),
            Access::NONE,
            vk::ImageLayout::UNDEFINED,
            Access::COLOR_ATTACHMENT,
            vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL,
        );
        barrier::image_barrier(
            &device,
            cmd,
            depth.image,
            range(vk::ImageAspectFlags::DEPTH),
            Access::NONE,
            vk::ImageLayout::UNDEFINED,
            Access::DEPTH_ATTACHMENT,
            vk::ImageLayout::DEPTH_ATTACHMENT_OPTIMAL,
        );
        // The host's pass: clear to a warm paper tone.
        let color_att = [vk::RenderingAttachmentInfo::default()
            .image_view(color.view)
            .image_layout(vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL)
            .load_op(vk::AttachmentLoadOp::CLEAR)
            .store_op(vk::AttachmentStoreOp::STORE)
            .clear_value(vk::ClearValue {
                color: vk::ClearColorValue {
                    float32: [0.95, 0.92, 0.85, 1.0],
                },
            })];
        let depth_att = vk::RenderingAttachmentInfo::default()
            .image_view(depth.view)
            .image_layout(vk::ImageLayout::DEPTH_ATTACHMENT_OPTIMAL)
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
        // rptam's hatching pass, inside the host's rendering.
        pass.record(
            &ctx,
            cmd,
            &HatchIo {
                frame: frame.raw,
                layers: layers.raw,
                seed_table: seeds.table.raw,
                seed_strings: seeds.strings.raw,
                strokes: strokes.image.view,
                sampler: strokes.sampler,
                coverage: Some(HatchCoverageIo {
                    layers: coverage.layers.raw,
                    masks: coverage.masks.raw,
                    lists: coverage.lists.raw,
                }),
                vertices: mesh.vertices.raw,
                indices: mesh.indices.raw,
                index_count: mesh.index_count,
            },
        )?;
        // The host's overlay after the hatching: a red HUD box.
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
        device.cmd_clear_attachments(cmd, &clear, &rect);
        device.cmd_end_rendering(cmd);
        barrier::image_barrier(
            &device,
            cmd,
            color.image,
            range(vk::ImageAspectFlags::COLOR),
            Access::COLOR_ATTACHMENT,
            vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL,
            Access::TRANSFER_READ,
            vk::ImageLayout::TRANSFER_SRC_OPTIMAL,
        );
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
        device.cmd_copy_image_to_buffer(
            cmd,
            color.image,
            vk::ImageLayout::TRANSFER_SRC_OPTIMAL,
            readback.raw,
            &region,
        );
        barrier::memory_barrier(&device, cmd, Access::TRANSFER_WRITE, Access::HOST_READ);
        device.end_command_buffer(cmd)?;
        let cmds = [vk::CommandBufferSubmitInfo::default().command_buffer(cmd)];
        device.queue_submit2(
            queue,
            &[vk::SubmitInfo2::default().command_buffer_infos(&cmds)],
            fence,
        )?;
        device.wait_for_fences(&[fence], true, u64::MAX)?;
    }
    let pixels: Vec<u8> = readback.read()?;
    let image = image::RgbaImage::from_raw(WIDTH, HEIGHT, pixels).context("readback size")?;
    rptam::output::save_png(&image, out)?;
    if image.get_pixel(20, 20).0[..3] != [204, 26, 26] {
        bail!("the host's overlay is missing");
    }

    // --- Teardown, in reverse order; the borrowed device and instance are the host's. ---
    for b in [frame, layers, readback] {
        b.destroy(&ctx);
    }
    pass.destroy(&ctx);
    compact.destroy(&ctx);
    build.destroy(&ctx);
    coverage.destroy(&ctx);
    strokes.destroy(&ctx);
    seeds.destroy(&ctx);
    mesh.destroy(&ctx);
    drop(ctx);
    // SAFETY: the GPU is idle (fence waited) and rptam's objects are gone.
    unsafe {
        device.destroy_fence(fence, None);
        device.destroy_command_pool(pool, None);
        for img in [color, depth] {
            device.destroy_image_view(img.view, None);
            device.destroy_image(img.image, None);
            device.free_memory(img.memory, None);
        }
        device.destroy_device(None);
        utils.destroy_debug_utils_messenger(messenger, None);
        instance.destroy_instance(None);
    }
    Ok(std::mem::take(
        &mut *MESSAGES.lock().unwrap_or_else(|e| e.into_inner()),
    ))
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
        "wrote {out}: rptam's passes recorded into the host's command buffer, validation clean"
    );
    Ok(())
}
