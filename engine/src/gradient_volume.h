// Precomputed shading gradients (docs/model.md section 7): per voxel the central
// differences of the sampled voxels, scaled by a power of two and stored as half floats, so
// a sample's gradient is one trilinear fetch instead of six trilinear samples.
#pragma once

#include <cstdint>
#include <memory>
#include <new>
#include <utility>
#include <vector>

#include "volcast/scene.h"
#include "volcast/volume.h"

namespace volcast {

// An allocator whose resize leaves new elements unset: the builder's threads write every
// one, without a zeroing pass (and its page faults) on one thread first
template <class T>
struct UnsetAllocator : std::allocator<T> {
  template <class U>
  struct rebind {
    using other = UnsetAllocator<U>;
  };
  UnsetAllocator() = default;
  template <class U>
  UnsetAllocator(const UnsetAllocator<U>&) noexcept {}
  template <class U>
  void construct(U* p) noexcept {
    ::new (static_cast<void*>(p)) U;
  }
  template <class U, class... A>
  void construct(U* p, A&&... a) {
    ::new (static_cast<void*>(p)) U(std::forward<A>(a)...);
  }
};

struct GradientVolume {
  // 4 halves per voxel (x fastest): s D_x, s D_y, s D_z, 0, with
  // D_a = v[i + e_a] - v[i - e_a], indices clamped to the volume
  std::vector<std::uint16_t, UnsetAllocator<std::uint16_t>> halves;
  double scale = 1;  // s, a power of two: s max|D| <= 32768
  std::uint64_t bytes() const { return halves.size() * sizeof(std::uint16_t); }
};

// The differences of `sampled` (the voxels the renderer samples), rounded to half after
// scaling: exact for integer differences of up to 11 significant bits (every uint8 and most
// int16 volumes), within a relative 2^-12 otherwise.
// `scale` > 0 sets s (a brick takes its whole volume's, model 15); 0 derives it as above.
// Slabs of z on `threads` threads (0: the machine's, parallel_for.h), the same bits on any number.
GradientVolume build_gradient_volume(const Volume& sampled, double scale = 0, int threads = 0);
// How many gradient volumes build_gradient_volume has made in this process, the scale alone
// (gradient_scale) not counted (tests: what a frame makes again)
std::uint64_t gradient_volumes_made();
// The s that build_gradient_volume derives for `sampled`, without the gradients
double gradient_scale(const Volume& sampled);

// Whether the scene's shading reads precomputed gradients: `precomputed`, or `auto` for a
// shaded composite with a trilinear gradient (not a tricubic filter's analytic one) whose
// gradients take at most kMaxPrecomputedGradientBytes (8 bytes a voxel).
bool uses_precomputed_gradients(const Scene& scene);

// The gradients decoded from halves to float, s D per axis, s and 1 / (2 s): what the oracle
// reads (made once per sampled volume and shared by the jobs on it: the error estimate's
// renders). Without data (lazy_gradients) the oracle computes each voxel's where it reads it,
// the same bits (reference/lazy_gradients.h).
struct DecodedGradients {
  std::vector<float> data[3];
  double scale = 1, unscale = 1;
};
std::shared_ptr<const DecodedGradients> decode_gradients(const Volume& sampled);
std::shared_ptr<const DecodedGradients> lazy_gradients(const Volume& sampled);

}  // namespace volcast
