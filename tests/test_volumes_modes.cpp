// Several volumes projected (mip, minip, average), as isosurfaces, sampled left or jittered,
// and filtered by Catmull-Rom or the B-spline (docs/model.md sections 4, 9 and 14): a volume
// beside a transparent one gives the image it gives alone, for every mode, quadrature and
// filter; two homogeneous boxes' projection is the more opaque box's classified colour,
// whatever their values; of two ramps' surfaces the nearer is hit; two homogeneous boxes
// composite exactly at any quadrature; and every device matches the oracle on a shaded,
// clipped image of each.
#include <doctest/doctest.h>

#include <cmath>
#include <string>
#include <vector>

#include "support/backends.h"
#include "volcast/scene.h"

using namespace volcast;

TEST_SUITE("volumes modes") {

namespace {

// The Marschner-Lobb signal on [0, 24]^3, its control points, and what the scene sets besides
const std::string kSignal = R"({"generator": "marschner-lobb", "dims": [25, 25, 25]})";
const std::string kPoints =
    R"({"points": [[0, 0, 0, 0, 0], [0.5, 1, 0.6, 0.2, 0.3], [1, 1, 1, 1, 0.6]], "opacity_unit_distance": 4})";

std::string rest(const std::string& render) {
  return R"("lights": [{"type": "directional", "direction": [-1, -0.5, -0.7]}],
    "camera": {"eye": [60, 45, 50], "center": [12, 12, 12], "up": [0, 0, 1], "width": 16, "height": 16},
    "render": {"step": 0.6, "gradients": "on-the-fly", "transfer_table": 0,
               "clip_planes": [{"point": [12, 12, 12], "normal": [0.2, -1, 0.3]}], )" +
         render + "}}";
}

// The signal alone, and beside a constant 0 over the same box whose function is transparent
// everywhere and which never reaches an iso value above 0 (first, so positions are centred on
// the same box)
Scene alone(const std::string& render) {
  return parse_scene(R"({"volume": )" + kSignal + R"(, "transfer": )" + kPoints + ", " + rest(render), "s.json", "");
}
Scene beside_transparent(const std::string& render) {
  return parse_scene(R"({"volumes": [{"volume": )" + kSignal + R"(, "transfer": )" + kPoints +
                         R"(}, {"volume": {"generator": "constant", "dims": [13, 13, 13], "spacing": [2, 2, 2], "value": 0},
                                "transfer": {"points": [[0, 1, 1, 1, 0], [1, 0, 1, 0, 0]]}}], )" +
                         rest(render),
                     "s.json", "");
}

// Two homogeneous boxes, both [0, 8]^3: A of value 10, red at opacity aA; B of value 200,
// blue at opacity aB; one pixel seen along -x through the middle
Scene two_constant_boxes(double a_a, double a_b, const char* mode) {
  const std::string text = R"({"volumes": [
      {"volume": {"generator": "constant", "dims": [9, 9, 9], "value": 10},
       "transfer": {"points": [[0, 1, 0, 0, )" + std::to_string(a_a) + R"(]]}},
      {"volume": {"generator": "constant", "dims": [9, 9, 9], "value": 200},
       "transfer": {"points": [[0, 0, 0, 1, )" + std::to_string(a_b) + R"(]]}}],
    "camera": {"eye": [40, 4, 4], "center": [4, 4, 4], "up": [0, 0, 1], "projection": "orthographic",
               "view_height": 0.01, "width": 1, "height": 1},
    "render": {"mode": ")" + std::string(mode) + R"(", "step": 0.7}})";
  return parse_scene(text, "s.json", "");
}

}  // namespace

TEST_CASE("a volume beside a transparent one gives its image alone: every mode, quadrature and filter") {
  // The transparent volume's projections classify to a = 0, so the signal's win every pixel
  // (the first on ties where both are 0); composited, it adds no extinction; it has no
  // surface, so the signal's is the nearest, and shadow rays find no other. Its samples,
  // chords and pieces are the ones it has alone, so the double oracle gives the same image up
  // to rounding, and float renderers within their own rounding of it
  const std::vector<std::string> renders = {
      R"("mode": "mip")", R"("mode": "minip")", R"("mode": "average")",
      R"("mode": "mip", "interpolation": "catmull-rom")", R"("mode": "average", "interpolation": "bspline")",
      R"("mode": "minip", "interpolation": "nearest")", R"("quadrature": "left")",
      R"("quadrature": "jittered", "seed": 7)", R"("interpolation": "catmull-rom")",
      R"("interpolation": "bspline", "quadrature": "jittered")", R"("mode": "isosurface", "iso_value": 0.45)",
      R"("mode": "isosurface", "iso_value": 0.6, "interpolation": "catmull-rom", "shadows": true)"};
  for (const std::string& r : renders) {
    const Image truth = test::backends()[0].render(alone(r)).image;
    const Scene both = beside_transparent(r);
    for (const test::Backend& b : test::backends()) {
      INFO("backend ", b.name, ": ", r);
      const ImageDiff d = diff_images(b.render(both).image, truth);
      CHECK(d.max_abs < (b.is_float() ? 2e-4 : 1e-9));
    }
  }
}

TEST_CASE("two boxes project as the more opaque one's classified colour, whatever their values") {
  // A (value 10, a = 0.6 red) and B (value 200, a = 0.3 blue) over the same box: each is
  // constant, so its mip, minip and average are its value and classify to its own colour; the
  // pixel is (a c, a) of the more opaque: A's red at 0.6, though B's value is larger. With B
  // at 0.8 the pixel is B's blue at 0.8; at equal opacities the first volume, A, is shown
  for (const char* mode : {"mip", "minip", "average"})
    for (const test::Backend& b : test::backends()) {
      INFO("backend ", b.name, ": ", std::string(mode));
      const double tol = 1e-6;  // (the image holds float)
      Image img = b.render(two_constant_boxes(0.6, 0.3, mode)).image;
      CHECK(img.pixel(0, 0)[0] == doctest::Approx(0.6).epsilon(tol));
      CHECK(img.pixel(0, 0)[2] == doctest::Approx(0).epsilon(tol));
      CHECK(img.pixel(0, 0)[3] == doctest::Approx(0.6).epsilon(tol));
      img = b.render(two_constant_boxes(0.6, 0.8, mode)).image;
      CHECK(img.pixel(0, 0)[0] == doctest::Approx(0).epsilon(tol));
      CHECK(img.pixel(0, 0)[2] == doctest::Approx(0.8).epsilon(tol));
      CHECK(img.pixel(0, 0)[3] == doctest::Approx(0.8).epsilon(tol));
      img = b.render(two_constant_boxes(0.5, 0.5, mode)).image;
      CHECK(img.pixel(0, 0)[0] == doctest::Approx(0.5).epsilon(tol));
      CHECK(img.pixel(0, 0)[2] == doctest::Approx(0).epsilon(tol));
      // The depth is A's: for mip and minip its entry (the first of its equal values, x = 8
      // seen from x = 40: 32), for average its chord's midpoint (36)
      CHECK(img.depth(0, 0) == doctest::Approx(std::string(mode) == "average" ? 36 : 32).epsilon(tol));
    }
}

TEST_CASE("of two ramps' isosurfaces the ray takes the nearer, coloured and placed by its volume") {
  // Both on [0, 8]^3, seen along -x from x = 40 through y = z = 4; iso 3. A = x (red) crosses at
  // x = 3, t = 37; B = 2 x - 8 (blue) at x = 5.5, t = 34.5, nearer: the pixel is B's, opaque,
  // with no red. With B = 2 x it crosses at x = 1.5, t = 38.5, behind A: the pixel is A's. A
  // ramp is linear along the ray, so the crossing is exact (model 9)
  auto scene = [](double b_v0, double b_v1) {
    return parse_scene(R"({"volumes": [
        {"volume": {"generator": "linear", "dims": [9, 9, 9], "axis": "x", "v0": 0, "v1": 8},
         "transfer": {"points": [[0, 1, 0, 0, 1]]}},
        {"volume": {"generator": "linear", "dims": [9, 9, 9], "axis": "x", "v0": )" +
                           std::to_string(b_v0) + R"(, "v1": )" + std::to_string(b_v1) + R"(},
         "transfer": {"points": [[0, 0, 0, 1, 1]]}}],
      "camera": {"eye": [40, 4, 4], "center": [4, 4, 4], "up": [0, 0, 1], "projection": "orthographic",
                 "view_height": 0.01, "width": 1, "height": 1},
      "render": {"mode": "isosurface", "iso_value": 3, "step": 0.7}})",
                       "s.json", "");
  };
  for (const test::Backend& b : test::backends()) {
    INFO("backend ", b.name);
    const double tol = b.is_float() ? 2e-6 : 1e-9;
    Image img = b.render(scene(-8, 8)).image;
    CHECK(img.depth(0, 0) == doctest::Approx(34.5).epsilon(tol));
    CHECK(img.pixel(0, 0)[0] == 0);
    CHECK(img.pixel(0, 0)[2] > 0);
    CHECK(img.pixel(0, 0)[3] == 1);
    img = b.render(scene(0, 16)).image;
    CHECK(img.depth(0, 0) == doctest::Approx(37).epsilon(tol));
    CHECK(img.pixel(0, 0)[0] > 0);
    CHECK(img.pixel(0, 0)[2] == 0);
  }
}

TEST_CASE("two overlapping homogeneous boxes composite exactly with left and jittered quadrature") {
  // Both [0, 8]^3 along 8 units of ray, A a = 0.1 per unit 1 red, B a = 0.2 per unit 2 blue: a
  // homogeneous medium, so wherever in its segment each sample sits, T = 0.9^8 0.8^4 and the
  // colour mixes by extinction, w_A = -log 0.9, w_B = -log(0.8) / 2
  const double wa = -std::log(0.9), wb = -std::log(0.8) / 2;
  const double alpha = 1 - std::pow(0.9, 8) * std::pow(0.8, 4);
  for (const char* q : {"left", "jittered"})
    for (double step : {0.3, 0.7, 1.0})
      for (const test::Backend& b : test::backends()) {
        INFO("backend ", b.name, ": ", q, " step ", step);
        Scene s = parse_scene(R"({"volumes": [
            {"volume": {"generator": "constant", "dims": [9, 9, 9], "value": 1},
             "transfer": {"points": [[0, 1, 0, 0, 0.1]]}},
            {"volume": {"generator": "constant", "dims": [9, 9, 9], "value": 1},
             "transfer": {"points": [[0, 0, 0, 1, 0.2]], "opacity_unit_distance": 2}}],
          "camera": {"eye": [40, 4, 4], "center": [4, 4, 4], "up": [0, 0, 1], "projection": "orthographic",
                     "view_height": 0.01, "width": 1, "height": 1},
          "render": {"early_termination": 1.0, "quadrature": ")" + std::string(q) + R"(", "seed": 3}})",
                              "s.json", "");
        s.render.step = step;
        const double tol = b.is_float() ? 2e-5 : 3e-7;
        const Image img = b.render(s).image;
        CHECK(img.pixel(0, 0)[0] == doctest::Approx(alpha * wa / (wa + wb)).epsilon(tol));
        CHECK(img.pixel(0, 0)[2] == doctest::Approx(alpha * wb / (wa + wb)).epsilon(tol));
        CHECK(img.pixel(0, 0)[3] == doctest::Approx(alpha).epsilon(tol));
      }
}

TEST_CASE("several volumes projected, jittered and tricubic: every device matches the oracle, shaded and clipped") {
  // The signal and a blob of its own grid overlapping it, both visible
  auto scene = [](const std::string& render) {
    return parse_scene(R"({"volumes": [{"volume": )" + kSignal + R"(, "transfer": )" + kPoints +
                           R"(}, {"volume": {"generator": "gaussian", "dims": [15, 15, 15], "spacing": [1.5, 1.5, 1.5],
                                             "origin": [6, 4, 5]},
                                  "transfer": {"points": [[0, 0, 0, 0, 0], [0.4, 0.2, 0.5, 1, 0.1], [1, 0.2, 0.5, 1, 0.7]]}}], )" +
                           rest(render),
                       "s.json", "");
  };
  struct Case {
    std::string render;
    double limit;  // 16x what PoCL 3.1 pthread and basic measured (after it), both drivers, AMD EPYC
  };
  const std::vector<Case> cases = {
      {R"("mode": "mip", "crop": {"min": [4, 4, 4], "max": [18, 30, 20], "invert": true})", 5.3e-6},  // 3.3e-7
      {R"("mode": "minip", "interpolation": "catmull-rom")", 4.7e-6},  // 2.9e-7
      {R"("mode": "average", "interpolation": "bspline")", 8.6e-6},  // 5.4e-7
      {R"("quadrature": "jittered", "seed": 11, "interpolation": "catmull-rom")", 1.2e-5},  // 7.5e-7
      {R"("quadrature": "left", "interpolation": "bspline", "shadows": true)", 1.5e-5},  // 9.2e-7
      {R"("mode": "isosurface", "iso_value": 0.45, "shadows": true, "ambient_occlusion": {"directions": 6, "radius": 3})",
       1.7e-5},  // 1.0e-6
  };
  for (const Case& c : cases) {
    const Scene s = scene(c.render);
    const Image oracle = test::backends()[0].render(s).image;
    for (const test::Backend& b : test::backends()) {
      INFO("backend ", b.name, ": ", c.render);
      const ImageDiff d = diff_images(b.render(s).image, oracle);
      CHECK(d.max_abs <= c.limit);
    }
  }
}

}  // TEST_SUITE
