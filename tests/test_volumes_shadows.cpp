// Shadow rays and ambient occlusion through several volumes (docs/model.md sections 7, 8 and
// 14): a homogeneous slab of a second volume between a volume and its light dims the lit
// colour by exactly (1 - a)^(L / u), the optical depths adding along the shadow ray; a second
// volume beyond the shadow and occlusion rays changes nothing; and every device matches the
// oracle on a shaded image with shadows and ambient occlusion.
#include <doctest/doctest.h>

#include <cmath>
#include <string>

#include "support/backends.h"
#include "volcast/scene.h"

using namespace volcast;

TEST_SUITE("volumes shadows") {

namespace {

// A: a ramp falling along z on [0, 8]^3, classified to one colour and opacity (0.1 per unit)
// whatever its value, so its gradient lights it (N = +z) without changing its opacity; lit by
// diffuse light only from straight above (to the light: +z), seen along -x through
// z in [1, 7]. `more`: further volumes, `render`: further render keys.
Scene lit_ramp(const std::string& more, const std::string& render) {
  return parse_scene(R"({"volumes": [
      {"volume": {"generator": "linear", "dims": [9, 9, 9], "axis": "z", "v0": 1, "v1": 0},
       "transfer": {"points": [[0, 0.9, 0.6, 0.3, 0.1]]}})" +
                         more + R"(],
    "lights": [{"type": "directional", "direction": [0, 0, -1]}],
    "material": {"ka": 0, "kd": 1, "ks": 0},
    "camera": {"eye": [40, 4, 4], "center": [4, 4, 4], "up": [0, 0, 1], "projection": "orthographic",
               "view_height": 6, "width": 6, "height": 6},
    "render": {"step": 0.7, "shadow_step": 0.45, "gradients": "on-the-fly", "transfer_table": 0)" +
                         render + "}}",
                     "s.json", "");
}

// B: a slab [-1, 9]^2 x [10, 12] of opacity 0.3 per unit 2 above A: every shadow ray from A
// crosses it whole (L = 2), no camera ray meets it
const std::string kSlab = R"(, {"volume": {"generator": "constant", "dims": [11, 11, 3], "value": 1, "origin": [-1, -1, 10]},
       "transfer": {"points": [[0, 0, 1, 0, 0.3]], "opacity_unit_distance": 2}})";
// C: the same slab far to the side, where no shadow or occlusion ray reaches
const std::string kAside = R"(, {"volume": {"generator": "constant", "dims": [11, 11, 3], "value": 1, "origin": [-1, 60, 10]},
       "transfer": {"points": [[0, 0, 1, 0, 0.3]], "opacity_unit_distance": 2}})";

// The largest difference between img's colours and k times base's, and between their alphas
// (the double oracle's within the float rounding of the images, 6e-8 near 1)
double worst_ratio_error(const Image& img, const Image& base, double k) {
  double worst = 0;
  for (int y = 0; y < img.height(); ++y)
    for (int x = 0; x < img.width(); ++x) {
      for (int c = 0; c < 3; ++c) worst = std::max(worst, std::abs(img.pixel(x, y)[c] - k * base.pixel(x, y)[c]));
      worst = std::max(worst, double(std::abs(img.pixel(x, y)[3] - base.pixel(x, y)[3])));
    }
  return worst;
}

}  // namespace

TEST_CASE("a slab of another volume between a volume and its light dims it by (1 - a)^(L / u): optical depths add") {
  // Lit by diffuse light alone, A's shaded colour is S I kd (N.L) c with S A's own
  // transmittance towards the light times the slab's, (1 - 0.3)^(2 / 2) = 0.7, at every
  // sample: the image is A's beside C (no slab in the light) with colours times 0.7, alpha
  // the same, for any shadow step
  const Scene aside = lit_ramp(kAside, R"(, "shadows": true)");
  const Scene slab = lit_ramp(kSlab, R"(, "shadows": true)");
  const Image base = test::backends()[0].render(aside).image;
  CHECK(base.pixel(3, 3)[0] > 0.05);  // (lit: the ramp's gradient is seen)
  for (const test::Backend& b : test::backends()) {
    INFO("backend ", b.name);
    CHECK(worst_ratio_error(b.render(slab).image, base, 0.7) < (b.is_float() ? 2e-5 : 1e-7));
    // Without shadows the slab changes nothing
    Scene unshadowed = slab;
    unshadowed.render.shadows = false;
    Scene unshadowed_aside = aside;
    unshadowed_aside.render.shadows = false;
    CHECK(worst_ratio_error(b.render(unshadowed).image, test::backends()[0].render(unshadowed_aside).image, 1) <
          (b.is_float() ? 2e-5 : 1e-7));
  }
}

TEST_CASE("a volume beyond every shadow and occlusion ray leaves a volume's shadows and occlusion as they are alone") {
  // A alone (one volume) and A beside C, with shadows and ambient occlusion of radius 3:
  // the same chords, segments and shadow rays, so the same image
  const std::string render = R"(, "shadows": true, "ambient_occlusion": {"directions": 16, "radius": 3})";
  Scene both_ambient = lit_ramp(kAside, render);
  both_ambient.material.ka = 0.5;
  Scene alone = both_ambient;
  alone.more_volumes.clear();
  const Image truth = test::backends()[0].render(alone).image;
  for (const test::Backend& b : test::backends()) {
    INFO("backend ", b.name);
    CHECK(diff_images(b.render(both_ambient).image, truth).max_abs < (b.is_float() ? 2e-5 : 1e-7));
  }
}

TEST_CASE("shadowed and occluded several volumes: every device matches the oracle") {
  const Scene s = parse_scene(R"({"volumes": [
      {"volume": {"generator": "marschner-lobb", "dims": [41, 41, 41]},
       "transfer": {"points": [[0, 0, 0, 0, 0], [0.5, 1, 0.6, 0.2, 0.3], [1, 1, 1, 1, 0.6]], "opacity_unit_distance": 4}},
      {"volume": {"generator": "gaussian", "dims": [21, 21, 21], "spacing": [1.5, 1.5, 1.5], "origin": [15, 8, 10]},
       "transfer": {"points": [[0, 0, 0, 0, 0], [0.4, 0.2, 0.5, 1, 0.05], [1, 0.2, 0.5, 1, 0.3]]}}],
    "lights": [{"type": "point", "position": [80, 60, 50], "intensity": [4000, 4000, 4000]},
               {"type": "directional", "direction": [-1, -0.5, -0.7]}],
    "camera": {"width": 24, "height": 24},
    "render": {"step": 0.8, "shadows": true, "shadow_step": 1.1, "ambient_occlusion": {"directions": 8, "radius": 4},
               "clip_planes": [{"point": [20, 20, 20], "normal": [0.3, -1, 0.2]}]}})",
                              "s.json", "");
  const Image oracle = test::backends()[0].render(s).image;
  for (const test::Backend& b : test::backends()) {
    INFO("backend ", b.name);
    const ImageDiff d = diff_images(b.render(s).image, oracle);
    CHECK(d.max_abs <= 1.7e-5);  // (16x the 1.05e-6 measured on PoCL pthread and basic, both drivers)
  }
}

}  // TEST_SUITE
