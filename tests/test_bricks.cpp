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
#include "support/bricks_apart.h"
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

#ifdef VOLCAST_WITH_OPENCL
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
        const RenderResult r = test::marched_apart(o, s, count);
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
      {R"("lights": [{"type": "directional", "direction": [0, 0, -1]}], "render": {"shadows": true})", "render.shadows: shadow rays with device bricks"},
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
