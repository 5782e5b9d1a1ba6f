// The precomputed gradients (docs/model.md section 7) computed where they are read instead of
// built for the whole volume: a few hundred rays (the error estimate's) read a sliver of a large
// volume's gradients. The same bits as reading the built and decoded volume (gradient_volume.h).
#pragma once

#include <algorithm>
#include <cstdint>

#include "reference/reference.h"
#include "sampled_volume.h"

namespace volcast::reference {

// Voxel (i, j, k)'s half-rounded s D_a, D_a its central difference along axis a with the
// neighbours clamped, as build_gradient_volume rounds it, decoded
template <class Real, class Voxel>
Real precomputed_difference(const GridView<Real, Voxel>& grid, int a, std::uint64_t i, std::uint64_t j, std::uint64_t k,
                            double scale) {
  std::uint64_t lo[3] = {i, j, k}, hi[3] = {i, j, k};
  lo[a] = lo[a] > 0 ? lo[a] - 1 : 0;
  hi[a] = std::min(hi[a] + 1, grid.n[a] - 1);
  auto at = [&](const std::uint64_t (&q)[3]) { return double(grid.data[q[0] + grid.n[0] * (q[1] + grid.n[1] * q[2])]); };
  return Real(half_value(half_bits(float((at(hi) - at(lo)) * scale))));
}

// The gradient at p: each axis's differences blended as sample_trilinear blends voxels, times
// `unscale` (1 / (2 s)) over the spacing
template <class Real, class Voxel>
Vec3<Real> precomputed_gradient_at(const GridView<Real, Voxel>& grid, const Vec3<Real>& p, double scale, Real unscale) {
  Real f[3];
  const TrilinearCell c = trilinear_cell(grid, p, f);
  auto lerp = [](Real x, Real y, Real t) { return (1 - t) * x + t * y; };
  Vec3<Real> g;
  for (int a = 0; a < 3; ++a) {
    auto d = [&](int x, int y, int z) {
      return precomputed_difference(grid, a, x ? c.i1[0] : c.i0[0], y ? c.i1[1] : c.i0[1], z ? c.i1[2] : c.i0[2], scale);
    };
    const Real c00 = lerp(d(0, 0, 0), d(1, 0, 0), f[0]), c10 = lerp(d(0, 1, 0), d(1, 1, 0), f[0]);
    const Real c01 = lerp(d(0, 0, 1), d(1, 0, 1), f[0]), c11 = lerp(d(0, 1, 1), d(1, 1, 1), f[0]);
    g[a] = lerp(lerp(c00, c10, f[1]), lerp(c01, c11, f[1]), f[2]) * unscale / grid.spacing[a];
  }
  return g;
}

}  // namespace volcast::reference
