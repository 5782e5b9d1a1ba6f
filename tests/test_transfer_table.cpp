// The tabulated classification of control points and its error bound (docs/model.md 5(d)).
#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <string>
#include <vector>

#include "reference/reference.h"
#include "transfer_table.h"
#include "volcast/error.h"
#include "volcast/renderer.h"
#include "volcast/scene.h"
#include "volcast/transfer_function.h"

using namespace volcast;

namespace {

// The exact model: the control points classified, then corrected for a full step (5(a))
struct Exact {
  double c[3];
  double alpha;
  double log1m;
};

Exact exact(const TransferFunction& tf, double x, double step) {
  const reference::Sample<double> s = reference::PointsClassifier<double>(tf)(x);
  const double alpha = s.opacity >= 1 ? 1.0 : reference::segment_alpha(s.opacity, step, tf.opacity_unit_distance());
  return {{s.color.x * alpha, s.color.y * alpha, s.color.z * alpha}, alpha,
          s.opacity >= 1 ? -INFINITY : std::log1p(-s.opacity)};
}

// A random transfer function: ramps, plateaus, a step, sometimes an opaque point
TransferFunction random_tf(std::mt19937& rng) {
  std::uniform_real_distribution<double> u(0, 1);
  const int n = 2 + int(rng() % 6);
  std::vector<ControlPoint> pts;
  double x = -50 + 100 * u(rng);
  for (int i = 0; i < n; ++i) {
    const bool step = i > 0 && rng() % 5 == 0;
    if (!step) x += 1 + 80 * u(rng);
    const double a = rng() % 7 == 0 ? 1.0 : rng() % 4 == 0 ? 0.0 : u(rng);
    pts.push_back({x, {3 * u(rng), u(rng), u(rng), a}});
  }
  return TransferFunction::from_points(pts, 0.2 + 3 * u(rng));
}

}  // namespace

TEST_SUITE("transfer table") {

TEST_CASE("the table interpolates within its stated bound, cell by cell, for every channel") {
  std::mt19937 rng(20261217);
  std::uniform_real_distribution<double> u(0, 1);
  for (int trial = 0; trial < 60; ++trial) {
    const TransferFunction tf = random_tf(rng);
    const double step = 0.05 + 4 * u(rng);
    const int size = 2 + int(rng() % 300);
    const double lo = tf.points().front().value - 20 * u(rng), hi = tf.points().back().value + 20 * u(rng);
    const TransferTable t = build_transfer_table(tf, lo, hi, step, size);
    REQUIRE(t.size == size);
    REQUIRE(t.cell_bound.size() == std::size_t(size - 1));
    for (int k = 0; k < 400; ++k) {
      const double x = t.v_lo + (t.v_hi - t.v_lo) * u(rng);
      int i = 0;
      double f = 0;
      table_coordinate(t, x, i, f);
      const TableSample<double> s = lookup_table(t, x);
      const Exact e = exact(tf, x, step);
      const double bound = t.cell_bound[std::size_t(i)] * (1 + 1e-9) + 1e-12;
      INFO("trial ", trial, ", x ", x, ", cell ", i, ", bound ", bound);
      CHECK(std::abs(s.alpha - e.alpha) <= bound);
      CHECK(std::abs(s.color.x - e.c[0]) <= bound);
      CHECK(std::abs(s.color.y - e.c[1]) <= bound);
      CHECK(std::abs(s.color.z - e.c[2]) <= bound);
      if (std::isfinite(t.log1m_error_bound) && std::isfinite(e.log1m))
        CHECK(std::abs(lookup_log1m(t, x) - e.log1m) <= t.log1m_error_bound * (1 + 1e-9) + 1e-12);
      CHECK(t.cell_bound[std::size_t(i)] <= t.error_bound);
    }
  }
}

TEST_CASE("on one linear piece the bound is second order: doubling the nodes quarters it, and it is attained") {
  // A ramp of opacity 0.05 -> 0.7 and colour 0.2 -> 1 over [10, 90]; the table over exactly it
  const TransferFunction tf =
      TransferFunction::from_points({{10, {0.2, 0.2, 0.2, 0.05}}, {90, {1, 1, 1, 0.7}}}, 1.0);
  const double step = 0.5;
  double previous = 0;
  for (int size : {17, 33, 65, 129}) {
    const TransferTable t = build_transfer_table(tf, 10, 90, step, size);
    // The worst measured error, found densely, stays under the bound and is a fair share of it
    double worst = 0;
    for (int k = 0; k <= 20000; ++k) {
      const double x = 10 + 80 * k / 20000.0;
      const TableSample<double> s = lookup_table(t, x);
      const Exact e = exact(tf, x, step);
      worst = std::max({worst, std::abs(s.alpha - e.alpha), std::abs(s.color.x - e.c[0])});
    }
    INFO("size ", size, ", bound ", t.error_bound, ", worst ", worst);
    CHECK(worst <= t.error_bound);
    CHECK(worst >= 0.2 * t.error_bound);
    if (previous > 0) {
      // h^2 scaling: (N - 1) doubles from one size to the next
      CHECK(previous / t.error_bound == doctest::Approx(4.0).epsilon(0.15));
    }
    previous = t.error_bound;
  }
}

TEST_CASE("nodes are exact; a constant function or a degenerate range gives the function's value everywhere") {
  const TransferFunction ramp = TransferFunction::from_points({{0, {1, 0.5, 0, 0}}, {100, {0, 0.5, 1, 0.9}}}, 2.0);
  const TransferTable t = build_transfer_table(ramp, 0, 100, 1.5, 11);
  for (int i = 0; i < t.size; ++i) {
    const TableSample<double> s = lookup_table(t, t.node(i));
    const Exact e = exact(ramp, t.node(i), 1.5);
    CHECK(s.alpha == doctest::Approx(e.alpha).epsilon(1e-14));
    CHECK(s.color.x == doctest::Approx(e.c[0]).epsilon(1e-14));
  }
  // A constant function: every entry equal, bound 0
  const TransferFunction flat = TransferFunction::from_points({{5, {0.3, 0.6, 0.9, 0.25}}}, 1.0);
  const TransferTable c = build_transfer_table(flat, -10, 10, 1, 64);
  CHECK(c.error_bound == 0);
  const Exact ef = exact(flat, 0, 1);
  for (double x : {-10.0, -3.3, 0.0, 7.7, 10.0}) CHECK(lookup_table(c, x).alpha == doctest::Approx(ef.alpha).epsilon(1e-15));
  // Every sample one value (a constant volume) on the ramp: widened, still the value there
  const TransferTable d = build_transfer_table(ramp, 40, 40, 1.5, 256);
  CHECK(float(d.x_lo) < float(d.x_hi));
  const Exact e40 = exact(ramp, 40, 1.5);
  for (double x : {39.0, 40.0, 41.0}) {
    CHECK(lookup_table(d, x).alpha == doctest::Approx(e40.alpha).epsilon(1e-14));
    CHECK(lookup_table(d, x).color.z == doctest::Approx(e40.c[2]).epsilon(1e-14));
  }
  CHECK(d.error_bound == 0);
  // Outside the points' span the function is constant, so the table spans only the points
  const TransferTable w = build_transfer_table(ramp, -1000, 1000, 1.5, 101);
  CHECK(w.x_lo == 0);
  CHECK(w.x_hi == 100);
  CHECK(lookup_table(w, -500.0).alpha == lookup_table(w, 0.0).alpha);
  CHECK(lookup_table(w, 900.0).alpha == doctest::Approx(exact(ramp, 900, 1.5).alpha).epsilon(1e-14));
}

TEST_CASE("an opaque point keeps log(1 - a) finite in the table and gives alpha 1 there") {
  const TransferFunction tf = TransferFunction::from_points({{0, {1, 1, 1, 0}}, {10, {1, 1, 1, 1}}}, 1.0);
  const TransferTable t = build_transfer_table(tf, 0, 10, 0.5, 11);
  CHECK(t.log1m.back() == kLog1mOpaque);
  CHECK(lookup_table(t, 10.0).alpha == 1.0);
  CHECK(std::isfinite(lookup_log1m(t, 9.5)));
  CHECK(-std::expm1(0.5 * lookup_log1m(t, 9.99)) > 0.999);
  CHECK(!std::isfinite(t.log1m_error_bound));  // the cell touching a = 1 has no finite bound
  // NaN reads node 0, as the kernel's comparisons do
  CHECK(lookup_table(t, std::nan("")).alpha == lookup_table(t, 0.0).alpha);
}

TEST_CASE("bad tables are input errors naming render.transfer_table and the value") {
  const TransferFunction tf = TransferFunction::from_points({{0, {1, 1, 1, 0}}, {1, {1, 1, 1, 1}}});
  auto fails = [&](auto&& f, const std::string& what) {
    try {
      f();
      FAIL("no error for " << what);
    } catch (const InputError& e) {
      const std::string m = e.what();
      CHECK(m.find("render.transfer_table") != std::string::npos);
      CHECK(m.find(what) != std::string::npos);
    }
  };
  fails([&] { build_transfer_table(tf, 0, 1, 1, 1); }, "got 1");
  fails([&] { build_transfer_table(tf, 0, 1, 1, 65537); }, "got 65537");
  fails([&] { build_transfer_table(tf, 1, 0, 1, 16); }, "not reversed");
  fails([&] { build_transfer_table(tf, 0, INFINITY, 1, 16); }, "finite");
  fails([&] { build_transfer_table(tf, 0, 1, 0, 16); }, "step");
  fails([&] { build_transfer_table(TransferFunction::from_labels({{1, {1, 1, 1, 1}}}), 0, 1, 1, 16); }, "label map");
  // The scene key
  Scene s = parse_scene(R"({"volume": {"generator": "sphere", "dims": [8, 8, 8]}, "render": {"transfer_table": 0}})", "s.json", "");
  CHECK(s.render.transfer_table == 0);
  for (const char* bad : {R"(1)", R"(65537)", R"(-4)", R"("big")", R"(2.5)"}) {
    INFO(bad);
    CHECK_THROWS_WITH_AS(parse_scene(std::string(R"({"volume": {"generator": "sphere", "dims": [8, 8, 8]}, "render": {"transfer_table": )") + bad + "}}", "s.json", ""),
                         doctest::Contains("render.transfer_table"), InputError);
  }
}

TEST_CASE("the oracle's tabulated image is within the composited table bound of its exact image") {
  // Front to back, |dC| <= sum_k (|dP_k| + C_max sum_{j<k} |d alpha_j|) <= n e (1 + n C_max)
  // for n segments of table error e; the same for A = 1 - T with C_max = 1
  const std::string base = R"({"volume": {"generator": "marschner-lobb", "dims": [41, 41, 41]},
      "transfer": {"points": [[0, 0, 0, 0, 0], [0.3, 0.2, 0.4, 1, 0.02], [0.6, 1, 0.6, 0.2, 0.4], [1, 1, 1, 1, 0.8]],
                   "opacity_unit_distance": 4},
      "camera": {"width": 24, "height": 24}, "render": {"step": 0.5, "early_termination": 1, "transfer_table": )";
  auto renderer = make_scalar_renderer();
  const Scene exact_scene = parse_scene(base + "0}}", "s.json", "");
  const RenderResult e = renderer->render(exact_scene);
  double previous = 0;
  for (int size : {64, 256, 4096}) {
    const Scene s = parse_scene(base + std::to_string(size) + "}}", "s.json", "");
    const RenderResult r = renderer->render(s);
    const auto range = s.volume->range();
    const TransferTable t = build_transfer_table(s.transfer, range.first, range.second, 0.5, size);
    const double n = std::ceil(std::sqrt(3.0) * 41 / 0.5);
    const double bound = n * t.error_bound * (1 + n);
    double worst = 0;
    for (std::size_t i = 0; i < r.image.rgba().size(); ++i)
      worst = std::max(worst, double(std::abs(r.image.rgba()[i] - e.image.rgba()[i])));
    INFO("size ", size, ", worst ", worst, ", bound ", bound);
    CHECK(worst <= bound);
    CHECK(worst > 0);  // the table is in use
    if (previous > 0) CHECK(worst < previous);  // and converges to the exact image
    previous = worst;
  }
}

}  // TEST_SUITE
