// Bricks (docs/model.md section 15): the grid of bricks a volume is cut into when its device
// copy does not fit, each brick's owned box and held voxels, the order that is front to back
// for every ray, and the crop of a brick's voxels.
#pragma once

#include <array>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "volcast/camera.h"
#include "volcast/scene.h"
#include "volcast/settings.h"
#include "volcast/volume.h"

namespace volcast {

// Ghost voxels a brick holds on each side beyond its owned box (clamped to the volume)
constexpr std::uint64_t kBrickGhost = 3;
// The fewest voxels a brick may own along an axis
constexpr std::uint64_t kMinBrickVoxels = 8;
// The owned box's bounds at the grid's ends: beyond every voxel coordinate of a sample
constexpr float kBrickUnbounded = 1e30f;
// A pixel's march state between bricks: r, g, b, T, optical depth, its compensation, depth,
// sample count (a uint's bits); for mip and minip the extreme in place of r and the depth its
// first sample's t (infinite before any), for average the two clip intervals' sums of f d in
// place of r and g (model 15)
constexpr int kBrickStateFloats = 8;

struct Brick {
  std::array<int, 3> index{0, 0, 0};  // in the grid
  Dims first{0, 0, 0};                 // the first voxel held
  Dims dims{0, 0, 0};                  // the voxels held (owned box and ghosts)
  std::array<float, 3> lo{}, hi{};     // the owned box [lo, hi) in voxel coordinates (+-kBrickUnbounded at the ends)
};

struct BrickGrid {
  std::array<int, 3> counts{1, 1, 1};
  std::array<std::vector<std::uint64_t>, 3> cuts;  // per axis counts + 1 voxel coordinates, 0 to n - 1
  std::uint64_t ghost = kBrickGhost;               // ghost voxels a side (more for long paired steps)

  int size() const { return counts[0] * counts[1] * counts[2]; }
  Brick brick(int i, int j, int k, const Dims& n) const;
  Brick brick(int index, const Dims& n) const;     // by index into bricks(n), x fastest
  std::vector<Brick> bricks(const Dims& n) const;  // x fastest
  std::string label() const;                       // "2x2x1"
};

// The cuts of an axis of n voxels into `count` bricks: round(i (n - 1) / count)
std::vector<std::uint64_t> brick_cuts(std::uint64_t n, int count);

// The voxels a brick of `g` along axis a holds at most (its widest owned span and ghosts)
std::uint64_t largest_brick_span(const BrickGrid& g, int a, std::uint64_t n);

// The grid for a volume of dims n whose device copy takes bytes_per_voxel a voxel, within
// `budget` bytes: one brick when the whole fits, else the axis with the most voxels a brick
// halved (its count doubled) until the largest brick fits. Throws InputError naming
// render.max_device_bytes when a brick would own fewer than kMinBrickVoxels on an axis.
// Bricks hold `ghost` voxels a side (at least kBrickGhost).
BrickGrid plan_bricks(const Dims& n, std::uint64_t bytes_per_voxel, std::uint64_t budget,
                      std::uint64_t ghost = kBrickGhost);

// The grid of exactly `count` bricks (a data-parallel frame's, one a process): count's prime
// factors, largest first, each multiplying the count of the axis with the most voxels a
// brick. Throws InputError when a brick would own fewer than kMinBrickVoxels on an axis.
BrickGrid bricks_for_count(const Dims& n, int count);

// The bricks' indices into bricks(n) in an order that is front to back for every ray of the
// camera (model 15): by |i - e_x| + |j - e_y| + |k - e_z| from the eye's brick e (per axis by
// the view direction's sign for a parallel projection), ties by index. `grid` is the volume's.
std::vector<int> brick_order(const BrickGrid& g, const Grid& grid, const Camera& camera);

// The pixels [x0, x1) x [y0, y1) whose rays can meet the brick's owned box within the volume
// box: the bounding rectangle of its 8 corners' projections, a pixel wider each side; the
// whole image when a corner is not in front of a perspective eye
struct PixelRect {
  int x0 = 0, y0 = 0, x1 = 0, y1 = 0;
};
PixelRect brick_footprint(const Brick& b, const Grid& grid, const Camera& camera);

// front := front over back, pixel by pixel (model 6 and 15): C = C_f + T_f C_b, T = T_f T_b,
// the optical depths added, the depth the front's where it has one (else the back's), the
// counts added. mip and minip keep the greater (smaller) extreme, on a tie the one at the
// smaller t, with its t and its label's slot (s2, functions by label); average adds the sums
// and keeps the larger slot (the midpoint's brick's; the others hold 0); the counts are added
// (associative, and for mip and minip commutative: exact in any order). Both hold `pixels` states of kBrickStateFloats.
void composite_states(float* front, const float* back, std::size_t pixels, RenderMode mode = RenderMode::composite);

// The ghost voxels a side one device's bricks hold for the scene (model 15): kBrickGhost, or
// for an isosurface or pre-integration, whose samples pair across a step (a bracket, a
// segment), 2 + ceil(step / the smallest spacing) when that is more, so the step's far end
// and its stencil lie inside the brick owning the near one
std::uint64_t brick_ghost(const Scene& scene);

// Whether a data-parallel rank's brick holds the whole volume (model 15): the scene's shadow
// rays or ambient occlusion leave the brick, so the rank's buffer is every voxel while its
// march takes only the samples its owned box owns (the other ranks' voxels shade, the
// frame's pieces still compose in depth order)
bool brick_holds_whole(const Scene& scene);

// Brick b held whole in a volume of dims n: its first voxel 0 and every voxel held, its
// owned box kept
Brick held_whole(Brick b, const Dims& n);

// Why a scene the compatibility table lets through bricks of `ghost` voxels a side cannot go
// for its values (model 15), as an error message naming the key, or "" where it can: an
// isosurface takes the primary ray alone (no reflected or transmitted rays: render.max_depth
// 0 or material ks and kt 0; no shadow rays or occlusion unless the brick is held whole); an
// isosurface or pre-integration a step of at most ghost - 2 times the smallest spacing
// (data-parallel ranks: kBrickGhost, so the spacing)
std::string brick_value_refusal(const Scene& scene, std::uint64_t ghost, bool whole = false);

// The brick's voxels of `v` (its first and dims), a new volume on the same spacing
std::shared_ptr<const Volume> crop_brick(const Volume& v, const Brick& b);

}  // namespace volcast
