// Functions by label in the modes beyond composite (docs/model.md sections 5(g) and 9): a mip or
// minip classifies its extreme by the label of the sample holding it, an average its mean by
// the label at the chord midpoint, an isosurface colours each hit by the label there. Closed
// forms on every backend (one label everywhere is the plain scene with that label's function;
// a field linear along the ray over two labels), and the oracle against both kernel drivers
// within `volcast check`'s limits.
#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "check/cases.h"
#include "check/tolerances.h"
#include "support/within_check.h"
#include "support/backends.h"
#include "support/scenes.h"
#include "volcast/check.h"
#include "volcast/scene.h"

using namespace volcast;

TEST_SUITE("label volume") {

namespace {

const RenderMode kModes[] = {RenderMode::mip, RenderMode::minip, RenderMode::average, RenderMode::isosurface};

const char* name_of(RenderMode m) {
  switch (m) {
    case RenderMode::mip: return "mip";
    case RenderMode::minip: return "minip";
    case RenderMode::average: return "average";
    case RenderMode::isosurface: return "isosurface";
    default: return "composite";
  }
}

// The Marschner-Lobb field, lit (an isosurface reflects, so Whitted rays meet the surface again)
std::string ml_scene(const std::string& transfer, const std::string& labels) {
  return R"({"volume": {"generator": "marschner-lobb", "dims": [33, 33, 33]}, )" + labels + R"("transfer": )" + transfer +
         R"(, "lights": [{"type": "directional", "direction": [-1, -0.4, -0.8]}],
      "material": {"ks": 0.3}, "camera": {"width": 20, "height": 18},
      "render": {"step": 0.7, "iso_value": 0.5, "max_depth": 2}})";
}

const char* kPoints = R"({"points": [[0, 0.2, 0.4, 1, 0.9], [0.5, 1, 0.6, 0.2, 0.3], [1, 1, 1, 1, 0.8]]})";
const char* kOther = R"({"points": [[0, 0, 1, 0, 0.5], [1, 0, 1, 0.5, 0.5]]})";

Scene with_mode(Scene s, RenderMode m) {
  s.render.mode = m;
  return s;
}

// x = 0 .. 16 along x (float32, 17^3) over labels `low` for x <= 7, `high` for x >= 8 (the
// boundary on the midplane x = 7.5), seen along -x through (8, 8, 8) by one orthographic ray
// from x = 40: a chord from x = 16 (t 24) to x = 0 (t 40)
Scene split_scene(std::uint8_t low, std::uint8_t high, const std::map<std::int64_t, TransferFunction>& functions) {
  Scene s;
  s.volume = test::field_volume({17, 17, 17}, [](double x, double, double) { return x; });
  std::vector<std::uint8_t> l(17 * 17 * 17);
  for (std::size_t i = 0; i < l.size(); ++i) l[i] = i % 17 <= 7 ? low : high;
  set_label_transfer(s, std::make_shared<const Volume>(Volume::copy(DataType::uint8, s.volume->grid(), l.data())),
                     functions);
  s.camera.eye = {40, 8, 8};
  s.camera.center = {8, 8, 8};
  s.camera.up = {0, 0, 1};
  s.camera.projection = Projection::orthographic;
  s.camera.view_height = 0.01;
  s.camera.width = s.camera.height = 1;
  s.render.step = 0.5;
  return s;
}

// (the image holds floats: the double oracle within their rounding)
double tol(const test::Backend& b) { return b.is_float() ? 2e-5 : 2e-7; }

}  // namespace

TEST_CASE("one label everywhere renders mip, minip, average and isosurface as that label's function alone") {
  const std::string labels =
      R"("label_volume": {"generator": "constant", "dims": [33, 33, 33], "dtype": "uint8", "value": 3}, )";
  struct Case {
    std::string by_label;  // over labels of 3 everywhere
    std::string plain;     // the one function they amount to
  };
  const Case cases[] = {
      {std::string(R"({"by_label": {"3": )") + kPoints + R"(, "1": )" + kOther + "}}", kPoints},
      // 3 not listed: label 0's function
      {std::string(R"({"by_label": {"0": )") + kPoints + R"(, "5": )" + kOther + "}}", kPoints},
      // 3 not listed and no label 0: transparent (a surface black, lit by its highlight alone)
      {std::string(R"({"by_label": {"5": )") + kOther + "}}", R"({"points": [[0, 0, 0, 0, 0]]})"},
  };
  for (const Case& c : cases) {
    const Scene by_label = parse_scene(ml_scene(c.by_label, labels), "s.json", "");
    const Scene plain = parse_scene(ml_scene(c.plain, ""), "s.json", "");
    REQUIRE(bool(by_label.by_label));
    for (RenderMode m : kModes)
      for (const test::Backend& b : test::backends()) {
        INFO(c.by_label, ", ", std::string(name_of(m)), " on ", b.name);
        const Image expected = b.render(with_mode(plain, m)).image;
        const Image actual = b.render(with_mode(by_label, m)).image;
        CHECK(actual.rgba() == expected.rgba());
        CHECK(actual.depth() == expected.depth());
        // Something was drawn (a projection of nothing is transparent; a black surface is opaque)
        const float top = *std::max_element(expected.rgba().begin(), expected.rgba().end());
        CHECK(top > (c.plain == kPoints || m == RenderMode::isosurface ? 0.05f : -1.0f));
      }
  }
}

TEST_CASE("over two labels the extreme takes the function of the label holding it, the average the midpoint's") {
  // Label a: red, opacity 0.3 + 0.6 x / 16; label b: blue, opacity 0.8 x / 16
  const TransferFunction red = TransferFunction::from_points({{0, {1, 0, 0, 0.3}}, {16, {1, 0, 0, 0.9}}}, 1.0);
  const TransferFunction blue = TransferFunction::from_points({{0, {0, 0, 1, 0}}, {16, {0, 0, 1, 0.8}}}, 1.0);
  for (bool swapped : {false, true}) {
    // Labels 1 (red) and 2 (blue), 2 in the x >= 8 half unless swapped
    const Scene s = swapped ? split_scene(2, 1, {{1, red}, {2, blue}}) : split_scene(1, 2, {{1, red}, {2, blue}});
    const TransferFunction& high = swapped ? red : blue;  // the x >= 8 half's
    const TransferFunction& low = swapped ? blue : red;
    struct Expected {
      RenderMode mode;
      const TransferFunction* f;
      double x, depth;
    };
    // mip: x = 16 at the entry (t 24); minip: 0 at the exit (t 40); average: 8, at the midpoint
    // x = 8 (t 32), in the x >= 8 half
    const Expected expected[] = {
        {RenderMode::mip, &high, 16, 24}, {RenderMode::minip, &low, 0, 40}, {RenderMode::average, &high, 8, 32}};
    for (const Expected& e : expected)
      for (const test::Backend& b : test::backends()) {
        INFO(std::string(name_of(e.mode)), std::string(swapped ? " (swapped)" : ""), " on ", b.name);
        const Image img = b.render(with_mode(s, e.mode)).image;
        const Rgba c = e.f->points().front().rgba;
        const double a = e.f->points().front().rgba.a + (e.f->points().back().rgba.a - c.a) * e.x / 16;
        CHECK(img.pixel(0, 0)[0] == doctest::Approx(a * c.r).epsilon(tol(b)));
        CHECK(img.pixel(0, 0)[2] == doctest::Approx(a * c.b).epsilon(tol(b)));
        CHECK(img.pixel(0, 0)[3] == doctest::Approx(a).epsilon(tol(b)));
        CHECK(img.depth(0, 0) == doctest::Approx(e.depth).epsilon(1e-6));
      }
    // The isosurface at x = 11.3 (label of the x >= 8 half) and x = 4.2 (the other's): coloured
    // as the plain scene of that half's function
    for (double iso : {11.3, 4.2})
      for (const test::Backend& b : test::backends()) {
        INFO("isosurface ", iso, std::string(swapped ? " (swapped)" : ""), " on ", b.name);
        Scene lit = with_mode(s, RenderMode::isosurface);
        lit.render.iso_value = iso;
        lit.lights = {Light{}};
        lit.lights[0].type = Light::Type::directional;
        lit.lights[0].direction = {-1, 0.2, 0.1};
        Scene plain = lit;
        plain.by_label = nullptr;
        plain.transfer = iso > 8 ? high : low;
        const Image img = b.render(lit).image, want = b.render(plain).image;
        CHECK(img.rgba() == want.rgba());
        CHECK(img.depth(0, 0) == doctest::Approx(40 - iso).epsilon(1e-6));
        // and not the other half's colour: red and blue differ
        CHECK(std::abs(img.pixel(0, 0)[0] - img.pixel(0, 0)[2]) > 0.05f);
      }
  }
}

TEST_CASE("by label in mip, minip, average and isosurface: the oracle and both kernel drivers within check's limits") {
  // The Marschner-Lobb field classified by the paper phantom's labels (0 to 3, 0 not listed:
  // transparent), a clip plane cutting the chords
  const std::string text = R"({"volume": {"generator": "marschner-lobb", "dims": [41, 41, 41]},
      "label_volume": {"generator": "paper", "dims": [41, 41, 41]},
      "transfer": {"by_label": {"1": {"points": [[0, 1, 1, 1, 0.1], [1, 1, 1, 1, 0.6]]},
                                "2": {"points": [[0, 1, 0, 0, 0.3], [1, 1, 0.5, 0, 0.6]]},
                                "3": {"points": [[0, 0, 0, 1, 0.4], [1, 1, 1, 0, 0.9]]}}},
      "lights": [{"type": "directional", "direction": [-1, -0.4, -0.8]}],
      "camera": {"width": 40, "height": 36},
      "render": {"step": 0.6, "iso_value": 0.5, "max_depth": 0, "background": [0.1, 0.1, 0.15],
                 "clip_planes": [{"point": [20, 20, 20], "normal": [0.3, 1, 0.2]}]}})";
  const Scene s = parse_scene(text, "s.json", "");
  std::vector<test::Backend> backends = test::backends();
  const test::Backend oracle = backends.front();
  for (RenderMode m : kModes) {
    const Scene scene = with_mode(s, m);
    const Image expected = oracle.render(scene).image;
    CHECK(*std::max_element(expected.rgba().begin(), expected.rgba().end()) > 0.3f);
    const check::Kind kind = m == RenderMode::isosurface ? check::Kind::surface : check::Kind::discrete;
    check::Measured loosest{0, 0};
    for (const check::Case& c : check::portability_cases())
      if (c.kind == kind) loosest = {std::max(loosest.max_abs, c.measured.max_abs), std::max(loosest.rmse, c.measured.rmse)};
    const check::Tolerance t = check::limits(kind, loosest, std::size_t(40 * 36), false);
    for (const test::Backend& b : backends) {
      if (b.device < 0) continue;
      INFO(std::string(name_of(m)), " on ", b.name);
      test::check_within(expected, b.render(scene).image, scene, t);
    }
  }
}

}  // TEST_SUITE
