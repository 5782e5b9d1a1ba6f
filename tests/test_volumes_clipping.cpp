// Several volumes cut by clip planes and the crop box (docs/model.md sections 3 and 14): two
// overlapping homogeneous boxes keep a closed form for what the cuts leave, for any step; a
// clip that removes one volume leaves the image of the other alone; a crop box that keeps
// nothing leaves the background; and every device matches the oracle on a clipped image.
#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "support/backends.h"
#include "volcast/scene.h"

using namespace volcast;

TEST_SUITE("volumes clipping") {

namespace {

// A: [0, 8]^3 red, a = 0.1 per unit 1; B: [4, 12] x [0, 8]^2 blue, a = 0.2 per unit 2; one
// pixel seen along -x through y = z = 4 from x = 40
Scene two_boxes(double step) {
  Scene s = parse_scene(R"({"volumes": [
      {"volume": {"generator": "constant", "dims": [9, 9, 9], "value": 1},
       "transfer": {"points": [[0, 1, 0, 0, 0.1]]}},
      {"volume": {"generator": "constant", "dims": [9, 9, 9], "value": 1, "origin": [4, 0, 0]},
       "transfer": {"points": [[0, 0, 0, 1, 0.2]], "opacity_unit_distance": 2}}],
    "camera": {"eye": [40, 4, 4], "center": [4, 4, 4], "up": [0, 0, 1], "projection": "orthographic",
               "view_height": 0.01, "width": 1, "height": 1},
    "render": {"early_termination": 1.0}})",
                        "s.json", "");
  s.render.step = step;
  return s;
}

// A stretch of the ray in front-to-back order: its length and which boxes cover it
struct Stretch {
  double length;
  bool a, b;
};

// The pixel (red, blue, alpha) of stretches composited front to back: each a homogeneous
// medium of extinction w_a + w_b, colour mixed by extinction (model 14), exact for any step
std::vector<double> composite(const std::vector<Stretch>& stretches) {
  const double wa = -std::log(0.9), wb = -std::log(0.8) / 2;
  double T = 1, red = 0, blue = 0;
  for (const Stretch& s : stretches) {
    const double w = (s.a ? wa : 0) + (s.b ? wb : 0);
    const double alpha = 1 - std::exp(-w * s.length);
    red += T * alpha * (s.a ? wa : 0) / w;
    blue += T * alpha * (s.b ? wb : 0) / w;
    T *= 1 - alpha;
  }
  return {red, blue, 1 - T};
}

void check_pixel(const test::Backend& b, const Scene& s, const std::vector<Stretch>& stretches) {
  const std::vector<double> want = composite(stretches);
  const double tol = b.is_float() ? 2e-5 : 3e-7;
  const Image img = b.render(s).image;
  CHECK(img.pixel(0, 0)[0] == doctest::Approx(want[0]).epsilon(tol));
  CHECK(img.pixel(0, 0)[2] == doctest::Approx(want[1]).epsilon(tol));
  CHECK(img.pixel(0, 0)[3] == doctest::Approx(want[2]).epsilon(tol));
}

ClipPlane plane(Vec3d point, Vec3d normal) {
  ClipPlane p;
  p.point = point;
  p.normal = normal;
  return p;
}

CropBox crop(Vec3d min, Vec3d max, bool invert) {
  CropBox c;
  c.min = min;
  c.max = max;
  c.invert = invert;
  return c;
}

}  // namespace

TEST_CASE("a clip plane and the crop box cut both boxes' chords alike: the stretches left, exactly for any step") {
  for (double step : {0.7, 1.0, 0.3}) {
    for (const test::Backend& b : test::backends()) {
      INFO("step ", step, ", backend ", b.name);
      // x <= 6 kept: both over x in [4, 6], A alone over [0, 4]
      Scene s = two_boxes(step);
      s.render.clip_planes = {plane({6, 4, 4}, {-1, 0, 0})};
      check_pixel(b, s, {{2, true, true}, {4, true, false}});
      // x >= 7 kept as well (a second plane): [7, 6] is empty, nothing is left
      s.render.clip_planes.push_back(plane({7, 0, 0}, {1, 0, 0}));
      check_pixel(b, s, {});
      // The crop box keeps x in [2, 10]: B alone [8, 10], both [4, 8], A alone [2, 4]
      s = two_boxes(step);
      s.render.crop = crop({2, -1, -1}, {10, 9, 9}, false);
      check_pixel(b, s, {{2, false, true}, {4, true, true}, {2, true, false}});
      // Cut away, x in (5, 7) goes: B alone [8, 12], both [7, 8] and [4, 5], A alone [0, 4]
      s.render.crop = crop({5, -1, -1}, {7, 9, 9}, true);
      check_pixel(b, s, {{4, false, true}, {1, true, true}, {1, true, true}, {4, true, false}});
      // An oblique plane through (6, 4, 4) keeping x <= 6 cuts the ray where it does alone
      s = two_boxes(step);
      s.render.clip_planes = {plane({6, 4, 4}, {-1, 0.5, -0.3})};
      check_pixel(b, s, {{2, true, true}, {4, true, false}});
    }
  }
}

TEST_CASE("a clip plane that removes one of two volumes leaves the image of the other alone") {
  // The Marschner-Lobb signal on [0, 32]^3, and a gaussian blob on [40, 60] x [0, 20]^2 that the
  // plane x <= 36 removes whole: the other's chords and segments are those it has alone
  const std::string ml = R"({"generator": "marschner-lobb", "dims": [33, 33, 33]})";
  const std::string tf =
      R"({"points": [[0, 0, 0, 0, 0], [0.5, 1, 0.6, 0.2, 0.3], [1, 1, 1, 1, 0.6]], "opacity_unit_distance": 4})";
  const std::string rest = R"("lights": [{"type": "directional", "direction": [-1, -0.5, -0.7]}],
    "camera": {"eye": [70, 50, 60], "center": [16, 16, 16], "up": [0, 0, 1], "width": 24, "height": 24},
    "render": {"step": 0.6, "gradients": "on-the-fly", "transfer_table": 0, "shadows": true}})";
  const Scene alone = parse_scene(R"({"volume": )" + ml + R"(, "transfer": )" + tf + ", " + rest, "s.json", "");
  Scene both = parse_scene(R"({"volumes": [{"volume": )" + ml + R"(, "transfer": )" + tf +
                               R"(}, {"volume": {"generator": "gaussian", "dims": [21, 21, 21], "origin": [40, 0, 0]},
                                      "transfer": {"points": [[0, 0, 0, 0, 0], [1, 0.2, 0.4, 1, 0.8]]}}], )" +
                               rest,
                           "s.json", "");
  both.render.clip_planes = {plane({36, 0, 0}, {-1, 0, 0})};
  const Image truth = test::backends()[0].render(alone).image;
  for (const test::Backend& b : test::backends()) {
    INFO("backend ", b.name);
    const ImageDiff d = diff_images(b.render(both).image, truth);
    CHECK(d.max_abs < (b.is_float() ? 5e-5 : 1e-6));
  }
}

TEST_CASE("a crop box that keeps nothing of any volume leaves the background") {
  Scene s = two_boxes(0.7);
  s.camera.view_height = 10;
  s.camera.width = s.camera.height = 6;
  s.render.background = Vec3d{0.1, 0.2, 0.3};
  s.render.crop = crop({20, 20, 20}, {21, 21, 21}, false);
  for (const test::Backend& b : test::backends()) {
    INFO("backend ", b.name);
    const Image img = b.render(s).image;
    for (int y = 0; y < 6; ++y)
      for (int x = 0; x < 6; ++x) {
        CHECK(img.pixel(x, y)[0] == doctest::Approx(0.1));
        CHECK(img.pixel(x, y)[2] == doctest::Approx(0.3));
        CHECK(img.pixel(x, y)[3] == 1);
        CHECK(std::isinf(img.depth(x, y)));
      }
  }
}

TEST_CASE("clipped several volumes: every device matches the oracle, a plane and a cut-away crop box, shaded") {
  Scene s = parse_scene(R"({"volumes": [
      {"volume": {"generator": "marschner-lobb", "dims": [41, 41, 41]},
       "transfer": {"points": [[0, 0, 0, 0, 0], [0.5, 1, 0.6, 0.2, 0.3], [1, 1, 1, 1, 0.6]], "opacity_unit_distance": 4}},
      {"volume": {"generator": "gaussian", "dims": [21, 21, 21], "spacing": [1.5, 1.5, 1.5], "origin": [15, 8, 10]},
       "transfer": {"points": [[0, 0, 0, 0, 0], [0.4, 0.2, 0.5, 1, 0.05], [1, 0.2, 0.5, 1, 0.3]]}}],
    "lights": [{"type": "directional", "direction": [-1, -0.5, -0.7]}],
    "camera": {"width": 32, "height": 32},
    "render": {"step": 0.7, "clip_planes": [{"point": [20, 20, 20], "normal": [0.3, -1, 0.2]}],
               "crop": {"min": [10, 12, 14], "max": [30, 44, 34], "invert": true}}})",
                        "s.json", "");
  const Image oracle = test::backends()[0].render(s).image;
  for (const test::Backend& b : test::backends()) {
    INFO("backend ", b.name);
    const ImageDiff d = diff_images(b.render(s).image, oracle);
    CHECK(d.max_abs <= 1.5e-4);  // (16x the 9.0e-6 measured on PoCL pthread and basic, both drivers)
  }
}

}  // TEST_SUITE
