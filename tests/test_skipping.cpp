// Empty-space skipping's block distances (docs/model.md section 6) against brute force.
#include <doctest/doctest.h>

#include <algorithm>
#include <cstdint>
#include <cstdlib>
#include <random>
#include <vector>

#include "block_distance.h"

using namespace volcast;

TEST_SUITE("skipping") {

TEST_CASE("block distances are the chessboard distance to the nearest non-transparent block, capped") {
  std::mt19937 rng(17);
  for (int trial = 0; trial < 40; ++trial) {
    const std::uint64_t nx = 1 + rng() % 9, ny = 1 + rng() % 7, nz = 1 + rng() % 8;
    const double density = trial % 4 == 0 ? 0.0 : 0.02 + 0.3 * (rng() % 100) / 100.0;
    std::vector<std::uint8_t> transparent(nx * ny * nz);
    for (auto& t : transparent) t = (rng() % 1000) / 1000.0 < density ? 0 : 1;
    const std::uint8_t cap = trial % 3 == 0 ? 2 : 255;
    const std::vector<std::uint8_t> d = chessboard_distances(transparent, nx, ny, nz, cap);
    for (std::uint64_t z = 0; z < nz; ++z)
      for (std::uint64_t y = 0; y < ny; ++y)
        for (std::uint64_t x = 0; x < nx; ++x) {
          int best = cap;
          for (std::uint64_t zz = 0; zz < nz; ++zz)
            for (std::uint64_t yy = 0; yy < ny; ++yy)
              for (std::uint64_t xx = 0; xx < nx; ++xx)
                if (!transparent[xx + nx * (yy + ny * zz)]) {
                  const int c = int(std::max({std::llabs(std::int64_t(x) - std::int64_t(xx)),
                                              std::llabs(std::int64_t(y) - std::int64_t(yy)),
                                              std::llabs(std::int64_t(z) - std::int64_t(zz))}));
                  best = std::min(best, c);
                }
          INFO("trial ", trial, " block ", x, " ", y, " ", z);
          CHECK(int(d[x + nx * (y + ny * z)]) == best);
        }
  }
}

}  // TEST_SUITE
