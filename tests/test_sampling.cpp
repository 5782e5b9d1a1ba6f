// Interpolation (docs/model.md section 4): nearest, trilinear, Catmull-Rom, the prefiltered
// cubic B-spline and the tricubic gradients, and half storage.
#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "reference/reference.h"
#include "sampled_volume.h"
#include "support/tolerances.h"
#include "volcast/error.h"
#include "volcast/volume.h"

using namespace volcast;
using reference::GridView;
using reference::sample_nearest;
using reference::sample_trilinear;

TEST_SUITE("sampling") {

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

// ---- Cubic B-spline with prefiltering, tricubic gradients, half storage ----

namespace {

Volume filled(const Grid& grid, double (*f)(double, double, double)) {
  Volume v(DataType::float32, grid);
  for (std::uint64_t k = 0; k < grid.dims[2]; ++k)
    for (std::uint64_t j = 0; j < grid.dims[1]; ++j)
      for (std::uint64_t i = 0; i < grid.dims[0]; ++i) {
        const Vec3d p = grid.position(i, j, k);
        v.set_value(i, j, k, f(p.x, p.y, p.z));
      }
  return v;
}

struct Coefficients {
  Volume volume;
  explicit Coefficients(const Volume& v) : volume(DataType::float32, v.grid()) {
    const std::vector<double> c = bspline_coefficients(v);
    for (std::size_t i = 0; i < c.size(); ++i) volume.data_as<float>()[i] = float(c[i]);
  }
};

}  // namespace

TEST_CASE("mirror_index reflects about 0 and n - 1 with period 2 (n - 1)") {
  CHECK(mirror_index(-1, 5) == 1);
  CHECK(mirror_index(-4, 5) == 4);
  CHECK(mirror_index(5, 5) == 3);
  CHECK(mirror_index(6, 5) == 2);
  CHECK(mirror_index(8, 5) == 0);
  CHECK(mirror_index(9, 5) == 1);
  CHECK(mirror_index(3, 2) == 1);
  CHECK(mirror_index(-1, 2) == 1);
  CHECK(mirror_index(2, 2) == 0);
  CHECK(mirror_index(7, 1) == 0);
}

TEST_CASE("the prefiltered B-spline interpolates the voxels, at every voxel of an irregular field") {
  const Grid grid{{9, 6, 4}, {0.5, 1, 2}, {1, -2, 0}};
  const Volume v = filled(grid, [](double x, double y, double z) { return std::sin(3 * x) + y * y - 0.3 * z * x; });
  const Coefficients c(v);
  // In double, from double coefficients: the filter inverts the sampled B-spline exactly
  const std::vector<double> cd = bspline_coefficients(v);
  const GridView<double, float> g(c.volume.data_as<float>(), grid);
  for (std::uint64_t k = 0; k < 4; ++k)
    for (std::uint64_t j = 0; j < 6; ++j)
      for (std::uint64_t i = 0; i < 9; ++i) {
        INFO("voxel ", i, ",", j, ",", k);
        CHECK(reference::sample_bspline(g, grid.position(i, j, k)) == doctest::Approx(v.value(i, j, k)).epsilon(1e-6));
      }
  // The coefficients differ from the values (the filter does something): a mutation that
  // skipped the prefilter would fail the check above
  double moved = 0;
  for (std::uint64_t i = 0; i < v.voxel_count(); ++i) moved = std::max(moved, std::abs(cd[i] - double(v.data_as<float>()[i])));
  CHECK(moved > 0.1);
}

TEST_CASE("the B-spline reproduces a cubic polynomial away from the faces, and its analytic gradient") {
  // Mirror boundaries bend the spline near the faces; their influence decays as
  // (2 - sqrt 3)^k, below 1e-8 at 14 voxels
  const Grid grid{{40, 40, 40}, {1, 1, 1}, {0, 0, 0}};
  auto f = [](double x, double y, double z) { return 1e-4 * (x * x * x - 2 * y * y * z) + 0.01 * x * z - 0.5 * y; };
  const Volume v = filled(grid, f);
  // The coefficients in double precision for this closed-form check
  std::vector<double> coeff = bspline_coefficients(v);
  const GridView<double, double> g(coeff.data(), grid);
  for (double x : {14.0, 17.3, 20.5, 25.9})
    for (double y : {14.2, 19.99, 25.0})
      for (double z : {15.5, 21.7}) {
        const Vec3d p(x, y, z);
        INFO("p = ", x, ",", y, ",", z);
        Vec3d grad;
        const double value = reference::sample_cubic(g, p, reference::Cubic::bspline, &grad);
        CHECK(value == doctest::Approx(f(x, y, z)).epsilon(1e-7));
        CHECK(grad.x == doctest::Approx(1e-4 * 3 * x * x + 0.01 * z).epsilon(1e-6));
        CHECK(grad.y == doctest::Approx(-1e-4 * 4 * y * z - 0.5).epsilon(1e-6));
        CHECK(grad.z == doctest::Approx(-1e-4 * 2 * y * y + 0.01 * x).epsilon(1e-6));
      }
}

TEST_CASE("tricubic gradients are the derivatives of the filters (both kinds), in world units") {
  const Grid grid{{12, 10, 9}, {0.7, 1.2, 0.9}, {0, 1, -1}};
  const Volume v = filled(grid, [](double x, double y, double z) { return std::cos(x) * std::sin(0.7 * y) + 0.2 * z * z; });
  std::vector<double> coeff = bspline_coefficients(v);
  std::vector<double> values(v.data_as<float>(), v.data_as<float>() + v.voxel_count());
  for (auto kind : {reference::Cubic::catmull_rom, reference::Cubic::bspline}) {
    const GridView<double, double> g(kind == reference::Cubic::bspline ? coeff.data() : values.data(), grid);
    for (const Vec3d& p : {Vec3d(2.1, 4.3, 1.7), Vec3d(5.55, 7.05, 3.3), Vec3d(1.0, 3.4, 0.2)}) {
      Vec3d grad;
      reference::sample_cubic(g, p, kind, &grad);
      for (int a = 0; a < 3; ++a) {
        Vec3d e(0, 0, 0);
        e[a] = 1e-6;
        const double fd = (reference::sample_cubic(g, p + e, kind) - reference::sample_cubic(g, p - e, kind)) / 2e-6;
        INFO("kind ", int(kind), " axis ", a);
        CHECK(grad[a] == doctest::Approx(fd).epsilon(1e-5));
      }
    }
  }
}

TEST_CASE("half storage rounds every voxel to binary16 and refuses values beyond 65504") {
  Volume v(DataType::float32, Grid{{4, 1, 1}, {1, 1, 1}, {0, 0, 0}});
  v.set_value(0, 0, 0, 1.0 / 3.0);
  v.set_value(1, 0, 0, 2049);      // between halves 2048 and 2050: ties to even, 2048
  v.set_value(2, 0, 0, -65504);    // the largest half magnitude
  v.set_value(3, 0, 0, 1e-5);      // a subnormal half
  auto shared = std::make_shared<const Volume>(std::move(v));
  RenderSettings r;
  r.storage = Storage::half;
  const auto h = sampled_volume(shared, r, false);
  REQUIRE(h->type() == DataType::float32);
  CHECK(h->value(0, 0, 0) == doctest::Approx(0.333251953125).epsilon(1e-12));  // 0x3555
  CHECK(h->value(1, 0, 0) == 2048);
  CHECK(h->value(2, 0, 0) == -65504);
  CHECK(h->value(3, 0, 0) == doctest::Approx(1.0013580322265625e-05).epsilon(1e-9));  // 168 * 2^-24
  // Labels keep their voxels; storage native keeps the very same volume
  CHECK((sampled_volume(shared, RenderSettings{}, false) == shared));
  Volume big(DataType::uint16, Grid{{2, 1, 1}, {1, 1, 1}, {0, 0, 0}});
  big.set_value(1, 0, 0, 65535);
  auto big_shared = std::make_shared<const Volume>(std::move(big));
  try {
    sampled_volume(big_shared, r, false);
    FAIL("expected an error");
  } catch (const InputError& e) {
    CHECK(std::string(e.what()).find("render.storage") != std::string::npos);
    CHECK(std::string(e.what()).find("linear index 1") != std::string::npos);
    CHECK(std::string(e.what()).find("65535") != std::string::npos);
  }
}

TEST_CASE("B-spline coefficients beyond float's range are an input error, not NaN pixels") {
  Volume v(DataType::float32, Grid{{9, 9, 9}, {1, 1, 1}, {0, 0, 0}});
  v.set_value(4, 4, 4, 3e38);  // its coefficient is about sqrt(3) x 3e38
  auto shared = std::make_shared<const Volume>(std::move(v));
  RenderSettings r;
  r.interpolation = Interpolation::bspline;
  try {
    sampled_volume(shared, r, false);
    FAIL("expected an error");
  } catch (const InputError& e) {
    CHECK(std::string(e.what()).find("render.interpolation") != std::string::npos);
    CHECK(std::string(e.what()).find("linear index") != std::string::npos);
  }
}

}  // TEST_SUITE
