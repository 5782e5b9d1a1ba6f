// The derived volumes the renderers sample: B-spline coefficients and half-rounded voxels.
#include "sampled_volume.h"

#include <half.h>

#include <algorithm>
#include <cmath>
#include <mutex>
#include <string>

#include "format.h"
#include "parallel_for.h"
#include "volcast/error.h"

namespace volcast {

bool samples_derived_volume(const RenderSettings& r, bool labels) {
  return !labels && (r.interpolation == Interpolation::bspline || r.storage == Storage::half);
}

std::int64_t mirror_index(std::int64_t j, std::int64_t n) {
  if (n <= 1) return 0;
  const std::int64_t period = 2 * (n - 1);
  j %= period;
  if (j < 0) j += period;
  return j > n - 1 ? period - j : j;
}

namespace {

// One line of `count` values `stride` apart, filtered in place (Unser, Aldroubi and Eden
// 1993; the initialisation of Thevenaz, Blu and Unser 2000 for mirror boundaries)
void prefilter_line(double* c, std::uint64_t count, std::uint64_t stride) {
  if (count < 2) return;
  const double z = std::sqrt(3.0) - 2.0;  // the cubic B-spline's pole
  const double gain = (1 - z) * (1 - 1 / z);  // = 6
  const std::int64_t n = std::int64_t(count);
  auto at = [&](std::int64_t k) -> double& { return c[std::uint64_t(k) * stride]; };
  for (std::int64_t k = 0; k < n; ++k) at(k) *= gain;
  // Causal initialisation: sum over the mirrored signal, truncated where z^k < 1e-17
  const std::int64_t horizon = std::int64_t(std::ceil(std::log(1e-17) / std::log(std::abs(z))));
  double sum;
  if (horizon < n) {
    double zn = z;
    sum = at(0);
    for (std::int64_t k = 1; k < horizon; ++k) {
      sum += zn * at(k);
      zn *= z;
    }
  } else {
    double zn = z;
    const double iz = 1 / z;
    double z2n = std::pow(z, double(n - 1));
    sum = at(0) + z2n * at(n - 1);
    z2n *= z2n * iz;
    for (std::int64_t k = 1; k <= n - 2; ++k) {
      sum += (zn + z2n) * at(k);
      zn *= z;
      z2n *= iz;
    }
    sum /= 1 - zn * zn;
  }
  at(0) = sum;
  for (std::int64_t k = 1; k < n; ++k) at(k) += z * at(k - 1);
  // Anti-causal initialisation and recursion
  at(n - 1) = (z / (z * z - 1)) * (z * at(n - 2) + at(n - 1));
  for (std::int64_t k = n - 2; k >= 0; --k) at(k) = z * (at(k + 1) - at(k));
}

}  // namespace

std::vector<double> bspline_coefficients(const Volume& v) {
  const Dims n = v.dims();
  std::vector<double> c(std::size_t(v.voxel_count()));
  for (std::uint64_t k = 0; k < n[2]; ++k)
    for (std::uint64_t j = 0; j < n[1]; ++j)
      for (std::uint64_t i = 0; i < n[0]; ++i) c[std::size_t(v.index(i, j, k))] = v.value(i, j, k);
  // Separable: every line along x, then y, then z
  for (std::uint64_t k = 0; k < n[2]; ++k)
    for (std::uint64_t j = 0; j < n[1]; ++j) prefilter_line(&c[std::size_t(v.index(0, j, k))], n[0], 1);
  for (std::uint64_t k = 0; k < n[2]; ++k)
    for (std::uint64_t i = 0; i < n[0]; ++i) prefilter_line(&c[std::size_t(v.index(i, 0, k))], n[1], n[0]);
  for (std::uint64_t j = 0; j < n[1]; ++j)
    for (std::uint64_t i = 0; i < n[0]; ++i) prefilter_line(&c[std::size_t(v.index(i, j, 0))], n[2], n[0] * n[1]);
  return c;
}

std::uint16_t half_bits(float x) { return half(x).bits(); }

// Runs of this many values a chunk: enough to outweigh handing the chunk out
constexpr std::uint64_t kHalfGrain = 1 << 16;

void half_bits_of(const float* in, std::uint64_t count, std::uint16_t* out, int threads) {
  parallel_for(count, [&](std::uint64_t first, std::uint64_t end) {
    for (std::uint64_t i = first; i < end; ++i) out[i] = half_bits(in[i]);
  }, threads, kHalfGrain);
}

float half_value(std::uint16_t bits) {
  half h;
  h.setBits(bits);
  return float(h);
}

std::shared_ptr<const Volume> sampled_volume(const std::shared_ptr<const Volume>& v, const RenderSettings& r,
                                             bool labels) {
  if (!samples_derived_volume(r, labels)) return v;
  auto out = std::make_shared<Volume>(DataType::float32, v->grid());
  float* d = out->data_as<float>();
  const std::uint64_t count = v->voxel_count();
  if (r.interpolation == Interpolation::bspline) {
    const std::vector<double> c = bspline_coefficients(*v);
    for (std::uint64_t i = 0; i < count; ++i) {
      d[i] = float(c[std::size_t(i)]);
      if (!std::isfinite(d[i]))
        throw InputError("render.interpolation: bspline: the B-spline coefficient at linear index " + std::to_string(i) +
                         " is " + num(c[std::size_t(i)]) + ", beyond float's range (the prefilter amplifies the "
                         "volume's extremes up to about 1.7x); rescale the values or use catmull-rom");
    }
  } else {
    const Dims n = v->dims();
    for (std::uint64_t k = 0; k < n[2]; ++k)
      for (std::uint64_t j = 0; j < n[1]; ++j)
        for (std::uint64_t i = 0; i < n[0]; ++i) d[v->index(i, j, k)] = float(v->value(i, j, k));
  }
  if (r.storage == Storage::half) {
    // Runs on the host's threads; each stops at its first value out of range, and the
    // lowest of those is the one reported, as on one thread
    constexpr float kHalfMax = 65504.0f;
    std::uint64_t bad = count;
    std::mutex bad_mutex;
    parallel_for(count, [&](std::uint64_t first, std::uint64_t end) {
      for (std::uint64_t i = first; i < end; ++i) {
        if (!(std::abs(d[i]) <= kHalfMax)) {
          const std::lock_guard<std::mutex> lock(bad_mutex);
          bad = std::min(bad, i);
          return;
        }
        d[i] = half_value(half_bits(d[i]));
      }
    }, 0, kHalfGrain);
    if (bad < count)
      throw InputError(std::string("render.storage: half holds values in [-65504, 65504], but the ") +
                       (r.interpolation == Interpolation::bspline ? "B-spline coefficient" : "voxel") +
                       " at linear index " + std::to_string(bad) + " is " + num(double(d[bad])) +
                       ": use storage native");
  }
  return out;
}

std::shared_ptr<const Volume> sampled_volume_of(const std::shared_ptr<const Volume>& v, const RenderSettings& r,
                                                std::size_t index) {
  try {
    return sampled_volume(v, r, false);
  } catch (const InputError& e) {
    throw InputError("volumes[" + std::to_string(index) + "]: " + e.what());
  }
}

}  // namespace volcast
