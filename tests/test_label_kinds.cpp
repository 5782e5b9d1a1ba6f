// Functions by label of every kind a label takes and the image sampler by label (docs/model.md
// section 5(g)): a label whose function is 2D boxes classifies the intensity's value and
// gradient magnitude as the scene's own boxes do (5(f)); the image sampler filters the intensity
// in the device's trilinear image filter, the label still read from its buffer. Closed forms on
// every backend (one label everywhere is the plain scene of its boxes; two labels of different
// kinds along one ray), and the oracle against both kernel drivers, and bricks against the whole
// frame.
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
#include "support/pipeline_options.h"
#include "support/scenes.h"
#include "volcast/check.h"
#include "volcast/error.h"
#include "volcast/generators.h"
#include "volcast/image.h"
#include "volcast/scene.h"

using namespace volcast;

TEST_SUITE("label volume") {

namespace {

// The Marschner-Lobb field, lit, with shadows
std::string ml_scene(const std::string& transfer, const std::string& labels, const std::string& render = "") {
  return R"({"volume": {"generator": "marschner-lobb", "dims": [33, 33, 33]}, )" + labels + R"("transfer": )" + transfer +
         R"(, "lights": [{"type": "directional", "direction": [-1, -0.4, -0.8]}],
      "camera": {"width": 20, "height": 18},
      "render": {"step": 0.7, "shadows": true, "shadow_step": 1.1)" + render + "}}";
}

// Two boxes over value and gradient magnitude (the field's gradients reach ~0.3 per world unit)
const char* kBoxes = R"({"boxes": [{"value": [0.2, 0.8], "gradient": [0.05, 1], "rgba": [1, 0.5, 0.2, 0.4]},
                                   {"value": [0.55, 1], "rgba": [0.2, 0.6, 1, 0.3]}]})";
const char* kOther = R"({"points": [[0, 0, 1, 0, 0.5], [1, 0, 1, 0.5, 0.5]]})";

// The loosest limits `volcast check` gives a case of `kind` over `pixels` pixels (`hardware`: the
// device filters the sampler image in hardware, as GPUs do)
check::Tolerance loosest_limits(check::Kind kind, std::size_t pixels, bool hardware = false) {
  check::Measured m{0, 0};
  for (const check::Case& c : check::portability_cases())
    if (c.kind == kind) m = {std::max(m.max_abs, c.measured.max_abs), std::max(m.rmse, c.measured.rmse)};
  return check::limits(kind, m, pixels, hardware);
}

// Whether backend b's device filters images in hardware (any but a CPU's PoCL)
bool hardware_filtering(const test::Backend& b) {
  for (const DeviceInfo& d : test::devices_under_test())
    if (d.index == b.device) return d.type != "cpu";
  return false;
}

using test::check_within;

// x = 0 .. 16 along x (float32, 17^3) over labels `low` for x <= 7, `high` for x >= 8 (the
// boundary on the midplane x = 7.5), seen along -x through (8, 8, 8) by one orthographic ray
// from x = 40: a chord from x = 16 (t 24) to x = 0 (t 40), 17 half-voxel segments in the
// x >= 8 half, 15 in the other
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
  s.render.early_termination = 1;
  return s;
}

// The same frame: bit for bit on the oracles; on a device within float rounding (a label map of
// its own reads each label's full-step opacity from a table made in double, a label's label map
// computes it in float), the depth of at most one pixel a step off (where 1 - T crosses 0.5)
void check_same(const test::Backend& b, const Image& expected, const Image& actual) {
  if (b.device < 0) {
    CHECK(actual.rgba() == expected.rgba());
    CHECK(actual.depth() == expected.depth());
    return;
  }
  CHECK(diff_images(actual, expected).max_abs <= 2e-6);
  std::size_t off = 0;
  for (std::size_t i = 0; i < actual.depth().size(); ++i) off += actual.depth()[i] != expected.depth()[i] ? 1 : 0;
  CHECK(off <= 1);
}

// (the image holds floats: the double oracle within their rounding)
double tol(const test::Backend& b) { return b.is_float() ? 2e-5 : 2e-7; }

// The Marschner-Lobb field by the paper phantom's labels (0 to 3, 0 not listed: transparent),
// labels 1 and 3 2D boxes, 2 control points
const char* kMixed = R"({"volume": {"generator": "marschner-lobb", "dims": [41, 41, 41]},
      "label_volume": {"generator": "paper", "dims": [41, 41, 41]},
      "transfer": {"by_label": {"1": {"boxes": [{"value": [0.3, 1], "gradient": [0.02, 1], "rgba": [1, 1, 1, 0.3]}]},
                                "2": {"points": [[0, 1, 0, 0, 0.3], [1, 1, 0.5, 0, 0.6]]},
                                "3": {"boxes": [{"value": [0, 0.6], "rgba": [0, 0, 1, 0.5]},
                                                {"value": [0.4, 1], "gradient": [0.1, 2], "rgba": [1, 1, 0, 0.8]}]}}},
      "lights": [{"type": "directional", "direction": [-1, -0.4, -0.8]}],
      "camera": {"width": 40, "height": 36}, )";

}  // namespace

TEST_CASE("one label everywhere whose function is 2D boxes renders as the scene of those boxes, bit for bit") {
  const std::string labels =
      R"("label_volume": {"generator": "constant", "dims": [33, 33, 33], "dtype": "uint8", "value": 3}, )";
  const std::string boxes = kBoxes;
  // Label 3 listed; 3 not listed but label 0 (its boxes then by_label's alone, the scene's
  // transfer transparent); each beside a label of control points the volume does not hold
  const std::string by_labels[] = {R"({"by_label": {"3": )" + boxes + R"(, "1": )" + kOther + "}}",
                                   R"({"by_label": {"0": )" + boxes + R"(, "5": )" + kOther + "}}"};
  for (const std::string& render : {std::string(), std::string(R"(, "gradients": "on-the-fly")")})
    for (const std::string& by_label : by_labels) {
      const Scene s = parse_scene(ml_scene(by_label, labels, render), "s.json", "");
      const Scene plain = parse_scene(ml_scene(boxes, "", render), "s.json", "");
      REQUIRE(bool(s.by_label));
      CHECK(s.transfer.kind() == TransferFunction::Kind::points);
      for (const test::Backend& b : test::backends()) {
        INFO(by_label, render, " on ", b.name);
        const Image expected = b.render(plain).image;
        const Image actual = b.render(s).image;
        CHECK(actual.rgba() == expected.rgba());
        CHECK(actual.depth() == expected.depth());
        CHECK(*std::max_element(expected.rgba().begin(), expected.rgba().end()) > 0.05f);
      }
    }
}

TEST_CASE("along one ray a label of 2D boxes and a label of control points: the closed form on every backend") {
  // x >= 8: a red box over every value, gradient magnitude [g_lo, g_hi], opacity 0.1; x <= 7:
  // blue control points of opacity 0.05. The field's gradient magnitude on the ray is 1 inside,
  // 0.625 and 0.875 at its end samples (the faces' one-sided differences): within [0.5, 2]
  // everywhere, below 1.5 everywhere
  const TransferFunction blue = TransferFunction::from_points({{0, {0, 0, 1, 0.05}}}, 1.0);
  for (double g_lo : {0.5, 1.5}) {
    const TransferFunction red = TransferFunction::from_boxes({{-1, 17, g_lo, 2 * g_lo + 1, {1, 0, 0, 0.1}}}, 1.0);
    const Scene s = split_scene(1, 2, {{1, blue}, {2, red}});
    const double front = g_lo < 1 ? std::pow(0.9, 8.5) : 1.0;  // the transmittance of the x >= 8 half
    const double back = 1 - std::pow(0.95, 7.5);                // the other half's opacity
    for (const test::Backend& b : test::backends()) {
      INFO("gradient from ", g_lo, " on ", b.name);
      const Image img = b.render(s).image;
      const float* px = img.pixel(0, 0);
      CHECK(px[0] == doctest::Approx(1 - front).epsilon(tol(b)).scale(1));
      CHECK(px[2] == doctest::Approx(front * back).epsilon(tol(b)));
      CHECK(px[3] == doctest::Approx(1 - front * (1 - back)).epsilon(tol(b)));
    }
  }
}

TEST_CASE("labels of 2D boxes and of control points in one scene: the oracle and both kernel drivers within check's limits") {
  const std::string renders[] = {
      R"("render": {"step": 0.6, "background": [0.1, 0.1, 0.15], "shadows": true, "shadow_step": 1.3}})",
      R"("render": {"step": 0.6, "gradients": "on-the-fly", "interpolation": "catmull-rom",
                    "clip_planes": [{"point": [20, 20, 20], "normal": [0.3, 1, 0.2]}]}})",
  };
  const check::Tolerance t = loosest_limits(check::Kind::discrete, 40 * 36);
  for (const std::string& render : renders) {
    const Scene s = parse_scene(std::string(kMixed) + render, "s.json", "");
    const std::vector<test::Backend> backends = test::backends();
    const Image expected = backends.front().render(s).image;
    CHECK(*std::max_element(expected.rgba().begin(), expected.rgba().end()) > 0.3f);
    for (const test::Backend& b : backends) {
      if (b.device < 0) continue;
      INFO(render, " on ", b.name);
      check_within(expected, b.render(s).image, s, t);
    }
  }
}

TEST_CASE("the image sampler by label is the buffer sampler's frame within check's image limits, and the oracle's") {
  // Control points by the paper phantom's labels over the Marschner-Lobb field (float32, a FLOAT
  // image), and by the pipeline's labels over its blob (uint8, a UNORM_INT8 image), shaded; the
  // transfer table on and off
  const std::string text = R"({"volume": {"generator": "marschner-lobb", "dims": [41, 41, 41]},
      "label_volume": {"generator": "paper", "dims": [41, 41, 41]},
      "transfer": {"by_label": {"1": {"points": [[0, 1, 1, 1, 0.1], [1, 1, 1, 1, 0.5]]},
                                "2": {"points": [[0, 1, 0, 0, 0.3], [1, 1, 0.5, 0, 0.6]]},
                                "3": {"points": [[0, 0, 0, 1, 0.4], [1, 1, 1, 0, 0.9]]}}},
      "lights": [{"type": "directional", "direction": [-1, -0.4, -0.8]}], "camera": {"width": 40, "height": 36},
      "render": {"step": 0.6}})";
  Scene blob = test::pipeline_scene();
  test::add_light(blob);
  set_label_transfer(blob, test::pipeline_labels(*blob.volume),
                     {{0, TransferFunction::from_points({{0, {0, 0, 0, 0}}, {255, {0.3, 0.3, 1, 0.4}}}, 2.0)},
                      {1, test::pipeline_points()},
                      {2, TransferFunction::from_points({{0, {0, 0, 0, 0}}, {255, {0.2, 1, 0.3, 0.7}}}, 2.0)}});
  const Scene scenes[] = {parse_scene(text, "s.json", ""), blob};
  for (const Scene& scene : scenes)
    for (int table : {4096, 0}) {
      Scene buffer = scene;
      buffer.render.transfer_table = table;
      Scene images = buffer;
      images.render.sampler = Sampler::image;
      const std::size_t pixels = std::size_t(buffer.camera.width) * std::size_t(buffer.camera.height);
      const check::Tolerance discrete = loosest_limits(check::Kind::discrete, pixels);
      const Image oracle = test::backends().front().render(buffer).image;
      CHECK(*std::max_element(oracle.rgba().begin(), oracle.rgba().end()) > 0.3f);
      for (const test::Backend& b : test::backends()) {
        if (b.device < 0) continue;
        INFO(scene.volume_source, ", table ", table, " on ", b.name);
        const Image sampled = b.render(images).image;
        check_within(b.render(buffer).image, sampled, images,
                     loosest_limits(check::Kind::image, pixels, hardware_filtering(b)));
        if (!hardware_filtering(b)) check_within(oracle, sampled, images, discrete);
      }
    }
}

TEST_CASE("a frame by label with 2D boxes rendered brick by brick is the whole frame's, bit for bit") {
  const Scene s0 = parse_scene(std::string(kMixed) + R"("render": {"step": 0.7, "gradients": "on-the-fly",
      "early_termination": 1}})", "s.json", "");
  for (const DeviceInfo& d : test::devices_under_test())
    for (int packets : {-1, 0}) {
      INFO(d.label(), packets == 0 ? " [one ray]" : "");
      OpenClOptions o;
      o.device = std::to_string(d.index);
      o.packets = packets;
      Scene s = s0;
      const RenderResult whole = make_opencl_renderer(o)->render(s);
      s.render.max_device_bytes = 24 * 24 * 24 * 5;  // (float32 values and a byte of slot a voxel)
      const RenderResult bricked = make_opencl_renderer(o)->render(s);
      CHECK(bricked.stats.bricks == "2x2x2");
      CHECK(bricked.image.rgba() == whole.image.rgba());
      CHECK(bricked.image.depth() == whole.image.depth());
      CHECK(*std::max_element(whole.image.rgba().begin(), whole.image.rgba().end()) > 0.05f);
    }
}

TEST_CASE("one label everywhere whose function is a label map renders as the scene of that label map, bit for bit") {
  // The paper phantom (uint8 values 0 to 3) as the intensity, one label (3) everywhere: composite
  // lit with shadows, mip and minip (trilinear, so the label map's nearest voxels are not the
  // other labels' samples); unshaded with the B-spline (its coefficients' interpolant at the
  // nearest voxel, rounded)
  const std::string map =
      R"({"labels": {"0": [0.3, 0.3, 0.3, 0.01], "1": [1, 1, 1, 0.05], "2": [1, 0.3, 0.2, 0.3], "3": [0.2, 0.4, 1, 0.9]}})";
  auto text = [&](const std::string& transfer, const std::string& labels, const std::string& render) {
    return R"({"volume": {"generator": "paper", "dims": [33, 33, 33]}, )" + labels + R"("transfer": )" + transfer +
           R"(, "lights": [{"type": "directional", "direction": [-1, -0.4, -0.8]}], "camera": {"width": 20, "height": 18},
        "render": {"step": 0.7)" + render + "}}";
  };
  const std::string labels =
      R"("label_volume": {"generator": "constant", "dims": [33, 33, 33], "dtype": "uint8", "value": 3}, )";
  const std::string renders[] = {R"(, "shadows": true, "shadow_step": 1.1)", R"(, "mode": "mip")", R"(, "mode": "minip")"};
  for (const std::string& render : renders)
    for (const std::string& by_label :
         {R"({"by_label": {"3": )" + map + R"(, "1": )" + kOther + "}}", R"({"by_label": {"0": )" + map + "}}"}) {
      const Scene s = parse_scene(text(by_label, labels, render), "s.json", "");
      const Scene plain = parse_scene(text(map, "", render), "s.json", "");
      Scene unlit = s, unlit_plain = plain;
      unlit.lights.clear(), unlit_plain.lights.clear();
      unlit.render.interpolation = unlit_plain.render.interpolation = Interpolation::bspline;
      for (const test::Backend& b : test::backends()) {
        INFO(by_label, render, " on ", b.name);
        const Image expected = b.render(plain).image;
        check_same(b, expected, b.render(s).image);
        check_same(b, b.render(unlit_plain).image, b.render(unlit).image);
        CHECK(*std::max_element(expected.rgba().begin(), expected.rgba().end()) > 0.005f);
      }
    }
}

TEST_CASE("a label map inside a segment beside 2D boxes and control points: the oracle and both drivers within check's limits") {
  // The paper phantom (values 0 to 3) as the intensity; labels: a ball (1) over the phantom's
  // sphere's edge, a slab (2) through it, 0 elsewhere. Label 1 colours the phantom's values by
  // a label map, label 2 by 2D boxes, label 0 by control points (mip: points for 2)
  Scene s;
  GeneratorParams intensity;
  intensity.kind = GeneratorKind::paper;
  intensity.grid.dims = {41, 41, 41};
  s.volume = std::make_shared<const Volume>(generate(intensity));
  std::vector<std::uint8_t> l(41 * 41 * 41);
  for (std::size_t i = 0; i < l.size(); ++i) {
    const double x = double(i % 41), y = double(i / 41 % 41), z = double(i / (41 * 41));
    l[i] = std::hypot(x - 14, y - 20, z - 22) < 11 ? 1 : (z > 24 && z < 31 ? 2 : 0);
  }
  const auto labels = std::make_shared<const Volume>(Volume::copy(DataType::uint8, s.volume->grid(), l.data()));
  const TransferFunction map = TransferFunction::from_labels({{1, {1, 1, 1, 0.1}}, {2, {1, 0.3, 0.2, 0.4}}, {3, {0.2, 0.4, 1, 0.9}}});
  const TransferFunction boxes =
      TransferFunction::from_boxes({{0.5, 3.5, 0.05, 10, {1, 1, 0, 0.5}}, {1.5, 3.5, 0, 1e300, {0, 1, 0.4, 0.2}}});
  const TransferFunction points = TransferFunction::from_points({{0, {0, 0, 0, 0}}, {3, {0.6, 0.6, 0.6, 0.3}}});
  s.camera.eye = {60, -30, 50};
  s.camera.center = {20, 20, 20};
  s.camera.up = {0, 0, 1};
  s.camera.width = 40, s.camera.height = 36;
  s.render.step = 0.6;
  s.lights = {Light{}};
  s.lights[0].type = Light::Type::directional;
  s.lights[0].direction = {-1, -0.4, -0.8};
  const check::Tolerance t = loosest_limits(check::Kind::discrete, 40 * 36);
  for (RenderMode m : {RenderMode::composite, RenderMode::mip}) {  // (a minip of it is 0, the outside's)
    Scene scene = s;
    scene.render.mode = m;
    if (m == RenderMode::composite) scene.render.shadows = true;
    set_label_transfer(scene, labels, {{0, points}, {1, map}, {2, m == RenderMode::composite ? boxes : points}});
    const Image expected = test::backends().front().render(scene).image;
    CHECK(*std::max_element(expected.rgba().begin(), expected.rgba().end()) > 0.3f);
    for (const test::Backend& b : test::backends()) {
      if (b.device < 0) continue;
      INFO(int(m), " on ", b.name);
      check_within(expected, b.render(scene).image, scene, t);
    }
  }
}

TEST_CASE("2D boxes and label maps by label keep their exclusions, naming the label") {
  const std::string labels =
      R"("label_volume": {"generator": "constant", "dims": [33, 33, 33], "dtype": "uint8", "value": 3}, )";
  Scene s = parse_scene(ml_scene(std::string(R"({"by_label": {"3": )") + kBoxes + "}}", labels), "s.json", "");
  for (RenderMode m : {RenderMode::mip, RenderMode::average, RenderMode::isosurface}) {
    Scene mode = s;
    mode.render.mode = m;
    CHECK_THROWS_WITH_AS(make_scalar_renderer()->render(mode), doctest::Contains("render.mode: "), InputError);
    CHECK_THROWS_WITH_AS(make_scalar_renderer()->render(mode), doctest::Contains("with 2D boxes cannot be"), InputError);
  }
  Scene sampled = s;
  sampled.render.sampler = Sampler::image;
  CHECK_THROWS_WITH_AS(make_scalar_renderer()->render(sampled), doctest::Contains("transfer.by_label.3: 2D boxes with image sampler cannot be"),
                       InputError);
  // A label map: an integer volume, and no average or isosurface
  const std::string map = R"({"by_label": {"3": {"labels": {"1": [1, 1, 1, 1]}}}})";
  CHECK_THROWS_WITH_AS(parse_scene(ml_scene(map, labels), "s.json", ""),
                       doctest::Contains("s.json: transfer.by_label.3.labels: a label map needs an integer volume"),
                       InputError);
  Scene api = s;
  CHECK_THROWS_WITH_AS(set_label_transfer(api, s.by_label->labels, {{3, TransferFunction::from_labels({{1, {1, 1, 1, 1}}})}}),
                       doctest::Contains("transfer.by_label.3.labels: a label map needs an integer volume"), InputError);
  Scene paper = parse_scene(R"({"volume": {"generator": "paper", "dims": [33, 33, 33]}, )" + labels +
                                R"("transfer": )" + map + "}",
                            "s.json", "");
  for (RenderMode m : {RenderMode::average, RenderMode::isosurface}) {
    Scene mode = paper;
    mode.render.mode = m;
    CHECK_THROWS_WITH_AS(make_scalar_renderer()->render(mode), doctest::Contains("with label map cannot be"), InputError);
  }
}

}  // TEST_SUITE
