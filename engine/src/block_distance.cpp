// Chessboard distances of the transparent blocks (docs/model.md section 6).
#include "block_distance.h"

#include <algorithm>

namespace volcast {

std::vector<std::uint8_t> chessboard_distances(const std::vector<std::uint8_t>& transparent, std::uint64_t nx,
                                               std::uint64_t ny, std::uint64_t nz, std::uint8_t cap) {
  std::vector<std::uint8_t> d(transparent.size());
  for (std::size_t i = 0; i < d.size(); ++i) d[i] = transparent[i] ? cap : 0;
  const std::int64_t X = std::int64_t(nx), Y = std::int64_t(ny), Z = std::int64_t(nz);
  auto at = [&](std::int64_t x, std::int64_t y, std::int64_t z) -> std::uint8_t& {
    return d[std::size_t(x + X * (y + Y * z))];
  };
  // One pass: each block takes 1 + the least of its neighbours already visited in this order
  // (the 13 of the 26 before it), forwards and then backwards
  auto pass = [&](int dir) {
    const std::int64_t z0 = dir > 0 ? 0 : Z - 1, y0 = dir > 0 ? 0 : Y - 1, x0 = dir > 0 ? 0 : X - 1;
    for (std::int64_t z = z0; z >= 0 && z < Z; z += dir)
      for (std::int64_t y = y0; y >= 0 && y < Y; y += dir)
        for (std::int64_t x = x0; x >= 0 && x < X; x += dir) {
          std::uint8_t& c = at(x, y, z);
          if (c == 0) continue;
          int best = c;
          for (int dz = -1; dz <= 0; ++dz)
            for (int dy = -1; dy <= 1; ++dy)
              for (int dx = -1; dx <= 1; ++dx) {
                if (dz == 0 && (dy > 0 || (dy == 0 && dx >= 0))) continue;  // not yet visited
                const std::int64_t xx = x + dir * dx, yy = y + dir * dy, zz = z + dir * dz;
                if (xx < 0 || yy < 0 || zz < 0 || xx >= X || yy >= Y || zz >= Z) continue;
                best = std::min(best, at(xx, yy, zz) + 1);
              }
          c = std::uint8_t(std::min<int>(best, cap));
        }
  };
  pass(1);
  pass(-1);
  return d;
}

std::vector<std::uint8_t> skip_distances(const std::vector<std::uint8_t>& transparent, std::uint64_t nx,
                                         std::uint64_t ny, std::uint64_t nz) {
  std::vector<std::uint8_t> opaque(transparent.size());
  for (std::size_t i = 0; i < opaque.size(); ++i) opaque[i] = transparent[i] ? 0 : 1;
  std::vector<std::uint8_t> d = chessboard_distances(transparent, nx, ny, nz, kSkipRunBase - 1);
  const std::vector<std::uint8_t> run = chessboard_distances(opaque, nx, ny, nz, kSkipRunBase);
  for (std::size_t i = 0; i < d.size(); ++i)
    if (!transparent[i]) d[i] = std::uint8_t(kSkipRunBase + run[i] - 1);
  return d;
}

std::vector<std::uint8_t> octant_skip_distances(const std::vector<std::uint8_t>& transparent, std::uint64_t nx,
                                                std::uint64_t ny, std::uint64_t nz) {
  const std::size_t n = transparent.size();
  const std::int64_t X = std::int64_t(nx), Y = std::int64_t(ny), Z = std::int64_t(nz);
  std::vector<std::uint8_t> out(8 * n), reach(n);
  for (int octant = 0; octant < 8; ++octant) {
    const std::int64_t s[3] = {octant & 1 ? -1 : 1, octant & 2 ? -1 : 1, octant & 4 ? -1 : 1};
    // Against the octant's direction, so that the 7 forward neighbours b + e s (e in {0, 1}^3,
    // not 0) come first: the forward cube [b, b + (R - 1) s] is of b's kind iff b is and the
    // cubes of R - 1 of its neighbours in the grid are (the cube's other blocks lie in those)
    for (std::int64_t zi = 0; zi < Z; ++zi)
      for (std::int64_t yi = 0; yi < Y; ++yi)
        for (std::int64_t xi = 0; xi < X; ++xi) {
          const std::int64_t x = s[0] > 0 ? X - 1 - xi : xi, y = s[1] > 0 ? Y - 1 - yi : yi, z = s[2] > 0 ? Z - 1 - zi : zi;
          const std::size_t b = std::size_t(x + X * (y + Y * z));
          const bool kind = transparent[b] != 0;
          const int cap = kind ? kSkipRunBase - 1 : kSkipRunBase;
          int best = cap;
          for (int e = 1; e < 8; ++e) {
            const std::int64_t xx = x + (e & 1 ? s[0] : 0), yy = y + (e & 2 ? s[1] : 0), zz = z + (e & 4 ? s[2] : 0);
            if (xx < 0 || yy < 0 || zz < 0 || xx >= X || yy >= Y || zz >= Z) continue;
            const std::size_t o = std::size_t(xx + X * (yy + Y * zz));
            best = std::min(best, (transparent[o] != 0) == kind ? reach[o] + 1 : 1);
          }
          reach[b] = std::uint8_t(best);
          out[std::size_t(octant) * n + b] = std::uint8_t(kind ? best : kSkipRunBase + best - 1);
        }
  }
  return out;
}

}  // namespace volcast
