//! Buffers and images backed by gpu-allocator, with debug names.
//!
//! Resources are destroyed explicitly with the context that made them
//! (`destroy(ctx)`), like the Vulkan objects they wrap.

use ash::vk;
use gpu_allocator::vulkan::{Allocation, AllocationCreateDesc, AllocationScheme};
use gpu_allocator::MemoryLocation;

use super::Context;
use crate::util::error::{Error, Result, VkResultExt};

/// How to create a [`Buffer`].
#[derive(Clone, Copy, Debug)]
pub struct BufferDesc {
    /// Size in bytes (> 0).
    pub size: u64,
    /// Vulkan usage flags.
    pub usage: vk::BufferUsageFlags,
    /// Where the memory lives.
    pub location: MemoryLocation,
    /// The format of the buffer's texel view (`UNDEFINED`: none), for buffers
    /// shaders read as uniform texel buffers ([`BufferDesc::texel_view`]).
    pub texel_format: vk::Format,
}

impl BufferDesc {
    /// Device-local storage buffer that transfers can fill and copy.
    pub fn gpu_storage(size: u64) -> Self {
        Self {
            size,
            usage: vk::BufferUsageFlags::STORAGE_BUFFER
                | vk::BufferUsageFlags::TRANSFER_DST
                | vk::BufferUsageFlags::TRANSFER_SRC,
            location: MemoryLocation::GpuOnly,
            texel_format: vk::Format::UNDEFINED,
        }
    }
    /// Host-visible buffer the CPU writes and the GPU reads.
    pub fn upload(size: u64, usage: vk::BufferUsageFlags) -> Self {
        Self {
            size,
            usage,
            location: MemoryLocation::CpuToGpu,
            texel_format: vk::Format::UNDEFINED,
        }
    }
    /// Host-visible buffer the GPU writes and the CPU reads back.
    pub fn readback(size: u64) -> Self {
        Self {
            size,
            usage: vk::BufferUsageFlags::TRANSFER_DST | vk::BufferUsageFlags::STORAGE_BUFFER,
            location: MemoryLocation::GpuToCpu,
            texel_format: vk::Format::UNDEFINED,
        }
    }

    /// Also a uniform texel buffer: the buffer gets a view of `format` over all
    /// of it ([`Buffer::view`]). On lavapipe, `texelFetch` of 32-bit texels is a
    /// vector gather, where a storage-buffer read in a fragment shader is a loop
    /// over the lanes.
    pub fn texel_view(mut self, format: vk::Format) -> Self {
        self.usage |= vk::BufferUsageFlags::UNIFORM_TEXEL_BUFFER;
        self.texel_format = format;
        self
    }
}

/// A buffer and its memory.
pub struct Buffer {
    /// The Vulkan handle.
    pub raw: vk::Buffer,
    /// What it was made with.
    pub desc: BufferDesc,
    /// Its texel view, if `desc.texel_format` names one (else null).
    pub view: vk::BufferView,
    allocation: Option<Allocation>,
}

impl Buffer {
    /// Creates the buffer, allocates and binds its memory, and names it.
    pub fn new(ctx: &Context, desc: &BufferDesc, name: &str) -> Result<Self> {
        if desc.size == 0 {
            return Err(Error::invalid(
                format!("size of buffer {name:?}"),
                "must be > 0",
            ));
        }
        let info = vk::BufferCreateInfo::default()
            .size(desc.size)
            .usage(desc.usage)
            .sharing_mode(vk::SharingMode::EXCLUSIVE);
        let device = ctx.device();
        // SAFETY: valid create info; the buffer is destroyed in `destroy`.
        let raw = unsafe { device.create_buffer(&info, None) }.vk("vkCreateBuffer")?;
        // SAFETY: `raw` was just created on this device.
        let requirements = unsafe { device.get_buffer_memory_requirements(raw) };
        let allocation = ctx.allocator().allocate(&AllocationCreateDesc {
            name,
            requirements,
            location: desc.location,
            linear: true,
            allocation_scheme: AllocationScheme::GpuAllocatorManaged,
        });
        let allocation = match allocation {
            Ok(a) => a,
            Err(source) => {
                // SAFETY: the buffer has no memory bound and is not in use.
                unsafe { device.destroy_buffer(raw, None) };
                return Err(Error::Allocation {
                    what: format!("buffer {name:?}"),
                    source,
                });
            }
        };
        // SAFETY: the allocation satisfies `requirements` and is bound once.
        let bound =
            unsafe { device.bind_buffer_memory(raw, allocation.memory(), allocation.offset()) };
        let mut buffer = Self {
            raw,
            desc: *desc,
            view: vk::BufferView::null(),
            allocation: Some(allocation),
        };
        if let Err(result) = bound {
            // SAFETY: no pending GPU work uses it (never submitted, or waited for).
            unsafe { buffer.destroy(ctx) };
            return Err(Error::Vk {
                call: "vkBindBufferMemory",
                result,
            });
        }
        ctx.debug().name(raw, name);
        if desc.texel_format != vk::Format::UNDEFINED {
            let info = vk::BufferViewCreateInfo::default()
                .buffer(raw)
                .format(desc.texel_format)
                .offset(0)
                .range(vk::WHOLE_SIZE);
            // SAFETY: `raw` is live with memory bound and texel-buffer usage; the
            // view is destroyed in `destroy`.
            match unsafe { device.create_buffer_view(&info, None) } {
                Ok(view) => {
                    buffer.view = view;
                    ctx.debug().name(view, name);
                }
                Err(result) => {
                    // SAFETY: never used by the GPU.
                    unsafe { buffer.destroy(ctx) };
                    return Err(Error::Vk {
                        call: "vkCreateBufferView",
                        result,
                    });
                }
            }
        }
        Ok(buffer)
    }

    /// Creates a host-visible buffer holding `data`.
    pub fn with_data<T: bytemuck::Pod>(
        ctx: &Context,
        data: &[T],
        usage: vk::BufferUsageFlags,
        name: &str,
    ) -> Result<Self> {
        let bytes: &[u8] = bytemuck::cast_slice(data);
        let mut buffer = Self::new(
            ctx,
            &BufferDesc::upload(bytes.len().max(4) as u64, usage),
            name,
        )?;
        buffer.write(0, bytes)?;
        Ok(buffer)
    }

    /// The mapped bytes of a host-visible buffer.
    pub fn mapped(&self) -> Result<&[u8]> {
        self.allocation
            .as_ref()
            .and_then(|a| a.mapped_slice())
            .map(|s| &s[..self.desc.size as usize])
            .ok_or_else(|| Error::invalid("buffer access", "the buffer is not host-visible"))
    }

    /// The mapped bytes of a host-visible buffer, to write in place.
    pub fn mapped_mut(&mut self) -> Result<&mut [u8]> {
        let size = self.desc.size as usize;
        self.allocation
            .as_mut()
            .and_then(|a| a.mapped_slice_mut())
            .map(|s| &mut s[..size])
            .ok_or_else(|| Error::invalid("buffer write", "the buffer is not host-visible"))
    }

    /// Writes `bytes` at `offset` of a host-visible buffer.
    pub fn write(&mut self, offset: usize, bytes: &[u8]) -> Result<()> {
        let size = self.desc.size as usize;
        let slice = self
            .allocation
            .as_mut()
            .and_then(|a| a.mapped_slice_mut())
            .ok_or_else(|| Error::invalid("buffer write", "the buffer is not host-visible"))?;
        let end = offset
            .checked_add(bytes.len())
            .filter(|&e| e <= size)
            .ok_or_else(|| {
                Error::invalid(
                    "buffer write",
                    format!("{} bytes at {offset} exceed {size}", bytes.len()),
                )
            })?;
        slice[offset..end].copy_from_slice(bytes);
        Ok(())
    }

    /// Reads the buffer back as `T`s (host-visible buffers; memory from
    /// gpu-allocator's CPU locations is host-coherent, so no invalidate is needed).
    pub fn read<T: bytemuck::Pod>(&self) -> Result<Vec<T>> {
        let bytes = self.mapped()?;
        let n = bytes.len() / std::mem::size_of::<T>();
        Ok(bytemuck::pod_collect_to_vec(
            &bytes[..n * std::mem::size_of::<T>()],
        ))
    }

    /// Destroys the buffer and frees its memory. The GPU must be done with it.
    ///
    /// # Safety
    /// No pending GPU work may use it.
    pub unsafe fn destroy(mut self, ctx: &Context) {
        if let Some(a) = self.allocation.take() {
            // Freeing can only fail for an allocation of another allocator.
            let _ = ctx.allocator().free(a);
        }
        // SAFETY: the caller guarantees the GPU no longer uses the buffer or its
        // view (destroying a null view is a no-op).
        unsafe {
            ctx.device().destroy_buffer_view(self.view, None);
            ctx.device().destroy_buffer(self.raw, None);
        }
    }
}

/// How to create an [`Image`] (2D, one mip level, one layer).
#[derive(Clone, Copy, Debug)]
pub struct ImageDesc {
    /// Width and height in texels.
    pub extent: vk::Extent2D,
    /// Texel format.
    pub format: vk::Format,
    /// Usage flags.
    pub usage: vk::ImageUsageFlags,
    /// Mip levels.
    pub mip_levels: u32,
    /// Array layers; with `array_view` the view is a 2D array even for one layer.
    pub array_layers: u32,
    /// View the image as `TYPE_2D_ARRAY`.
    pub array_view: bool,
}

impl ImageDesc {
    /// A 2D image of one mip level.
    pub fn new_2d(format: vk::Format, width: u32, height: u32) -> Self {
        Self {
            extent: vk::Extent2D { width, height },
            format,
            usage: vk::ImageUsageFlags::empty(),
            mip_levels: 1,
            array_layers: 1,
            array_view: false,
        }
    }
    /// Makes it a 2D array of `layers` layers with `mip_levels` levels.
    pub fn array(mut self, layers: u32, mip_levels: u32) -> Self {
        self.array_layers = layers;
        self.mip_levels = mip_levels;
        self.array_view = true;
        self
    }
    /// Sets the usage flags.
    pub fn usage(mut self, usage: vk::ImageUsageFlags) -> Self {
        self.usage = usage;
        self
    }
    /// The aspect implied by the format.
    pub fn aspect(&self) -> vk::ImageAspectFlags {
        match self.format {
            vk::Format::D32_SFLOAT | vk::Format::D16_UNORM => vk::ImageAspectFlags::DEPTH,
            _ => vk::ImageAspectFlags::COLOR,
        }
    }
}

/// A device-local image, its memory and a view of all of it.
pub struct Image {
    /// The Vulkan image.
    pub raw: vk::Image,
    /// A view of every mip level.
    pub view: vk::ImageView,
    /// What it was made with.
    pub desc: ImageDesc,
    allocation: Option<Allocation>,
}

impl Image {
    /// Creates the image, binds device-local memory, creates the view, names both.
    pub fn new(ctx: &Context, desc: &ImageDesc, name: &str) -> Result<Self> {
        let limit = ctx.info().limits.max_image_dimension2_d;
        let (w, h) = (desc.extent.width, desc.extent.height);
        if w == 0 || h == 0 || w > limit || h > limit {
            return Err(Error::invalid(
                format!("size of image {name:?}"),
                format!("{w}x{h} is outside 1..={limit} per side"),
            ));
        }
        let device = ctx.device();
        let info = vk::ImageCreateInfo::default()
            .image_type(vk::ImageType::TYPE_2D)
            .format(desc.format)
            .extent(vk::Extent3D {
                width: w,
                height: h,
                depth: 1,
            })
            .mip_levels(desc.mip_levels)
            .array_layers(desc.array_layers)
            .samples(vk::SampleCountFlags::TYPE_1)
            .tiling(vk::ImageTiling::OPTIMAL)
            .usage(desc.usage)
            .sharing_mode(vk::SharingMode::EXCLUSIVE)
            .initial_layout(vk::ImageLayout::UNDEFINED);
        // SAFETY: valid create info; destroyed in `destroy`.
        let raw = unsafe { device.create_image(&info, None) }.vk("vkCreateImage")?;
        // SAFETY: `raw` was just created on this device.
        let requirements = unsafe { device.get_image_memory_requirements(raw) };
        let allocation = match ctx.allocator().allocate(&AllocationCreateDesc {
            name,
            requirements,
            location: MemoryLocation::GpuOnly,
            linear: false,
            allocation_scheme: AllocationScheme::GpuAllocatorManaged,
        }) {
            Ok(a) => a,
            Err(source) => {
                // SAFETY: unused image without memory.
                unsafe { device.destroy_image(raw, None) };
                return Err(Error::Allocation {
                    what: format!("image {name:?}"),
                    source,
                });
            }
        };
        let mut image = Self {
            raw,
            view: vk::ImageView::null(),
            desc: *desc,
            allocation: Some(allocation),
        };
        let allocation = image.allocation.as_ref().expect("just set");
        // SAFETY: the allocation satisfies the requirements and is bound once.
        if let Err(result) =
            unsafe { device.bind_image_memory(raw, allocation.memory(), allocation.offset()) }
        {
            // SAFETY: no pending GPU work uses it (never submitted, or waited for).
            unsafe { image.destroy(ctx) };
            return Err(Error::Vk {
                call: "vkBindImageMemory",
                result,
            });
        }
        let view_info = vk::ImageViewCreateInfo::default()
            .image(raw)
            .view_type(if desc.array_view {
                vk::ImageViewType::TYPE_2D_ARRAY
            } else {
                vk::ImageViewType::TYPE_2D
            })
            .format(desc.format)
            .subresource_range(image.full_range());
        // SAFETY: the image is bound and the range lies within it.
        match unsafe { device.create_image_view(&view_info, None) } {
            Ok(view) => image.view = view,
            Err(result) => {
                // SAFETY: no pending GPU work uses it (never submitted, or waited for).
                unsafe { image.destroy(ctx) };
                return Err(Error::Vk {
                    call: "vkCreateImageView",
                    result,
                });
            }
        }
        ctx.debug().name(raw, name);
        ctx.debug().name(image.view, &format!("{name} view"));
        Ok(image)
    }

    /// Every mip level and layer of the image.
    pub fn full_range(&self) -> vk::ImageSubresourceRange {
        vk::ImageSubresourceRange {
            aspect_mask: self.desc.aspect(),
            base_mip_level: 0,
            level_count: self.desc.mip_levels,
            base_array_layer: 0,
            layer_count: self.desc.array_layers,
        }
    }

    /// Destroys the view, the image and its memory. The GPU must be done with it.
    ///
    /// # Safety
    /// No pending GPU work may use it.
    pub unsafe fn destroy(mut self, ctx: &Context) {
        // SAFETY: the caller guarantees the GPU no longer uses the image; null views
        // are ignored by vkDestroyImageView.
        unsafe {
            ctx.device().destroy_image_view(self.view, None);
            ctx.device().destroy_image(self.raw, None);
        }
        if let Some(a) = self.allocation.take() {
            let _ = ctx.allocator().free(a);
        }
    }
}
