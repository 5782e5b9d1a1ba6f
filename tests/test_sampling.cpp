// Nearest and trilinear interpolation (docs/model.md section 4).
#include <doctest/doctest.h>

#include <cstdint>
#include <vector>

#include "reference/reference.h"
#include "support/tolerances.h"
#include "volcast/volume.h"

using namespace volcast;
using reference::GridView;
using reference::sample_nearest;
using reference::sample_trilinear;

namespace {

// 2x2x2 grid, spacing (2, 1, 0.5), origin (1, -1, 0): v(i, j, k) = 1 + i + 2 j + 4 k
Volume cube2() {
  Volume v(DataType::float32, Grid{{2, 2, 2}, {2, 1, 0.5}, {1, -1, 0}});
  for (int k = 0; k < 2; ++k)
    for (int j = 0; j < 2; ++j)
      for (int i = 0; i < 2; ++i) v.set_value(i, j, k, 1 + i + 2 * j + 4 * k);
  return v;
}

}  // namespace

TEST_CASE("trilinear matches hand-computed values in a 2x2x2 cell") {
  const Volume v = cube2();
  const GridView<double, float> g(v.data_as<float>(), v.grid());
  // Centre of the cell: f = (0.5, 0.5, 0.5) -> mean of 1..8 = 4.5
  CHECK(sample_trilinear(g, Vec3d(2, -0.5, 0.25)) == doctest::Approx(4.5));
  // f = (0.25, 0, 0) at p = (1.5, -1, 0): (1 - 0.25) * 1 + 0.25 * 2 = 1.25
  CHECK(sample_trilinear(g, Vec3d(1.5, -1, 0)) == doctest::Approx(1.25));
  // f = (1, 0.5, 0.2): x = 3, y = -0.5, z = 0.1 -> 2 + 0.5 * 2 + 0.2 * 4 = 3.8
  CHECK(sample_trilinear(g, Vec3d(3, -0.5, 0.1)) == doctest::Approx(3.8));
  // The blend is not separable-sum in general: v = i * j is not linear; at the centre -> 0.25
  Volume w(DataType::float32, Grid{{2, 2, 2}, {1, 1, 1}, {0, 0, 0}});
  for (int k = 0; k < 2; ++k) w.set_value(1, 1, k, 1);
  const GridView<double, float> h(w.data_as<float>(), w.grid());
  CHECK(sample_trilinear(h, Vec3d(0.5, 0.5, 0.5)) == doctest::Approx(0.25));
  CHECK(sample_trilinear(h, Vec3d(0.5, 0.5, 0.9)) == doctest::Approx(0.25));
  CHECK(sample_trilinear(h, Vec3d(0.8, 0.3, 0.0)) == doctest::Approx(0.24));
}

TEST_CASE("trilinear returns the voxel values at grid vertices, both types and precisions") {
  Volume v(DataType::uint16, Grid{{5, 4, 3}, {0.7, 1.3, 2.1}, {-1, 2, 0.5}});
  for (int k = 0; k < 3; ++k)
    for (int j = 0; j < 4; ++j)
      for (int i = 0; i < 5; ++i) v.set_value(i, j, k, (i * 37 + j * 101 + k * 997) % 65535);
  const GridView<double, std::uint16_t> gd(v.data_as<std::uint16_t>(), v.grid());
  const GridView<float, std::uint16_t> gf(v.data_as<std::uint16_t>(), v.grid());
  for (int k = 0; k < 3; ++k)
    for (int j = 0; j < 4; ++j)
      for (int i = 0; i < 5; ++i) {
        const Vec3d p = v.grid().position(i, j, k);
        INFO("voxel ", i, ",", j, ",", k);
        // p -> q = (p - o) / s rounds, so the vertex is reproduced to rounding, not bit-exactly
        CHECK(sample_trilinear(gd, p) == doctest::Approx(v.value(i, j, k)).epsilon(1e-12));
        CHECK(sample_nearest(gd, p) == v.value(i, j, k));
        CHECK(sample_trilinear(gf, Vec3f(p)) == doctest::Approx(v.value(i, j, k)).epsilon(1e-5));
      }
}

TEST_CASE("trilinear reproduces a linear field exactly, anywhere in the box") {
  // f(p) = 0.5 + 0.25 x - 1.5 y + 2 z, sampled at the voxels of an anisotropic grid
  const Grid grid{{6, 7, 5}, {0.5, 0.25, 1.5}, {-1, 0.5, 2}};
  auto f = [](const Vec3d& p) { return 0.5 + 0.25 * p.x - 1.5 * p.y + 2 * p.z; };
  Volume v(DataType::float32, grid);
  for (std::uint64_t k = 0; k < 5; ++k)
    for (std::uint64_t j = 0; j < 7; ++j)
      for (std::uint64_t i = 0; i < 6; ++i) v.set_value(i, j, k, f(grid.position(i, j, k)));
  const GridView<double, float> g(v.data_as<float>(), grid);
  const Vec3d lo = grid.box_lo(), hi = grid.box_hi();
  for (int n = 0; n < 200; ++n) {
    // A deterministic scatter of points in the box
    const Vec3d t{std::fmod(n * 0.618034, 1.0), std::fmod(n * 0.414214, 1.0), std::fmod(n * 0.732051, 1.0)};
    const Vec3d p = lo + t * (hi - lo);
    // The stored voxels are float32-rounded values of f: compare with f to float precision
    CHECK(sample_trilinear(g, p) == doctest::Approx(f(p)).epsilon(1e-6));
  }
}

TEST_CASE("nearest picks the nearest voxel, ties rounding up, and clamps at the faces") {
  const Volume v = cube2();
  const GridView<double, float> g(v.data_as<float>(), v.grid());
  // q = ((x - 1) / 2, y + 1, z / 0.5)
  CHECK(sample_nearest(g, Vec3d(1.9, -0.6, 0.1)) == 1.0);  // q = (0.45, 0.4, 0.2) -> (0,0,0)
  CHECK(sample_nearest(g, Vec3d(2.1, -0.6, 0.1)) == 2.0);  // q = (0.55, ...) -> (1,0,0)
  CHECK(sample_nearest(g, Vec3d(2.0, -0.5, 0.25)) == 8.0);  // q = (0.5, 0.5, 0.5): ties go up -> (1,1,1)
  // Outside the box the sample clamps to the face (the renderer never samples there)
  CHECK(sample_nearest(g, Vec3d(-10, -10, -10)) == 1.0);
  CHECK(sample_trilinear(g, Vec3d(100, 100, 100)) == 8.0);
  CHECK(sample_trilinear(g, Vec3d(2, -0.5, -1)) == doctest::Approx(2.5));  // z clamped to the k = 0 face
}

TEST_CASE("a grid of one voxel along an axis samples that voxel") {
  Volume v(DataType::float32, Grid{{3, 1, 1}, {1, 1, 1}, {0, 0, 0}});
  v.set_value(0, 0, 0, 1);
  v.set_value(1, 0, 0, 3);
  v.set_value(2, 0, 0, 7);
  const GridView<double, float> g(v.data_as<float>(), v.grid());
  CHECK(sample_trilinear(g, Vec3d(0.5, 0, 0)) == 2.0);
  CHECK(sample_trilinear(g, Vec3d(1.5, 0.3, -0.2)) == 5.0);
}

TEST_CASE("Catmull-Rom interpolates the voxels and reproduces quadratic fields away from the faces") {
  // f = 0.3 x^2 - 0.2 x y + 0.5 z^2 + y: quadratic in each axis
  const Grid grid{{9, 8, 10}, {0.5, 1.0, 0.25}, {-1, 2, 0.5}};
  auto f = [](const Vec3d& p) { return 0.3 * p.x * p.x - 0.2 * p.x * p.y + 0.5 * p.z * p.z + p.y; };
  Volume v(DataType::float32, grid);
  for (std::uint64_t k = 0; k < 10; ++k)
    for (std::uint64_t j = 0; j < 8; ++j)
      for (std::uint64_t i = 0; i < 9; ++i) v.set_value(i, j, k, f(grid.position(i, j, k)));
  const GridView<double, float> g(v.data_as<float>(), grid);
  // At the voxels: their values (to the rounding of q)
  for (std::uint64_t k = 0; k < 10; k += 3)
    for (std::uint64_t j = 0; j < 8; j += 2)
      for (std::uint64_t i = 0; i < 9; i += 2)
        CHECK(reference::sample_catmull_rom(g, grid.position(i, j, k)) == doctest::Approx(v.value(i, j, k)).epsilon(1e-9));
  // Between them, at least one voxel from every face: the quadratic itself (voxels hold
  // float-rounded values, so to float precision)
  const Vec3d lo = grid.position(1, 1, 1), hi = grid.position(7, 6, 8);
  for (int n = 0; n < 100; ++n) {
    const Vec3d t{std::fmod(n * 0.618034, 1.0), std::fmod(n * 0.414214, 1.0), std::fmod(n * 0.732051, 1.0)};
    const Vec3d p = lo + t * (hi - lo);
    INFO("point ", p.x, ", ", p.y, ", ", p.z);
    CHECK(reference::sample_catmull_rom(g, p) == doctest::Approx(f(p)).epsilon(1e-6));
    // Trilinear is not exact on a quadratic: Catmull-Rom is the better reconstruction
  }
  CHECK(std::abs(reference::sample_trilinear(g, Vec3d(0.25, 3.5, 1.1)) - f(Vec3d(0.25, 3.5, 1.1))) > 1e-3);
}
