// 2D transfer functions over value and gradient magnitude (docs/model.md section 5(f))
// against closed forms, on the double and float oracles and every OpenCL device: a linear
// ramp has one gradient magnitude everywhere, a constant field has none.
#include <doctest/doctest.h>

#include <cmath>
#include <memory>
#include <string>
#include <vector>

#include "support/backends.h"
#include "support/scenes.h"
#include "volcast/error.h"

using namespace volcast;

TEST_SUITE("transfer 2d") {

namespace {

// f = slope * x on a 17^3 grid of spacing 1, seen straight down -z through (8, 8): every sample
// has the value 8 slope and the gradient (slope, 0, 0), along a chord of 16
Scene ramp(double slope, std::vector<TransferBox> boxes) {
  Scene s;
  s.volume = test::field_volume({17, 17, 17}, [slope](double x, double, double) { return slope * x; });
  s.transfer = TransferFunction::from_boxes(std::move(boxes));
  s.camera = test::looking_down({8, 8, 8}, 40, 0.01, 1, 1);
  s.render.step = 0.7;
  s.render.early_termination = 1.0;
  return s;
}

TransferBox box(double v_lo, double v_hi, double g_lo, double g_hi, Rgba rgba) {
  TransferBox b;
  b.value_lo = v_lo, b.value_hi = v_hi, b.gradient_lo = g_lo, b.gradient_hi = g_hi;
  b.rgba = rgba;
  return b;
}

double tol(const test::Backend& b) { return b.is_float() ? 2e-5 : 3e-7; }

// The pixel of a chord of 16 through a medium of colour c and opacity a per unit length
void check_medium(const test::Backend& b, const Scene& s, Rgba c) {
  const Image img = b.render(s).image;
  const double A = 1 - std::pow(1 - c.a, 16.0);
  CHECK(img.pixel(0, 0)[0] == doctest::Approx(c.r * A).epsilon(tol(b)));
  CHECK(img.pixel(0, 0)[2] == doctest::Approx(c.b * A).epsilon(tol(b)));
  CHECK(img.pixel(0, 0)[3] == doctest::Approx(A).epsilon(tol(b)));
}

}  // namespace

TEST_CASE("a box holds the samples whose value and gradient magnitude it spans") {
  const Rgba c{0.9, 0.5, 0.2, 0.1};
  for (const test::Backend& b : test::backends())
    for (bool precomputed : {false, true}) {
      INFO("backend ", b.name, precomputed ? ", precomputed gradients" : ", gradients on the fly");
      auto with = [&](std::vector<TransferBox> boxes) {
        Scene s = ramp(2, std::move(boxes));  // value 16, gradient magnitude 2
        s.render.gradients = precomputed ? Gradients::precomputed : Gradients::on_the_fly;
        return s;
      };
      check_medium(b, with({box(10, 20, 1, 3, c)}), c);
      check_medium(b, with({box(10, 20, 0, 1e300, c)}), c);                 // any gradient
      check_medium(b, with({box(10, 20, 3, 5, c)}), {0, 0, 0, 0});          // too steep a box
      check_medium(b, with({box(20, 30, 1, 3, c)}), {0, 0, 0, 0});          // another value
      check_medium(b, with({box(0, 9, 0, 9, c), box(16, 17, 1.5, 2.5, c)}), c);  // the second box
    }
}

TEST_CASE("overlapping boxes add their optical depths and mix their colours by opacity") {
  const Rgba c1{1, 0, 0, 0.1}, c2{0, 0, 1, 0.3};
  const double a = 1 - (1 - c1.a) * (1 - c2.a);
  const Rgba mixed{(c1.a * c1.r + c2.a * c2.r) / (c1.a + c2.a), 0, (c1.a * c1.b + c2.a * c2.b) / (c1.a + c2.a), a};
  for (const test::Backend& b : test::backends()) {
    INFO("backend ", b.name);
    check_medium(b, ramp(2, {box(10, 20, 1, 3, c1), box(15, 17, 0, 2, c2)}), mixed);
    // The same two boxes in the other order: the same medium
    check_medium(b, ramp(2, {box(15, 17, 0, 2, c2), box(10, 20, 1, 3, c1)}), mixed);
  }
  // lookup(value, gradient) is the same classification
  const TransferFunction tf = TransferFunction::from_boxes({box(10, 20, 1, 3, c1), box(15, 17, 0, 2, c2)});
  CHECK(tf.lookup(16, 2).a == doctest::Approx(a));
  CHECK(tf.lookup(16, 2.5).a == doctest::Approx(c1.a));
  CHECK(tf.lookup(16, 5).a == 0);
  CHECK(tf.lookup(16).a == doctest::Approx(a));  // any gradient: the most it can be
  CHECK(tf.max_opacity_on(0, 9) == 0);
  CHECK(tf.max_opacity_on(0, 12) == doctest::Approx(c1.a));
}

TEST_CASE("a constant field has gradient 0: only boxes reaching 0 show it") {
  const Rgba c{0.3, 0.8, 0.4, 0.05};
  for (const test::Backend& b : test::backends()) {
    INFO("backend ", b.name);
    check_medium(b, ramp(0, {box(-1, 1, 0, 0.5, c)}), c);
    check_medium(b, ramp(0, {box(-1, 1, 0.1, 1, c)}), {0, 0, 0, 0});
  }
}

TEST_CASE("2D transfer functions are refused where they have no meaning, and bad boxes name the box") {
  Scene s = ramp(2, {box(10, 20, 1, 3, {1, 1, 1, 0.1})});
  s.render.mode = RenderMode::mip;
  CHECK_THROWS_WITH_AS(s.validate(), doctest::Contains("render.mode: mip with 2D boxes cannot be"), InputError);
  s.render.mode = RenderMode::composite;
  s.render.classification = Classification::preintegrated;
  CHECK_THROWS_WITH_AS(make_scalar_renderer()->render(s), doctest::Contains("render.classification: preintegrated"),
                       InputError);
  auto refuse = [](const std::string& boxes, const std::string& part) {
    INFO(boxes);
    CHECK_THROWS_WITH_AS(parse_scene(R"({"volume": {"generator": "linear", "dims": [8, 8, 8]}, "transfer": {"boxes": )" +
                                         boxes + "}}",
                                     "s.json", ""),
                         doctest::Contains(part.c_str()), InputError);
  };
  refuse("[]", "s.json: transfer.boxes: expected a non-empty array");
  refuse(R"([{"value": [5, 1], "rgba": [1, 1, 1, 0.1]}])", "s.json: transfer.boxes[0].value: expected finite [lo, hi] with lo <= hi");
  refuse(R"([{"value": [0, 1], "gradient": [-1, 2], "rgba": [1, 1, 1, 0.1]}])",
         "s.json: transfer.boxes[0].gradient: expected [lo, hi] with 0 <= lo <= hi");
  refuse(R"([{"value": [0, 1], "rgba": [1, 1, 1, 1.5]}])", "s.json: transfer.boxes[0].rgba: opacity must be in [0, 1]");
  refuse(R"([{"value": [0, 1]}])", "s.json: transfer.boxes[0]: needs 'rgba'");
  refuse(R"([{"value": [0, 1], "rgba": [1, 1, 1, 0.1], "colour": 3}])", "colour");
  refuse(R"([{"value": [0], "rgba": [1, 1, 1, 0.1]}])", "s.json: transfer.boxes[0].value");
  // A scene file's boxes are the C++ ones
  const Scene parsed = parse_scene(R"({"volume": {"generator": "linear", "dims": [8, 8, 8]},
      "transfer": {"boxes": [{"value": [0.2, 0.6], "gradient": [0.5, 2], "rgba": [1, 0.5, 0, 0.2]}, {"value": [0.7, 1], "rgba": [0, 0, 1, 0.4]}]}})",
                                   "s.json", "");
  REQUIRE(parsed.transfer.kind() == TransferFunction::Kind::boxes);
  REQUIRE(parsed.transfer.boxes().size() == 2);
  CHECK(parsed.transfer.boxes()[0].gradient_hi == 2);
  CHECK(parsed.transfer.boxes()[1].gradient_lo == 0);
  CHECK(parsed.transfer.boxes()[1].gradient_hi > 1e299);  // no gradient: any
}

}  // TEST_SUITE
