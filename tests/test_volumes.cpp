// Several volumes in one scene (docs/model.md section 14): two overlapping homogeneous boxes
// have a closed form for any step, on every backend; a scene of several volumes defaults its
// camera and step over all of them; the march jumps over the blocks every volume has
// transparent, the same image from fewer samples; and every bad "volumes" entry or unsupported setting is an
// error naming its key.
#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <string>

#include "support/backends.h"
#include "support/scenes.h"
#include "support/devices.h"
#include "volcast/error.h"
#include "volcast/scene.h"

using namespace volcast;

TEST_SUITE("volumes") {

namespace {

// A: [0, 8]^3 red, a = 0.1 per unit 1; B: [4, 12] x [0, 8]^2 blue, a = 0.2 per unit 2; seen
// along -x through y = z = 4: 4 of B alone, 4 of both, 4 of A alone
std::string two_boxes(const std::string& render) {
  return R"({"volumes": [
      {"volume": {"generator": "constant", "dims": [9, 9, 9], "value": 1},
       "transfer": {"points": [[0, 1, 0, 0, 0.1]]}},
      {"volume": {"generator": "constant", "dims": [9, 9, 9], "value": 1, "origin": [4, 0, 0]},
       "transfer": {"points": [[0, 0, 0, 1, 0.2]], "opacity_unit_distance": 2}}],
    "camera": {"eye": [40, 4, 4], "center": [4, 4, 4], "up": [0, 0, 1], "projection": "orthographic",
               "view_height": 0.01, "width": 1, "height": 1},
    "render": {"early_termination": 1.0)" + render + "}}";
}

std::string error_of(const std::string& text) { return test::scene_error(text); }

// The depth of two_boxes for a step: its stretches [28, 32] (B alone), [32, 36] (both) and
// [36, 40] (A alone) from the eye, each in segments of `step` from its start; the midpoint of
// the segment after which the optical depth reaches log 2 (1 - T = 1/2)
double two_boxes_depth(double step) {
  const double wa = -std::log(0.9), wb = -std::log(0.8) / 2;
  const double cuts[] = {28, 32, 36, 40}, w[] = {wb, wa + wb, wa};
  double tau = 0;
  for (int i = 0; i < 3; ++i)
    for (int k = 0; cuts[i] + k * step < cuts[i + 1]; ++k) {
      const double t = cuts[i] + k * step, d = std::min(step, cuts[i + 1] - t);
      tau += w[i] * d;
      if (tau >= std::log(2.0)) return t + d / 2;
    }
  return INFINITY;
}

}  // namespace

TEST_CASE("two overlapping boxes: optical depths add and colours mix by extinction, exactly for any step") {
  const double wa = -std::log(0.9), wb = -std::log(0.8) / 2;
  const double tb = std::pow(0.8, 4.0 / 2), to = std::exp(-(wa + wb) * 4), ta = std::pow(0.9, 4.0);
  const double red = tb * (1 - to) * wa / (wa + wb) + tb * to * (1 - ta);
  const double blue = (1 - tb) + tb * (1 - to) * wb / (wa + wb);
  for (const char* step : {"0.7", "1", "0.25", "3"}) {
    const Scene s = parse_scene(two_boxes(std::string(R"(, "step": )") + step), "s.json", "");
    REQUIRE(s.more_volumes.size() == 1);
    for (const test::Backend& b : test::backends()) {
      INFO("step ", std::string(step), ", backend ", b.name);
      const double tol = b.is_float() ? 2e-5 : 3e-7;
      const Image img = b.render(s).image;
      CHECK(img.pixel(0, 0)[3] == doctest::Approx(1 - tb * to * ta).epsilon(tol));
      CHECK(img.pixel(0, 0)[0] == doctest::Approx(red).epsilon(tol));
      CHECK(img.pixel(0, 0)[2] == doctest::Approx(blue).epsilon(tol));
      // The depth: the midpoint of the segment after which 1 - T first reaches 1/2 (model 10),
      // each stretch marched from its start (model 14)
      CHECK(img.depth(0, 0) == doctest::Approx(two_boxes_depth(std::stod(step))).epsilon(b.is_float() ? 1e-5 : 1e-7));  // (stored as float)
    }
  }
  // An opaque volume over the other: its colour, the mean of the opaque ones where several are
  const Scene opaque = parse_scene(R"({"volumes": [
      {"volume": {"generator": "constant", "dims": [9, 9, 9], "value": 1}, "transfer": {"points": [[0, 1, 0, 0, 1]]}},
      {"volume": {"generator": "constant", "dims": [9, 9, 9], "value": 1}, "transfer": {"points": [[0, 0, 0, 1, 1]]}}],
    "camera": {"eye": [40, 4, 4], "center": [4, 4, 4], "up": [0, 0, 1], "projection": "orthographic",
               "view_height": 0.01, "width": 1, "height": 1}})",
                                   "s.json", "");
  for (const test::Backend& b : test::backends()) {
    INFO("backend ", b.name);
    const Image img = b.render(opaque).image;
    CHECK(img.pixel(0, 0)[0] == doctest::Approx(0.5));
    CHECK(img.pixel(0, 0)[2] == doctest::Approx(0.5));
    CHECK(img.pixel(0, 0)[3] == doctest::Approx(1));
  }
}

TEST_CASE("one OpenCL renderer keeps the volumes on the device while they stay, and sends them again when one changes") {
  Scene s = parse_scene(two_boxes(R"(, "step": 0.7)"), "s.json", "");
  for (const DeviceInfo& d : test::devices_under_test()) {
    INFO("device ", d.label());
    OpenClOptions o;
    o.device = std::to_string(d.index);
    auto renderer = make_opencl_renderer(o);
    const RenderResult first = renderer->render(s);
    CHECK(first.stats.upload_bytes == 2 * 9 * 9 * 9 * sizeof(float));
    CHECK(renderer->render(s).stats.upload_bytes == 0);
    // The second block denser: sent again, and its image is a fresh renderer's
    Scene denser = s;
    denser.more_volumes[0].transfer = TransferFunction::from_points({ControlPoint{0, Rgba{0, 0, 1, 0.2}}}, 2);
    denser.more_volumes[0].volume = std::make_shared<const Volume>(Volume::copy(
        DataType::float32, s.more_volumes[0].volume->grid(), std::vector<float>(9 * 9 * 9, 1.0f).data()));
    const RenderResult again = renderer->render(denser);
    CHECK(again.stats.upload_bytes > 0);
    CHECK(again.image.rgba() == make_opencl_renderer(o)->render(denser).image.rgba());
  }
}

TEST_CASE("a scene of several volumes frames them all and steps by the finest spacing") {
  const Scene s = parse_scene(R"({"volumes": [
      {"volume": {"generator": "constant", "dims": [9, 9, 9], "value": 1, "spacing": [2, 2, 2]}},
      {"volume": {"generator": "gaussian", "dims": [11, 11, 11], "spacing": [0.5, 0.5, 0.5], "origin": [20, 0, 0]}}]})",
                              "s.json", "");
  CHECK(s.render.step == 0.5);
  CHECK(s.camera.center.x == doctest::Approx((0 + 25) / 2.0));  // the union box [0, 25] on x
  CHECK(s.notes.size() == 2);                                   // each volume's default ramp, named
  CHECK(s.notes[1].rfind("volumes[1]: ", 0) == 0);
  // Renders on every backend alike (a gaussian blob and a block of different grids)
  Scene small = s;
  small.camera.width = small.camera.height = 12;
  const Image oracle = test::backends()[0].render(small).image;
  for (const test::Backend& b : test::backends()) {
    INFO("backend ", b.name);
    const Image img = b.render(small).image;
    CHECK(diff_images(img, oracle).max_abs <= 1e-6);  // (9e-8 measured on PoCL, both drivers)
  }
}

TEST_CASE("shaded, each volume takes its own gradient: beside a transparent one, a volume looks as it does alone") {
  // The Marschner-Lobb signal lit by a point and a directional light, alone (gradients on the
  // fly, no table: what several volumes use) and inside the box of a transparent second volume
  // (which cuts no chord inside the first, so the samples fall where they fall alone)
  const std::string ml = R"({"generator": "marschner-lobb", "dims": [33, 33, 33]})";
  const std::string tf = R"({"points": [[0, 0, 0, 0, 0], [0.5, 1, 0.6, 0.2, 0.3], [1, 1, 1, 1, 0.6]], "opacity_unit_distance": 4})";
  const std::string rest = R"("lights": [{"type": "point", "position": [60, 50, 40], "intensity": [800, 800, 800]},
                                         {"type": "directional", "direction": [-1, -0.5, -0.7]}],
    "camera": {"width": 24, "height": 20}, "render": {"step": 0.6, "gradients": "on-the-fly", "transfer_table": 0}})";
  const Scene alone = parse_scene(R"({"volume": )" + ml + R"(, "transfer": )" + tf + ", " + rest, "s.json", "");
  Scene both = parse_scene(R"({"volumes": [{"volume": )" + ml + R"(, "transfer": )" + tf +
                               R"(}, {"volume": {"generator": "gaussian", "dims": [9, 9, 9], "spacing": [5.25, 5.25, 5.25], "origin": [-5, -5, -5]},
                                      "transfer": {"points": [[0, 1, 1, 1, 0]]}}], )" + rest,
                           "s.json", "");
  both.camera = alone.camera;  // (the default camera frames the union)
  const Image truth = test::backends()[0].render(alone).image;
  for (const test::Backend& b : test::backends()) {
    INFO("backend ", b.name);
    const Image img = b.render(both).image;
    double worst = 0;
    for (std::size_t i = 0; i < img.rgba().size(); ++i) worst = std::max(worst, double(std::abs(img.rgba()[i] - truth.rgba()[i])));
    CHECK(worst < (b.is_float() ? 5e-5 : 1e-6));
  }
}

#ifdef VOLCAST_WITH_OPENCL
TEST_CASE("the march jumps over the blocks transparent in every volume: the same image from fewer samples") {
  // A ball in a 48^3 box (most blocks empty) and a Gaussian blob over one corner of it
  const std::string json = R"({"volumes": [
      {"volume": {"generator": "sphere", "dims": [48, 48, 48]},
       "transfer": {"points": [[0, 0, 0, 0, 0], [0.5, 0, 0, 0, 0], [1, 1, 0.8, 0.6, 0.4]]}},
      {"volume": {"generator": "gaussian", "dims": [21, 21, 21], "origin": [30, 30, 30]},
       "transfer": {"points": [[0, 0, 0, 1, 0], [0.3, 0, 0, 1, 0], [1, 0, 0.4, 1, 0.8]]}}],
    "lights": [{"type": "directional", "direction": [-1, -0.4, -0.8]}],
    "camera": {"width": 40, "height": 36}, "render": {"step": 0.7, "early_termination": 1)";
  for (const DeviceInfo& d : test::devices_under_test())
    for (const char* render : {R"(, "shading": false})", R"(, "shadows": true})", R"(, "quadrature": "left", "shading": false})"}) {
      INFO(d.label(), ": ", std::string(render));
      const Scene s = parse_scene(json + render + "}", "volumes", "");
      OpenClOptions o;
      o.device = std::to_string(d.index);
      o.skip_along_rays = 0;
      const RenderResult every = make_opencl_renderer(o)->render(s);
      o.skip_along_rays = -1;
      const RenderResult jumped = make_opencl_renderer(o)->render(s);
      CHECK(diff_images(every.image, jumped.image).max_abs <= 1e-6);
      CHECK(every.image.depth() == jumped.image.depth());
      CHECK(double(jumped.stats.samples) < 0.9 * double(every.stats.samples));  // (0.80 measured)
      CHECK(diff_images(every.image, make_scalar_renderer()->render(s).image).max_abs <= 2e-3);
    }
}
#endif

TEST_CASE("bad volumes entries and unsupported settings are errors naming the key") {
  const std::string one = R"({"volume": {"generator": "constant", "dims": [4, 4, 4]}})";
  struct Case {
    std::string text, expected;
  };
  const Case cases[] = {
      {R"({"volumes": [)" + one + "]}", "s.json: volumes: expected a list of 2 to 4 entries"},
      {R"({"volumes": [)" + one + "," + one + "," + one + "," + one + "," + one + "]}", "s.json: volumes: expected a list of 2 to 4"},
      {R"({"volumes": 3})", "s.json: volumes: expected a list of 2 to 4 entries"},
      {R"({"volumes": [)" + one + R"(, {"transfer": {"points": [[0, 1, 1, 1, 1]]}}]})", "s.json: volumes[1]: needs 'volume'"},
      {R"({"volumes": [)" + one + R"(, {"volume": {"generator": "constant"}, "camera": {}}]})",
       "s.json: volumes[1].camera: unknown key 'camera'"},
      {R"({"volume": {"generator": "paper"}, "volumes": [)" + one + "," + one + "]}",
       "s.json: volume: is not allowed with 'volumes'"},
      {R"({"transfer": {"points": [[0, 1, 1, 1, 1]]}, "volumes": [)" + one + "," + one + "]}",
       "s.json: transfer: is not allowed with 'volumes'"},
      {R"({"volumes": [)" + one + R"(, {"volume": {"generator": "constant", "dims": [4, 4, 0]}}]})",
       "s.json: volumes[1].volume.dims[2]"},
  };
  for (const Case& c : cases) {
    INFO(c.text);
    const std::string e = error_of(c.text);
    CHECK_MESSAGE(e.find(c.expected) != std::string::npos, e);
  }
  const Scene s = parse_scene(two_boxes(""), "s.json", "");
  struct Refused {
    void (*change)(Scene&);
    const char* expected;
  };
  const Refused refused[] = {
      {[](Scene& x) { x.render.classification = Classification::pre; }, "render.classification: pre with several volumes is not supported yet"},
      {[](Scene& x) {
         x.more_volumes[0].transfer = TransferFunction::from_labels({{1, {1, 1, 1, 1}}});
         x.render.storage = Storage::half;
       },
       "render.storage: half storage with label map cannot be"},
  };
  for (const test::Backend& b : test::backends())
    for (const Refused& r : refused) {
      INFO("backend ", b.name, ": ", r.expected);
      Scene x = s;
      r.change(x);
      CHECK_THROWS_WITH_AS(b.render(x), doctest::Contains(r.expected), InputError);
    }
}

}  // TEST_SUITE
