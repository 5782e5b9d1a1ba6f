// The robust slab test at its edge cases (docs/model.md section 3).
#include <doctest/doctest.h>

#include <cmath>

#include "reference/reference.h"

using namespace volcast;
using reference::intersect_box;
using reference::Ray;

TEST_SUITE("intersect") {

namespace {
const Vec3d kLo{0, 0, 0}, kHi{2, 3, 4};

void check_finite(const reference::Chord<double>& c) {
  CHECK(std::isfinite(c.t_in));
  CHECK(std::isfinite(c.t_out));
}
}  // namespace

TEST_CASE("an oblique ray through the box gives the exact entry and exit") {
  // From (-1, 1, 1) along +x: enters at x = 0 (t = 1), leaves at x = 2 (t = 3)
  const auto c = intersect_box(Ray<double>{{-1, 1, 1}, {1, 0, 0}}, kLo, kHi);
  REQUIRE(c);
  CHECK(c->t_in == 1.0);
  CHECK(c->t_out == 3.0);
  // A diagonal: from (-1, -1, -1) along (1,1,1)/sqrt(3) -> x = 2 is reached first at t = 3 sqrt(3)
  const double s = 1 / std::sqrt(3.0);
  const auto d = intersect_box(Ray<double>{{-1, -1, -1}, {s, s, s}}, kLo, kHi);
  REQUIRE(d);
  CHECK(d->t_in == doctest::Approx(std::sqrt(3.0)));
  CHECK(d->t_out == doctest::Approx(3 * std::sqrt(3.0)));
}

TEST_CASE("axis-parallel rays with signed zeros are defined, on faces too") {
  for (double zero : {0.0, -0.0}) {
    INFO("zero sign ", std::signbit(zero));
    // Inside the slabs of y and z: parallel to them, crossing x
    auto c = intersect_box(Ray<double>{{-1, 1.5, 2}, {1, zero, zero}}, kLo, kHi);
    REQUIRE(c);
    check_finite(*c);
    CHECK(c->t_out - c->t_in == 2.0);
    // Exactly on the faces y = 0 and z = 4 (the box is closed): still inside, never NaN
    c = intersect_box(Ray<double>{{-1, 0, 4}, {1, zero, zero}}, kLo, kHi);
    REQUIRE(c);
    check_finite(*c);
    CHECK(c->t_out - c->t_in == 2.0);
    // Just outside y = 0: a miss
    CHECK_FALSE(intersect_box(Ray<double>{{-1, -1e-12, 2}, {1, zero, zero}}, kLo, kHi));
  }
}

TEST_CASE("a ray whose origin lies on a face starts there") {
  const auto c = intersect_box(Ray<double>{{0, 1, 1}, {1, 0, 0}}, kLo, kHi);
  REQUIRE(c);
  CHECK(c->t_in == 0.0);
  CHECK(c->t_out == 2.0);
  // Leaving through the face it starts on: t_out == t_in == 0, no chord -> a miss
  CHECK_FALSE(intersect_box(Ray<double>{{0, 1, 1}, {-1, 0, 0}}, kLo, kHi));
}

TEST_CASE("rays through an edge or a corner only touching the box miss; along an edge they hit") {
  const double s = 1 / std::sqrt(2.0);
  // Touches the edge x = 0, y = 0 at one point
  CHECK_FALSE(intersect_box(Ray<double>{{-1, 1, 2}, {s, -s, 0}}, kLo, kHi));
  // Touches the corner (0, 0, 0)
  const double r = 1 / std::sqrt(3.0);
  CHECK_FALSE(intersect_box(Ray<double>{{-1, 1, 1}, {r, -r, -r}}, kLo, kHi));
  // Runs along the edge x = 0, y = 0 (closed box): the full edge
  const auto c = intersect_box(Ray<double>{{0, 0, -1}, {0, 0, 1}}, kLo, kHi);
  REQUIRE(c);
  CHECK(c->t_in == 1.0);
  CHECK(c->t_out == 5.0);
  // Through a corner into the interior: enters at the corner
  const auto d = intersect_box(Ray<double>{{-1, -1, -1}, {r, r, r}}, kLo, kHi);
  REQUIRE(d);
  CHECK(d->t_in == doctest::Approx(std::sqrt(3.0)));
}

TEST_CASE("a camera inside the box gets t_in = 0 and boxes behind the ray are missed") {
  const auto c = intersect_box(Ray<double>{{1, 1, 1}, {0, 0, 1}}, kLo, kHi);
  REQUIRE(c);
  CHECK(c->t_in == 0.0);
  CHECK(c->t_out == 3.0);
  CHECK_FALSE(intersect_box(Ray<double>{{1, 1, 10}, {0, 0, 1}}, kLo, kHi));
}

TEST_CASE("tiny direction components give finite, correct chords in float and double") {
  const float tiny = 1e-30f;
  const auto c = intersect_box(Ray<float>{{-1, 1, 1}, {1, tiny, -tiny}}, Vec3f(kLo), Vec3f(kHi));
  REQUIRE(c);
  CHECK(std::isfinite(c->t_in));
  CHECK(std::isfinite(c->t_out));
  CHECK(c->t_out - c->t_in == doctest::Approx(2.0f));
}

}  // TEST_SUITE
