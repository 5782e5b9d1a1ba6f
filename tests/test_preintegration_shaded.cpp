// Shaded pre-integrated classification (docs/model.md section 5(c), "Shaded"): each segment's
// straight colour lit at its midpoint as post-classification lights its sample there. For a
// transfer function constant over the values every table entry is the post-classified
// segment, so the shaded pre-integrated image is the shaded post-classified one, on the
// double and float oracles and every OpenCL device with both kernel drivers (the packet
// driver leaves pre-integrated frames to one ray per work-item: packets_cover); and shaded
// pre-integrated scenes with a varying function on the kernels within check's limits of the
// double oracle (the portability cases that name them).
#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "check/cases.h"
#include "check/tolerances.h"
#include "support/backends.h"
#include "volcast/check.h"
#include "volcast/image.h"
#include "volcast/scene.h"

using namespace volcast;

TEST_SUITE("preintegration") {

namespace {

// The Marschner-Lobb signal, 25^3 voxels over [0, 1], lit by a directional and a point light;
// `transfer` and `render` complete it
Scene lit_signal(const std::string& transfer, const std::string& render) {
  return parse_scene(R"({"volume": {"generator": "marschner-lobb", "dims": [25, 25, 25]},
      "transfer": )" + transfer + R"(,
      "lights": [{"type": "directional", "direction": [-1, -0.5, -0.7]},
                 {"type": "point", "position": [40, -10, 30], "intensity": [900, 700, 500]}],
      "camera": {"width": 20, "height": 18}, "render": )" + render + "}",
                     "preintegration shaded", "");
}

// The largest difference of two images over the four channels
double max_abs(const Image& a, const Image& b) {
  double m = 0;
  for (std::size_t i = 0; i < a.rgba().size(); ++i) m = std::max(m, std::abs(double(a.rgba()[i]) - double(b.rgba()[i])));
  return m;
}

}  // namespace

TEST_CASE("shaded pre-integration of a constant transfer function is the shaded post-classified image on every backend") {
  // Colour and opacity the same at every value: every table entry is the post-classified
  // segment (model 5(c)), so only where and how the segment is lit can tell the two apart
  const std::string constant = R"({"points": [[0, 0.9, 0.6, 0.3, 0.25], [1, 0.9, 0.6, 0.3, 0.25]], "opacity_unit_distance": 3})";
  const std::vector<std::string> renders = {
      // on-the-fly gradients, Cook-Torrance, a step that leaves a short last segment
      R"({"step": 1.3, "gradients": "on-the-fly", "early_termination": 1})",
      // precomputed gradients, shadow rays and ambient occlusion, a background
      R"({"step": 0.9, "gradients": "precomputed", "shadows": true, "shadow_step": 1.2,
          "ambient_occlusion": {"radius": 3, "directions": 6}, "background": [0.1, 0.2, 0.3]})",
      // the analytic gradient of Catmull-Rom, optical-depth accumulation
      R"({"step": 1.7, "interpolation": "catmull-rom", "accumulation": "optical-depth", "early_termination": 1})",
  };
  for (const std::string& render : renders) {
    Scene post = lit_signal(constant, render);
    Scene pre = post;
    pre.render.classification = Classification::preintegrated;
    // Unshaded, the same comparison: what shading adds is seen against it
    Scene unlit_post = post, unlit_pre = pre;
    unlit_post.render.shading = unlit_pre.render.shading = false;
    for (const test::Backend& b : test::backends()) {
      INFO(b.name, ": ", render);
      const Image shaded = b.render(pre).image, expected = b.render(post).image;
      const Image unlit = b.render(unlit_pre).image;
      // The table's entries are float-rounded, blended and the last segment shortened by the
      // model's rule (exact for a homogeneous segment): a unit or two of float rounding a
      // segment (measured 0 in double, 2.4e-7 in the float oracle, 3.5e-6 on PoCL with optical
      // depth); lighting each segment at its back instead of its midpoint moves pixels by 0.1
      CHECK(max_abs(shaded, expected) <= 1e-5);
      CHECK(max_abs(unlit, b.render(unlit_post).image) <= 1e-5);
      // The lights change the image far beyond that: the comparison sees the shading
      CHECK(max_abs(shaded, unlit) > 0.05);
      CHECK(test::all_finite(shaded));
    }
  }
}

TEST_CASE("the shaded pre-integrated portability cases render on both kernel drivers within check's limits") {
  std::vector<check::Case> cases;
  for (const check::Case& c : check::portability_cases())
    if (c.name.find("preintegrated/shaded") != std::string::npos) cases.push_back(c);
  REQUIRE(cases.size() >= 2);
  const std::vector<test::Backend> backends = test::backends();
  const auto oracle = make_scalar_renderer();
  for (const check::Case& c : cases) {
    const Scene s = parse_scene(c.json, c.name, "");
    CHECK(s.render.classification == Classification::preintegrated);
    CHECK(s.shading_enabled());
    const Image expected = oracle->render(s).image;
    const std::size_t pixels = std::size_t(s.camera.width) * std::size_t(s.camera.height);
    const check::Tolerance t = check::limits(c.kind, c.measured, pixels, false);
    for (const test::Backend& b : backends) {
      if (b.device < 0) continue;
      INFO(c.name, " on ", b.name);
      const Image actual = b.render(s).image;
      CaseResult r;
      r.max_abs_limit = t.max_abs, r.rmse_limit = t.rmse, r.outlier_limit = t.outliers, r.outlier_cap = t.outlier_max_abs;
      check::compare_colour(expected, actual, t, r);
      check::compare_depth(expected, actual, s, r);
      INFO(describe(r));
      CHECK(r.max_abs <= r.max_abs_limit);
      CHECK(r.rmse <= r.rmse_limit);
      CHECK(r.outliers <= r.outlier_limit);
      CHECK(r.depth_max_abs <= r.depth_limit);
      CHECK(r.depth_mismatch <= check::kDepthOutliers);
    }
  }
}

}  // TEST_SUITE
