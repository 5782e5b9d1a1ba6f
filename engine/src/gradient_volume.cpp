// Precomputed shading gradients (docs/model.md section 7).
#include "gradient_volume.h"

#include <algorithm>
#include <cmath>

#include "sampled_volume.h"
#include "invariant.h"

namespace volcast {

namespace {

template <class V>
GradientVolume build_of(const Volume& v, double scale) {
  const Dims n = v.dims();
  const V* d = v.data_as<V>();
  const std::uint64_t nx = n[0], nxy = n[0] * n[1];
  auto at = [&](std::uint64_t i, std::uint64_t j, std::uint64_t k) { return double(d[i + nx * j + nxy * k]); };
  // The differences along axis a at voxel (i, j, k), neighbours clamped to the volume
  auto diff = [&](std::uint64_t i, std::uint64_t j, std::uint64_t k, int a) {
    const std::uint64_t c[3] = {i, j, k};
    std::uint64_t lo[3] = {i, j, k}, hi[3] = {i, j, k};
    lo[a] = c[a] > 0 ? c[a] - 1 : 0;
    hi[a] = std::min(c[a] + 1, n[std::size_t(a)] - 1);
    return at(hi[0], hi[1], hi[2]) - at(lo[0], lo[1], lo[2]);
  };
  GradientVolume g;
  if (scale > 0) {
    g.scale = scale;
  } else {
    double largest = 0;
    for (std::uint64_t k = 0; k < n[2]; ++k)
      for (std::uint64_t j = 0; j < n[1]; ++j)
        for (std::uint64_t i = 0; i < n[0]; ++i)
          for (int a = 0; a < 3; ++a) largest = std::max(largest, std::abs(diff(i, j, k, a)));
    // s = 2^floor(log2(32768 / max|D|)): the largest difference lands in [16384, 32768]
    g.scale = largest > 0 ? std::ldexp(1.0, int(std::floor(std::log2(32768.0 / largest)))) : 1.0;
  }
  if (scale < 0) {
    g.halves.clear();  // (the scale alone)
    return g;
  }
  g.halves.resize(4 * std::size_t(v.voxel_count()));
  std::size_t o = 0;
  for (std::uint64_t k = 0; k < n[2]; ++k)
    for (std::uint64_t j = 0; j < n[1]; ++j)
      for (std::uint64_t i = 0; i < n[0]; ++i) {
        for (int a = 0; a < 3; ++a) g.halves[o++] = half_bits(float(diff(i, j, k, a) * g.scale));
        g.halves[o++] = 0;
      }
  return g;
}

}  // namespace

GradientVolume build_gradient_volume(const Volume& sampled, double scale) {
  switch (sampled.type()) {
    case DataType::uint8: return build_of<std::uint8_t>(sampled, scale);
    case DataType::uint16: return build_of<std::uint16_t>(sampled, scale);
    case DataType::int16: return build_of<std::int16_t>(sampled, scale);
    case DataType::float32: return build_of<float>(sampled, scale);
  }
  VOLCAST_UNREACHABLE("an enumerator outside the enumeration");
}

double gradient_scale(const Volume& sampled) { return build_gradient_volume(sampled, -1).scale; }

bool uses_precomputed_gradients(const Scene& scene) {
  const RenderSettings& r = scene.render;
  if (r.gradients == Gradients::on_the_fly) return false;
  const bool labels = scene.transfer.kind() == TransferFunction::Kind::labels;
  const bool cubic = !labels && (r.interpolation == Interpolation::catmull_rom || r.interpolation == Interpolation::bspline);
  if (cubic) return false;  // the analytic gradient of the filter
  if (r.gradients == Gradients::precomputed) return true;
  // Shading reads the gradient at every lit sample, a 2D transfer function at every sample
  const bool boxes = scene.transfer.kind() == TransferFunction::Kind::boxes;
  return r.mode == RenderMode::composite && (scene.shading_enabled() || boxes) &&
         8 * scene.volume->voxel_count() <= kMaxPrecomputedGradientBytes;
}

}  // namespace volcast
