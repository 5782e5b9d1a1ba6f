// Empty-space skipping's distances along rays (docs/model.md section 6): for each block of a
// grid and each octant of ray directions, the chessboard (L-infinity) distance in blocks to
// the nearest block of the other kind ahead of it.
#pragma once

#include <cstdint>
#include <vector>

namespace volcast {

// A non-transparent block's flag is kSkipRunBase + R - 1; a transparent one's is R < 128
constexpr std::uint8_t kSkipRunBase = 128;

// The flags rays test along the way, 8 x nx ny nz bytes. `transparent` holds nx ny nz flags,
// x fastest (nonzero: every sample of the block is transparent). Octant o (bit 0, 1, 2 set:
// the ray's x, y, z decreasing; an axis it does not move along counts as increasing) holds at
// block b the flag of b's forward cube [b, b + (R - 1) s], s the octant's signs: a transparent
// block holds R in [1, 127], every block of that cube in the grid transparent (R the chessboard
// distance to the nearest non-transparent block b + m s, m >= 0 componentwise, capped; 127
// where there is none); a non-transparent one holds 128 + R - 1 with R in [1, 128], its forward
// cube non-transparent. A ray moving along s from a sample in b stays among the blocks
// b + m s, so it leaps a transparent forward cube at once, and in a non-transparent one takes
// every sample without testing again (which only saves tests). The forward cube contains
// the whole cube of the same reach around b, so R is at least the distance to the nearest
// block of the other kind in any direction. One raster pass per octant against its
// direction: R(b) = 1 + the least R of the 7 forward neighbours in the grid, one of the
// other kind counting 0. The octants on `threads` threads (0: the machine's, parallel_for.h),
// each pass on one, so the same bits on any number.
std::vector<std::uint8_t> octant_skip_distances(const std::vector<std::uint8_t>& transparent, std::uint64_t nx,
                                                std::uint64_t ny, std::uint64_t nz, int threads = 0);

}  // namespace volcast
