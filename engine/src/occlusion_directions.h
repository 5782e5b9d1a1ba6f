// The fixed directions of local ambient occlusion (docs/model.md section 7): the spherical
// Fibonacci set of n unit vectors, computed in double by the host for both renderers.
#pragma once

#include <cmath>
#include <vector>

#include "volcast/vec.h"

namespace volcast {

// d_i = (sqrt(1 - z^2) cos phi, sqrt(1 - z^2) sin phi, z), z = 1 - (2 i + 1) / n,
// phi = i pi (3 - sqrt(5)), i = 0 .. n - 1
inline std::vector<Vec3d> occlusion_directions(int n) {
  std::vector<Vec3d> out;
  const double golden = 3.14159265358979323846 * (3 - std::sqrt(5.0));
  for (int i = 0; i < n; ++i) {
    const double z = 1 - (2.0 * i + 1) / n, r = std::sqrt(std::max(0.0, 1 - z * z)), phi = i * golden;
    out.push_back({r * std::cos(phi), r * std::sin(phi), z});
  }
  return out;
}

}  // namespace volcast
