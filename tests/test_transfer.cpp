// Transfer functions and the stable opacity correction (docs/model.md section 5).
#include <doctest/doctest.h>

#include <cmath>

#include "reference/reference.h"
#include "volcast/error.h"
#include "volcast/transfer_function.h"

using namespace volcast;

TEST_SUITE("transfer") {

TEST_CASE("control points interpolate every channel linearly and clamp outside") {
  const TransferFunction tf = TransferFunction::from_points(
      {{10, {0, 0, 0, 0}}, {20, {1, 2, 4, 0.5}}, {40, {1, 0, 0, 1}}});
  const reference::PointsClassifier<double> ref(tf);
  // x = 15 is halfway between the first two points
  const Rgba m = tf.lookup(15);
  CHECK(m.r == doctest::Approx(0.5));
  CHECK(m.g == doctest::Approx(1.0));
  CHECK(m.b == doctest::Approx(2.0));
  CHECK(m.a == doctest::Approx(0.25));
  // x = 25 is a quarter of the way from 20 to 40
  const auto s = ref(25);
  CHECK(s.color.x == doctest::Approx(1.0));
  CHECK(s.color.y == doctest::Approx(1.5));
  CHECK(s.color.z == doctest::Approx(3.0));
  CHECK(s.opacity == doctest::Approx(0.625));
  // Clamped below the first and above the last point
  CHECK(ref(-100).opacity == 0.0);
  CHECK(ref(1e9).opacity == 1.0);
  CHECK(tf.lookup(1e9).r == 1.0);
}

TEST_CASE("two points at one value make a step, the later point winning at and above it") {
  const TransferFunction tf =
      TransferFunction::from_points({{0, {0, 0, 0, 0}}, {5, {0, 0, 0, 0}}, {5, {1, 1, 1, 1}}, {10, {1, 1, 1, 1}}});
  const reference::PointsClassifier<double> ref(tf);
  CHECK(ref(4.999).opacity == 0.0);
  CHECK(ref(5.0).opacity == 1.0);
  CHECK(tf.lookup(5.0).a == 1.0);
  CHECK(tf.lookup(4.999).a == 0.0);
}

TEST_CASE("a label map looks up exact labels; unlisted labels are transparent") {
  const TransferFunction tf = TransferFunction::from_labels({{1, {1, 1, 1, 0.1}}, {3, {1, 1, 0, 0.5}}});
  const reference::LabelClassifier<float> ref(tf, DataType::uint8);
  CHECK(ref(1).opacity == doctest::Approx(0.1f));
  CHECK(ref(2).opacity == 0.0f);
  CHECK(ref(3).color.y == 1.0f);
  CHECK(ref(255).opacity == 0.0f);
  const reference::LabelClassifier<double> neg(TransferFunction::from_labels({{-32768, {1, 0, 0, 1}}}), DataType::int16);
  CHECK(neg(-32768).opacity == 1.0);
  CHECK(neg(32767).opacity == 0.0);
}

TEST_CASE("segment opacity is 1 - (1 - a)^(d / unit), stable at the extremes") {
  using reference::segment_alpha;
  // a slab of exactly the unit distance has opacity a
  CHECK(segment_alpha(0.3, 2.0, 2.0) == doctest::Approx(0.3));
  // two units: 1 - 0.7^2 = 0.51
  CHECK(segment_alpha(0.3, 4.0, 2.0) == doctest::Approx(0.51));
  // a = 1 is opaque at any length, with no NaN, in float and double
  CHECK(segment_alpha(1.0, 1e-9, 1.0) == 1.0);
  CHECK(segment_alpha(1.0f, 1e-9f, 1.0f) == 1.0f);
  CHECK(segment_alpha(0.0, 5.0, 1.0) == 0.0);
  // tiny a and tiny d keep full relative precision: alpha ~ a d for a d << 1
  const double tiny = segment_alpha(1e-12, 1e-6, 1.0);
  CHECK(tiny == doctest::Approx(1e-18).epsilon(1e-9));
  const float tiny_f = segment_alpha(1e-7f, 1e-3f, 1.0f);
  CHECK(tiny_f == doctest::Approx(1e-10).epsilon(1e-5));
  // Composition law: two half segments compose to one full segment
  const double a = 0.8, h = segment_alpha(a, 0.5, 1.0);
  CHECK(1 - (1 - h) * (1 - h) == doctest::Approx(a).epsilon(1e-14));
}

TEST_CASE("transfer function input errors name the entry") {
  auto message = [](auto&& make) {
    try {
      make();
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  CHECK(message([] { TransferFunction::from_points({}); }).find("at least one") != std::string::npos);
  CHECK(message([] { TransferFunction::from_points({{1, {0, 0, 0, 0}}, {0, {0, 0, 0, 0}}}); })
            .find("points[1]: values must be non-decreasing") != std::string::npos);
  CHECK(message([] { TransferFunction::from_points({{0, {0, 0, 0, 1.5}}}); }).find("points[0]: opacity") !=
        std::string::npos);
  CHECK(message([] { TransferFunction::from_points({{0, {-1, 0, 0, 0}}}); }).find("points[0]: colour") !=
        std::string::npos);
  CHECK(message([] { TransferFunction::from_points({{0, {0, 0, 0, 0}}}, 0.0); }).find("opacity_unit_distance") !=
        std::string::npos);
  CHECK(message([] { TransferFunction::from_labels({{4, {0, 0, 0, NAN}}}); }).find("labels.\"4\"") !=
        std::string::npos);
}

}  // TEST_SUITE
