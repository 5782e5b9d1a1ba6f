// The accuracy knobs' closed forms and bounds (docs/accuracy.md, "Measured in the tests"):
// quadrature order, jittered quadrature, compensated accumulation and the kernel math
// options, on every backend.
#include <doctest/doctest.h>

#include <cmath>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "reference/reference.h"
#include "support/analytic.h"
#include "support/backends.h"
#include "support/scenes.h"
#include "volcast/devices.h"
#include "volcast/error.h"

using namespace volcast;

TEST_SUITE("knobs") {

TEST_CASE("quadrature: left is first order, midpoint second order on a curved extinction") {
  // sigma(t) = 0.02 + 0.01 t^2 on [0, 6]: tau = 0.12 + 0.72 = 0.84
  const double exact_tau = 0.02 * 6 + 0.01 * 216 / 3;
  auto tau_for = [&](double step, double fraction) {
    auto segment = [](double t, double d) {
      return std::make_pair(Vec3d(0, 0, 0), -std::expm1(-(0.02 + 0.01 * t * t) * d));
    };
    const auto r = reference::integrate_ray<double>(0.0, 6.0, step, 1.0, segment, fraction);
    return -std::log(r.transmittance);
  };
  for (const auto& c : {std::pair{0.0, 1.0}, std::pair{0.5, 2.0}}) {
    const double fraction = c.first, order = c.second;
    const double e1 = std::abs(tau_for(0.2, fraction) - exact_tau), e2 = std::abs(tau_for(0.1, fraction) - exact_tau);
    INFO("fraction ", fraction, " errors ", e1, " ", e2);
    // Halving the step divides the error by 2^order
    CHECK(e1 / e2 == doctest::Approx(std::pow(2.0, order)).epsilon(0.05));
  }
}

TEST_CASE("jittered quadrature: the same seed is bit-identical, and the mean over K seeds converges at K^-1/2") {
  Scene s;
  auto v = std::make_shared<Volume>(DataType::float32, Grid{{9, 9, 9}, {1, 1, 1}, {0, 0, 0}});
  for (std::uint64_t k = 0; k < 9; ++k)
    for (std::uint64_t j = 0; j < 9; ++j)
      for (std::uint64_t i = 0; i < 9; ++i) v->set_value(i, j, k, double(i + j * k) / 72.0);
  s.volume = v;
  s.transfer = TransferFunction::from_points({{0, {1, 1, 1, 0}}, {1, {1, 0.5, 0.2, 0.3}}});
  s.camera.eye = {20, 15, 12};
  s.camera.center = {4, 4, 4};
  s.camera.up = {0, 0, 1};
  s.camera.width = s.camera.height = 12;
  s.render.quadrature = Quadrature::jittered;
  s.render.seed = 7;
  s.render.step = 0.8;
  const std::vector<test::Rendered> a = test::render_everywhere(s), b = test::render_everywhere(s);
  for (std::size_t i = 0; i < a.size(); ++i) {
    INFO(a[i].backend);
    CHECK(a[i].image.rgba() == b[i].image.rgba());
    // Every backend computes the same jitter: within float rounding of the double oracle
    CHECK(diff_images(a[0].image, a[i].image).max_abs <= 2e-5);
  }
  s.render.seed = 8;
  CHECK(test::render_scalar(s).image.rgba() != a[0].image.rgba());

  // The mean optical depth over K seeds against the exact integral of a curved extinction:
  // jittered midpoints are unbiased, so the error of a K-seed mean has a spread of sigma /
  // sqrt(K). Its RMS over 64 disjoint batches of seeds, at K = 16 and at K = 256, falls by
  // sqrt(16) = 4 (the RMS of 64 draws is within about 9% of its expectation: [3, 5.3] is
  // over 3 standard deviations each way, while K^-1/4 would give 2 and K^-1 16)
  const double exact_tau = 0.02 * 6 + 0.01 * 216 / 3;
  auto batch_rms = [&](std::uint32_t K) {
    double sum_squares = 0;
    for (std::uint32_t batch = 0; batch < 64; ++batch) {
      double sum = 0;
      for (std::uint32_t i = 0; i < K; ++i) {
        const double j = reference::jitter_fraction(3, 5, 64, batch * K + i + 1000 * K);
        auto segment = [](double t, double d) {
          return std::make_pair(Vec3d(0, 0, 0), -std::expm1(-(0.02 + 0.01 * t * t) * d));
        };
        sum += -std::log(reference::integrate_ray<double>(0.0, 6.0, 1.5, 1.0, segment, j).transmittance);
      }
      sum_squares += (sum / K - exact_tau) * (sum / K - exact_tau);
    }
    return std::sqrt(sum_squares / 64);
  };
  const double e16 = batch_rms(16), e256 = batch_rms(256);
  INFO("RMS errors of the mean ", e16, " (16 seeds) ", e256, " (256 seeds), ratio ", e16 / e256);
  CHECK(e16 / e256 >= 3);
  CHECK(e16 / e256 <= 5.3);
}

TEST_CASE("accumulation: 1e6 segments of total optical depth 1 give T = e^-1 to 1e-5, compensated product and optical depth") {
  // Chord 8 straight down, step 8e-6: 1e6 segments, -log(1 - a) = 1/8 per unit
  Scene s = test::homogeneous_scene(Grid{{9, 9, 9}, {1, 1, 1}, {0, 0, 0}}, {1, 1, 1, -std::expm1(-0.125)});
  s.camera = test::looking_down({4, 4, 4}, 20, 2, 2, 1);
  s.render.step = 8e-6;
  const double A = 1 - std::exp(-1.0);
  for (Accumulation acc : {Accumulation::optical_depth, Accumulation::product}) {
    s.render.accumulation = acc;
    for (const test::Rendered& r : test::render_everywhere(s)) {
      const double error = std::abs(r.image.pixel(0, 0)[3] - A);
      INFO(r.backend, " accumulation ", to_string(acc), " error ", error);
      // Both compensated (model 6): a few rounding units whatever the segment count (the plain
      // float product T *= 1 - a was 2e-2 off here)
      CHECK(error <= 1e-5);
      CHECK(std::isfinite(r.image.pixel(0, 0)[3]));
    }
  }
}

TEST_CASE("accumulation: the default product stays on the closed form at 150,000 segments and just under the 2^24 cap") {
  // A homogeneous cube [0, 15]^3 seen straight down: alpha = 1 - (1 - a)^15 for every pixel,
  // at step 1e-4 (150,000 segments: the plain float product was 4.4e-4 off on OpenCL) and at
  // the smallest step the cap allows (2^24 segments on the box's diagonal: 9.7 million here)
  const double a = 0.05, A = 1 - std::pow(1 - a, 15.0);
  Scene s = test::homogeneous_scene(Grid{{16, 16, 16}, {1, 1, 1}, {0, 0, 0}}, {0.8, 0.6, 0.4, a});
  s.camera = test::looking_down({7.5, 7.5, 7.5}, 40, 2, 3, 2);
  for (double step : {1e-4, 15.0 * std::sqrt(3.0) / double((1 << 24) - 4096)}) {
    s.render.step = step;
    for (const test::Rendered& r : test::render_everywhere(s)) {
      double worst = 0;
      for (int y = 0; y < 2; ++y)
        for (int x = 0; x < 3; ++x) worst = std::max(worst, std::abs(double(r.image.pixel(x, y)[3]) - A));
      INFO(r.backend, " step ", step, " worst alpha error ", worst);
      // a few rounding units (2.3e-9 measured on PoCL, the float output's own rounding of A);
      // the plain float product was 2.4e-4 and 1.9e-3 off here
      CHECK(worst <= 2e-6);
    }
  }
}

TEST_CASE("fast and native kernel math stay within 2e-3 of the oracle on tiny steps, face rays and far cameras") {
  struct Case {
    const char* name;
    Scene scene;
  };
  std::vector<Case> cases;
  {
    Scene s = test::homogeneous_scene(Grid{{9, 9, 9}, {1, 1, 1}, {0, 0, 0}}, {1, 1, 1, -std::expm1(-0.125)});
    s.camera = test::looking_down({4, 4, 4}, 20, 2, 2, 1);
    s.render.step = 8e-5;
    s.render.accumulation = Accumulation::optical_depth;
    cases.push_back({"tiny steps", s});
  }
  {
    Scene s = test::homogeneous_scene(Grid{{5, 5, 5}, {1, 1, 1}, {0, 0, 0}}, {1, 1, 1, 0.2});
    s.camera = test::looking_down({2, 2, 0}, 10, 8, 2, 2);
    cases.push_back({"rays on edges", s});
  }
  {
    Scene s = test::homogeneous_scene(Grid{{11, 11, 11}, {1, 1, 1}, {0, 0, 0}}, {1, 1, 1, 0.2});
    s.camera.center = {5, 5, 5};
    s.camera.eye = Vec3d(5, 5, 5) + 1e7 * normalize(Vec3d(0.3, -0.2, 1));
    s.camera.up = {0, 1, 0};
    s.camera.fov_y = 7.0 / 1e7 * 57.2957795;
    s.camera.width = 7;
    s.camera.height = 5;
    cases.push_back({"far camera", s});
  }
  for (Case& c : cases) {
    const Image reference = test::render_scalar(c.scene).image;
    for (const DeviceInfo& d : test::devices_under_test())
      for (KernelMath math : {KernelMath::standard, KernelMath::fast, KernelMath::native}) {
        c.scene.render.kernel_math = math;
        OpenClOptions o;
        o.device = std::to_string(d.index);
        // (a non-finite pixel would make render() throw: the final guard)
        Image img;
        const std::string name = c.name;
        INFO(name, " ", to_string(math), " on ", d.label());
        REQUIRE_NOTHROW(img = make_opencl_renderer(o)->render(c.scene).image);
        const ImageDiff diff = diff_images(reference, img);
        // The default is float IEEE: 1e-4; fast and native trade ulps for speed: 2e-3, 4x
        // the largest measured (5.0e-4, native on 1e5 tiny steps; docs/accuracy.md)
        CHECK(diff.max_abs <= (math == KernelMath::standard ? 1e-4 : 2e-3));
        MESSAGE(name, ", kernel_math ", to_string(math), ", ", d.label(), ": max abs ", diff.max_abs);
      }
  }
}

}  // TEST_SUITE
