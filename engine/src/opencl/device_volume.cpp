// The volume on one device and what is derived from it (device_volume.h).
#include "opencl/device_volume.h"

#include <algorithm>
#include <array>
#include <string>
#include <vector>

#include "gradient_volume.h"
#include "invariant.h"
#include "label_slots.h"
#include "opencl/device_gradients.h"
#include "opencl/kernel_params.h"
#include "sampled_volume.h"
#include "transfer_table.h"
#include "volcast/error.h"

namespace volcast::ocl {

namespace {

// How the scene's volume is sampled: bspline, half, image (a label map: neither of the first two)
std::array<bool, 3> sampling_of(const Scene& scene) {
  const bool labels = scene.transfer.kind() == TransferFunction::Kind::labels;
  return {!labels && scene.render.interpolation == Interpolation::bspline,
          !labels && scene.render.storage == Storage::half, scene.render.sampler == Sampler::image};
}

}  // namespace

HostDerived derive_on_host(const Scene& scene, int along) {
  HostDerived d;
  const Volume& volume = *scene.volume;
  const std::array<bool, 3> how = sampling_of(scene);
  d.volume = scene.volume.get(), d.voxels = volume.data(), d.generation = volume.generation();
  d.bspline = how[0], d.half = how[1], d.image = how[2];
  d.holds = scene.volume;
  d.sampled = sampled_volume(scene.volume, scene.render, scene.transfer.kind() == TransferFunction::Kind::labels);
  const Volume& v = *d.sampled;
  if (d.half && !d.image) {
    d.halves.resize(std::size_t(v.voxel_count()));
    half_bits_of(v.data_as<float>(), d.halves.size(), d.halves.data());
  }
  // (the image sampler's gradients: a buffer's are made on the device from its voxels, in
  // less time than the host's build and their upload, device_gradients.h)
  if (uses_precomputed_gradients(scene) && d.image) d.gradients = std::make_shared<const GradientVolume>(build_gradient_volume(v, 0));
  // The block ranges, and (not by label) the frame's plan as prepare() will ask it: the same
  // table of the same sampled range
  if (scene.render.empty_space_block > 0) d.skipping.adopt(block_ranges(v, scene.render.empty_space_block));
  if (!scene.by_label) {
    std::optional<TransferTable> table;
    if (frame_tabulates(scene)) {
      const auto [lo, hi] = sample_range(v.range(), scene.render.interpolation == Interpolation::catmull_rom);
      table.emplace(build_transfer_table(scene.transfer, lo, hi, scene.render.step, scene.render.transfer_table));
    }
    d.skipping.plan(scene, v, table ? &*table : nullptr, along);
  }
  if (scene.shading_enabled()) {
    const Dims n = v.dims();
    d.uniform = uniform_blocks(v, (n[0] + kUniformBlock - 1) / kUniformBlock, (n[1] + kUniformBlock - 1) / kUniformBlock,
                               (n[2] + kUniformBlock - 1) / kUniformBlock);
  }
  return d;
}

std::uint64_t DeviceVolume::ensure(const Scene& scene, std::shared_ptr<HostDerived> prepared) {
  const Volume& volume = *scene.volume;
  const std::array<bool, 3> how = sampling_of(scene);
  const Key key{scene.volume.get(), volume.data(), volume.generation(), how[0], how[1], how[2]};
  if (uploaded_ == scene.volume && key == key_) return 0;
  uploaded_.reset();
  key_ = key;
  // (what was prefetched for this volume as it is sampled now)
  const bool same = prepared && prepared->volume == key.volume && prepared->voxels == key.voxels &&
                    prepared->generation == key.generation && prepared->bspline == key.bspline &&
                    prepared->half == key.half && prepared->image == key.image;
  prepared_ = same ? std::move(prepared) : nullptr;
  const std::uint64_t bytes = upload(scene);
  uploaded_ = scene.volume;
  if (prepared_) {  // (the voxels' derivations are sent: the host copies go)
    prepared_->halves = {};
    prepared_->holds.reset();
  }
  return bytes;
}

std::uint64_t DeviceVolume::ensure_brick(const Scene& scene, std::shared_ptr<const Volume> brick,
                                         std::pair<double, double> value_range, std::pair<double, double> sample_range,
                                         double gradient_scale) {
  const bool labels = scene.transfer.kind() == TransferFunction::Kind::labels;
  uploaded_.reset();
  key_ = Key{brick.get(), brick->data(), brick->generation(),
             !labels && scene.render.interpolation == Interpolation::bspline,
             !labels && scene.render.storage == Storage::half, scene.render.sampler == Sampler::image};
  sampled_ = std::move(brick);
  prepared_.reset();
  value_range_ = value_range;
  sample_range_ = sample_range;
  gradient_scale_ = gradient_scale;
  return upload_sampled();
}

cl::Buffer DeviceVolume::filled_buffer(cl::Buffer& spare, std::size_t bytes, const void* host) {
  cl::Buffer out;
  if (spare() && spare.getInfo<CL_MEM_SIZE>() == bytes) {
    // (no kernel reads it: every dispatch waits for its kernel)
    out = std::move(spare);
    device_->queue.enqueueWriteBuffer(out, CL_TRUE, 0, bytes, host);
  } else {
    out = cl::Buffer(device_->context, CL_MEM_READ_ONLY | CL_MEM_COPY_HOST_PTR, bytes, const_cast<void*>(host));
  }
  spare = cl::Buffer();
  return out;
}

const cl::Buffer& DeviceVolume::uniform_blocks() {
  if (!uniform_blocks_()) {
    const Dims n = sampled_->dims();
    const std::uint64_t bx = (n[0] + kUniformBlock - 1) / kUniformBlock, by = (n[1] + kUniformBlock - 1) / kUniformBlock,
                        bz = (n[2] + kUniformBlock - 1) / kUniformBlock;
    std::vector<std::uint8_t> flags = prepared_ && !prepared_->uniform.empty() ? std::move(prepared_->uniform)
                                                                                : ocl::uniform_blocks(*sampled_, bx, by, bz);
    VOLCAST_CHECK_EQ(flags.size(), std::size_t(bx * by * bz));
    uniform_blocks_ = cl::Buffer(device_->context, CL_MEM_READ_ONLY | CL_MEM_COPY_HOST_PTR, flags.size(), flags.data());
  }
  return uniform_blocks_;
}

const cl::Buffer& DeviceVolume::gradients(std::uint64_t& upload_bytes) {
  if (gradients_()) return gradients_;
  const DeviceInfo& info = device_->info;
  const std::uint64_t bytes = 8 * sampled_->voxel_count();
  if (bytes > info.max_allocation)
    throw RuntimeError("render.gradients: the precomputed gradients need " + std::to_string(bytes) + " bytes but device " +
                       info.label() + " allows at most " + std::to_string(info.max_allocation) +
                       " in one allocation; use gradients on-the-fly");
  // (the prefetched ones where they were made at this scale: the volume's own, 0)
  std::shared_ptr<const GradientVolume> made =
      prepared_ && prepared_->gradients && gradient_scale_ == 0 ? std::move(prepared_->gradients) : nullptr;
  // Else made on the device from the voxel buffer (the same bits), where it holds one; not on
  // PoCL's basic device, which runs each command in the thread that enqueues it and
  // deadlocked there (in pocl_update_event_running) when renderers on several threads shared
  // its queue (the api suite's threaded case)
  if (!made && buffer_() && !runs_inline(info)) {
    const double scale = gradient_scale_ > 0 ? gradient_scale_ : gradient_scale(*sampled_);
    if (std::optional<cl::Buffer> on_device =
            device_gradients(*device_, buffer_, dtype_, sampled_->dims(), scale, std::move(spare_gradients_))) {
      gradients_ = std::move(*on_device);
      spare_gradients_ = cl::Buffer();
      gradient_unscale_ = 1 / (2 * scale);
      return gradients_;
    }
  }
  if (!made) made = std::make_shared<const GradientVolume>(build_gradient_volume(*sampled_, gradient_scale_));
  const GradientVolume& gv = *made;
  gradients_ = filled_buffer(spare_gradients_, std::size_t(gv.bytes()), gv.halves.data());
  gradient_unscale_ = 1 / (2 * gv.scale);
  upload_bytes += gv.bytes();
  return gradients_;
}

const cl::Buffer& DeviceVolume::label_slots(const Scene& scene, std::uint64_t& upload_bytes) {
  std::vector<std::int64_t> labels;
  for (const auto& entry : scene.by_label->functions) labels.push_back(entry.first);
  const std::shared_ptr<const Volume>& l = scene.by_label->labels;
  if (label_slots_() && slots_of_ == l && slots_generation_ == l->generation() && slots_labels_ == labels)
    return label_slots_;
  const LabelSlots slots = volcast::label_slots(scene);
  const std::size_t bytes = slots.slot.size() * sizeof(std::uint8_t);
  label_slots_ = cl::Buffer(device_->context, CL_MEM_READ_ONLY | CL_MEM_COPY_HOST_PTR, bytes,
                            const_cast<std::uint8_t*>(slots.slot.data()));
  slots_of_ = l;
  slots_generation_ = l->generation();
  slots_labels_ = std::move(labels);
  upload_bytes += bytes;
  return label_slots_;
}

// Derives the sampled volume and uploads it as a buffer or a 3D image; returns the bytes sent
std::uint64_t DeviceVolume::upload(const Scene& scene) {
  const bool labels = scene.transfer.kind() == TransferFunction::Kind::labels;
  sampled_ = prepared_ ? prepared_->sampled : sampled_volume(scene.volume, scene.render, labels);
  value_range_ = scene.volume->range();  // the values (not B-spline coefficients)
  // what the kernel samples (B-spline coefficients, half floats; else the voxels: not scanned twice)
  sample_range_ = sampled_.get() == scene.volume.get() ? value_range_ : sampled_->range();
  gradient_scale_ = 0;
  return upload_sampled();
}

// Uploads sampled_ as key_ says: a buffer (half floats or the voxels) or a 3D image
std::uint64_t DeviceVolume::upload_sampled() {
  const Key& key = key_;
  const DeviceInfo& info = device_->info;
  skipping_.reset();
  if (prepared_) skipping_ = std::move(prepared_->skipping);
  uniform_blocks_ = cl::Buffer();
  // (the last volume's buffers kept for the next of the same size: a time series' steps)
  if (gradients_()) spare_gradients_ = std::move(gradients_);
  if (buffer_() && !buffer_holds_) spare_voxels_ = std::move(buffer_);  // (a host-backed one is the host's memory)
  gradients_ = cl::Buffer();
  buffer_ = cl::Buffer();
  buffer_holds_.reset();  // (after the buffer that read it)
  image_ = cl::Image3D();
  const Volume& v = *sampled_;
  if (key.image) {
    // (under storage half sampled_ holds the half-rounded values as float32: a float image)
    dtype_ = dtype_code(v.type());
    return upload_image(v);
  }
  std::vector<cl_half, UnsetAllocator<cl_half>> halves;  // (each one written by half_bits_of)
  const bool prefetched_halves = key.half && prepared_ && !prepared_->halves.empty();
  if (key.half && !prefetched_halves) {
    halves.resize(std::size_t(v.voxel_count()));
    half_bits_of(v.data_as<float>(), halves.size(), halves.data());
  }
  dtype_ = key.half ? VC_DTYPE_HALF : dtype_code(v.type());
  const std::uint64_t bytes = key.half ? v.voxel_count() * 2 : v.size_bytes();
  // The volume (or brick) must fit one allocation of this device
  if (bytes > info.max_allocation || bytes > info.global_memory)
    throw RuntimeError("the volume needs " + std::to_string(bytes) + " bytes but device " + info.label() +
                       " allows at most " + std::to_string(info.max_allocation) + " bytes in one allocation (" +
                       std::to_string(info.global_memory) + " bytes of memory)");
  void* host = prefetched_halves ? const_cast<std::uint16_t*>(prepared_->halves.data())
               : key.half        ? static_cast<void*>(halves.data())
                                 : const_cast<std::byte*>(v.data());
  // A CPU device reads the host's voxels where they are (CL_MEM_USE_HOST_PTR: no copy, no new
  // pages), the volume kept alive with the buffer; elsewhere, or for voxels made for the upload
  // (half floats), a copy
  // (not on PoCL's basic device: see gradients() below; its threaded renders deadlocked there)
  if (info.type == "cpu" && host == static_cast<const void*>(v.data()) && !runs_inline(info)) {
    buffer_ = cl::Buffer(device_->context, CL_MEM_READ_ONLY | CL_MEM_USE_HOST_PTR, std::size_t(bytes), host);
    buffer_holds_ = sampled_;
  } else {
    buffer_ = filled_buffer(spare_voxels_, std::size_t(bytes), host);
  }
  image_scale_ = 1;
  return bytes;
}

// The sampler image: a one-channel 3D image in a format the device filters linearly (under
// storage half a FLOAT image of the half-rounded values: PoCL 3.1 reads HALF_FLOAT images
// wrongly, and half to float is exact)
std::uint64_t DeviceVolume::upload_image(const Volume& v) {
  VolumeImage made = volume_image(*device_, v);
  image_ = std::move(made.image);
  image_scale_ = made.scale;
  return made.bytes;
}

VolumeImage volume_image(const DeviceContext& device, const Volume& v) {
  const DeviceInfo& info = device.info;
  const cl::Device& dev = device.device;
  if (!dev.getInfo<CL_DEVICE_IMAGE_SUPPORT>())
    throw RuntimeError("render.sampler image: device " + info.label() + " has no image support; use sampler buffer");
  const std::size_t limits[3] = {dev.getInfo<CL_DEVICE_IMAGE3D_MAX_WIDTH>(), dev.getInfo<CL_DEVICE_IMAGE3D_MAX_HEIGHT>(),
                                 dev.getInfo<CL_DEVICE_IMAGE3D_MAX_DEPTH>()};
  for (int a = 0; a < 3; ++a)
    if (v.dims()[std::size_t(a)] > limits[a])
      throw RuntimeError("render.sampler image: volume.dims[" + std::to_string(a) + "] = " +
                         std::to_string(v.dims()[std::size_t(a)]) + " exceeds device " + info.label() +
                         "'s 3D image limit of " + std::to_string(limits[a]) + "; use sampler buffer");
  std::vector<cl::ImageFormat> formats;
  device.context.getSupportedImageFormats(CL_MEM_READ_ONLY, CL_MEM_OBJECT_IMAGE3D, &formats);
  auto supported = [&](cl_channel_type t) {
    return std::any_of(formats.begin(), formats.end(), [&](const cl::ImageFormat& f) {
      return f.image_channel_order == CL_R && f.image_channel_data_type == t;
    });
  };
  // Normalised integers keep the voxel's bytes (read back times the scale); int16 and
  // float voxels go as float
  cl_channel_type type = CL_FLOAT;
  VolumeImage out;
  std::vector<float> as_float;
  void* host = const_cast<std::byte*>(v.data());
  if (v.type() == DataType::uint8 && supported(CL_UNORM_INT8)) type = CL_UNORM_INT8, out.scale = 255;
  else if (v.type() == DataType::uint16 && supported(CL_UNORM_INT16)) type = CL_UNORM_INT16, out.scale = 65535;
  if (!supported(type))
    throw RuntimeError("render.sampler image: device " + info.label() +
                       " cannot hold this volume in a one-channel 3D image format; use sampler buffer");
  out.bytes = v.voxel_count() * (type == CL_FLOAT ? 4 : type == CL_UNORM_INT16 ? 2 : 1);
  // The image (or a brick's) must fit one allocation of this device
  if (out.bytes > info.max_allocation || out.bytes > info.global_memory)
    throw RuntimeError("render.sampler image: the volume's image needs " + std::to_string(out.bytes) +
                       " bytes but device " + info.label() + " allows at most " + std::to_string(info.max_allocation) +
                       " bytes in one allocation (" + std::to_string(info.global_memory) + " bytes of memory)");
  if (type == CL_FLOAT && v.type() != DataType::float32) {
    as_float.resize(std::size_t(v.voxel_count()));
    const Dims n = v.dims();
    for (std::uint64_t k = 0; k < n[2]; ++k)
      for (std::uint64_t j = 0; j < n[1]; ++j)
        for (std::uint64_t i = 0; i < n[0]; ++i) as_float[std::size_t(v.index(i, j, k))] = float(v.value(i, j, k));
    host = as_float.data();
  }
  out.image = cl::Image3D(device.context, CL_MEM_READ_ONLY | CL_MEM_COPY_HOST_PTR, cl::ImageFormat(CL_R, type),
                          std::size_t(v.dims()[0]), std::size_t(v.dims()[1]), std::size_t(v.dims()[2]), 0, 0, host);
  return out;
}

}  // namespace volcast::ocl
