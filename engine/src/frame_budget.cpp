// What a frame holds and costs, counted before it renders (frame_budget.h).
#include "frame_budget.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <limits>

#include "format.h"
#include "gradient_volume.h"
#include "render_common.h"
#include "sampled_volume.h"
#include "volcast/error.h"

namespace volcast {

VoxelBytes device_bytes_per_voxel(const Scene& scene) {
  const RenderSettings& r = scene.render;
  const DataType t = scene.volume->type();
  const bool labels = scene.transfer.kind() == TransferFunction::Kind::labels;
  std::uint64_t voxel = bytes_per_voxel(t);
  // The sampler image holds uint8 and uint16 voxels in their bytes, everything else (int16,
  // float32, half-rounded values) as float; the buffer holds binary16 under storage half
  const bool derived = !labels && (r.storage == Storage::half || r.interpolation == Interpolation::bspline);
  if (r.sampler == Sampler::image) voxel = !derived && (t == DataType::uint8 || t == DataType::uint16) ? voxel : 4;
  else if (!labels && r.storage == Storage::half) voxel = 2;
  else if (!labels && r.interpolation == Interpolation::bspline) voxel = 4;
  VoxelBytes b;
  b.total = voxel;
  b.largest = voxel;
  if (uses_precomputed_gradients(scene)) b.total += 8, b.largest = 8;
  if (scene.by_label) b.total += 1;
  return b;
}

std::vector<FrameBuffer> frame_buffers(const Scene& scene, bool device_copies) {
  const std::uint64_t pixels = std::uint64_t(scene.camera.width) * std::uint64_t(scene.camera.height);
  const std::uint64_t voxels = scene.volume->voxel_count();
  const bool gradients = uses_precomputed_gradients(scene);
  std::vector<FrameBuffer> out;
  out.push_back({"the image (RGBA and depth, float)", 20 * pixels});
  if (gradients) out.push_back({"the precomputed gradients", 8 * voxels});
  if (!device_copies) return out;
  // The OpenCL frame: the host's counts read back, then the device's side
  out.push_back({"the sample counts read back", 4 * pixels});
  out.push_back({"the device's image, depth and sample counts", 24 * pixels});
  const bool labels = scene.transfer.kind() == TransferFunction::Kind::labels;
  const VoxelBytes per = device_bytes_per_voxel(scene);
  out.push_back({"the device's voxels as sampled", (per.total - (gradients ? 8 : 0) - (scene.by_label ? 1 : 0)) * voxels});
  if (samples_derived_volume(scene.render, labels)) out.push_back({"the host's derived float32 voxels", 4 * voxels});
  if (gradients) out.push_back({"the device's precomputed gradients", 8 * voxels});
  if (scene.by_label) out.push_back({"the device's label slots", voxels});
  if (scene.host) out.push_back({"the device's copy of the host layer", 4 * (scene.host->depth.size() + scene.host->rgba.size())});
  // Transfer and pre-integration tables (at most 1 MiB), lights and parameters, and the
  // skipping blocks' ranges and flags (9 bytes a block of at least 4^3 voxels: voxels / 8)
  out.push_back({"tables, block flags and parameters", (std::uint64_t(4) << 20) + voxels / 8});
  return out;
}

std::uint64_t frame_bytes(const Scene& scene, bool device_copies) {
  std::uint64_t sum = 0;
  for (const FrameBuffer& b : frame_buffers(scene, device_copies)) sum += b.bytes;
  return sum;
}

void check_frame_memory(const Scene& scene, bool device_copies) {
  // (device_copies false is the scalar renderer's call: its frames are held to a cost too)
  if (!device_copies) check_frame_cost(scene);
  const std::uint64_t pixels = std::uint64_t(scene.camera.width) * std::uint64_t(scene.camera.height);
  const std::uint64_t bytes = frame_bytes(scene, device_copies);
  check_fits_in_memory(bytes, "the frame (a " + std::to_string(scene.camera.width) + "x" +
                                  std::to_string(scene.camera.height) + " image" +
                                  (uses_precomputed_gradients(scene) ? ", precomputed gradients" : "") +
                                  (device_copies ? " and the device's copies: " + std::to_string(bytes / pixels) +
                                                       " bytes a pixel with the voxels" : "") + ")");
}

namespace {

// The chord of the ray o + t d, t >= 0, through the box [lo, hi] (slabs; 0 when it misses)
double chord(const Vec3d& o, const Vec3d& d, const Vec3d& lo, const Vec3d& hi) {
  double t0 = 0, t1 = std::numeric_limits<double>::infinity();
  for (int a = 0; a < 3; ++a) {
    if (d[a] == 0) {
      if (o[a] < lo[a] || o[a] > hi[a]) return 0;
      continue;
    }
    const double ta = (lo[a] - o[a]) / d[a], tb = (hi[a] - o[a]) / d[a];
    t0 = std::max(t0, std::min(ta, tb));
    t1 = std::min(t1, std::max(ta, tb));
  }
  return t1 > t0 ? (t1 - t0) * length(d) : 0;
}

}  // namespace

double estimate_frame_samples(const Scene& scene) {
  const Camera& c = scene.camera;
  const Vec3d lo = scene.volume->box_lo(), hi = scene.volume->box_hi();
  // At most 128 rays a side, at the centres of equal shares of the image
  const int nx = std::min(c.width, 128), ny = std::min(c.height, 128);
  double sum = 0;
  for (int j = 0; j < ny; ++j)
    for (int i = 0; i < nx; ++i) {
      const int px = int((double(i) + 0.5) * c.width / nx), py = int((double(j) + 0.5) * c.height / ny);
      const Camera::Ray r = c.ray(px, py);
      sum += chord(r.origin, r.direction, lo, hi) / scene.render.step;
    }
  return sum * (double(c.width) * double(c.height)) / (double(nx) * double(ny));
}

double max_frame_samples() {
  if (const char* cap = std::getenv("VOLCAST_MAX_FRAME_SAMPLES")) {
    char* end = nullptr;
    const double v = std::strtod(cap, &end);
    if (end != cap && *end == '\0' && v > 0 && std::isfinite(v)) return v;
  }
  return kMaxFrameSamples;
}

void check_frame_cost(const Scene& scene) {
  const double samples = estimate_frame_samples(scene), cap = max_frame_samples();
  if (samples <= cap) return;
  auto whole = [](double v) { return v < 1.8e19 ? std::to_string(std::uint64_t(std::round(v))) : num(v); };
  throw InputError("render.step: " + num(scene.render.step) + " would take about " + whole(samples) +
                   " samples for this " + std::to_string(scene.camera.width) + "x" + std::to_string(scene.camera.height) +
                   " frame (each pixel's chord through the volume / step), beyond the scalar renderer's limit of " +
                   whole(cap) + (cap == kMaxFrameSamples ? " (2^31: tens of seconds to minutes on a few cores)" : " (VOLCAST_MAX_FRAME_SAMPLES)") +
                   ": use a larger step or a smaller image, render on OpenCL, or raise the limit with "
                   "VOLCAST_MAX_FRAME_SAMPLES");
}

}  // namespace volcast
