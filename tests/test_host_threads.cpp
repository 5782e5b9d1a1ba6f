// The host builders on the machine's threads (parallel_for.h): the gradients, block ranges,
// uniform blocks, octant skip distances and half floats the same bits on any number of
// threads as on one, on odd sizes and every voxel type; and what a camera move or a
// transfer-function edit leaves built.
#include <doctest/doctest.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <memory>
#include <random>
#include <stdexcept>
#include <vector>

#include "block_distance.h"
#include "gradient_volume.h"
#include "opencl/skipping.h"
#ifdef VOLCAST_WITH_OPENCL
#include "opencl/device_gradients.h"
#endif
#include "parallel_for.h"
#include "sampled_volume.h"
#include "support/devices.h"
#include "volcast/error.h"
#include "volcast/renderer.h"
#include "volcast/scene.h"

using namespace volcast;

namespace {

constexpr DataType kTypes[] = {DataType::uint8, DataType::uint16, DataType::int16, DataType::float32};
constexpr int kThreads[] = {2, 3, 7, 64};

// 37 x 23 x 19 voxels of `type`: random values, with a constant slab (uniform blocks, equal
// ranges) and for float a NaN and an outlier
Volume odd_volume(DataType type, unsigned seed) {
  Volume v(type, Grid{{37, 23, 19}, {1, 1, 1}, {0, 0, 0}});
  std::mt19937 rng(seed);
  const double top = type == DataType::uint8 ? 255 : type == DataType::float32 ? 1e4 : 30000;
  const double bottom = type == DataType::int16 || type == DataType::float32 ? -top : 0;
  std::uniform_real_distribution<double> value(bottom, top);
  for (std::uint64_t k = 0; k < 19; ++k)
    for (std::uint64_t j = 0; j < 23; ++j)
      for (std::uint64_t i = 0; i < 37; ++i) {
        const double x = k < 12 ? 7 : value(rng);  // the slab z < 12 constant
        v.set_value(i, j, k, type == DataType::float32 ? x : std::round(x));
      }
  if (type == DataType::float32) {
    float* d = v.data_as<float>();
    d[37 * 23 * 12 + 5] = std::numeric_limits<float>::quiet_NaN();  // (an infinity would make s 0)
    d[37 * 23 * 15 + 40] = 6e4f;
  }
  return v;
}

template <class C>
bool same_bits(const C& a, const C& b) {
  return a.size() == b.size() && std::memcmp(a.data(), b.data(), a.size() * sizeof(a[0])) == 0;
}

// The gradient volume as it was built before threads, a voxel and an axis at a time
std::vector<std::uint16_t> gradients_one_at_a_time(const Volume& v, double* scale) {
  const Dims n = v.dims();
  auto diff = [&](std::uint64_t i, std::uint64_t j, std::uint64_t k, int a) {
    std::uint64_t lo[3] = {i, j, k}, hi[3] = {i, j, k};
    lo[a] = lo[a] > 0 ? lo[a] - 1 : 0;
    hi[a] = std::min(hi[a] + 1, n[std::size_t(a)] - 1);
    return v.value(hi[0], hi[1], hi[2]) - v.value(lo[0], lo[1], lo[2]);
  };
  double largest = 0;
  for (std::uint64_t k = 0; k < n[2]; ++k)
    for (std::uint64_t j = 0; j < n[1]; ++j)
      for (std::uint64_t i = 0; i < n[0]; ++i)
        for (int a = 0; a < 3; ++a) largest = std::max(largest, std::abs(diff(i, j, k, a)));
  *scale = largest > 0 ? std::ldexp(1.0, int(std::floor(std::log2(32768.0 / largest)))) : 1.0;
  std::vector<std::uint16_t> h;
  for (std::uint64_t k = 0; k < n[2]; ++k)
    for (std::uint64_t j = 0; j < n[1]; ++j)
      for (std::uint64_t i = 0; i < n[0]; ++i) {
        for (int a = 0; a < 3; ++a) h.push_back(half_bits(float(diff(i, j, k, a) * *scale)));
        h.push_back(0);
      }
  return h;
}

}  // namespace

TEST_SUITE("host threads") {

TEST_CASE("parallel_for covers every index once, in chunks of at least the grain, and rethrows a chunk's exception") {
  for (int threads : {1, 2, 5, 64})
    for (std::uint64_t count : {0ull, 1ull, 7ull, 1000ull}) {
      std::vector<std::atomic<int>> seen(static_cast<std::size_t>(count));
      std::atomic<bool> short_chunk{false};
      parallel_for(count, [&](std::uint64_t b, std::uint64_t e) {
        if (!(b < e && (e - b >= 3 || e == count))) short_chunk = true;
        for (std::uint64_t i = b; i < e; ++i) ++seen[std::size_t(i)];
      }, threads, 3);
      CHECK(!short_chunk);
      CHECK(std::all_of(seen.begin(), seen.end(), [](const std::atomic<int>& n) { return n == 1; }));
    }
  CHECK_THROWS_WITH_AS(parallel_for(100, [](std::uint64_t b, std::uint64_t) {
    if (b > 0) throw std::runtime_error("chunk");
  }, 4), "chunk", std::runtime_error);
}

TEST_CASE("the gradient volume is the same bits on several threads as on one, and as a voxel at a time, for every voxel type") {
  for (DataType type : kTypes) {
    CAPTURE(to_string(type));
    const Volume v = odd_volume(type, 33);
    const GradientVolume one = build_gradient_volume(v, 0, 1);
    CHECK(one.bytes() == 8ull * 37 * 23 * 19);
    double scale = 0;
    const std::vector<std::uint16_t> before = gradients_one_at_a_time(v, &scale);
    CHECK(one.scale == scale);
    CHECK(std::equal(one.halves.begin(), one.halves.end(), before.begin(), before.end()));
    for (int threads : kThreads) {
      CAPTURE(threads);
      const GradientVolume many = build_gradient_volume(v, 0, threads);
      CHECK(many.scale == one.scale);
      CHECK(same_bits(many.halves, one.halves));
      CHECK(same_bits(build_gradient_volume(v, 64, threads).halves, build_gradient_volume(v, 64, 1).halves));
    }
    CHECK(gradient_scale(v) == one.scale);
  }
}

TEST_CASE("a float volume's gradient scale is the brute force's wherever its largest difference lies") {
  // (the scale pass runs along rows in lanes: the row's ends, its tail past the lanes, the
  // first and last rows and slices)
  const std::uint64_t nx = 21, ny = 5, nz = 4;
  for (std::uint64_t at : {std::uint64_t(0), nx - 1, std::uint64_t(8), std::uint64_t(17), nx * ny - 1, nx * ny * nz - 1,
                           nx * ny * 2 + nx + 9}) {
    CAPTURE(at);
    Volume v(DataType::float32, Grid{{nx, ny, nz}, {1, 1, 1}, {0, 0, 0}});
    float* d = v.data_as<float>();
    for (std::uint64_t i = 0; i < v.voxel_count(); ++i) d[i] = float(i % 7) * 0.25f;
    d[at] = -3.5e3f;
    double scale = 0;
    gradients_one_at_a_time(v, &scale);
    CHECK(gradient_scale(v) == scale);
  }
}

TEST_CASE("a volume's range is its least and largest voxel, over chunks on the threads and the lanes' tail") {
  std::mt19937 rng(35);
  for (DataType type : kTypes) {
    CAPTURE(to_string(type));
    // (over 2^20 voxels: several chunks; 2^21 + 13 leaves a tail past the lanes)
    Volume v(type, Grid{{(std::uint64_t(1) << 21) + 13, 1, 1}, {1, 1, 1}, {0, 0, 0}});
    std::uniform_real_distribution<double> value(10, 200);
    for (std::uint64_t i = 0; i < v.voxel_count(); ++i) v.set_value(i, 0, 0, std::round(value(rng)));
    for (std::uint64_t lo_at : {std::uint64_t(0), std::uint64_t(1) << 20, v.voxel_count() - 1}) {
      const std::uint64_t hi_at = v.voxel_count() - 1 - lo_at / 2;
      v.set_value(lo_at, 0, 0, 3);
      v.set_value(hi_at, 0, 0, 250);
      CAPTURE(lo_at);
      CHECK(v.range() == std::pair<double, double>(3, 250));
      v.set_value(lo_at, 0, 0, 50), v.set_value(hi_at, 0, 0, 50);
    }
  }
}

TEST_CASE("block ranges and uniform blocks are the same bits on several threads as on one, for every voxel type") {
  for (DataType type : kTypes) {
    CAPTURE(to_string(type));
    const Volume v = odd_volume(type, 34);
    for (int side : {4, 8, 16}) {
      const ocl::BlockRanges one = ocl::block_ranges(v, side, 1);
      for (int threads : kThreads) {
        const ocl::BlockRanges many = ocl::block_ranges(v, side, threads);
        CHECK(many.nx == one.nx);
        CHECK(many.ny == one.ny);
        CHECK(many.nz == one.nz);
        CHECK(same_bits(many.lo, one.lo));
        CHECK(same_bits(many.hi, one.hi));
      }
    }
    const std::vector<std::uint8_t> one = ocl::uniform_blocks(v, 5, 3, 3, 1);
    CHECK(std::count(one.begin(), one.end(), 1) > 0);  // the constant slab's
    CHECK(std::count(one.begin(), one.end(), 0) > 0);
    for (int threads : kThreads) CHECK(ocl::uniform_blocks(v, 5, 3, 3, threads) == one);
  }
}

TEST_CASE("uniform blocks are the blocks whose voxels within 2 all hold one value, for every voxel type") {
  for (DataType type : kTypes) {
    CAPTURE(to_string(type));
    Volume v = odd_volume(type, 37);
    if (type == DataType::float32) v.replace_non_finite();  // (the model's volumes are finite)
    // (a constant corner and a lone different voxel in the constant slab, at a block's reach)
    for (std::uint64_t k = 12; k < 19; ++k)
      for (std::uint64_t j = 0; j < 12; ++j)
        for (std::uint64_t i = 0; i < 20; ++i) v.set_value(i, j, k, 7);
    v.set_value(17, 9, 5, 8);
    const Dims n = v.dims();
    const std::uint64_t bx = 5, by = 3, bz = 3;
    const std::vector<std::uint8_t> flags = ocl::uniform_blocks(v, bx, by, bz);
    REQUIRE(flags.size() == bx * by * bz);
    for (std::uint64_t c = 0; c < bz; ++c)
      for (std::uint64_t b = 0; b < by; ++b)
        for (std::uint64_t a = 0; a < bx; ++a) {
          // a voxel at a time, over [8 a - 2, 8 a + 10] per axis clamped to the volume
          auto lo = [](std::uint64_t x) { return x * 8 >= 2 ? x * 8 - 2 : 0; };
          auto hi = [](std::uint64_t x, std::uint64_t size) { return std::min(size - 1, x * 8 + 10); };
          const double first = v.value(lo(a), lo(b), lo(c));
          bool uniform = true;
          for (std::uint64_t z = lo(c); z <= hi(c, n[2]); ++z)
            for (std::uint64_t y = lo(b); y <= hi(b, n[1]); ++y)
              for (std::uint64_t x = lo(a); x <= hi(a, n[0]); ++x) uniform = uniform && v.value(x, y, z) == first;
          CAPTURE(a);
          CAPTURE(b);
          CAPTURE(c);
          CHECK(flags[std::size_t(a + bx * (b + by * c))] == (uniform ? 1 : 0));
        }
    CHECK(std::count(flags.begin(), flags.end(), 1) > 0);
  }
}

TEST_CASE("octant skip distances are the same on several threads as on one") {
  std::mt19937 rng(35);
  std::vector<std::uint8_t> transparent(37 * 23 * 19);
  // Clumps: a transparent ball and noise
  for (std::size_t b = 0; b < transparent.size(); ++b) {
    const int x = int(b % 37), y = int(b / 37 % 23), z = int(b / (37 * 23));
    const bool ball = (x - 20) * (x - 20) + (y - 11) * (y - 11) + (z - 9) * (z - 9) < 64;
    transparent[b] = ball || rng() % 5 == 0 ? 1 : 0;
  }
  const std::vector<std::uint8_t> one = octant_skip_distances(transparent, 37, 23, 19, 1);
  CHECK(one.size() == 8 * transparent.size());
  for (int threads : kThreads) CHECK(octant_skip_distances(transparent, 37, 23, 19, threads) == one);
}

TEST_CASE("half floats on several threads are half_bits of each value, and storage half reports the first value out of range") {
  std::mt19937 rng(36);
  std::uniform_real_distribution<float> value(-70000, 70000);
  std::vector<float> in(37 * 23 * 19 * 11);  // several chunks of 2^16 and a partial one
  for (float& x : in) x = value(rng);
  in[3] = std::numeric_limits<float>::quiet_NaN();
  in[4] = -std::numeric_limits<float>::infinity();
  in[5] = 1e-8f;  // subnormal in half
  for (int threads : {1, 2, 3, 7}) {
    std::vector<std::uint16_t> out(in.size(), 0xdead);
    half_bits_of(in.data(), in.size(), out.data(), threads);
    bool all = true;
    for (std::size_t i = 0; i < in.size(); ++i) all = all && out[i] == half_bits(in[i]);
    CHECK(all);
  }
  // The sampled volume with storage half: each voxel rounded to half, the lowest bad index named
  auto v = std::make_shared<Volume>(odd_volume(DataType::float32, 37));
  RenderSettings r;
  r.storage = Storage::half;
  float* d = v->data_as<float>();
  d[37 * 23 * 12 + 5] = 1;
  d[37 * 23 * 15 + 40] = 2;
  const std::shared_ptr<const Volume> s = sampled_volume(v, r, false);
  bool all = true;
  for (std::uint64_t i = 0; i < v->voxel_count(); ++i) all = all && s->data_as<float>()[i] == half_value(half_bits(d[i]));
  CHECK(all);
  d[15000] = 1e6f;
  d[9000] = -7e4f;
  CHECK_THROWS_WITH_AS(sampled_volume(v, r, false), doctest::Contains("at linear index 9000 is -70000"), InputError);
}

#ifdef VOLCAST_WITH_OPENCL
TEST_CASE("a camera move, new lights or a transfer-function edit reuse a shaded volume's gradients and uploads") {
  if (test::devices_under_test().empty()) return;
  auto v = std::make_shared<Volume>(odd_volume(DataType::int16, 38));
  Scene s = make_scene(v, R"({"camera": {"width": 24, "height": 16}, "render": {"gradients": "precomputed"},
      "lights": [{"type": "directional", "direction": [-1, -0.4, -0.8]}]})");
  s.transfer = TransferFunction::from_points({{-30000, {1, 1, 1, 0}}, {30000, {1, 1, 1, 0.8}}});
  auto renderer = make_opencl_renderer();
  // The voxels (2 bytes a voxel) sent, the gradients made on the device from them (8 bytes
  // a voxel, sent by nothing), or where this device has no buffer path on the host and sent
  const std::uint64_t gradients_made = gradient_volumes_made(), on_device = ocl::device_gradient_volumes_made();
  const RenderResult first = renderer->render(s);
  const bool device_made = ocl::device_gradient_volumes_made() == on_device + 1;
  CHECK(device_made != (gradient_volumes_made() > gradients_made));
  CHECK(first.stats.upload_bytes == (device_made ? 2 : 10) * v->voxel_count());
  s.camera.eye = s.camera.eye + Vec3d(4, -3, 2);
  CHECK(renderer->render(s).stats.upload_bytes == 0);
  s.transfer = TransferFunction::from_points({{-30000, {1, 0, 0, 0}}, {30000, {1, 0, 0, 0.4}}});
  CHECK(renderer->render(s).stats.upload_bytes == 0);
  s.lights.front().direction = Vec3d(0.3, -1, 0.2);
  CHECK(renderer->render(s).stats.upload_bytes == 0);
  CHECK(ocl::device_gradient_volumes_made() == on_device + (device_made ? 1 : 0));  // (none made again)
  v->touch();  // new voxels: both again
  CHECK(renderer->render(s).stats.upload_bytes == (device_made ? 2 : 10) * v->voxel_count());
  CHECK(ocl::device_gradient_volumes_made() == on_device + (device_made ? 2 : 0));
}
#endif

TEST_CASE("the block ranges are made once per volume: not again for a camera move or a transfer-function edit") {
  if (test::devices_under_test().empty()) return;
  auto renderer = make_opencl_renderer();
  // One volume, skipping empty space: its ranges kept by the skipping plan
  Scene s = make_scene(std::make_shared<Volume>(odd_volume(DataType::uint8, 39)),
                       R"({"camera": {"width": 16, "height": 16}, "render": {"empty_space_block": 4}})");
  s.transfer = TransferFunction::from_points({{0, {1, 1, 1, 0}}, {200, {1, 1, 1, 0}}, {255, {1, 1, 1, 0.5}}});
  std::uint64_t made = ocl::block_ranges_made();
  renderer->render(s);
  CHECK(ocl::block_ranges_made() == made + 1);
  s.camera.eye = s.camera.eye + Vec3d(2, 5, -1);
  s.transfer = TransferFunction::from_points({{0, {1, 1, 1, 0}}, {100, {1, 1, 1, 0}}, {255, {1, 0, 0, 0.3}}});
  renderer->render(s);
  CHECK(ocl::block_ranges_made() == made + 1);
  // Several volumes (model 14): each volume's ranges kept with its voxels (they were made
  // again every frame)
  Scene two = parse_scene(R"({"volumes": [
      {"volume": {"generator": "sphere", "dims": [19, 17, 13]}, "transfer": {"points": [[0, 1, 0, 0, 0], [1, 1, 0, 0, 0.5]]}},
      {"volume": {"generator": "sphere", "dims": [11, 13, 9], "origin": [4, 0, 0]},
       "transfer": {"points": [[0, 0, 0, 1, 0], [1, 0, 0, 1, 0.4]]}}],
    "camera": {"width": 16, "height": 16}})", "two.json", "");
  made = ocl::block_ranges_made();
  renderer->render(two);
  CHECK(ocl::block_ranges_made() == made + 2);
  two.camera.eye = two.camera.eye + Vec3d(3, -2, 1);
  two.more_volumes[0].transfer = TransferFunction::from_points({{0, {0, 1, 0, 0}}, {1, {0, 1, 0, 0.7}}});
  const RenderResult moved = renderer->render(two);
  CHECK(ocl::block_ranges_made() == made + 2);
  CHECK(moved.stats.upload_bytes == 0);
  // ... and the frame the same bits as a fresh renderer's
  CHECK(moved.image.rgba() == make_opencl_renderer()->render(two).image.rgba());
  CHECK(ocl::block_ranges_made() == made + 4);
}

}  // TEST_SUITE
