// Sampling and compositing against closed forms (docs/model.md sections 4 and 6).
#include <doctest/doctest.h>

#include <cmath>

#include "reference/reference.h"
#include "support/analytic.h"
#include "support/scenes.h"
#include "support/tolerances.h"

using namespace volcast;

TEST_SUITE("integrate") {

namespace {

const Grid kGrid{{9, 7, 11}, {1.0, 1.5, 0.8}, {-2.0, 1.0, 0.5}};
const Rgba kMedium{0.9, 0.5, 2.0, 0.3};
constexpr double kUnit = 0.7;

Camera oblique(Projection projection) {
  Camera c;
  c.center = {2.1, 5.4, 4.3};
  c.eye = c.center + Vec3d(14.0, -9.0, 6.5);
  c.up = {0.0, 0.2, 1.0};
  c.projection = projection;
  c.view_height = 16.0;
  c.fov_y = 50.0;
  c.width = 24;
  c.height = 18;
  return c;
}

// Checks every pixel of `s` against A = 1 - (1 - a)^(L / unit), C = c A (+ T background).
void check_homogeneous(const Scene& s, double tolerance) {
  const Image img = test::render_scalar(s).image;
  const long double lo[3] = {kGrid.box_lo().x, kGrid.box_lo().y, kGrid.box_lo().z};
  const long double hi[3] = {kGrid.box_hi().x, kGrid.box_hi().y, kGrid.box_hi().z};
  int hits = 0, misses = 0;
  for (int py = 0; py < s.camera.height; ++py)
    for (int px = 0; px < s.camera.width; ++px) {
      const long double L = test::chord_length_l(test::camera_ray_l(s.camera, px, py), lo, hi);
      // -> A = 1 - (1 - a)^(L / unit), C = c * A
      const double A = double(1 - std::pow(1 - (long double)kMedium.a, L / kUnit));
      double expect[4] = {kMedium.r * A, kMedium.g * A, kMedium.b * A, A};
      if (s.render.background) {
        for (int c = 0; c < 3; ++c) expect[c] += (1 - A) * (*s.render.background)[c];
        expect[3] = 1;
      }
      (L > 0 ? hits : misses)++;
      const float* p = img.pixel(px, py);
      INFO("pixel ", px, ",", py, " chord ", double(L));
      for (int c = 0; c < 4; ++c) CHECK(std::abs(double(p[c]) - expect[c]) <= tolerance);
    }
  // The view covers the box and some empty space around it
  CHECK(hits > 50);
  CHECK(misses > 10);
}

}  // namespace

TEST_CASE("a homogeneous medium gives A = 1 - (1 - a)^(L / unit) at any step, in double and float") {
  for (Projection proj : {Projection::orthographic, Projection::perspective})
    for (Precision prec : {Precision::float64, Precision::float32})
      // Steps that do and do not divide the chord, and one longer than any chord
      for (double step : {0.3, 0.7, 2.0, 50.0}) {
        Scene s = test::homogeneous_scene(kGrid, kMedium, kUnit);
        s.camera = oblique(proj);
        s.render.step = step;
        s.render.precision = prec;
        INFO("projection ", to_string(proj), " precision ", to_string(prec), " step ", step);
        check_homogeneous(s, prec == Precision::float64 ? test::kDoubleClosedForm : test::kFloatClosedForm);
      }
}

TEST_CASE("the background is composited under the volume and misses give exactly the background") {
  Scene s = test::homogeneous_scene(kGrid, kMedium, kUnit);
  s.camera = oblique(Projection::perspective);
  s.render.background = Vec3d(0.25, 0.5, 0.125);
  s.render.step = 0.7;
  check_homogeneous(s, test::kDoubleClosedForm);
  // A corner pixel misses the box: exactly (background, 1), in both precisions
  for (Precision prec : {Precision::float64, Precision::float32}) {
    s.render.precision = prec;
    const Image img = test::render_scalar(s).image;
    const float* p = img.pixel(0, 0);
    CHECK(p[0] == 0.25f);
    CHECK(p[1] == 0.5f);
    CHECK(p[2] == 0.125f);
    CHECK(p[3] == 1.0f);
  }
  // Without a background a miss is exactly transparent black
  s.render.background.reset();
  const Image img = test::render_scalar(s).image;
  for (int c = 0; c < 4; ++c) CHECK(img.pixel(0, 0)[c] == 0.0f);
}

TEST_CASE("midpoint segments integrate a linear ramp of extinction exactly at any step") {
  // sigma(t) = s0 + k (t - t_in) -> T = exp(-(s0 L + k L^2 / 2)), C = c (1 - T) for constant c
  auto run = [](auto zero, double step) {
    using Real = decltype(zero);
    const Real t_in = Real(1.25), t_out = Real(8.0), s0 = Real(0.05), k = Real(0.09);
    const Vec3<Real> c{Real(1), Real(0.5), Real(0.25)};
    auto segment = [&](Real m, Real d) {
      const Real sigma = s0 + k * (m - t_in);
      return std::make_pair(c, Real(-std::expm1(-sigma * d)));
    };
    const auto r = reference::integrate_ray<Real>(t_in, t_out, Real(step), Real(1), segment);
    const double L = double(t_out - t_in);
    const double T = std::exp(-(double(s0) * L + double(k) * L * L / 2));
    return std::make_pair(double(r.transmittance) - T, double(r.color.x) - (1 - T));
  };
  for (double step : {0.3, 0.7, 2.0, 10.0}) {
    INFO("step ", step);
    const auto [dt, dc] = run(0.0, step);
    CHECK(std::abs(dt) <= test::kDoubleExact);
    CHECK(std::abs(dc) <= test::kDoubleExact);
    const auto [ft, fc] = run(0.0f, step);
    CHECK(std::abs(ft) <= test::kFloatExact);
    CHECK(std::abs(fc) <= test::kFloatExact);
  }
}

TEST_CASE("segments cover the chord exactly: counts, the short last segment and tiny steps") {
  int calls = 0;
  double covered = 0, last = 0;
  auto segment = [&](double, double d) {
    ++calls;
    covered += d;
    last = d;
    return std::make_pair(Vec3d(0, 0, 0), 0.0);
  };
  // L = 1, step 0.3 -> 4 segments: 0.3, 0.3, 0.3, 0.1
  const auto r = reference::integrate_ray<double>(2.0, 3.0, 0.3, 1.0, segment);
  CHECK(r.samples == 4);
  CHECK(calls == 4);
  CHECK(covered == doctest::Approx(1.0).epsilon(1e-15));
  CHECK(last == doctest::Approx(0.1).epsilon(1e-12));
  // A tiny step: 10^6 segments, positions from k * step (no drift)
  calls = 0;
  covered = 0;
  const auto tiny = reference::integrate_ray<double>(0.0, 1.0, 1e-6, 1.0, segment);
  CHECK(tiny.samples == doctest::Approx(1e6).epsilon(1e-6));
  CHECK(covered == doctest::Approx(1.0).epsilon(1e-9));
}

TEST_CASE("early termination stops once 1 - T reaches the threshold; 1 gives the exact integral") {
  Scene s = test::homogeneous_scene(kGrid, {1, 1, 1, 0.5}, 1.0);
  s.camera = oblique(Projection::orthographic);
  s.render.step = 1.0;
  s.render.early_termination = 0.9;
  const RenderResult r = test::render_scalar(s);
  // alpha = 0.5 per segment: T = 0.5^n, and 1 - T >= 0.9 first at n = 4 (T = 0.0625)
  const float* centre = r.image.pixel(12, 9);
  CHECK(centre[3] == doctest::Approx(1 - 0.0625));
  CHECK(centre[0] == doctest::Approx(1 - 0.0625));
  // An opaque medium terminates after one segment at early_termination = 1 (T == 0 exactly)
  Scene o = test::homogeneous_scene(kGrid, {0.3, 0.6, 0.9, 1.0}, 1.0);
  o.camera = oblique(Projection::orthographic);
  const RenderResult opaque = test::render_scalar(o);
  const float* p = opaque.image.pixel(12, 9);
  CHECK(p[3] == 1.0f);
  CHECK(p[0] == 0.3f);
  CHECK(p[2] == 0.9f);
  int hits = 0;
  for (int y = 0; y < o.camera.height; ++y)
    for (int x = 0; x < o.camera.width; ++x) hits += opaque.image.pixel(x, y)[3] > 0;
  CHECK(opaque.stats.samples == std::uint64_t(hits));
}

TEST_CASE("rays along faces and edges, with signed-zero directions, give finite correct values") {
  // Box [0, 4]^3; orthographic camera looking down -z: direction (-0, -0, -1)
  const Grid grid{{5, 5, 5}, {1, 1, 1}, {0, 0, 0}};
  for (Precision prec : {Precision::float64, Precision::float32}) {
    Scene s = test::homogeneous_scene(grid, {1, 1, 1, 0.2}, 1.0);
    s.render.precision = prec;
    s.camera.eye = {2, 2, 10};
    s.camera.center = {2, 2, 0};
    s.camera.up = {0, 1, 0};
    s.camera.projection = Projection::orthographic;
    // 2x2 pixels over an 8-unit view: pixel centres at x, y = 2 -+ 2 = the box's edges
    s.camera.view_height = 8;
    s.camera.width = s.camera.height = 2;
    const Image edges = test::render_scalar(s).image;
    // 2x1 pixels over a 4-unit view: centres at x = 0 and x = 4, y = 2, on the faces
    s.camera.view_height = 4;
    s.camera.width = 2;
    s.camera.height = 1;
    const Image faces = test::render_scalar(s).image;
    // -> the chord is the full z extent 4: A = 1 - 0.8^4
    const double A = 1 - std::pow(0.8, 4);
    INFO("precision ", to_string(prec));
    for (const Image* img : {&edges, &faces})
      for (int y = 0; y < img->height(); ++y)
        for (int x = 0; x < img->width(); ++x) {
          CHECK(std::isfinite(img->pixel(x, y)[3]));
          CHECK(img->pixel(x, y)[3] == doctest::Approx(A).epsilon(1e-6));
        }
  }
}

TEST_CASE("a camera inside the volume integrates from the eye to the exit") {
  for (Precision prec : {Precision::float64, Precision::float32}) {
    Scene s = test::homogeneous_scene(kGrid, kMedium, kUnit);
    s.render.precision = prec;
    s.render.step = 0.3;
    s.camera = oblique(Projection::perspective);
    s.camera.eye = {1.0, 4.0, 3.0};  // inside the box
    s.camera.center = {5.0, 9.0, 8.0};
    s.camera.fov_y = 120;
    INFO("precision ", to_string(prec));
    const Image img = test::render_scalar(s).image;
    const long double lo[3] = {kGrid.box_lo().x, kGrid.box_lo().y, kGrid.box_lo().z};
    const long double hi[3] = {kGrid.box_hi().x, kGrid.box_hi().y, kGrid.box_hi().z};
    for (int py = 0; py < s.camera.height; ++py)
      for (int px = 0; px < s.camera.width; ++px) {
        const long double L = test::chord_length_l(test::camera_ray_l(s.camera, px, py), lo, hi);
        const double A = double(1 - std::pow(1 - (long double)kMedium.a, L / kUnit));
        CHECK(L > 0);
        CHECK(std::abs(img.pixel(px, py)[3] - A) <=
              (prec == Precision::float64 ? test::kDoubleClosedForm : test::kFloatClosedForm));
      }
  }
}

TEST_CASE("render statistics count the composited segments") {
  // Orthographic, looking down z through a box of z extent 8 (dims 9, spacing 1) at step 1:
  // every ray crosses the full extent -> 8 segments per pixel
  Scene s = test::homogeneous_scene(Grid{{9, 9, 9}, {1, 1, 1}, {0, 0, 0}}, {1, 1, 1, 0.01}, 1.0);
  s.camera.eye = {4, 4, 20};
  s.camera.center = {4, 4, 0};
  s.camera.up = {0, 1, 0};
  s.camera.projection = Projection::orthographic;
  s.camera.view_height = 4;
  s.camera.width = s.camera.height = 4;
  const RenderResult r = test::render_scalar(s);
  CHECK(r.stats.samples == 16 * 8);
  CHECK(r.image.metadata.numbers.at("samples") == 128.0);
  CHECK(r.image.metadata.strings.at("renderer") == "volcast scalar reference");
}

}  // TEST_SUITE
