// Precomputed shading gradients (docs/model.md section 7).
#include "gradient_volume.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdint>
#include <limits>
#include <mutex>
#include <type_traits>
#include <vector>

#include "invariant.h"
#include "sampled_volume.h"
#include "parallel_for.h"
#include "sampled_volume.h"

namespace volcast {

namespace {

// s = 2^floor(log2(32768 / max|D|)): the largest difference lands in [16384, 32768]
double scale_of(double largest) { return largest > 0 ? std::ldexp(1.0, int(std::floor(std::log2(32768.0 / largest)))) : 1.0; }

// max |D| over every voxel and axis of an integer volume (neighbours clamped, as build_of):
// in int32 along whole rows, where the compiler vectorises it (restrict: the voxel types
// alias everything)
template <class V>
std::int32_t largest_row_difference(const V* __restrict c, const V* __restrict y0, const V* __restrict y1,
                                    const V* __restrict z0, const V* __restrict z1, std::uint64_t nx) {
  std::int32_t m = 0;
  for (std::uint64_t i = 0; i < nx; ++i) {
    const std::int32_t dy = std::int32_t(y1[i]) - std::int32_t(y0[i]), dz = std::int32_t(z1[i]) - std::int32_t(z0[i]);
    m = std::max(m, std::max(std::abs(dy), std::abs(dz)));
  }
  for (std::uint64_t i = 1; i + 1 < nx; ++i) m = std::max(m, std::abs(std::int32_t(c[i + 1]) - std::int32_t(c[i - 1])));
  if (nx > 1) {
    m = std::max(m, std::abs(std::int32_t(c[1]) - std::int32_t(c[0])));
    m = std::max(m, std::abs(std::int32_t(c[nx - 1]) - std::int32_t(c[nx - 2])));
  }
  return m;
}

template <class V>
double largest_integer_difference(const Volume& v, int threads) {
  const Dims n = v.dims();
  const V* d = v.data_as<V>();
  const std::uint64_t nx = n[0], nxy = n[0] * n[1];
  std::atomic<std::int32_t> largest{0};
  parallel_for(n[2], [&](std::uint64_t k0, std::uint64_t k1) {
    std::int32_t mine = 0;
    for (std::uint64_t k = k0; k < k1; ++k)
      for (std::uint64_t j = 0; j < n[1]; ++j)
        mine = std::max(mine, largest_row_difference(d + nx * j + nxy * k, d + nx * (j > 0 ? j - 1 : 0) + nxy * k,
                                                     d + nx * std::min(j + 1, n[1] - 1) + nxy * k,
                                                     d + nx * j + nxy * (k > 0 ? k - 1 : 0),
                                                     d + nx * j + nxy * std::min(k + 1, n[2] - 1), nx));
    for (std::int32_t seen = largest.load(); mine > seen && !largest.compare_exchange_weak(seen, mine);) {
    }
  }, threads);
  return double(largest.load());
}

// max |D| over a row of a float volume, in double as build_of takes the differences, kept as
// std::max keeps it (a NaN difference never enters) in 8 lanes the compiler vectorises: the
// same value as one pass in order
double largest_float_row_difference(const float* __restrict c, const float* __restrict y0, const float* __restrict y1,
                                    const float* __restrict z0, const float* __restrict z1, std::uint64_t nx) {
  constexpr std::uint64_t kLanes = 8;
  double m[kLanes] = {};
  auto take = [](double& to, double d) { to = to < std::abs(d) ? std::abs(d) : to; };
  std::uint64_t i = 0;
  for (; i + kLanes <= nx; i += kLanes)
    for (std::uint64_t k = 0; k < kLanes; ++k) {
      take(m[k], double(y1[i + k]) - double(y0[i + k]));
      take(m[k], double(z1[i + k]) - double(z0[i + k]));
    }
  for (; i < nx; ++i) take(m[0], double(y1[i]) - double(y0[i])), take(m[0], double(z1[i]) - double(z0[i]));
  i = 1;
  for (; i + kLanes < nx; i += kLanes)
    for (std::uint64_t k = 0; k < kLanes; ++k) take(m[k], double(c[i + k + 1]) - double(c[i + k - 1]));
  for (; i + 1 < nx; ++i) take(m[0], double(c[i + 1]) - double(c[i - 1]));
  if (nx > 1) take(m[0], double(c[1]) - double(c[0])), take(m[0], double(c[nx - 1]) - double(c[nx - 2]));
  double largest = 0;
  for (double x : m) largest = std::max(largest, x);
  return largest;
}

template <class V>
GradientVolume build_of(const Volume& v, double scale, int threads) {
  const Dims n = v.dims();
  const V* d = v.data_as<V>();
  const std::uint64_t nx = n[0], nxy = n[0] * n[1];
  // each(i, D_x, D_y, D_z) along row (j, k): the differences at voxel (i, j, k), neighbours
  // clamped to the volume
  auto row = [&](std::uint64_t j, std::uint64_t k, auto&& each) {
    const V* c = d + nx * j + nxy * k;
    const V* y0 = d + nx * (j > 0 ? j - 1 : 0) + nxy * k;
    const V* y1 = d + nx * std::min(j + 1, n[1] - 1) + nxy * k;
    const V* z0 = d + nx * j + nxy * (k > 0 ? k - 1 : 0);
    const V* z1 = d + nx * j + nxy * std::min(k + 1, n[2] - 1);
    for (std::uint64_t i = 0; i < nx; ++i) {
      const std::uint64_t x0 = i > 0 ? i - 1 : 0, x1 = std::min(i + 1, nx - 1);
      each(i, double(c[x1]) - double(c[x0]), double(y1[i]) - double(y0[i]), double(z1[i]) - double(z0[i]));
    }
  };
  GradientVolume g;
  if (scale > 0) {
    g.scale = scale;
  } else if constexpr (std::is_integral_v<V>) {
    g.scale = scale_of(largest_integer_difference<V>(v, threads));
  } else {
    // Slabs of z on the host's threads: the largest of their largest (a NaN difference is
    // passed over as on one thread, std::max keeping its first argument)
    double largest = 0;
    std::mutex largest_mutex;
    parallel_for(n[2], [&](std::uint64_t k0, std::uint64_t k1) {
      double mine = 0;
      for (std::uint64_t k = k0; k < k1; ++k)
        for (std::uint64_t j = 0; j < n[1]; ++j)
          mine = std::max(mine, largest_float_row_difference(
                                    d + nx * j + nxy * k, d + nx * (j > 0 ? j - 1 : 0) + nxy * k,
                                    d + nx * std::min(j + 1, n[1] - 1) + nxy * k, d + nx * j + nxy * (k > 0 ? k - 1 : 0),
                                    d + nx * j + nxy * std::min(k + 1, n[2] - 1), nx));
      const std::lock_guard<std::mutex> lock(largest_mutex);
      largest = std::max(largest, mine);
    }, threads);
    g.scale = scale_of(largest);
  }
  if (scale < 0) {
    g.halves.clear();  // (the scale alone)
    return g;
  }
  // Left unset by resize: slabs of z on the host's threads write every voxel's 4 halves
  g.halves.resize(4 * std::size_t(v.voxel_count()));
  std::uint16_t* h = g.halves.data();
  const double s = g.scale;
  // Integer voxels differ by integers D in [-span, span]: their halves, half_bits(float(D s)),
  // looked up (the same bits, one conversion per D instead of per voxel and axis)
  std::vector<std::uint16_t> table;
  std::int64_t span = 0;
  if constexpr (std::is_integral_v<V>) {
    span = std::int64_t(std::numeric_limits<V>::max()) - std::int64_t(std::numeric_limits<V>::min());
    table.resize(std::size_t(2 * span + 1));
    for (std::int64_t dv = -span; dv <= span; ++dv) table[std::size_t(dv + span)] = half_bits(float(double(dv) * s));
  }
  auto to_half = [&](double dv) {
    if constexpr (std::is_integral_v<V>) return table[std::size_t(std::int64_t(dv) + span)];
    return half_bits(float(dv * s));
  };
  parallel_for(n[2], [&](std::uint64_t k0, std::uint64_t k1) {
    for (std::uint64_t k = k0; k < k1; ++k)
      for (std::uint64_t j = 0; j < n[1]; ++j) {
        std::uint16_t* o = h + 4 * (nx * j + nxy * k);
        row(j, k, [&](std::uint64_t i, double dx, double dy, double dz) {
          o[4 * i] = to_half(dx);
          o[4 * i + 1] = to_half(dy);
          o[4 * i + 2] = to_half(dz);
          o[4 * i + 3] = 0;
        });
      }
  }, threads);
  return g;
}

}  // namespace

namespace {
std::atomic<std::uint64_t> gradients_made{0};
}  // namespace

std::uint64_t gradient_volumes_made() { return gradients_made; }

GradientVolume build_gradient_volume(const Volume& sampled, double scale, int threads) {
  if (scale >= 0) ++gradients_made;  // (not the scale alone: gradient_scale)
  switch (sampled.type()) {
    case DataType::uint8: return build_of<std::uint8_t>(sampled, scale, threads);
    case DataType::uint16: return build_of<std::uint16_t>(sampled, scale, threads);
    case DataType::int16: return build_of<std::int16_t>(sampled, scale, threads);
    case DataType::float32: return build_of<float>(sampled, scale, threads);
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
  bool boxes = scene.transfer.kind() == TransferFunction::Kind::boxes;
  if (scene.by_label)  // (a label's 2D boxes read it at every sample of that label, model 5(g))
    for (const auto& entry : scene.by_label->functions) boxes = boxes || entry.second.kind() == TransferFunction::Kind::boxes;
  return r.mode == RenderMode::composite && (scene.shading_enabled() || boxes) &&
         8 * scene.volume->voxel_count() <= kMaxPrecomputedGradientBytes;
}

std::shared_ptr<const DecodedGradients> decode_gradients(const Volume& sampled) {
  const GradientVolume gv = build_gradient_volume(sampled);
  auto d = std::make_shared<DecodedGradients>();
  for (auto& axis : d->data) axis.resize(std::size_t(sampled.voxel_count()));
  parallel_for(sampled.voxel_count(), [&](std::uint64_t i0, std::uint64_t i1) {
    for (std::size_t i = std::size_t(i0); i < std::size_t(i1); ++i)
      for (std::size_t a = 0; a < 3; ++a) d->data[a][i] = half_value(gv.halves[4 * i + a]);
  }, 0, 65536);
  d->scale = gv.scale;
  d->unscale = 1 / (2 * gv.scale);
  return d;
}

std::shared_ptr<const DecodedGradients> lazy_gradients(const Volume& sampled) {
  auto d = std::make_shared<DecodedGradients>();
  d->scale = gradient_scale(sampled);
  d->unscale = 1 / (2 * d->scale);
  return d;
}

}  // namespace volcast
