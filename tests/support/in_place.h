// Checks that a volume read from a file with a flipped or permuted orientation keeps every
// voxel at its world position: file voxel (i, j, k) sits at origin + i a0 + j a1 + k a2.
#pragma once

#include <doctest/doctest.h>

#include <array>
#include <cmath>
#include <cstdint>
#include <functional>

#include "volcast/volume.h"

namespace volcast::test {

// `file_dims` and `axes` in the file's index order; `value` of file voxel (i, j, k)
inline void check_voxels_in_place(const Volume& v, const Dims& file_dims, const std::array<Vec3d, 3>& axes,
                                  const Vec3d& origin, const std::function<double(int, int, int)>& value) {
  int mismatches = 0;
  for (int k = 0; k < int(file_dims[2]); ++k)
    for (int j = 0; j < int(file_dims[1]); ++j)
      for (int i = 0; i < int(file_dims[0]); ++i) {
        const Vec3d world = origin + double(i) * axes[0] + double(j) * axes[1] + double(k) * axes[2];
        // -> the world position falls on a grid node of v, inside v
        const Vec3d at = (world - v.origin()) / v.spacing();
        const Vec3d node(std::round(at.x), std::round(at.y), std::round(at.z));
        REQUIRE(std::abs(at.x - node.x) + std::abs(at.y - node.y) + std::abs(at.z - node.z) < 1e-6);
        for (int a = 0; a < 3; ++a) REQUIRE((node[a] >= 0 && node[a] < double(v.dims()[std::size_t(a)])));
        const double got = v.value(std::uint64_t(node.x), std::uint64_t(node.y), std::uint64_t(node.z));
        if (got != value(i, j, k) && ++mismatches <= 5)
          CHECK_MESSAGE(false, "file voxel (", i, ", ", j, ", ", k, "): ", got, ", expected ", value(i, j, k));
      }
  CHECK(mismatches == 0);
}

}  // namespace volcast::test
