// Empty-space skipping's distances (docs/model.md section 6): for each block of a grid, the
// chessboard (L-infinity) distance in blocks to the nearest block that is not transparent.
#pragma once

#include <cstdint>
#include <vector>

namespace volcast {

// `transparent` holds nx ny nz flags, x fastest (nonzero: every sample of the block is
// transparent). Returns per block 0 where it is not transparent, else the chessboard distance
// to the nearest such block (every block within distance - 1 is transparent too), capped at
// `cap`; `cap` where no block is non-transparent. Two raster passes over the 26 neighbours
// with unit weights (exact for this metric).
std::vector<std::uint8_t> chessboard_distances(const std::vector<std::uint8_t>& transparent, std::uint64_t nx,
                                               std::uint64_t ny, std::uint64_t nz, std::uint8_t cap = 255);

// The flags rays test along the way (docs/model.md section 6), one byte per block: a
// transparent block holds its chessboard distance d in [1, 127] to the nearest
// non-transparent one (the cube of blocks within d - 1 is transparent: the ray leaps it); a
// non-transparent block holds 128 + r with r in [0, 127] the radius of the cube of
// non-transparent blocks around it (r = distance to the nearest transparent block - 1,
// capped): the ray takes every sample there without testing again. Nothing is skipped on
// the strength of r, so it only saves tests.
std::vector<std::uint8_t> skip_distances(const std::vector<std::uint8_t>& transparent, std::uint64_t nx,
                                         std::uint64_t ny, std::uint64_t nz);
constexpr std::uint8_t kSkipRunBase = 128;

// The same flags for rays going one way (docs/model.md section 6), 8 x nx ny nz bytes: octant
// o (bit 0, 1, 2 set: the ray's x, y, z decreasing; an axis it does not move along counts as
// increasing) holds at block b the flag of b's forward cube [b, b + (R - 1) s], s the octant's
// signs: a transparent block holds R in [1, 127] with every block of that cube in the grid
// transparent (R the chessboard distance to the nearest non-transparent block b + m s, m >= 0
// componentwise, capped), a non-transparent one 128 + R - 1 with R in [1, 128], its forward
// cube non-transparent. A ray moving along s from a sample in b stays in b + m s, so it leaps
// or takes its forward cube as it does the whole cube of skip_distances, which the forward
// cube contains (R >= d), so it tests no more often and mostly less.
std::vector<std::uint8_t> octant_skip_distances(const std::vector<std::uint8_t>& transparent, std::uint64_t nx,
                                                std::uint64_t ny, std::uint64_t nz);

}  // namespace volcast
