// Bricks (docs/model.md section 15): the grid's cuts and ownership, the plan within a budget,
// the order that is front to back for every ray, and on every OpenCL device a frame rendered
// brick by brick against the same frame rendered whole, bit for bit.
#include <doctest/doctest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <functional>
#include <limits>
#include <optional>
#include <random>
#include <string>
#include <vector>

#include "bricks.h"
#include "io/volume_io.h"
#include "support/readers.h"
#include "data_parallel.h"
#include "sampled_volume.h"
#include "support/devices.h"
#include "support/scenes.h"
#include "support/temp_dir.h"
#include "volcast/error.h"
#include "volcast/renderer.h"
#include "volcast/scene.h"
#include "volcast/volume_file.h"

using namespace volcast;

TEST_SUITE("bricks") {

namespace {

// A grid of these counts a side over dims n
BrickGrid grid_of(const Dims& n, std::array<int, 3> counts) {
  BrickGrid g;
  g.counts = counts;
  for (int a = 0; a < 3; ++a) g.cuts[std::size_t(a)] = brick_cuts(n[std::size_t(a)], counts[std::size_t(a)]);
  return g;
}

// The brick (by index into bricks(n)) whose owned box holds voxel coordinate q
int owner(const std::vector<Brick>& bricks, const Vec3d& q) {
  int found = -1;
  for (std::size_t b = 0; b < bricks.size(); ++b) {
    const Brick& x = bricks[b];
    const double c[3] = {q.x, q.y, q.z};
    bool inside = true;
    for (int a = 0; a < 3; ++a) inside = inside && c[a] >= double(x.lo[std::size_t(a)]) && c[a] < double(x.hi[std::size_t(a)]);
    if (inside) {
      CHECK(found < 0);  // exactly one
      found = int(b);
    }
  }
  return found;
}

}  // namespace

TEST_CASE("the cuts split each axis evenly and the owned boxes tile space, each brick holding its reach") {
  CHECK(brick_cuts(41, 2) == std::vector<std::uint64_t>{0, 20, 40});
  CHECK(brick_cuts(100, 3) == std::vector<std::uint64_t>{0, 33, 66, 99});
  const Dims n{41, 30, 17};
  const BrickGrid g = grid_of(n, {2, 3, 1});
  const std::vector<Brick> bricks = g.bricks(n);
  REQUIRE(bricks.size() == 6);
  CHECK(g.label() == "2x3x1");
  // Every point, inside the grid or beyond it, has exactly one owner; its stencil (the voxels
  // within 2 of its cell) lies inside the owner's voxels
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-3.0, 45.0);
  for (int t = 0; t < 4000; ++t) {
    const Vec3d q{u(rng), u(rng) * 0.7, u(rng) * 0.4};
    const int b = owner(bricks, q);
    REQUIRE(b >= 0);
    const Brick& x = bricks[std::size_t(b)];
    const double c[3] = {q.x, q.y, q.z};
    for (int a = 0; a < 3; ++a) {
      const double clamped = std::clamp(c[a], 0.0, double(n[std::size_t(a)] - 1));
      const double lo = std::max(0.0, std::floor(clamped) - 2), hi = std::min(double(n[std::size_t(a)] - 1), std::floor(clamped) + 3);
      CHECK(lo >= double(x.first[std::size_t(a)]));
      CHECK(hi <= double(x.first[std::size_t(a)] + x.dims[std::size_t(a)] - 1));
    }
  }
  // The cut faces themselves belong to the brick above them
  CHECK(owner(bricks, {20.0, 0.0, 0.0}) == 1);
  CHECK(owner(bricks, {19.999, 0.0, 0.0}) == 0);
}

TEST_CASE("plan_bricks keeps one brick when the volume fits and halves the longest axis until a brick does") {
  const Dims n{41, 41, 41};
  CHECK(plan_bricks(n, 4, 41 * 41 * 41 * 4).size() == 1);
  // 2x2x2 bricks hold 24^3 voxels (20 owned + 3 ghosts, and 21 + 3), 2x2x1 24 x 24 x 41
  const BrickGrid eight = plan_bricks(n, 4, 24 * 24 * 24 * 4);
  CHECK(eight.label() == "2x2x2");
  CHECK(plan_bricks(n, 4, 24 * 24 * 24 * 4 - 1).size() > 8);
  CHECK(plan_bricks(n, 4, 24 * 24 * 41 * 4).label() == "2x2x1");
  // The longest axis goes first
  CHECK(plan_bricks(Dims{200, 50, 50}, 1, 200 * 50 * 50 - 1).label() == "2x1x1");
  for (int a = 0; a < 3; ++a) CHECK(largest_brick_span(eight, a, 41) == 24);
  // A budget no brick of 8 voxels fits is an error naming the key
  try {
    plan_bricks(n, 4, 1000);
    FAIL("expected an InputError");
  } catch (const InputError& e) {
    CHECK(std::string(e.what()).find("render.max_device_bytes") != std::string::npos);
    CHECK(std::string(e.what()).find("41 x 41 x 41") != std::string::npos);
  }
}

TEST_CASE("the brick order is front to back along every ray, perspective from inside and outside, and parallel") {
  const Dims n{33, 41, 25};
  Grid grid{n, {1.0, 0.5, 2.0}, {-4, 2, 1}};
  const BrickGrid g = grid_of(n, {3, 4, 2});
  const std::vector<Brick> bricks = g.bricks(n);
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  const Vec3d lo = grid.box_lo(), hi = grid.box_hi(), mid = grid.box_centre();
  int rays = 0, crossings = 0;
  for (int c = 0; c < 60; ++c) {
    Camera cam;
    cam.projection = c % 3 == 2 ? Projection::orthographic : Projection::perspective;
    // Eyes inside the box (c % 3 == 0) and outside it
    const double reach = c % 3 == 0 ? 0.45 : 1.6;
    cam.eye = mid + Vec3d{u(rng) * reach * (hi.x - lo.x), u(rng) * reach * (hi.y - lo.y), u(rng) * reach * (hi.z - lo.z)};
    cam.center = mid + Vec3d{u(rng) * 5, u(rng) * 5, u(rng) * 5};
    cam.up = {0, 0, 1};
    const std::vector<int> order = brick_order(g, grid, cam);
    std::vector<int> rank(order.size());
    for (std::size_t r = 0; r < order.size(); ++r) rank[std::size_t(order[r])] = int(r);
    const Vec3d w = cam.w();
    for (int ray = 0; ray < 40; ++ray) {
      // A ray from the eye (perspective) or along -w from behind the box (parallel)
      Vec3d d = cam.projection == Projection::perspective ? normalize(Vec3d{u(rng), u(rng), u(rng)}) : -w;
      Vec3d o = cam.eye;
      if (cam.projection == Projection::orthographic) {
        const Vec3d side = normalize(cross(w, Vec3d{0.3, 1, 0.2}));
        o = mid + 60.0 * w + u(rng) * 15.0 * side + u(rng) * 15.0 * cross(w, side);
      }
      ++rays;
      int last_rank = -1, last = -1;
      for (double t = 0; t < 200; t += 0.01) {
        const Vec3d p = o + t * d;
        if (p.x < lo.x || p.y < lo.y || p.z < lo.z || p.x > hi.x || p.y > hi.y || p.z > hi.z) continue;
        const Vec3d q{(p.x - grid.origin.x) / grid.spacing.x, (p.y - grid.origin.y) / grid.spacing.y,
                      (p.z - grid.origin.z) / grid.spacing.z};
        const int b = owner(bricks, q);
        if (b == last) continue;
        INFO("camera ", c, " ray ", ray, " at t = ", t);
        CHECK(rank[std::size_t(b)] > last_rank);  // every brick the ray enters comes later in the order
        last_rank = rank[std::size_t(b)];
        last = b;
        ++crossings;
      }
    }
  }
  CHECK(rays == 2400);
  CHECK(crossings > 2 * rays);  // the rays cross many bricks
}

TEST_CASE("a brick's pixel footprint holds every pixel whose ray meets the brick inside the volume box") {
  const Dims n{33, 41, 25};
  Grid grid{n, {1.0, 0.5, 2.0}, {-4, 2, 1}};
  const BrickGrid g = grid_of(n, {2, 3, 2});
  const std::vector<Brick> bricks = g.bricks(n);
  // The slab test of the ray from its origin (t >= 0) against [lo, hi]
  auto hits = [](const Camera::Ray& r, const double lo[3], const double hi[3]) {
    double t0 = 0, t1 = 1e300;
    const double o[3] = {r.origin.x, r.origin.y, r.origin.z}, d[3] = {r.direction.x, r.direction.y, r.direction.z};
    for (int a = 0; a < 3; ++a) {
      if (d[a] == 0) {
        if (o[a] < lo[a] || o[a] > hi[a]) return false;
        continue;
      }
      const double ta = (lo[a] - o[a]) / d[a], tb = (hi[a] - o[a]) / d[a];
      t0 = std::max(t0, std::min(ta, tb));
      t1 = std::min(t1, std::max(ta, tb));
    }
    return t1 > t0;
  };
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  const Vec3d mid = grid.box_centre();
  int outside = 0, narrower = 0;
  for (int c = 0; c < 12; ++c) {
    Camera cam;
    cam.width = 48;
    cam.height = 40;
    cam.projection = c % 2 ? Projection::orthographic : Projection::perspective;
    cam.view_height = 60;
    cam.eye = mid + Vec3d{u(rng) * 90, u(rng) * 90, 60 + u(rng) * 30};
    cam.center = mid + Vec3d{u(rng) * 3, u(rng) * 3, u(rng) * 3};
    cam.up = {0, 1, 0};
    for (const Brick& b : bricks) {
      const PixelRect r = brick_footprint(b, grid, cam);
      if ((r.x1 - r.x0) * (r.y1 - r.y0) < cam.width * cam.height) ++narrower;
      double lo[3], hi[3];
      const double o[3] = {grid.origin.x, grid.origin.y, grid.origin.z}, sp[3] = {grid.spacing.x, grid.spacing.y, grid.spacing.z};
      const Vec3d blo = grid.box_lo(), bhi = grid.box_hi();
      const double vlo[3] = {blo.x, blo.y, blo.z}, vhi[3] = {bhi.x, bhi.y, bhi.z};
      for (int a = 0; a < 3; ++a) {
        lo[a] = std::max(vlo[a], o[a] + double(b.lo[std::size_t(a)]) * sp[a]);
        hi[a] = std::min(vhi[a], o[a] + double(b.hi[std::size_t(a)]) * sp[a]);
      }
      for (int py = 0; py < cam.height; ++py)
        for (int px = 0; px < cam.width; ++px) {
          if (px >= r.x0 && px < r.x1 && py >= r.y0 && py < r.y1) continue;
          ++outside;
          INFO("camera ", c, " pixel ", px, ", ", py);
          CHECK_FALSE(hits(cam.ray(px, py), lo, hi));
        }
    }
  }
  CHECK(narrower > 100);  // the footprints do leave pixels out
  CHECK(outside > 50000);
}

TEST_CASE("crop_brick copies the brick's voxels") {
  const auto v = test::field_volume(Dims{13, 11, 9}, [](double x, double y, double z) { return x + 20 * y + 400 * z; });
  Brick b;
  b.first = {3, 2, 4};
  b.dims = {7, 5, 3};
  const auto c = crop_brick(*v, b);
  REQUIRE(c->dims() == b.dims);
  for (std::uint64_t z = 0; z < 3; ++z)
    for (std::uint64_t y = 0; y < 5; ++y)
      for (std::uint64_t x = 0; x < 7; ++x) CHECK(c->value(x, y, z) == v->value(x + 3, y + 2, z + 4));
}

TEST_CASE("bricks_for_count cuts exactly the count, the axis with the most voxels a brick first") {
  const Dims n{61, 41, 33};
  for (int count : {1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 12, 16}) CHECK(bricks_for_count(n, count).size() == count);
  CHECK(bricks_for_count(n, 2).label() == "2x1x1");
  CHECK(bricks_for_count(n, 3).label() == "3x1x1");
  CHECK(bricks_for_count(n, 4).label() == "2x2x1");
  CHECK(bricks_for_count(n, 6).label() == "3x2x1");
  CHECK(bricks_for_count(n, 8).label() == "2x2x2");
  try {
    bricks_for_count(Dims{20, 20, 20}, 64);
    FAIL("expected an InputError");
  } catch (const InputError& e) {
    CHECK(std::string(e.what()).find("use fewer processes") != std::string::npos);
  }
}

TEST_CASE("composite_states is front-to-back over: colour, transmittance, optical depth, the nearest depth, the counts") {
  const float inf = std::numeric_limits<float>::infinity();
  std::vector<float> front = {0.2f, 0.1f, 0.0f, 0.5f, 0.7f, 0.0f, inf, 0, 0.0f, 0.0f, 0.0f, 1.0f, 0.0f, 0.0f, 3.0f, 0};
  const std::vector<float> back = {0.4f, 0.2f, 0.6f, 0.25f, 1.4f, 0.0f, 9.0f, 0, 0.5f, 0.5f, 0.5f, 0.5f, 0.7f, 0.0f, 8.0f, 0};
  std::uint32_t n = 7, m = 5;
  std::memcpy(&front[7], &n, 4);
  std::memcpy(&front[15], &n, 4);
  std::vector<float> b = back;
  std::memcpy(&b[7], &m, 4);
  std::memcpy(&b[15], &m, 4);
  composite_states(front.data(), b.data(), 2);
  CHECK(front[0] == doctest::Approx(0.2 + 0.5 * 0.4));
  CHECK(front[2] == doctest::Approx(0.5 * 0.6));
  CHECK(front[3] == doctest::Approx(0.125));
  CHECK(front[4] == doctest::Approx(2.1));
  CHECK(front[6] == 9.0f);   // the front had no depth: the back's
  CHECK(front[14] == 3.0f);  // the front's depth stays
  CHECK(front[8] == 0.5f);   // T = 1 in front: the back shows whole
  std::uint32_t sum = 0;
  std::memcpy(&sum, &front[7], 4);
  CHECK(sum == 12);
}

namespace {

// A raw Marschner-Lobb field of 41 x 37 x 45 float32 voxels in `dir` and a scene over it
// with `transfer` (a JSON member, or "" for none)
std::string raw_scene(const test::TempDir& dir, const std::string& transfer, const std::string& render = "") {
  const Scene g = parse_scene(R"({"volume": {"generator": "marschner-lobb", "dims": [41, 37, 45]}})", "gen", "");
  write_volume(*g.volume, dir.file("ml.raw"));
  return dir.write("scene.json", std::string(R"({"volume": {"file": "ml.raw", "dims": [41, 37, 45], "dtype": "float32",
      "spacing": [1, 1.2, 0.9], "origin": [3, -2, 1]}, "lights": [{"type": "directional", "direction": [-1, -0.4, -0.8]}],
      "camera": {"width": 40, "height": 36}, "render": {"early_termination": 1)") + render + "}" +
                     (transfer.empty() ? "" : ", " + transfer) + "}");
}

const char* const kPoints = R"("transfer": {"points": [[0, 0, 0, 0, 0], [0.45, 0, 0, 0, 0], [0.6, 1, 0.6, 0.2, 0.3],
    [1, 1, 1, 1, 0.7]], "opacity_unit_distance": 3})";

}  // namespace

TEST_CASE("load_scene_brick reads only the brick's voxels and keeps the whole volume's geometry and defaults") {
  test::TempDir dir;
  const std::string path = raw_scene(dir, kPoints);
  const Scene whole = load_scene(path);
  std::string why;
  const Dims first{17, 0, 20}, dims{24, 37, 25};
  const std::optional<Scene> b = load_scene_brick(path, [&](const Grid& g) {
    CHECK(g.dims == whole.volume->dims());
    return std::pair<Dims, Dims>{first, dims};
  }, &why);
  REQUIRE(b);
  REQUIRE(b->brick_of);
  CHECK(b->volume->dims() == dims);
  CHECK(b->brick_of->first == first);
  CHECK(b->brick_of->whole.dims == whole.volume->dims());
  CHECK(b->geometry().box_lo() == whole.volume->box_lo());
  CHECK(b->geometry().box_hi() == whole.volume->box_hi());
  for (std::uint64_t z = 0; z < dims[2]; z += 3)
    for (std::uint64_t y = 0; y < dims[1]; y += 2)
      for (std::uint64_t x = 0; x < dims[0]; ++x)
        REQUIRE(b->volume->value(x, y, z) == whole.volume->value(x + first[0], y + first[1], z + first[2]));
  // The defaults that depend on the grid are the whole volume's
  CHECK(b->camera.eye == whole.camera.eye);
  CHECK(b->camera.center == whole.camera.center);
  CHECK(b->render.step == whole.render.step);
  CHECK(b->transfer == whole.transfer);
  // Only data-parallel frames render it
  CHECK_THROWS_WITH_AS(test::render_scalar(*b), doctest::Contains("one brick of a larger volume"), InputError);
  // Scenes it does not serve say why
  test::TempDir other;
  for (const auto& c : std::vector<std::pair<std::string, const char*>>{
           {raw_scene(other, ""), "transfer function is not given"},
           {raw_scene(other, R"("transfer": {"preset": "ct-bone"})"), "transfer function is not given"},
           {other.write("g.json", R"({"volume": {"generator": "sphere", "dims": [20, 20, 20]}, "transfer": {"points": [[0, 1, 1, 1, 0], [1, 1, 1, 1, 1]]}})"),
            "not one raw"},
           // (the default camera frames the visible content: every voxel)
           {other.write("n.json", R"({"volume": {"file": ")" + dir.file("ml.raw") + R"(", "dims": [41, 37, 45], "dtype": "float32"},
                          "transfer": {"points": [[0, 1, 1, 1, 0], [1, 1, 1, 1, 1]]}})"),
            "it gives no camera"}}) {
    INFO(c.first);
    why.clear();
    CHECK_FALSE(load_scene_brick(c.first, [](const Grid& g) { return std::pair<Dims, Dims>{Dims{0, 0, 0}, g.dims}; }, &why));
    CHECK(why.find(c.second) != std::string::npos);
  }
}

namespace {

// Voxel i of a test volume as bytes of `bytes` each in `big` or little endian order: values
// that differ from voxel to voxel (a float type gets halves)
std::string voxel_bytes(std::uint64_t count, int bytes, bool is_float, bool big) {
  std::string out;
  for (std::uint64_t i = 0; i < count; ++i) {
    const std::int64_t v = std::int64_t((i * 37) % 251) - (bytes > 1 ? 100 : 0);
    char b[8] = {};
    if (is_float && bytes == 8) {
      const double d = double(v) + 0.5;
      std::memcpy(b, &d, 8);
    } else if (is_float) {
      const float f = float(v) + 0.5f;
      std::memcpy(b, &f, 4);
    } else if (bytes == 2) {
      const std::int16_t h = std::int16_t(v);
      std::memcpy(b, &h, 2);
    } else {
      b[0] = char(std::uint8_t(v));
    }
    if (big) std::reverse(b, b + bytes);  // (this machine is little endian: CI's and the tests')
    out.append(b, std::size_t(bytes));
  }
  return out;
}

std::string nrrd_header(const std::string& type, const std::string& endian, const std::string& extra) {
  return "NRRD0004\ntype: " + type + "\ndimension: 3\nsizes: 26 22 18\nendian: " + endian + "\n" + extra;
}

// A NIfTI-1 file of 26 x 22 x 18 x `steps` int16 voxels, its sform rows `rows`, scl_slope
// and scl_inter as given
std::string nifti_bytes(const std::string& voxels, int steps, const float (&rows)[3][4], float slope, float inter) {
  std::string h(352, '\0');
  auto put = [&](std::size_t at, auto v) { std::memcpy(&h[at], &v, sizeof v); };
  put(0, std::int32_t(348));
  const std::int16_t dim[8] = {std::int16_t(steps > 1 ? 4 : 3), 26, 22, 18, std::int16_t(steps), 1, 1, 1};
  for (int i = 0; i < 8; ++i) put(40 + 2 * std::size_t(i), dim[i]);
  put(70, std::int16_t(4));
  put(72, std::int16_t(16));
  const float pixdim[4] = {1, std::abs(rows[0][0] + rows[0][1] + rows[0][2]), std::abs(rows[1][0] + rows[1][1] + rows[1][2]),
                           std::abs(rows[2][0] + rows[2][1] + rows[2][2])};
  for (int i = 0; i < 4; ++i) put(76 + 4 * std::size_t(i), pixdim[i]);
  put(108, 352.0f);
  put(112, slope);
  put(116, inter);
  put(254, std::int16_t(2));
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 4; ++c) put(280 + 16 * std::size_t(r) + 4 * std::size_t(c), rows[r][c]);
  std::memcpy(&h[344], "n+1\0", 4);
  return h + voxels;
}

// Every brick of `counts` bricks, read alone, against the whole read's voxels and grid
void check_boxes(const std::string& path, int time) {
  INFO(path);
  std::vector<std::string> warnings;
  const Volume whole = io::read_volume_file(path, &warnings, time);
  std::string why;
  const std::optional<io::VoxelSource> source = io::voxel_source(path, time, &why);
  REQUIRE_MESSAGE(source, why);
  CHECK(io::orientation(source->layout.grid.dims, source->layout.axes, source->layout.grid.origin, "").grid.dims ==
        whole.dims());
  for (int count : {1, 2, 3, 4, 8}) {
    const BrickGrid grid = bricks_for_count(whole.dims(), count);
    for (int index = 0; index < count; ++index) {
      const Brick b = grid.brick(index, whole.dims());
      const Volume box = io::read_source_box(*source, b.first, b.dims, nullptr);
      REQUIRE(box.dims() == b.dims);
      CHECK(box.type() == whole.type());
      CHECK(box.type() == source->kept);
      CHECK(box.spacing() == whole.spacing());
      CHECK(box.origin() == whole.grid().position(b.first[0], b.first[1], b.first[2]));
      for (std::uint64_t z = 0; z < b.dims[2]; ++z)
        for (std::uint64_t y = 0; y < b.dims[1]; ++y)
          for (std::uint64_t x = 0; x < b.dims[0]; ++x)
            REQUIRE(box.value(x, y, z) == whole.value(x + b.first[0], y + b.first[1], z + b.first[2]));
    }
  }
}

}  // namespace

TEST_CASE("a brick of a NRRD or NIfTI file read alone is that box of the whole read, on every orientation") {
  test::TempDir dir;
  const std::uint64_t n = 26 * 22 * 18;
  const std::string flipped = "space dimension: 3\nspace directions: (0,-2,0) (1.5,0,0) (0,0,-1)\nspace origin: (1,2,3)\n";
  // NRRD: attached raw, attached gzip with a byte skip, a data file with byte skip -1, each
  // type kind and byte order, the axes as they are, flipped and permuted
  dir.write("a.nrrd", nrrd_header("uint16", "little", "encoding: raw\n\n") + voxel_bytes(n, 2, false, false));
  dir.write("b.nrrd", nrrd_header("int16", "big", flipped + "encoding: raw\n\n") + voxel_bytes(n, 2, false, true));
  dir.write("c.nrrd", nrrd_header("double", "little", flipped + "encoding: gzip\nbyte skip: 5\n\n") +
                          test::gzip("12345" + voxel_bytes(n, 8, true, false)));
  dir.write("d.raw", "header bytes" + voxel_bytes(n, 4, true, true));
  dir.write("d.nhdr", nrrd_header("float", "big", "spacings: 0.5 1 2\nencoding: raw\nbyte skip: -1\ndata file: d.raw\n"));
  dir.write("e.nrrd", nrrd_header("uchar", "little", flipped + "encoding: gz\n\n") + test::gzip(voxel_bytes(n, 1, false, false)));
  for (const char* name : {"a.nrrd", "b.nrrd", "c.nrrd", "d.nhdr", "e.nrrd"}) check_boxes(dir.file(name), -1);
  // NIfTI: .nii and .nii.gz, scl_slope, permuted and flipped rows, a step of a series
  const float permuted[3][4] = {{-1.5f, 0, 0, 10}, {0, 0, 2, 0}, {0, 0.5f, 0, -5}};
  const float plain[3][4] = {{1, 0, 0, 0}, {0, 1, 0, 0}, {0, 0, 1, 0}};
  dir.write("f.nii", nifti_bytes(voxel_bytes(n, 2, false, false), 1, permuted, 0.5f, 10));
  dir.write("g.nii.gz", test::gzip(nifti_bytes(voxel_bytes(3 * n, 2, false, false), 3, plain, 0, 0)));
  dir.write("h.nii", nifti_bytes(voxel_bytes(3 * n, 2, false, false), 3, permuted, 1, 0));
  check_boxes(dir.file("f.nii"), -1);
  for (int t : {0, 1, 2}) {
    check_boxes(dir.file("g.nii.gz"), t);
    check_boxes(dir.file("h.nii"), t);
  }

  // A scene over a NRRD reads only its brick
  const std::string scene = dir.write("s.json", R"({"volume": {"file": "b.nrrd"}, "transfer": {"points": [[-100, 0, 0, 0, 0], [150, 1, 1, 1, 1]]},
      "camera": {"width": 16, "height": 12}})");
  std::string why;
  const Dims first{2, 3, 1}, dims{5, 4, 6};
  const std::optional<Scene> b = load_scene_brick(scene, [&](const Grid&) { return std::pair<Dims, Dims>{first, dims}; }, &why);
  REQUIRE_MESSAGE(b, why);
  const Scene whole = load_scene(scene);
  CHECK(b->volume->dims() == dims);
  CHECK(b->brick_of->whole.dims == whole.volume->dims());
  CHECK(b->geometry().box_lo() == whole.volume->box_lo());
  CHECK(b->geometry().box_hi() == whole.volume->box_hi());
  CHECK(b->volume->value(1, 2, 3) == whole.volume->value(first[0] + 1, first[1] + 2, first[2] + 3));
  CHECK(b->camera.eye == whole.camera.eye);
  CHECK(std::find(b->inputs.begin(), b->inputs.end(), dir.file("b.nrrd")) != b->inputs.end());
}

TEST_CASE("a box of a DICOM series, decoded from only its slices, is that box of the whole read") {
  // tests/data/dicom (make_fixtures.sh): axial, flipped, coronal and sagittal series; int16,
  // uint16, 12 bits with a slope, uint8 of odd length, RLE and lossless JPEG
  const std::string data = std::string(VOLCAST_SOURCE_DIR) + "/tests/data/dicom/";
  for (const char* name : {"ct_int16", "flipped", "coronal", "sagittal", "mr_uint16_reversed", "be_uint12_slope",
                           "uint8_odd", "rle", "jpeg_lossless"}) {
    INFO(std::string(name));
    const Volume whole = io::read_volume_file(data + name, nullptr);
    std::string why;
    const std::optional<io::BoxSource> source = io::box_source(data + name, -1, &why);
    REQUIRE_MESSAGE(source, why);
    CHECK(source->grid.dims == whole.dims());
    CHECK(source->grid.spacing == whole.spacing());
    CHECK(source->grid.origin == whole.origin());
    CHECK(source->files.size() >= 2);  // (the slices: an output must not replace one)
    const Dims& n = whole.dims();
    // Every box with its corners on the grid's first, middle and last voxels
    for (std::uint64_t x0 = 0; x0 < n[0]; x0 += std::max<std::uint64_t>(1, n[0] / 2))
      for (std::uint64_t y0 = 0; y0 < n[1]; y0 += std::max<std::uint64_t>(1, n[1] / 2))
        for (std::uint64_t z0 = 0; z0 < n[2]; z0 += std::max<std::uint64_t>(1, n[2] / 2)) {
          const Dims first{x0, y0, z0}, dims{n[0] - x0, n[1] - y0, std::min<std::uint64_t>(2, n[2] - z0)};
          const Volume box = source->read(first, dims, nullptr);
          REQUIRE(box.dims() == dims);
          CHECK(box.type() == source->kept);
          CHECK(box.origin() == whole.grid().position(x0, y0, z0));
          for (std::uint64_t z = 0; z < dims[2]; ++z)
            for (std::uint64_t y = 0; y < dims[1]; ++y)
              for (std::uint64_t x = 0; x < dims[0]; ++x)
                REQUIRE(box.value(x, y, z) == whole.value(x + x0, y + y0, z + z0));
        }
  }
}

TEST_CASE("a box of a bad DICOM series fails with the whole read's error") {
  // Every bad fixture (tests/data/dicom/bad): the headers' errors when the source is made, the
  // pixels' when a box crossing the slice is read; the same message as the whole read
  const std::string bad = std::string(VOLCAST_SOURCE_DIR) + "/tests/data/dicom/bad/";
  auto error = [](const std::function<void()>& f) {
    try {
      f();
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  int cases = 0;
  for (const auto& entry : std::filesystem::directory_iterator(bad)) {
    if (!entry.is_directory()) continue;
    const std::string dir = entry.path().string();
    INFO(dir);
    const std::string whole = error([&] { io::read_volume_file(dir, nullptr); });
    const std::string box = error([&] {
      std::string why;
      const std::optional<io::BoxSource> s = io::box_source(dir, -1, &why);
      REQUIRE_MESSAGE(s, why);
      s->read(Dims{0, 0, 0}, s->grid.dims, nullptr);
    });
    CHECK(whole != "no error");
    CHECK(box == whole);
    ++cases;
  }
  CHECK(cases >= 25);
}

TEST_CASE("a brick read of a bad NRRD or NIfTI file fails as the whole read does, or says why it reads whole") {
  test::TempDir dir;
  const std::uint64_t n = 26 * 22 * 18;
  const Dims first{0, 0, 0}, dims{4, 4, 4};
  auto box_error = [&](const std::string& name, int time = -1) {
    std::string why;
    const std::optional<io::VoxelSource> source = io::voxel_source(dir.file(name), time, &why);
    REQUIRE_MESSAGE(source, why);
    try {
      io::read_source_box(*source, first, dims, nullptr);
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    FAIL("no error for " << name);
    return std::string();
  };
  // A raw file a byte short, or a byte long
  std::string voxels = voxel_bytes(n, 2, false, false);
  dir.write("short.nrrd", nrrd_header("short", "little", "encoding: raw\n\n") + voxels.substr(1));
  dir.write("long.nii", nifti_bytes(voxels + "x", 1, {{1, 0, 0, 0}, {0, 1, 0, 0}, {0, 0, 1, 0}}, 0, 0));
  CHECK(box_error("short.nrrd").find("header declares") != std::string::npos);
  CHECK(box_error("long.nii").find("header declares") != std::string::npos);
  // gzip data that decode short, or long, of the voxels
  dir.write("gz-short.nrrd", nrrd_header("short", "little", "encoding: gzip\n\n") + test::gzip(voxels.substr(2)));
  dir.write("gz-long.nrrd", nrrd_header("short", "little", "encoding: gzip\n\n") + test::gzip(voxels + "xy"));
  CHECK(box_error("gz-short.nrrd").find("decode to") != std::string::npos);
  CHECK(box_error("gz-long.nrrd").find("decode to more") != std::string::npos);
  CHECK_THROWS_AS(io::read_volume_file(dir.file("gz-long.nrrd"), nullptr), InputError);
  // A NaN inside the box: an error naming its byte offset (voxel (1, 2, 3) of the file)
  std::string floats = voxel_bytes(n, 4, true, false);
  const std::uint64_t nan_voxel = (3 * 22 + 2) * 26 + 1;
  const float nan = std::numeric_limits<float>::quiet_NaN();
  std::memcpy(&floats[nan_voxel * 4], &nan, 4);
  const std::string header = nrrd_header("float", "little", "encoding: raw\n\n");
  dir.write("nan.nrrd", header + floats);
  const std::string e = box_error("nan.nrrd");
  CHECK(e.find("non-finite value at byte offset " + std::to_string(header.size() + nan_voxel * 4)) != std::string::npos);
  // Files a brick cannot be read from alone say why (the whole read then applies)
  dir.write("skip.nrrd", nrrd_header("short", "little", "encoding: raw\nline skip: 1\n\n") + "line\n" + voxels);
  dir.write("m.mha", "ObjectType = Image\nNDims = 3\nDimSize = 13 11 9\nElementType = MET_SHORT\nElementDataFile = LOCAL\n" + voxels);
  for (const auto& c : std::vector<std::pair<std::string, std::string>>{{"skip.nrrd", "line skip"}, {"m.mha", "read whole"}}) {
    std::string why;
    CHECK_FALSE(io::voxel_source(dir.file(c.first), -1, &why));
    CHECK(why.find(c.second) != std::string::npos);
  }
  // A time step past the last: the whole read's error
  dir.write("series.nii", nifti_bytes(voxel_bytes(2 * n, 2, false, false), 2, {{1, 0, 0, 0}, {0, 1, 0, 0}, {0, 0, 1, 0}}, 0, 0));
  std::string why;
  CHECK_THROWS_WITH_AS(io::voxel_source(dir.file("series.nii"), 2, &why), doctest::Contains("past the last"), InputError);
}

#ifdef VOLCAST_WITH_OPENCL
TEST_CASE("bricks each read alone, marched and composited in the order are the whole frame") {
  test::TempDir dir;
  for (const char* render : {R"(, "gradients": "on-the-fly")", R"(, "storage": "half", "shading": false)"}) {
    const std::string path = raw_scene(dir, kPoints, render);
    const Scene whole = load_scene(path);
    for (const DeviceInfo& d : test::devices_under_test()) {
      OpenClOptions o;
      o.device = std::to_string(d.index);
      o.packets = 0;
      const RenderResult reference = make_opencl_renderer(o)->render(whole);
      const BrickGrid grid = bricks_for_count(whole.volume->dims(), 4);
      BrickMarcher marcher(o);
      std::vector<float> composited;
      for (int index : brick_order(grid, whole.volume->grid(), whole.camera)) {
        std::string why;
        std::optional<Scene> b = load_scene_brick(path, [&](const Grid& g) {
          const Brick x = grid.brick(index, g.dims);
          return std::pair<Dims, Dims>{x.first, x.dims};
        }, &why);
        REQUIRE(b);
        // The ranges and the gradient threshold the ranks agree: the whole volume's
        auto of = std::make_shared<BrickOf>(*b->brick_of);
        of->value_range = whole.volume->range();
        of->sample_range = sampled_volume(whole.volume, whole.render, false)->range();
        b->brick_of = of;
        b->render.gradient_threshold = whole.gradient_threshold();
        RenderStats stats;
        std::vector<float> state = marcher.march(*b, grid, index, stats);
        if (composited.empty()) composited = std::move(state);
        else composite_states(composited.data(), state.data(), composited.size() / kBrickStateFloats);
      }
      INFO(d.label(), ": ", std::string(render));
      CHECK(diff_images(marcher.finish(whole, composited).image, reference.image).max_abs <= 1e-5);
    }
  }
}

TEST_CASE("bricks marched apart and composited in the order are the whole frame (the data-parallel path without MPI)") {
  for (const DeviceInfo& d : test::devices_under_test()) {
    OpenClOptions o;
    o.device = std::to_string(d.index);
    o.packets = 0;
    for (const char* camera : {R"("width": 40, "height": 36)", R"("width": 40, "height": 36, "projection": "orthographic")",
                               R"("width": 40, "height": 36, "eye": [17, 22, 25], "center": [40, 0, 3], "fov_y": 80)"}) {
      Scene s = parse_scene(std::string(R"({"volume": {"generator": "marschner-lobb", "dims": [41, 41, 41]},
          "lights": [{"type": "directional", "direction": [-1, -0.4, -0.8]}],
          "render": {"step": 0.7, "early_termination": 1, "background": [0.1, 0.1, 0.2]}, "camera": {)") + camera + "}}",
                            "parts", "");
      const RenderResult whole = make_opencl_renderer(o)->render(s);
      for (int count : {1, 2, 3, 4}) {
        INFO(d.label(), ", ", std::string(camera), ": ", count, " bricks");
        const BrickGrid grid = bricks_for_count(s.volume->dims(), count);
        const std::vector<int> order = brick_order(grid, s.volume->grid(), s.camera);
        BrickMarcher marcher(o);
        std::vector<float> composited;
        for (int index : order) {
          RenderStats stats;
          std::vector<float> state = marcher.march(s, grid, index, stats);
          if (composited.empty()) composited = std::move(state);
          else composite_states(composited.data(), state.data(), composited.size() / kBrickStateFloats);
        }
        const RenderResult r = marcher.finish(s, composited);
        const ImageDiff diff = diff_images(r.image, whole.image);
        CHECK(diff.max_abs <= 1e-5);
        // The depth is the nearest brick's own (where its T alone reaches 1/2): never nearer
        // than the whole frame's, and none where the whole frame has none
        std::size_t nearer = 0, extra = 0, same = 0, finite = 0;
        for (std::size_t i = 0; i < r.image.depth().size(); ++i) {
          const float z = r.image.depth()[i], w = whole.image.depth()[i];
          nearer += z < w - 1e-3f;
          extra += std::isinf(w) && !std::isinf(z);
          same += z == w || std::abs(z - w) <= 1e-3f;
          finite += !std::isinf(w);
        }
        CHECK(nearer == 0);
        CHECK(extra == 0);
        CHECK(finite > 100);
        if (count == 1) CHECK(same == r.image.depth().size());
      }
    }
  }
}

TEST_CASE("a frame rendered brick by brick is the whole frame's, bit for bit, on every device") {
  const char* const ml = R"("volume": {"generator": "marschner-lobb", "dims": [41, 41, 41]},
      "transfer": {"points": [[0, 0, 0, 0, 0], [0.45, 0, 0, 0, 0], [0.6, 1, 0.6, 0.2, 0.3], [1, 1, 1, 1, 0.7]],
                   "opacity_unit_distance": 3})";
  const char* const light = R"("lights": [{"type": "directional", "direction": [-1, -0.4, -0.8]}])";
  struct Case {
    const char* name;
    std::string json;
    std::uint64_t bytes_per_voxel;  // on the device: 2x2x2 bricks of 24^3 voxels fit 24^3 times this
  };
  const std::string m = ml;
  const std::string unlit = std::string(ml) + R"(, "lights": [])";  // (no headlight: as the cases were written)
  const std::vector<Case> cases = {
      {"trilinear, table, perspective", "{" + unlit + R"(, "camera": {"width": 40, "height": 36}, "render": {"step": 0.7}})", 4},
      {"orthographic", "{" + unlit + R"(, "camera": {"width": 40, "height": 36, "projection": "orthographic"}, "render": {"step": 0.7}})", 4},
      {"the camera inside the volume",
       "{" + unlit + R"(, "camera": {"width": 40, "height": 36, "eye": [17, 22, 25], "center": [40, 0, 3], "fov_y": 80}, "render": {"step": 0.5}})", 4},
      {"nearest, exact transfer, jittered, optical depth",
       "{" + unlit + R"(, "camera": {"width": 32, "height": 30}, "render": {"step": 0.6, "interpolation": "nearest",
         "transfer_table": 0, "quadrature": "jittered", "seed": 5, "accumulation": "optical-depth"}})", 4},
      {"catmull-rom, shaded", "{" + m + ", " + light + R"(, "camera": {"width": 32, "height": 30}, "render": {"step": 0.8, "interpolation": "catmull-rom"}})", 4},
      {"bspline", "{" + unlit + R"(, "camera": {"width": 32, "height": 30}, "render": {"step": 0.8, "interpolation": "bspline"}})", 4},
      {"shaded, on-the-fly gradients",
       "{" + m + ", " + light + R"(, "camera": {"width": 40, "height": 36}, "render": {"step": 0.7, "gradients": "on-the-fly"}})", 4},
      {"shaded, precomputed gradients, early termination",
       "{" + m + ", " + light + R"(, "camera": {"width": 40, "height": 36}, "render": {"step": 0.7, "gradients": "precomputed", "early_termination": 0.9}})", 12},
      {"half storage, background, clip plane and a cut-away crop",
       "{" + unlit + R"(, "camera": {"width": 40, "height": 36}, "render": {"step": 0.7, "storage": "half", "background": [0.1, 0.2, 0.3],
         "clip_planes": [{"point": [20, 20, 20], "normal": [0.3, 1, 0.2]}], "crop": {"min": [5, 5, 5], "max": [22, 30, 19], "invert": true}}})", 2},
      {"pre-weighted classification", "{" + unlit + R"(, "camera": {"width": 32, "height": 30}, "render": {"step": 0.7, "classification": "pre-weighted"}})", 4},
      {"label map, shaded", R"({"volume": {"generator": "paper", "dims": [41, 41, 41]}, )" + std::string(light) +
                                R"(, "camera": {"width": 40, "height": 36}, "render": {"step": 0.6, "gradients": "on-the-fly"}})", 1},
  };
  for (const DeviceInfo& d : test::devices_under_test()) {
    OpenClOptions o;
    o.device = std::to_string(d.index);
    o.packets = 0;  // (the bricked frame runs one ray per work-item: so does the whole one here)
    auto whole_renderer = make_opencl_renderer(o), bricked_renderer = make_opencl_renderer(o);
    for (const Case& c : cases) {
      INFO(d.label(), ": ", std::string(c.name));
      Scene s = parse_scene(c.json, "bricks", "");
      const RenderResult whole = whole_renderer->render(s);
      CHECK(whole.stats.bricks.empty());
      s.render.max_device_bytes = 24 * 24 * 24 * c.bytes_per_voxel;
      const RenderResult bricked = bricked_renderer->render(s);
      CHECK(bricked.stats.bricks == "2x2x2");
      CHECK(bricked.image.metadata.strings.at("bricks") == "2x2x2");
      CHECK(bricked.image.rgba() == whole.image.rgba());
      CHECK(bricked.image.depth() == whole.image.depth());
      INFO("max abs ", diff_images(bricked.image, whole.image).max_abs);
      // Something was drawn, and the bricks were sent one by one
      CHECK(*std::max_element(whole.image.rgba().begin(), whole.image.rgba().end()) > 0.05f);
      CHECK(bricked.stats.upload_bytes > 0);
      // The same renderer renders the whole volume again when the cap is lifted
      s.render.max_device_bytes = 0;
      CHECK(bricked_renderer->render(s).image.rgba() == whole.image.rgba());
    }
  }
}

TEST_CASE("bricks within the oracle's limits, with the default packet kernel for the whole frame") {
  for (const DeviceInfo& d : test::devices_under_test()) {
    OpenClOptions o;
    o.device = std::to_string(d.index);
    Scene s = parse_scene(R"({"volume": {"generator": "marschner-lobb", "dims": [41, 41, 41]}, "lights": [],
        "camera": {"width": 40, "height": 36}, "render": {"step": 0.7}})", "bricks", "");
    const RenderResult oracle = test::render_scalar(s);
    const RenderResult whole = make_opencl_renderer(o)->render(s);
    s.render.max_device_bytes = 30000;
    const RenderResult bricked = make_opencl_renderer(o)->render(s);
    INFO(d.label(), ": ", bricked.stats.bricks);
    CHECK(bricked.stats.bricks.size() >= 5);  // (more than 8 bricks: "4x2x2" or so)
    const ImageDiff to_whole = diff_images(bricked.image, whole.image), to_oracle = diff_images(bricked.image, oracle.image);
    CHECK(to_whole.max_abs <= 1e-5);
    CHECK(to_oracle.max_abs <= diff_images(whole.image, oracle.image).max_abs + 1e-5);
  }
}

TEST_CASE("automatic gradients that do not fit the device go on the fly before the volume goes into bricks") {
  for (const DeviceInfo& d : test::devices_under_test()) {
    OpenClOptions o;
    o.device = std::to_string(d.index);
    Scene s = parse_scene(R"({"volume": {"generator": "marschner-lobb", "dims": [41, 41, 41]},
        "lights": [{"type": "directional", "direction": [-1, -0.4, -0.8]}],
        "camera": {"width": 32, "height": 30}, "render": {"step": 0.8}})", "bricks", "");
    // 41^3 float32 voxels take 275684 bytes, with precomputed gradients 3 times that
    s.render.max_device_bytes = 41 * 41 * 41 * 4;
    const RenderResult fitted = make_opencl_renderer(o)->render(s);
    CHECK(fitted.stats.bricks.empty());
    s.render.gradients = Gradients::on_the_fly;
    CHECK(make_opencl_renderer(o)->render(s).image.rgba() == fitted.image.rgba());
    // Asked for, precomputed gradients are kept and the volume goes into bricks
    s.render.gradients = Gradients::precomputed;
    CHECK_FALSE(make_opencl_renderer(o)->render(s).stats.bricks.empty());
  }
}

TEST_CASE("scenes bricks do not serve are refused with the reason, naming the limit") {
  const std::vector<std::pair<const char*, const char*>> cases = {
      {R"("render": {"mode": "isosurface", "iso_value": 0.5})", "render.max_depth: an isosurface through bricks"},
      {R"("lights": [{"type": "directional", "direction": [0, 0, -1]}], "render": {"shadows": true})", "render.shadows: shadow rays with bricks"},
  };
  for (const DeviceInfo& d : test::devices_under_test()) {
    OpenClOptions o;
    o.device = std::to_string(d.index);
    auto r = make_opencl_renderer(o);
    for (const auto& c : cases) {
      const std::string json = c.first, why = c.second;
      INFO(json);
      Scene s = parse_scene(std::string(R"({"volume": {"generator": "marschner-lobb", "dims": [41, 41, 41]},
          "camera": {"width": 16, "height": 16}, )") + json + "}", "bricks", "");
      CHECK_NOTHROW(r->render(s));
      s.render.max_device_bytes = 60000;
      try {
        r->render(s);
        FAIL("expected an error");
      } catch (const Error& e) {
        const std::string m = e.what();
        CHECK(m.find(why) != std::string::npos);
        CHECK(m.find("render.max_device_bytes") != std::string::npos);
        CHECK(m.find("docs/model.md section 15") != std::string::npos);
      }
    }
  }
}
#endif

}  // TEST_SUITE
