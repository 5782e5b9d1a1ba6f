// The oracle on a list of pixels (reference/pixel_list.h): ScalarJob's pixels, in chunks on
// the scalar renderer's threads.
#include "reference/pixel_list.h"

#include <algorithm>
#include <atomic>
#include <memory>
#include <string>

#include "reference/row_pool.h"
#include "reference/scalar_job.h"
#include "render_common.h"
#include "sampled_volume.h"
#include "volcast/error.h"

namespace volcast::reference {

namespace {

constexpr int kChunk = 8;  // pixels a worker takes at a time
constexpr std::uint64_t kLazyGradientVoxels = std::uint64_t(1) << 20;  // beyond: gradients computed where read

template <class Real, class Voxel>
std::uint64_t render_list(const Scene& scene, const Volume& sampled, const std::vector<PixelAt>& pixels,
                          std::vector<RenderedPixel>& out, std::shared_ptr<const DecodedGradients> gradients) {
  Image unused;  // (the job writes rows of this only through render_row, which is not called)
  const ScalarJob<Real, Voxel> job(scene, sampled, unused, std::move(gradients));
  const int chunks = int((pixels.size() + kChunk - 1) / kChunk);
  const std::atomic<bool> cancel{false};
  return run_rows(chunks, worker_count(scene.render), {}, cancel, [&](int c) {
    std::uint64_t samples = 0;
    const std::size_t end = std::min(pixels.size(), std::size_t(c + 1) * kChunk);
    for (std::size_t i = std::size_t(c) * kChunk; i < end; ++i) {
      float depth = 0;
      samples += job.render_at(pixels[i].x, pixels[i].y, out[i].rgba, &depth, &out[i].transmittance);
    }
    return samples;
  });
}

// The volume the job samples and its decoded gradients where it reads them: from the cache,
// or made (and kept there)
std::shared_ptr<const Volume> sampled_of(const Scene& scene, PixelCache* cache,
                                         std::shared_ptr<const DecodedGradients>* gradients) {
  if (!scene.more_volumes.empty()) return sampled_volume_of(scene.volume, scene.render, 0);
  const bool labels = scene.transfer.kind() == TransferFunction::Kind::labels;
  if (!cache) return sampled_volume(scene.volume, scene.render, labels);
  std::shared_ptr<const Volume>& sampled =
      cache->sampled[{scene.volume.get(), scene.render.storage, scene.render.interpolation}];
  if (!sampled) sampled = sampled_volume(scene.volume, scene.render, labels);
  if (uses_precomputed_gradients(scene)) {
    std::shared_ptr<const DecodedGradients>& g = cache->gradients[sampled.get()];
    // (a large volume's gradients computed where the few rays read them)
    if (!g) g = sampled->voxel_count() > kLazyGradientVoxels ? lazy_gradients(*sampled) : decode_gradients(*sampled);
    *gradients = g;
  }
  return sampled;
}

template <class Real>
std::uint64_t render_typed(const Scene& scene, const std::vector<PixelAt>& pixels, std::vector<RenderedPixel>& out,
                           PixelCache* cache) {
  std::shared_ptr<const DecodedGradients> g;
  const std::shared_ptr<const Volume> sampled = sampled_of(scene, cache, &g);
  const Volume& v = *sampled;
  switch (v.type()) {
    case DataType::uint8: return render_list<Real, std::uint8_t>(scene, v, pixels, out, g);
    case DataType::uint16: return render_list<Real, std::uint16_t>(scene, v, pixels, out, g);
    case DataType::int16: return render_list<Real, std::int16_t>(scene, v, pixels, out, g);
    case DataType::float32: return render_list<Real, float>(scene, v, pixels, out, g);
  }
  return 0;
}

}  // namespace

std::vector<RenderedPixel> render_pixels(const Scene& scene, const std::vector<PixelAt>& pixels, std::uint64_t* samples,
                                         PixelCache* cache) {
  const bool single = scene.render.precision == Precision::float32;
  check_renderable(scene, single);
  refuse_brick_scene(scene);
  refuse_streamed_scene(scene, "the scalar renderer");
  for (const PixelAt& p : pixels)
    if (p.x < 0 || p.y < 0 || p.x >= scene.camera.width || p.y >= scene.camera.height)
      throw InputError("pixel (" + std::to_string(p.x) + ", " + std::to_string(p.y) + ") is outside the " +
                       std::to_string(scene.camera.width) + "x" + std::to_string(scene.camera.height) + " camera");
  std::vector<RenderedPixel> out(pixels.size());
  const std::uint64_t n = single ? render_typed<float>(scene, pixels, out, cache) : render_typed<double>(scene, pixels, out, cache);
  if (samples) *samples = n;
  return out;
}

}  // namespace volcast::reference
