// The volume on one device and what is derived from it, uploaded once per (volume,
// derivation, sampler) and kept while the scene's volume stays: the voxels the kernel
// samples (the volume, its B-spline coefficients or half floats; a buffer or a 3D image),
// their ranges, the uniform-block flags and precomputed gradients (made on first use), and
// the empty-space skipping block ranges.
#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <utility>
#include <vector>

#include "gradient_volume.h"
#include "opencl/device.h"
#include "opencl/skipping.h"
#include "volcast/scene.h"

namespace volcast::ocl {

// A one-channel 3D image of `v` that the device filters linearly (model 4's image sampler):
// uint8 and uint16 voxels in their bytes as normalised integers (read back times `scale`, 255
// or 65535) where the device takes them, others as float (`scale` 1); `bytes` the image's.
// RuntimeError (naming render.sampler) where the device cannot hold it.
struct VolumeImage {
  cl::Image3D image;
  float scale = 1;
  std::uint64_t bytes = 0;
};
VolumeImage volume_image(const DeviceContext& device, const Volume& v);

// What a frame derives on the host from its scene's volume before it uploads (Renderer::
// prefetch): the voxels as sampled, their half floats under storage half, the precomputed
// gradients where the frame reads them from a 3D image (a buffer's are made on the device),
// the skipping block ranges and the uniform blocks of a
// shaded frame; made by derive_on_host, on any thread, from the scene alone
struct HostDerived {
  const Volume* volume = nullptr;  // the volume it was made from, and how it is sampled
  const std::byte* voxels = nullptr;
  std::uint64_t generation = 0;
  bool bspline = false, half = false, image = false;
  std::shared_ptr<const Volume> holds;    // (keeps `volume` alive)
  std::shared_ptr<const Volume> sampled;  // sampled_volume(...)
  std::vector<std::uint16_t> halves;      // storage half's buffer (buffer sampler), else empty
  std::shared_ptr<const GradientVolume> gradients;  // the image sampler's precomputed gradients, else null
  std::vector<std::uint8_t> uniform;      // shaded composites' uniform blocks, else empty
  // The skipping: its block ranges, and where the scene is not by label the plan of the
  // frame's own transfer function and table
  EmptySpaceSkipping skipping;
};
// Whether a frame of the scene classifies from a transfer table (model 5(d))
bool frame_tabulates(const Scene& scene);
// `along`: OpenClOptions::skip_along_rays
HostDerived derive_on_host(const Scene& scene, int along);

class DeviceVolume {
 public:
  explicit DeviceVolume(std::shared_ptr<DeviceContext> device) : device_(std::move(device)) {}

  // Uploads the scene's volume as it is sampled, unless it is there already; returns the
  // bytes sent (0 when cached). Throws RuntimeError when the device cannot hold it. What
  // `prepared` holds of the same volume and sampling is taken instead of made again.
  std::uint64_t ensure(const Scene& scene, std::shared_ptr<HostDerived> prepared = nullptr);
  // Uploads one brick of the scene's volume (model 15): `brick` holds the sampled voxels of
  // its box and ghosts (already derived: B-spline coefficients or half-rounded values); the
  // value ranges and the gradients' scale are the whole volume's, so its tables are the
  // unbricked ones. Returns the bytes sent.
  std::uint64_t ensure_brick(const Scene& scene, std::shared_ptr<const Volume> brick, std::pair<double, double> value_range,
                             std::pair<double, double> sample_range, double gradient_scale);
  // The uniform-block flags of the sampled volume (kUniformBlock voxels a side), made and
  // uploaded on first use
  const cl::Buffer& uniform_blocks();
  // The precomputed gradients (model 7), made on first use: the prefetched host ones where
  // there are, else on the device from the voxel buffer (device_gradients.h), else (the image
  // sampler) on the host and uploaded; adds the bytes sent to `upload_bytes`
  const cl::Buffer& gradients(std::uint64_t& upload_bytes);
  const cl::Buffer& gradient_buffer() const { return gradients_; }
  // Frees the last volume's gradient buffer kept for reuse (a frame that reads none)
  void drop_spare_gradients() { spare_gradients_ = cl::Buffer(); }
  // By label (model 5(g)): each voxel's slot (label_slots.h), uploaded when the label volume
  // or the labels listed change; adds the bytes sent to `upload_bytes`
  const cl::Buffer& label_slots(const Scene& scene, std::uint64_t& upload_bytes);

  bool image() const { return key_.image; }
  const cl::Buffer& buffer() const { return buffer_; }
  const cl::Image3D& image3d() const { return image_; }
  const Volume& sampled() const { return *sampled_; }
  int dtype() const { return dtype_; }                    // VC_DTYPE_* of what the kernel samples
  float image_scale() const { return image_scale_; }      // normalised image formats' value scale
  double gradient_unscale() const { return gradient_unscale_; }
  std::pair<double, double> value_range() const { return value_range_; }    // the volume's values
  std::pair<double, double> sample_range() const { return sample_range_; }  // what the kernel samples
  EmptySpaceSkipping& skipping() { return skipping_; }

 private:
  // What was uploaded: the volume object, and how it is sampled
  struct Key {
    const Volume* volume = nullptr;
    const std::byte* voxels = nullptr;
    std::uint64_t generation = 0;  // unique per content in the process (Volume::generation)
    bool bspline = false, half = false, image = false;
    bool operator==(const Key& o) const {
      return volume == o.volume && voxels == o.voxels && generation == o.generation && bspline == o.bspline &&
             half == o.half && image == o.image;
    }
  };
  std::uint64_t upload(const Scene& scene);
  // The prefetched derivations of the volume now uploaded not yet used (null: none match it;
  // each is dropped once used)
  std::shared_ptr<HostDerived> prepared_;
  std::uint64_t upload_sampled();
  std::uint64_t upload_image(const Volume& v);
  // A read-only buffer of `bytes` holding `host`: `spare` written again where it has that size
  // (a time series' next step; no allocation, no new pages), else a new one; `spare` released
  cl::Buffer filled_buffer(cl::Buffer& spare, std::size_t bytes, const void* host);
  cl::Buffer spare_voxels_, spare_gradients_;
  std::shared_ptr<const Volume> buffer_holds_;  // the host voxels a CPU device's buffer_ reads in place

  std::shared_ptr<DeviceContext> device_;
  std::shared_ptr<const Volume> uploaded_;
  Key key_;
  std::shared_ptr<const Volume> sampled_;
  std::pair<double, double> value_range_{0, 0}, sample_range_{0, 0};
  int dtype_ = 0;
  float image_scale_ = 1;
  cl::Buffer buffer_;
  cl::Image3D image_;
  cl::Buffer uniform_blocks_;
  cl::Buffer gradients_;
  double gradient_unscale_ = 1;  // 1 / (2 s) of gradients_
  double gradient_scale_ = 0;    // s to use (a brick's: its volume's), 0 derived from the voxels
  EmptySpaceSkipping skipping_;
  // The label slots and what they were made from
  cl::Buffer label_slots_;
  std::shared_ptr<const Volume> slots_of_;
  std::uint64_t slots_generation_ = 0;
  std::vector<std::int64_t> slots_labels_;
};

}  // namespace volcast::ocl
