// Precomputed shading gradients against the on-the-fly central differences (docs/model.md 7).
#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <string>

#include "gradient_volume.h"
#include "render_common.h"
#include "sampled_volume.h"
#include "support/devices.h"
#include "volcast/devices.h"
#include "volcast/error.h"
#include "volcast/renderer.h"
#include "volcast/scene.h"

using namespace volcast;

namespace {

double max_abs_difference(const Image& a, const Image& b) {
  double worst = 0;
  for (std::size_t i = 0; i < a.rgba().size(); ++i) worst = std::max(worst, double(std::abs(a.rgba()[i] - b.rgba()[i])));
  return worst;
}

}  // namespace

TEST_SUITE("gradients") {

TEST_CASE("the precomputed differences are the voxels' central differences, clamped at the faces, scaled by 2^k") {
  // v = 3 i + 5 j - 7 k on a 6 x 5 x 4 grid: D = (6, 10, -14) inside, half that on a face
  Volume v(DataType::int16, Grid{{6, 5, 4}, {1, 1, 1}, {0, 0, 0}});
  for (std::uint64_t k = 0; k < 4; ++k)
    for (std::uint64_t j = 0; j < 5; ++j)
      for (std::uint64_t i = 0; i < 6; ++i) v.set_value(i, j, k, 3.0 * i + 5.0 * j - 7.0 * k + 100);
  const GradientVolume g = build_gradient_volume(v);
  CHECK(g.bytes() == 8 * 6 * 5 * 4);
  // max |D| = 14: s = 2^floor(log2(32768 / 14)) = 2048
  CHECK(g.scale == 2048);
  auto d = [&](std::uint64_t i, std::uint64_t j, std::uint64_t k, int a) {
    return half_value(g.halves[4 * (i + 6 * (j + 5 * k)) + std::size_t(a)]) / g.scale;
  };
  CHECK(d(2, 2, 2, 0) == 6);
  CHECK(d(2, 2, 2, 1) == 10);
  CHECK(d(2, 2, 2, 2) == -14);
  CHECK(d(0, 2, 2, 0) == 3);
  CHECK(d(5, 2, 2, 0) == 3);
  CHECK(d(3, 4, 1, 1) == 5);
  CHECK(d(3, 2, 0, 2) == -7);
  CHECK(half_value(g.halves[3]) == 0);
  // A constant volume has no gradient and scale 1
  Volume flat(DataType::uint8, Grid{{3, 3, 3}, {1, 1, 1}, {0, 0, 0}});
  const GradientVolume z = build_gradient_volume(flat);
  CHECK(z.scale == 1);
  CHECK(std::all_of(z.halves.begin(), z.halves.end(), [](std::uint16_t h) { return h == 0; }));
}

TEST_CASE("auto precomputes for shaded composites with a trilinear gradient; precomputed with a cubic filter is an input error") {
  const std::string lit = R"({"volume": {"generator": "marschner-lobb", "dims": [21, 21, 21]},
      "lights": [{"type": "directional", "direction": [-1, -0.4, -0.8]}], "camera": {"width": 16, "height": 16}, "render": {)";
  CHECK(uses_precomputed_gradients(parse_scene(lit + "}}", "s", "")));
  CHECK(!uses_precomputed_gradients(parse_scene(lit + R"("shading": false}})", "s", "")));
  CHECK(!uses_precomputed_gradients(parse_scene(lit + R"("gradients": "on-the-fly"}})", "s", "")));
  CHECK(!uses_precomputed_gradients(parse_scene(lit + R"("interpolation": "catmull-rom"}})", "s", "")));
  CHECK(!uses_precomputed_gradients(parse_scene(lit + R"("mode": "isosurface", "iso_value": 0.5}})", "s", "")));
  CHECK(uses_precomputed_gradients(parse_scene(lit + R"("mode": "isosurface", "iso_value": 0.5, "gradients": "precomputed"}})", "s", "")));
  CHECK_THROWS_WITH_AS(check_renderable(parse_scene(lit + R"("interpolation": "bspline", "gradients": "precomputed"}})", "s", ""), false),
                       doctest::Contains("render.interpolation: bspline with precomputed gradients"), InputError);
  CHECK_THROWS_WITH_AS(parse_scene(lit + R"("gradients": "sobel"}})", "s", ""),
                       doctest::Contains("expected one of: auto, on-the-fly, precomputed"), InputError);
}

TEST_CASE("precomputed gradients shade as the on-the-fly central differences do, on both renderers") {
  // uint8: every difference is an integer of at most 9 bits, exact in half: the images agree to
  // float rounding. float32 (Marschner-Lobb): the differences round to half, relative 2^-12.
  const std::string paper = R"({"volume": {"generator": "paper", "dims": [40, 40, 40]},
      "lights": [{"position": [90, -30, 110], "intensity": 9000}], "camera": {"width": 32, "height": 28},
      "render": {"shadows": true, "gradients": ")";
  const std::string ml = R"({"volume": {"generator": "marschner-lobb", "dims": [31, 31, 31]},
      "transfer": {"points": [[0, 0, 0, 0, 0], [0.5, 0, 0, 0, 0], [0.6, 1, 0.6, 0.2, 0.4], [1, 1, 1, 1, 0.8]]},
      "lights": [{"type": "directional", "direction": [-1, -0.4, -0.8]}], "camera": {"width": 30, "height": 30},
      "material": {"model": "blinn-phong", "ks": 0.4, "shininess": 30}, "render": {"step": 0.5, "gradients": ")";
  std::vector<std::unique_ptr<Renderer>> renderers;
  renderers.push_back(make_scalar_renderer());
  if (!test::devices_under_test().empty()) renderers.push_back(make_opencl_renderer());
  for (auto& r : renderers) {
    for (const auto& entry : {std::make_pair(paper, 2e-5), std::make_pair(ml, 2e-3)}) {
      const std::string& base = entry.first;  // (captured by INFO: no structured binding in C++17)
      const double tolerance = entry.second;
      INFO(r->name(), " ", base.substr(0, 60));
      const RenderResult fly = r->render(parse_scene(base + R"(on-the-fly"}})", "s", ""));
      const RenderResult pre = r->render(parse_scene(base + R"(precomputed"}})", "s", ""));
      const double d = max_abs_difference(fly.image, pre.image);
      CHECK(d <= tolerance);
      // and shading is in use: the unshaded image differs by far more
      Scene unshaded = parse_scene(base + R"(precomputed"}})", "s", "");
      unshaded.render.shading = false;
      CHECK(max_abs_difference(r->render(unshaded).image, pre.image) > 100 * tolerance);
    }
  }
}

}  // TEST_SUITE
