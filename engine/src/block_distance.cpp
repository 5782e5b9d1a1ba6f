// Empty-space skipping's distances along rays, per octant of directions (docs/model.md section 6).
#include "block_distance.h"

#include <algorithm>

#include "parallel_for.h"

namespace volcast {

std::vector<std::uint8_t> octant_skip_distances(const std::vector<std::uint8_t>& transparent, std::uint64_t nx,
                                                std::uint64_t ny, std::uint64_t nz, int threads) {
  const std::size_t n = transparent.size();
  const std::int64_t X = std::int64_t(nx), Y = std::int64_t(ny), Z = std::int64_t(nz);
  std::vector<std::uint8_t> out(8 * n);
  // One octant a chunk: each its own pass with its own reach, writing its own eighth of out
  parallel_for(8, [&](std::uint64_t first, std::uint64_t end) {
    std::vector<std::uint8_t> reach(n);
    for (int octant = int(first); octant < int(end); ++octant) {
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
  }, threads);
  return out;
}

}  // namespace volcast
