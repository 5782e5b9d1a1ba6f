// Empty-space skipping (docs/model.md section 6) as its own object: the block distances
// against brute force, the model's max_opacity_on against the oracle's classifier, the
// block ranges and the frame's plan against the voxels; and the multi-device bands.
#include <doctest/doctest.h>

#include <algorithm>
#include <cstdint>
#include <cstdlib>
#include <functional>
#include <random>
#include <string>
#include <vector>

#include "block_distance.h"
#include "opencl/bands.h"
#include "opencl/skipping.h"
#include "reference/reference.h"
#include "transfer_table.h"
#include "volcast/generators.h"
#include "volcast/scene.h"

using namespace volcast;

TEST_SUITE("skipping") {

TEST_CASE("octant skip distances: each block's forward cube in each octant of directions, against brute force") {
  // Octant o (bits: x, y, z decreasing) at block b: the chessboard distance R to the nearest
  // block of the other kind among b + m s (m >= 0 componentwise, s the octant's signs);
  // transparent blocks hold min(R, 127), the others 128 + min(R, 128) - 1
  std::mt19937 rng(29);
  // (the last two long along one axis, then another, mostly transparent, then mostly not: the caps reached)
  for (int trial = 0; trial < 32; ++trial) {
    const bool run = trial >= 30;
    const std::uint64_t nx = trial == 30 ? 140 : 1 + rng() % 9, ny = trial == 31 ? 135 : 1 + rng() % 7,
                        nz = run ? 2 : 1 + rng() % 8;
    const double density = trial == 30   ? 0.004
                           : trial == 31 ? 0.996
                           : trial % 5 == 0 ? 1.0
                           : trial % 5 == 1 ? 0.0
                                            : 0.05 + 0.9 * double(rng() % 100) / 100.0;
    std::vector<std::uint8_t> transparent(nx * ny * nz);
    for (auto& t : transparent) t = double(rng() % 1000) / 1000.0 < density ? 0 : 1;
    const std::vector<std::uint8_t> d = octant_skip_distances(transparent, nx, ny, nz);
    REQUIRE(d.size() == 8 * transparent.size());
    int capped = 0;
    for (int octant = 0; octant < 8; ++octant) {
      const std::int64_t s[3] = {octant & 1 ? -1 : 1, octant & 2 ? -1 : 1, octant & 4 ? -1 : 1};
      for (std::uint64_t b = 0; b < transparent.size(); ++b) {
        const std::int64_t x = std::int64_t(b % nx), y = std::int64_t(b / nx % ny), z = std::int64_t(b / (nx * ny));
        int nearest = 1000, around = 1000;  // ahead of b in the octant, and in any direction
        for (std::uint64_t o = 0; o < transparent.size(); ++o) {
          const std::int64_t mx = (std::int64_t(o % nx) - x) * s[0], my = (std::int64_t(o / nx % ny) - y) * s[1],
                             mz = (std::int64_t(o / (nx * ny)) - z) * s[2];
          if (transparent[o] == transparent[b]) continue;
          const int c = int(std::max({std::llabs(mx), std::llabs(my), std::llabs(mz)}));
          around = std::min(around, c);
          if (mx >= 0 && my >= 0 && mz >= 0) nearest = std::min(nearest, c);
        }
        const int got = d[std::size_t(octant) * transparent.size() + b];
        capped += got == 127 || got == 255;
        INFO("trial ", trial, " octant ", octant, " block ", b);
        if (transparent[b]) CHECK(got == std::min(nearest, 127));
        else CHECK(got == 128 + std::min(nearest, 128) - 1);
        // The forward cube holds the whole cube of the same reach: never a shorter one
        if (transparent[b]) CHECK(got >= std::min(around, 127));
        else CHECK(got >= 128 + std::min(around, 128) - 1);
      }
    }
    if (run) CHECK(capped > 0);
  }
}

TEST_CASE("max_opacity_on is the oracle classifier's largest opacity on the interval, for points and labels") {
  std::mt19937 rng(5);
  auto uniform = [&](double lo, double hi) { return lo + (hi - lo) * double(rng() % 100000) / 99999.0; };
  for (int trial = 0; trial < 200; ++trial) {
    // Random control points, some at one value (a step), some opacities exactly 0
    std::vector<ControlPoint> points;
    double x = uniform(-50, 0);
    const int n = 1 + int(rng() % 6);
    for (int i = 0; i < n; ++i) {
      if (rng() % 4) x += uniform(0, 30);
      const double a = rng() % 3 == 0 ? 0.0 : uniform(0, 1);
      points.push_back({x, {0.5, 0.5, 0.5, a}});
    }
    const TransferFunction tf = TransferFunction::from_points(points);
    const reference::PointsClassifier<double> oracle(tf);
    for (int q = 0; q < 20; ++q) {
      double lo = uniform(-80, 150), hi = lo + (q % 5 == 0 ? 0.0 : uniform(0, 60));
      // The oracle at both ends and every point inside (piecewise linear: the maximum is
      // at one of them), and densely sampled in between, which never exceeds it
      double best = std::max(oracle(lo).opacity, oracle(hi).opacity);
      for (const ControlPoint& p : points)
        if (p.value >= lo && p.value <= hi) best = std::max(best, p.rgba.a);
      double dense = 0;
      for (int k = 0; k <= 400; ++k) dense = std::max(dense, oracle(lo + (hi - lo) * k / 400.0).opacity);
      INFO("trial ", trial, " [", lo, ", ", hi, "]");
      CHECK(tf.max_opacity_on(lo, hi) == best);
      CHECK(dense <= best + 1e-12);
      CHECK((dense > 0) <= (best > 0));
    }
  }
  const TransferFunction labels = TransferFunction::from_labels({{2, {1, 0, 0, 0.25}}, {5, {0, 1, 0, 0.75}}, {9, {0, 0, 1, 0}}});
  CHECK(labels.max_opacity_on(0, 1.4) == 0);
  CHECK(labels.max_opacity_on(1.6, 1.6) == 0.25);  // rounds to label 2
  CHECK(labels.max_opacity_on(2, 5) == 0.75);
  CHECK(labels.max_opacity_on(5.6, 9) == 0);
}

namespace {

// A 24^3 uint8 volume: 0 everywhere but a 4^3 cube of 200 at [10, 13]^3
Volume small_cube() {
  Volume v(DataType::uint8, Grid{{24, 24, 24}, {1, 1, 1}, {0, 0, 0}});
  for (std::uint64_t k = 10; k < 14; ++k)
    for (std::uint64_t j = 10; j < 14; ++j)
      for (std::uint64_t i = 10; i < 14; ++i) v.set_value(i, j, k, 200);
  return v;
}

}  // namespace

TEST_CASE("block ranges of random volumes of every voxel type and odd sizes equal brute force, for every block side") {
  std::mt19937 rng(41);
  for (DataType type : {DataType::uint8, DataType::uint16, DataType::int16, DataType::float32}) {
    CAPTURE(to_string(type));
    const Dims n{37, 23, 19};
    Volume v(type, Grid{n, {1, 1, 1}, {0, 0, 0}});
    const double top = type == DataType::uint8 ? 255 : 30000, bottom = type == DataType::uint16 || type == DataType::uint8 ? 0 : -top;
    std::uniform_real_distribution<double> value(bottom, top);
    for (std::uint64_t k = 0; k < n[2]; ++k)
      for (std::uint64_t j = 0; j < n[1]; ++j)
        for (std::uint64_t i = 0; i < n[0]; ++i)
          v.set_value(i, j, k, type == DataType::float32 ? value(rng) * 1e-3 : std::round(value(rng)));
    for (int side : {4, 8, 16}) {
      CAPTURE(side);
      const ocl::BlockRanges r = ocl::block_ranges(v, side);
      const std::uint64_t s = std::uint64_t(side);
      REQUIRE(r.nx == (n[0] + s - 1) / s);
      REQUIRE(r.ny == (n[1] + s - 1) / s);
      REQUIRE(r.nz == (n[2] + s - 1) / s);
      bool all = true;
      for (std::uint64_t k = 0; k < r.nz; ++k)
        for (std::uint64_t j = 0; j < r.ny; ++j)
          for (std::uint64_t i = 0; i < r.nx; ++i) {
            // Brute force over voxels [s b - 1, s (b + 1) + 1] clamped
            double lo = 1e30, hi = -1e30;
            const std::uint64_t b[3] = {i, j, k};
            std::uint64_t a0[3], a1[3];
            for (int a = 0; a < 3; ++a) {
              a0[a] = b[a] * s >= 1 ? b[a] * s - 1 : 0;
              a1[a] = std::min(n[std::size_t(a)] - 1, (b[a] + 1) * s + 1);
            }
            for (std::uint64_t z = a0[2]; z <= a1[2]; ++z)
              for (std::uint64_t y = a0[1]; y <= a1[1]; ++y)
                for (std::uint64_t x = a0[0]; x <= a1[0]; ++x) {
                  lo = std::min(lo, v.value(x, y, z));
                  hi = std::max(hi, v.value(x, y, z));
                }
            const std::size_t at = std::size_t(i + r.nx * (j + r.ny * k));
            all = all && double(r.lo[at]) == double(float(lo)) && double(r.hi[at]) == double(float(hi));
          }
      CHECK(all);
    }
  }
}

TEST_CASE("block ranges hold every voxel within one of each block, and the plan marks the transparent blocks") {
  const Volume v = small_cube();
  const ocl::BlockRanges r = ocl::block_ranges(v, 4);
  CHECK(r.nx == 6);
  for (std::uint64_t k = 0; k < r.nz; ++k)
    for (std::uint64_t j = 0; j < r.ny; ++j)
      for (std::uint64_t i = 0; i < r.nx; ++i) {
        // Brute force over voxels [4b - 1, 4b + 5] clamped
        double lo = 1e9, hi = -1e9;
        for (std::uint64_t z = k > 0 ? k * 4 - 1 : 0; z <= std::min<std::uint64_t>(23, k * 4 + 5); ++z)
          for (std::uint64_t y = j > 0 ? j * 4 - 1 : 0; y <= std::min<std::uint64_t>(23, j * 4 + 5); ++y)
            for (std::uint64_t x = i > 0 ? i * 4 - 1 : 0; x <= std::min<std::uint64_t>(23, i * 4 + 5); ++x) {
              lo = std::min(lo, v.value(x, y, z));
              hi = std::max(hi, v.value(x, y, z));
            }
        const std::size_t b = std::size_t(i + r.nx * (j + r.ny * k));
        INFO("block ", i, " ", j, " ", k);
        CHECK(double(r.lo[b]) == lo);
        CHECK(double(r.hi[b]) == hi);
      }
  Scene s = make_scene(std::make_shared<const Volume>(small_cube()),
                       R"({"transfer": {"points": [[0, 0, 0, 0, 0], [100, 0, 0, 0, 0], [200, 1, 1, 1, 0.5]]},
                           "render": {"empty_space_block": 4}})");
  ocl::EmptySpaceSkipping skipping;
  const ocl::SkipPlan plan = skipping.plan(s, *s.volume, nullptr, 0);
  CHECK(plan.shift == 2);
  CHECK(plan.blocks_x == 6);
  CHECK_FALSE(plan.in_ray);
  // Blocks 2 and 3 on each axis reach the cube (voxels 7-13 and 11-17); all others are empty
  for (std::uint64_t b = 0; b < plan.flags.size(); ++b) {
    const std::uint64_t i = b % 6, j = b / 6 % 6, k = b / 36;
    const bool reaches = i >= 2 && i <= 3 && j >= 2 && j <= 3 && k >= 2 && k <= 3;
    CHECK(plan.flags[b] == (reaches ? 0 : 1));
  }
  // The box of the non-transparent blocks: [8, 16] widened by the margin
  for (int a = 0; a < 3; ++a) {
    CHECK(plan.lo[a] < 8.0f);
    CHECK(plan.lo[a] > 7.99f);
    CHECK(plan.hi[a] > 16.0f);
    CHECK(plan.hi[a] < 16.01f);
  }
  // Along the rays (forced): the flags become each octant's forward chessboard distances
  const ocl::SkipPlan along = skipping.plan(s, *s.volume, nullptr, 1);
  CHECK(along.in_ray);
  CHECK(along.blocks == 216);
  CHECK(along.flags == octant_skip_distances(plan.flags, 6, 6, 6));
  // An opaque transfer function leaves nothing to skip; skipping off gives no plan
  update_scene(s, R"({"render": {"empty_space_block": 4}})");
  s.transfer = TransferFunction::from_points({{0, {1, 1, 1, 0.1}}, {200, {1, 1, 1, 0.5}}});
  const ocl::SkipPlan opaque = skipping.plan(s, *s.volume, nullptr, 0);
  CHECK(std::count(opaque.flags.begin(), opaque.flags.end(), 1) == 0);
  s.render.empty_space_block = 0;
  CHECK(skipping.plan(s, *s.volume, nullptr, 0).shift == -1);
}

TEST_CASE("each block's flag is its range's alone: many ranges, repeated and not, flagged as each alone") {
  // Blocks in slabs on several threads, each remembering the ranges it met: the flags equal
  // those of one block at a time, for control points with and without a table and for Catmull-Rom
  Scene s = make_scene(std::make_shared<const Volume>(small_cube()),
                       R"({"transfer": {"points": [[0, 0, 0, 0, 0], [90, 0, 0, 0, 0], [130, 1, 1, 1, 0.4], [170, 0, 0, 0, 0]]}})");
  std::mt19937 rng(41);
  ocl::BlockRanges r;
  r.side = 4, r.nx = 97, r.ny = 61, r.nz = 7;  // (more distinct ranges than any table of them holds)
  for (std::uint64_t b = 0; b < r.nx * r.ny * r.nz; ++b) {
    if (b > 0 && rng() % 3 == 0) {  // (a run: its predecessor's range)
      r.lo.push_back(r.lo.back()), r.hi.push_back(r.hi.back());
      continue;
    }
    // (few lows, many highs: ranges of one low meet in the table's entries, and the highs decide)
    const float lo = float(rng() % 10) * 10, hi = lo + float(rng() % 1700) / 10;
    r.lo.push_back(lo), r.hi.push_back(hi);
  }
  const TransferTable table = build_transfer_table(s.transfer, 0, 255, 1.0, 256);
  for (const bool catmull_rom : {false, true})
    for (const TransferTable* t : {static_cast<const TransferTable*>(nullptr), &table}) {
      INFO("catmull-rom ", catmull_rom, ", table ", t != nullptr);
      s.render.interpolation = catmull_rom ? Interpolation::catmull_rom : Interpolation::trilinear;
      const std::vector<std::uint8_t> all = ocl::empty_blocks(r, s, t);
      REQUIRE(all.size() == r.lo.size());
      std::size_t mismatches = 0, transparent = 0;
      for (std::size_t b = 0; b < all.size(); ++b) {
        ocl::BlockRanges one;
        one.side = 4, one.nx = one.ny = one.nz = 1;
        one.lo = {r.lo[b]}, one.hi = {r.hi[b]};
        mismatches += ocl::empty_blocks(one, s, t)[0] != all[b];
        transparent += all[b];
      }
      CHECK(mismatches == 0);
      CHECK(transparent > 0);  // (both kinds of block among them)
      CHECK(transparent < all.size());
    }
}

TEST_CASE("a plan is reused only while everything it is made from is unchanged") {
  // One EmptySpaceSkipping across frames against a fresh one each frame: the same plan after
  // every change of an input (the reuse must never keep a stale plan)
  Scene s = make_scene(std::make_shared<const Volume>(small_cube()),
                       R"({"transfer": {"points": [[0, 0, 0, 0, 0], [100, 0, 0, 0, 0], [200, 1, 1, 1, 0.5]]},
                           "render": {"empty_space_block": 4}})");
  ocl::EmptySpaceSkipping kept;
  const TransferTable table = build_transfer_table(s.transfer, 0, 255, 1.0, 64);
  TransferTable other_table = table;
  other_table.rgba[3] = 0.25;  // node 0 (the zeros around the cube) made visible
  struct Frame {
    const char* what;
    std::function<void(Scene&)> change;
    const TransferTable* table;
    int along;
  };
  const Frame frames[] = {
      {"first", [](Scene&) {}, nullptr, 0},
      {"the same again", [](Scene&) {}, nullptr, 0},
      {"a camera move", [](Scene& x) { x.camera.eye.x += 1; }, nullptr, 0},
      {"along the rays", [](Scene&) {}, nullptr, 1},
      {"a control point moved", [](Scene& x) {
         x.transfer = TransferFunction::from_points({{0, {0, 0, 0, 0}}, {40, {0, 0, 0, 0}}, {200, {1, 1, 1, 0.5}}});
       }, nullptr, 1},
      {"the opacity halved (the same transparent blocks)", [](Scene& x) {
         x.transfer = TransferFunction::from_points({{0, {0, 0, 0, 0}}, {40, {0, 0, 0, 0}}, {200, {1, 1, 1, 0.25}}});
       }, nullptr, 1},
      {"the zeros made visible (no transparent block)", [](Scene& x) {
         x.transfer = TransferFunction::from_points({{0, {1, 1, 1, 0.05}}, {200, {1, 1, 1, 0.25}}});
       }, nullptr, 1},
      {"the zeros clear again (the transparent blocks of two plans before)", [](Scene& x) {
         x.transfer = TransferFunction::from_points({{0, {0, 0, 0, 0}}, {40, {0, 0, 0, 0}}, {200, {1, 1, 1, 0.5}}});
       }, nullptr, 1},
      {"a table", [](Scene&) {}, &table, 1},
      {"another table", [](Scene&) {}, &other_table, 1},
      {"the block side", [](Scene& x) { x.render.empty_space_block = 8; }, &other_table, 1},
      {"isosurface mode", [](Scene& x) { x.render.mode = RenderMode::isosurface; x.render.iso_value = 150; }, nullptr, -1},
      {"another iso value", [](Scene& x) { x.render.iso_value = 30; }, nullptr, -1},
      {"Catmull-Rom", [](Scene& x) { x.render.interpolation = Interpolation::catmull_rom; }, nullptr, -1},
      {"composite again, shaded", [](Scene& x) {
         x.render.mode = RenderMode::composite;
         x.render.shading = true;
       }, nullptr, -1},
      {"labels", [](Scene& x) {
         x.render.interpolation = Interpolation::nearest;
         x.transfer = TransferFunction::from_labels({{150, {1, 0, 0, 0.5}}});
       }, nullptr, -1},
  };
  for (const Frame& f : frames) {
    INFO(std::string(f.what));
    f.change(s);
    const ocl::SkipPlan reused = kept.plan(s, *s.volume, f.table, f.along);
    ocl::EmptySpaceSkipping fresh;
    const ocl::SkipPlan expected = fresh.plan(s, *s.volume, f.table, f.along);
    CHECK(reused.flags == expected.flags);
    CHECK(reused.shift == expected.shift);
    CHECK(reused.in_ray == expected.in_ray);
    for (int a = 0; a < 3; ++a) {
      CHECK(reused.lo[a] == expected.lo[a]);
      CHECK(reused.hi[a] == expected.hi[a]);
    }
  }
}

TEST_CASE("the multi-device bands follow the measured speeds, cover every row once and give each device a row") {
  CHECK(ocl::band_edges({0, 0}, 100) == std::vector<int>{0, 50, 100});  // unmeasured: equal
  CHECK(ocl::band_edges({1, 3}, 100) == std::vector<int>{0, 25, 100});
  CHECK(ocl::band_edges({30, 0}, 90) == std::vector<int>{0, 45, 90});   // an unmeasured one: the mean
  CHECK(ocl::band_edges({1000, 1, 1}, 3) == std::vector<int>{0, 1, 2, 3});  // one row each at least
  CHECK(ocl::band_edges({1, 1, 1}, 2) == std::vector<int>{0, 1, 1, 2});   // fewer rows than devices
  CHECK(ocl::band_edges({5}, 7) == std::vector<int>{0, 7});
  std::mt19937 rng(3);
  for (int trial = 0; trial < 500; ++trial) {
    std::vector<double> speeds(1 + rng() % 5);
    for (double& s : speeds) s = rng() % 4 == 0 ? 0.0 : double(1 + rng() % 1000);
    const int height = int(rng() % 300);
    const std::vector<int> e = ocl::band_edges(speeds, height);
    REQUIRE(e.size() == speeds.size() + 1);
    CHECK(e.front() == 0);
    CHECK(e.back() == height);
    for (std::size_t i = 0; i + 1 < e.size(); ++i) {
      CHECK(e[i] <= e[i + 1]);
      if (height >= int(speeds.size())) CHECK(e[i + 1] - e[i] >= 1);
    }
  }
}

}  // TEST_SUITE
