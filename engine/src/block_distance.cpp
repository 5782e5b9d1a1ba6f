// Empty-space skipping's distances along rays, per octant of directions (docs/model.md section 6).
#include "block_distance.h"

#include <algorithm>

#include "parallel_for.h"

namespace volcast {

namespace {

// One octant's pass (block_distance.h) in the octant's own coordinates u, v, w (u = x where
// the octant's x increases, else nx - 1 - x; so the forward neighbours are u + 1, v + 1, w + 1),
// each kind's reach in its own padded grid: `same[0]` holds a non-transparent block's reach
// (0 at a transparent block), `same[1]` a transparent one's (0 at a non-transparent block),
// and the padding beyond the grid 255, which no cap reaches: a neighbour outside the grid
// limits nothing, one of the other kind limits the reach to 1, as R(b) = 1 + the least R of
// the 7 forward neighbours says. The 6 neighbours in rows done before are taken for a whole
// row first, so only the row's own neighbour u + 1 is a dependence.
void octant_pass(const std::vector<std::uint8_t>& transparent, std::int64_t X, std::int64_t Y, std::int64_t Z,
                 int octant, std::uint8_t* out, std::vector<std::uint8_t> (&same)[2], std::vector<std::uint8_t>& kind,
                 std::vector<std::uint8_t>& around) {
  const std::int64_t PX = X + 1, PY = Y + 1;
  const std::size_t padded = std::size_t(PX * PY * (Z + 1));
  for (auto& s : same) s.assign(padded, 255);
  kind.resize(std::size_t(X));
  around.resize(2 * std::size_t(X));
  const bool flip[3] = {(octant & 1) != 0, (octant & 2) != 0, (octant & 4) != 0};
  for (std::int64_t w = Z - 1; w >= 0; --w) {
    const std::int64_t z = flip[2] ? Z - 1 - w : w;
    for (std::int64_t v = Y - 1; v >= 0; --v) {
      const std::int64_t y = flip[1] ? Y - 1 - v : v;
      const std::size_t row = std::size_t(X * (y + Y * z));
      const std::uint8_t* in = transparent.data() + row;
      for (std::int64_t u = 0; u < X; ++u) kind[std::size_t(u)] = in[flip[0] ? X - 1 - u : u] != 0 ? 1 : 0;
      // The 6 neighbours in the rows v + 1, w + 1 and both (at u and u + 1), a kind at a time
      const std::size_t here = std::size_t(PX * (v + PY * w)), up = here + std::size_t(PX),
                        back = here + std::size_t(PX * PY), both = back + std::size_t(PX);
      for (int k = 0; k < 2; ++k) {
        const std::uint8_t* s = same[k].data();
        std::uint8_t* a = around.data() + std::size_t(k) * std::size_t(X);
        for (std::int64_t u = 0; u < X; ++u) {
          const std::size_t i = std::size_t(u);
          a[i] = std::min({s[up + i], s[up + i + 1], s[back + i], s[back + i + 1], s[both + i], s[both + i + 1]});
        }
      }
      std::uint8_t next[2] = {255, 255};  // (the row's own u + 1 of each kind, padding at the end)
      std::uint8_t* row_out = out + row;
      for (std::int64_t u = X - 1; u >= 0; --u) {
        const std::size_t i = std::size_t(u);
        const int k = kind[i];
        const int m = std::min(around[std::size_t(k) * std::size_t(X) + i], next[k]);
        const int cap = k ? kSkipRunBase - 1 : kSkipRunBase;
        const int best = std::min(cap, 1 + m);
        same[k][here + i] = std::uint8_t(best);
        same[1 - k][here + i] = 0;
        next[k] = std::uint8_t(best);
        next[1 - k] = 0;
        row_out[flip[0] ? X - 1 - u : u] = std::uint8_t(k ? best : kSkipRunBase + best - 1);
      }
    }
  }
}

}  // namespace

std::vector<std::uint8_t> octant_skip_distances(const std::vector<std::uint8_t>& transparent, std::uint64_t nx,
                                                std::uint64_t ny, std::uint64_t nz, int threads) {
  const std::size_t n = transparent.size();
  std::vector<std::uint8_t> out(8 * n);
  // One octant a chunk: each its own pass with its own grids, writing its own eighth of out
  parallel_for(8, [&](std::uint64_t first, std::uint64_t end) {
    std::vector<std::uint8_t> same[2], kind, around;
    for (int octant = int(first); octant < int(end); ++octant)
      octant_pass(transparent, std::int64_t(nx), std::int64_t(ny), std::int64_t(nz), octant,
                  out.data() + std::size_t(octant) * n, same, kind, around);
  }, threads);
  return out;
}

}  // namespace volcast
