// The pre-integration table and its lookup against closed forms (docs/model.md section 5(c)).
#include <doctest/doctest.h>

#include <cmath>
#include <functional>
#include <string>

#include "preintegration.h"
#include "reference/reference.h"
#include "volcast/error.h"
#include "volcast/transfer_function.h"

using namespace volcast;

TEST_SUITE("preintegration") {

namespace {

const double* entry(const PreintegrationTable& t, int i_front, int j_back) { return t.entry(i_front, j_back); }

// integral_0^1 f(s) ds by composite Simpson after s = 1 - (1 - v)^2 near 1 and s = v^2 near
// 0 (split at 1/2): smooths the s log s behaviour of T where a path ends on a = 1
double integrate_01(const std::function<double(double)>& f, int n = 4000) {
  auto simpson = [&](const std::function<double(double)>& g) {
    double sum = g(0) + g(1);
    for (int k = 1; k < n; ++k) sum += (k % 2 ? 4 : 2) * g(double(k) / n);
    return sum / (3.0 * n);
  };
  // s = v^2 / 2 on [0, 1/2] and s = 1 - (1 - v)^2 / 2 on [1/2, 1], v in [0, 1]
  const double lower = simpson([&](double v) { return f(0.5 * v * v) * v; });
  const double upper = simpson([&](double v) { return f(1 - 0.5 * (1 - v) * (1 - v)) * (1 - v); });
  return lower + upper;
}

// The model's compositing sum along the linear path from x_f to x_b, m midpoint segments of
// length d / m, each classified and composited as in sections 5 and 6: it converges to the
// pre-integrated entry as m grows (error ~ m^-2 for a transfer function without steps)
Rgba composite_path(const TransferFunction& tf, double x_f, double x_b, double d, int m) {
  const double h = d / m, u = tf.opacity_unit_distance();
  double C[3] = {0, 0, 0}, tau = 0;
  for (int k = 0; k < m; ++k) {
    const Rgba c = tf.lookup(x_f + (k + 0.5) / m * (x_b - x_f));
    const double alpha = -std::expm1((h / u) * std::log1p(-c.a));
    const double T = std::exp(-tau);
    C[0] += T * alpha * c.r;
    C[1] += T * alpha * c.g;
    C[2] += T * alpha * c.b;
    tau += -std::log1p(-alpha);
  }
  return {C[0], C[1], C[2], -std::expm1(-tau)};
}

std::string message_of(const std::function<void()>& make) {
  try {
    make();
  } catch (const InputError& e) {
    return e.what();
  }
  return "no error";
}

}  // namespace

TEST_CASE("pre-integration of a constant transfer function is the post-classified segment everywhere") {
  const Rgba c{0.9, 0.4, 2.5, 0.35};
  const double d = 1.3, u = 0.6;
  const PreintegrationTable t =
      build_preintegration_table(TransferFunction::from_points({{10, c}, {50, c}}, u), 0, 100, d, 17);
  // -> every entry: alpha = 1 - (1 - a)^(d / u), colour = c alpha
  const double alpha = 1 - std::pow(1 - c.a, d / u);
  for (int j = 0; j < t.size; ++j)
    for (int i = 0; i < t.size; ++i) {
      INFO("front ", i, " back ", j);
      const double* e = entry(t, i, j);
      CHECK(e[3] == doctest::Approx(alpha).epsilon(1e-13));
      CHECK(e[0] == doctest::Approx(c.r * alpha).epsilon(1e-13));
      CHECK(e[1] == doctest::Approx(c.g * alpha).epsilon(1e-13));
      CHECK(e[2] == doctest::Approx(c.b * alpha).epsilon(1e-13));
    }
}

TEST_CASE("pre-integration with a constant colour gives C = c alpha for every entry") {
  // Opacity varies (including a = 0 and a = 1 stretches), colour never does
  const double r = 1.5, g = 0.25, b = 0.75;
  const TransferFunction tf = TransferFunction::from_points(
      {{0, {r, g, b, 0}}, {2, {r, g, b, 0.7}}, {3, {r, g, b, 0.1}}, {3, {r, g, b, 0.9}}, {5, {r, g, b, 1}},
       {6, {r, g, b, 1}}, {7, {r, g, b, 0}}},
      0.8);
  const PreintegrationTable t = build_preintegration_table(tf, -1, 8, 2.0, 37);
  // -> C = c alpha: the colour integral is c times integral dA = c alpha, self-attenuation or not
  for (int j = 0; j < t.size; ++j)
    for (int i = 0; i < t.size; ++i) {
      INFO("front ", i, " back ", j);
      const double* e = entry(t, i, j);
      CHECK(e[3] >= 0);
      CHECK(e[3] <= 1);
      CHECK(std::abs(e[0] - r * e[3]) <= 1e-14);
      CHECK(std::abs(e[1] - g * e[3]) <= 1e-14);
      CHECK(std::abs(e[2] - b * e[3]) <= 1e-14);
    }
}

TEST_CASE("pre-integrated opacity of a linear opacity ramp matches the closed form") {
  // a(x) = k x on [0, 1]: integral -log(1 - k x) dx = F(x) = ((1 - k x) log(1 - k x) - (1 - k x)) / k
  const double k = 0.9, d = 1.7, u = 0.8;
  const TransferFunction tf = TransferFunction::from_points({{0, {1, 1, 1, 0}}, {1, {1, 1, 1, k}}}, u);
  const PreintegrationTable t = build_preintegration_table(tf, 0, 1, d, 65);
  auto F = [k](double x) { return ((1 - k * x) * std::log(1 - k * x) - (1 - k * x)) / k; };
  // -> alpha(x_f, x_b) = 1 - exp(-(d / u) (F(x_b) - F(x_f)) / (x_b - x_f)), a's own value on the diagonal
  double worst = 0;
  for (int j = 0; j < t.size; ++j)
    for (int i = 0; i < t.size; ++i) {
      const double xf = t.node(i), xb = t.node(j);
      const double mean = i == j ? -std::log(1 - k * xf) : (F(xb) - F(xf)) / (xb - xf);
      const double expected = 1 - std::exp(-(d / u) * mean);
      worst = std::max(worst, std::abs(entry(t, i, j)[3] - expected));
    }
  CHECK(worst <= 1e-12);
  // The piece formula itself, at the ends of its range: a = 0 .. 1 has mean 1; a = 1 .. 1 is opaque
  CHECK(mean_log_transmittance(0, 1) == doctest::Approx(1.0).epsilon(1e-15));
  CHECK(mean_log_transmittance(1, 0) == doctest::Approx(1.0).epsilon(1e-15));
  CHECK(std::isinf(mean_log_transmittance(1, 1)));
  CHECK(mean_log_transmittance(0, 0) == 0.0);
  // Tiny opacities keep their relative precision: mean(-log(1 - a)) ~ (a0 + a1) / 2
  CHECK(mean_log_transmittance(1e-12, 3e-12) == doctest::Approx(2e-12).epsilon(1e-9));
}

TEST_CASE("the pre-integrated diagonal is the post-classified single segment exactly") {
  const double d = 0.7, u = 1.9;
  const TransferFunction tf = TransferFunction::from_points(
      {{0, {0, 0, 0, 0}}, {1, {0.2, 1, 3, 0.3}}, {2, {1, 0.5, 0, 1}}, {2, {4, 4, 4, 0.6}}, {3, {1e-3, 0, 1, 1e-9}}}, u);
  const PreintegrationTable t = build_preintegration_table(tf, -0.5, 3.5, d, 41);
  for (int i = 0; i < t.size; ++i) {
    INFO("node ", i, " value ", t.node(i));
    // -> alpha = -expm1((d / u) log1p(-a)) and C = c alpha, bit for bit
    const Rgba c = tf.lookup(t.node(i));
    const double alpha = reference::segment_alpha(c.a, d, u);
    const double* e = entry(t, i, i);
    CHECK(e[3] == alpha);
    CHECK(e[0] == c.r * alpha);
    CHECK(e[1] == c.g * alpha);
    CHECK(e[2] == c.b * alpha);
  }
}

TEST_CASE("pre-integrated opacity is symmetric; colour weights the front of the segment") {
  // Constant a, colour red at x = 0 to blue at x = 1. Along the path c(s) = (1 - s) c_f + s c_b
  // and sigma d = lambda, so C = c_f integral lambda (1 - s) e^(-lambda s) ds + c_b integral lambda s e^(-lambda s) ds
  //   integral_0^1 lambda s e^(-lambda s) ds = (1 - e^-lambda (1 + lambda)) / lambda = W_back
  //   integral_0^1 lambda (1 - s) e^(-lambda s) ds = (1 - e^-lambda) - W_back = W_front
  const double a = 0.6, d = 2.0, u = 1.0;
  const TransferFunction tf = TransferFunction::from_points({{0, {1, 0, 0, a}}, {1, {0, 0, 1, a}}}, u);
  const PreintegrationTable t = build_preintegration_table(tf, 0, 1, d, 33);
  const double lambda = -(d / u) * std::log1p(-a);
  const double w_back = (1 - std::exp(-lambda) * (1 + lambda)) / lambda;
  const double w_front = -std::expm1(-lambda) - w_back;
  for (int j = 0; j < t.size; ++j)
    for (int i = 0; i < t.size; ++i) {
      INFO("front ", i, " back ", j);
      const double* e = entry(t, i, j);
      CHECK(e[3] == entry(t, j, i)[3]);
      if (i == j) continue;
      const Rgba cf = tf.lookup(t.node(i)), cb = tf.lookup(t.node(j));
      CHECK(e[0] == doctest::Approx(cf.r * w_front + cb.r * w_back).epsilon(1e-11));
      CHECK(e[2] == doctest::Approx(cf.b * w_front + cb.b * w_back).epsilon(1e-11));
      CHECK(e[1] == 0.0);
    }
  // -> front red, back blue: red dominates (W_front > W_back), and the reverse swaps them
  const double* red_first = entry(t, 0, t.size - 1);
  const double* blue_first = entry(t, t.size - 1, 0);
  CHECK(red_first[0] > 1.5 * red_first[2]);
  CHECK(red_first[0] == doctest::Approx(blue_first[2]).epsilon(1e-12));
  CHECK(red_first[2] == doctest::Approx(blue_first[0]).epsilon(1e-12));
}

TEST_CASE("pre-integration is opaque where a = 1 over part of the path, not where it touches a = 1 at one point") {
  // a ramps 0 -> 1 on [0, 1] (red -> green), stays 1 on [1, 2] (green -> blue)
  const double d = 1.5, u = 1.0;
  const TransferFunction tf =
      TransferFunction::from_points({{0, {1, 0, 0, 0}}, {1, {0, 1, 0, 1}}, {2, {0, 0, 1, 1}}}, u);
  const PreintegrationTable t = build_preintegration_table(tf, 0, 2, d, 9);  // nodes every 0.25
  const int x0 = 0, x1 = 4, x15 = 6, x2 = 8;

  // Path 0 -> 1, ending where a reaches 1: integral_0^1 -log(1 - s) ds = 1, so alpha = 1 - e^(-d/u) < 1.
  // T(s) = exp(-(d/u)((1 - s) log(1 - s) + s)); with c = (1 - s, s, 0) and dA = -T' ds,
  // C_g = integral s dA = -T(1) + integral T ds and C_r = alpha - C_g
  const double alpha = 1 - std::exp(-d / u);
  const double int_T = integrate_01([&](double s) {
    const double L = s < 1 ? (1 - s) * std::log1p(-s) : 0.0;
    return std::exp(-(d / u) * (L + s));
  });
  const double c_g = -(1 - alpha) + int_T, c_r = alpha - c_g;
  const double* up = entry(t, x0, x1);
  CHECK(up[3] == doctest::Approx(alpha).epsilon(1e-12));
  CHECK(up[0] == doctest::Approx(c_r).epsilon(1e-7));
  CHECK(up[1] == doctest::Approx(c_g).epsilon(1e-7));
  CHECK(up[2] == 0.0);
  // Path 1 -> 0, starting on a = 1: the same alpha; front green weighs in as red did above.
  // Along it T(s) = exp(-(d/u)(s - s log s)), c = (s, 1 - s, 0): C_r = -T(1) + integral T ds
  const double int_T_rev = integrate_01([&](double s) {
    const double L = s > 0 ? s * std::log(s) : 0.0;
    return std::exp(-(d / u) * (s - L));
  });
  const double* down = entry(t, x1, x0);
  CHECK(down[3] == up[3]);
  CHECK(down[0] == doctest::Approx(-(1 - alpha) + int_T_rev).epsilon(1e-7));
  CHECK(down[1] == doctest::Approx(alpha - (-(1 - alpha) + int_T_rev)).epsilon(1e-7));
  CHECK(down[1] > up[1]);

  // Path 0 -> 1.5 enters a = 1 at x = 1 (s = 2/3): opaque, nothing behind it shows (blue = 0),
  // and green at least T(x = 1) = e^(-(2/3) d / u) from the entry point; C_r + C_g = alpha = 1
  const double* through = entry(t, x0, x15);
  CHECK(through[3] == 1.0);
  CHECK(through[2] == 0.0);
  CHECK(through[1] > std::exp(-(2.0 / 3.0) * d / u));
  CHECK(through[0] + through[1] == doctest::Approx(1.0).epsilon(1e-13));
  // Starting inside a = 1: opaque at once, the front colour c(1.5) = (0, 0.5, 0.5) exactly
  for (int back : {x0, x1, x2}) {
    INFO("back node ", back);
    const double* e = entry(t, x15, back);
    CHECK(e[3] == 1.0);
    CHECK(e[0] == 0.0);
    CHECK(e[1] == doctest::Approx(0.5).epsilon(1e-15));
    CHECK(e[2] == doctest::Approx(0.5).epsilon(1e-15));
  }
  // The diagonal at x = 1 (a = 1): the post-classified opaque segment
  CHECK(entry(t, x1, x1)[3] == 1.0);
  CHECK(entry(t, x1, x1)[1] == 1.0);
}

TEST_CASE("pre-integration crosses a transfer-function step as two constant pieces") {
  // a = 0.2 red below x = 5, a = 0.6 blue at and above it; nodes at the integers 0 .. 10
  const double d = 1.2, u = 0.5;
  const TransferFunction tf = TransferFunction::from_points(
      {{0, {1, 0, 0, 0.2}}, {5, {1, 0, 0, 0.2}}, {5, {0, 0, 1, 0.6}}, {10, {0, 0, 1, 0.6}}}, u);
  const PreintegrationTable t = build_preintegration_table(tf, 0, 10, d, 11);
  // -> with shares w_lo, w_hi of the path below and above 5: tau = (d / u) w (-log(1 - a)) per part,
  // C = c_front (1 - e^-tau_front) + e^-tau_front c_back (1 - e^-tau_back). A path that only
  // touches the step (4 -> 5 or 5 -> 4) never sees blue: one point has no length; the diagonal
  // at 5 is blue (the later point wins at the step, as in post-classification)
  for (int j = 0; j <= 10; ++j)
    for (int i = 0; i <= 10; ++i) {
      if (i == j) continue;
      INFO("front ", i, " back ", j);
      const double lo = std::min(i, j), hi = std::max(i, j);
      const double w_lo = (std::min(hi, 5.0) - std::min(lo, 5.0)) / (hi - lo), w_hi = 1 - w_lo;
      const double tau_red = (d / u) * w_lo * -std::log(0.8), tau_blue = (d / u) * w_hi * -std::log(0.4);
      const bool red_first = i < j;
      const double tau_f = red_first ? tau_red : tau_blue, tau_b = red_first ? tau_blue : tau_red;
      const double front = 1 - std::exp(-tau_f), back = std::exp(-tau_f) * (1 - std::exp(-tau_b));
      const double* e = entry(t, i, j);
      CHECK(e[3] == doctest::Approx(1 - std::exp(-tau_red - tau_blue)).epsilon(1e-12));
      CHECK(e[0] == doctest::Approx(red_first ? front : back).epsilon(1e-12));
      CHECK(e[2] == doctest::Approx(red_first ? back : front).epsilon(1e-12));
    }
  CHECK(entry(t, 4, 5)[2] == 0.0);
  CHECK(entry(t, 5, 4)[2] == 0.0);
  CHECK(entry(t, 5, 4)[3] == doctest::Approx(1 - std::pow(0.8, d / u)).epsilon(1e-14));
  CHECK(entry(t, 5, 5)[0] == 0.0);
  CHECK(entry(t, 5, 5)[3] == doctest::Approx(1 - std::pow(0.4, d / u)).epsilon(1e-14));
  CHECK(entry(t, 5, 6)[0] == 0.0);
}

TEST_CASE("pre-integration agrees with the model's compositing sum refined to convergence") {
  // A smooth (step-free) transfer function with colour and opacity varying together; the
  // table must match the limit of per-sample compositing, self-attenuation included
  const double d = 2.5, u = 0.9;
  const TransferFunction tf = TransferFunction::from_points(
      {{-1, {0, 0, 0, 0}}, {0.5, {2, 0.1, 0, 0.45}}, {1.1, {0.2, 1.5, 0.3, 0.05}}, {2, {0, 0.4, 3, 0.8}},
       {3, {1, 1, 1, 0.2}}},
      u);
  const PreintegrationTable t = build_preintegration_table(tf, -1.5, 3.5, d, 26);
  const int pairs[][2] = {{0, 25}, {25, 0}, {5, 12}, {12, 5}, {8, 9}, {9, 8}, {3, 17}, {17, 3}, {14, 22}, {6, 6}};
  for (const auto& p : pairs) {
    INFO("front ", p[0], " back ", p[1]);
    // The midpoint sum with m and 2m segments; its error falls as m^-2: Richardson to ~1e-10
    const Rgba c1 = composite_path(tf, t.node(p[0]), t.node(p[1]), d, 20000);
    const Rgba c2 = composite_path(tf, t.node(p[0]), t.node(p[1]), d, 40000);
    const double* e = entry(t, p[0], p[1]);
    CHECK(e[0] == doctest::Approx((4 * c2.r - c1.r) / 3).epsilon(1e-7));
    CHECK(e[1] == doctest::Approx((4 * c2.g - c1.g) / 3).epsilon(1e-7));
    CHECK(e[2] == doctest::Approx((4 * c2.b - c1.b) / 3).epsilon(1e-7));
    CHECK(e[3] == doctest::Approx((4 * c2.a - c1.a) / 3).epsilon(1e-7));
  }
}

TEST_CASE("pre-integrated lookup reproduces entries at nodes and blends bilinearly between them") {
  const TransferFunction tf = TransferFunction::from_points(
      {{0, {1, 0, 0, 0.1}}, {3, {0, 1, 0, 0.9}}, {5, {0, 0, 1, 0.3}}, {7, {1, 1, 1, 0.6}}}, 1.0);
  // Range [0, N - 1]: the node coordinate is the value itself, exact in float too
  const PreintegrationTable t = build_preintegration_table(tf, 0, 7, 1.0, 8);
  const std::vector<float> f = t.as_float();
  REQUIRE(f.size() == std::size_t(4 * 8 * 8));
  for (int j = 0; j < 8; ++j)
    for (int i = 0; i < 8; ++i) {
      INFO("front ", i, " back ", j);
      const double* e = entry(t, i, j);
      const auto sd = lookup_preintegrated<double>(t, i, j, 1.0);
      CHECK(sd.color.x == e[0]);
      CHECK(sd.color.y == e[1]);
      CHECK(sd.color.z == e[2]);
      CHECK(sd.alpha == e[3]);
      // float: the as_float() buffer at 4 (i + N j)
      const auto sf = lookup_preintegrated<float>(t, float(i), float(j), 1.0f);
      const std::size_t k = 4 * std::size_t(i + 8 * j);
      CHECK(sf.color.x == f[k]);
      CHECK(sf.color.z == f[k + 2]);
      CHECK(sf.alpha == f[k + 3]);
    }
  // -> between nodes: (front 2.25, back 4.5) is 3/4 (2, 4) + 1/4 (3, 4) blended half and half with row 5
  const auto s = lookup_preintegrated<double>(t, 2.25, 4.5, 1.0);
  auto blend = [&](int c) {
    return 0.5 * (0.75 * entry(t, 2, 4)[c] + 0.25 * entry(t, 3, 4)[c]) +
           0.5 * (0.75 * entry(t, 2, 5)[c] + 0.25 * entry(t, 3, 5)[c]);
  };
  CHECK(s.color.x == doctest::Approx(blend(0)).epsilon(1e-15));
  CHECK(s.color.y == doctest::Approx(blend(1)).epsilon(1e-15));
  CHECK(s.alpha == doctest::Approx(blend(3)).epsilon(1e-15));
  // A general range: nodes land on entries to rounding
  const PreintegrationTable g = build_preintegration_table(tf, -0.3, 7.9, 1.0, 17);
  const auto sg = lookup_preintegrated<double>(g, g.node(5), g.node(11), 1.0);
  CHECK(sg.alpha == doctest::Approx(entry(g, 5, 11)[3]).epsilon(1e-12));
  CHECK(sg.color.y == doctest::Approx(entry(g, 5, 11)[1]).epsilon(1e-12));
}

TEST_CASE("a partial pre-integrated segment takes alpha_k = 1 - (1 - alpha)^(d_k / d)") {
  // Constant medium: the rule is then exact, so a table built for step d / 3 must agree
  const Rgba c{0.5, 1.5, 0.25, 0.4};
  const TransferFunction tf = TransferFunction::from_points({{0, c}}, 0.7);
  const double d = 1.2;
  const PreintegrationTable full = build_preintegration_table(tf, 0, 1, d, 4);
  const PreintegrationTable third = build_preintegration_table(tf, 0, 1, d / 3, 4);
  const auto s = lookup_preintegrated<double>(full, 0.2, 0.9, d / 3);
  const auto expected = lookup_preintegrated<double>(third, 0.2, 0.9, d / 3);
  CHECK(s.alpha == doctest::Approx(expected.alpha).epsilon(1e-14));
  CHECK(s.alpha == doctest::Approx(1 - std::pow(1 - c.a, (d / 3) / 0.7)).epsilon(1e-14));
  CHECK(s.color.y == doctest::Approx(c.g * s.alpha).epsilon(1e-14));
  CHECK(lookup_preintegrated<float>(full, 0.2f, 0.9f, float(d / 3)).alpha ==
        doctest::Approx(s.alpha).epsilon(1e-6));
  // d_k >= d is the full entry unchanged; d_k <= 0 or NaN an empty segment
  const auto whole = lookup_preintegrated<double>(full, 0.0, 1.0, d);
  CHECK(whole.alpha == entry(full, 0, 3)[3]);
  CHECK(whole.color.x == entry(full, 0, 3)[0]);
  CHECK(lookup_preintegrated<double>(full, 0.0, 1.0, 0.0).alpha == 0.0);
  CHECK(lookup_preintegrated<double>(full, 0.0, 1.0, NAN).alpha == 0.0);
  // alpha = 0: no colour and no NaN; alpha = 1: stays opaque at any length, colour unscaled
  const PreintegrationTable clear =
      build_preintegration_table(TransferFunction::from_points({{0, {1, 1, 1, 0}}}), 0, 1, 1.0, 2);
  const auto z = lookup_preintegrated<float>(clear, 0.5f, 0.5f, 0.25f);
  CHECK(z.alpha == 0.0f);
  CHECK(z.color.x == 0.0f);
  const PreintegrationTable opaque =
      build_preintegration_table(TransferFunction::from_points({{0, {2, 1, 1, 1}}}), 0, 1, 1.0, 2);
  const auto o = lookup_preintegrated<float>(opaque, 0.5f, 0.5f, 1e-6f);
  CHECK(o.alpha == 1.0f);
  CHECK(o.color.x == 2.0f);
}

TEST_CASE("pre-integrated lookup clamps values outside the table's range") {
  const TransferFunction tf =
      TransferFunction::from_points({{0, {1, 0, 0, 0.1}}, {1, {0, 1, 0, 0.5}}, {2, {0, 0, 1, 0.9}}}, 1.0);
  const PreintegrationTable t = build_preintegration_table(tf, 0, 2, 1.0, 9);
  const double* corner = entry(t, 0, 8);
  // -> below x_lo reads node 0, above x_hi node N - 1 (infinities too; NaN counts as x_lo)
  for (double below : {-0.001, -100.0, -double(INFINITY), double(NAN)})
    for (double above : {2.001, 1e30, double(INFINITY)}) {
      INFO("front ", below, " back ", above);
      const auto s = lookup_preintegrated<double>(t, below, above, 1.0);
      CHECK(s.alpha == corner[3]);
      CHECK(s.color.y == corner[1]);
    }
  CHECK(lookup_preintegrated<float>(t, 5.0f, -5.0f, 1.0f).alpha == float(entry(t, 8, 0)[3]));
}

TEST_CASE("pre-integration input errors name the problem") {
  const TransferFunction tf = TransferFunction::from_points({{0, {1, 1, 1, 0.5}}});
  auto has = [](const std::string& message, const std::string& part) {
    INFO(message);
    CHECK(message.find(part) != std::string::npos);
  };
  has(message_of([] { build_preintegration_table(TransferFunction::from_labels({{1, {1, 1, 1, 1}}}), 0, 1, 1); }),
      "label maps are not supported");
  has(message_of([&] { build_preintegration_table(tf, 0, 1, 0.0); }), "step must be a finite number > 0, got 0");
  has(message_of([&] { build_preintegration_table(tf, 0, 1, -1.0); }), "step must be a finite number > 0");
  has(message_of([&] { build_preintegration_table(tf, 0, 1, NAN); }), "step must be a finite number > 0, got nan");
  has(message_of([&] { build_preintegration_table(tf, 0, 1, INFINITY); }), "step must be");
  has(message_of([] {
        build_preintegration_table(TransferFunction::from_points({{0, {1, 1, 1, 0.5}}}, 1e-300), 0, 1, 1e300);
      }),
      "step / opacity_unit_distance must be finite");
  has(message_of([&] { build_preintegration_table(tf, 0, 1, 1.0, 1); }), "size must be in [2, 4096], got 1");
  has(message_of([&] { build_preintegration_table(tf, 0, 1, 1.0, 4097); }), "got 4097");
  has(message_of([&] { build_preintegration_table(tf, 2, 1, 1.0); }), "value range is reversed: x_lo = 2 > x_hi = 1");
  has(message_of([&] { build_preintegration_table(tf, NAN, 1, 1.0); }), "value range must be finite");
  has(message_of([&] { build_preintegration_table(tf, 0, INFINITY, 1.0); }), "value range must be finite");
  has(message_of([&] { build_preintegration_table(tf, 0, 1e39, 1.0); }), "finite in float");
}

TEST_CASE("a degenerate pre-integration range is widened around its value") {
  const TransferFunction tf = TransferFunction::from_points({{0, {1, 1, 1, 0}}, {10, {1, 1, 1, 1}}});
  // x_lo == x_hi (a constant volume): [x - 0.5, x + 0.5]
  const PreintegrationTable t = build_preintegration_table(tf, 3, 3, 1.0, 4);
  CHECK(t.x_lo == 2.5);
  CHECK(t.x_hi == 3.5);
  CHECK(t.node(0) == 2.5);
  CHECK(t.node(3) == 3.5);
  // A constant volume's value reads the diagonal at its own value, in between nodes
  const auto s = lookup_preintegrated<double>(t, 3.0, 3.0, 1.0);
  CHECK(s.alpha == doctest::Approx(0.3).epsilon(1e-3));
  // Distinct in double but one float: widened by 2^-20 |x| so float keeps x_lo < x_hi
  const PreintegrationTable big = build_preintegration_table(tf, 1e8, 1e8 + 1, 1.0, 4);
  CHECK(float(big.x_lo) < float(big.x_hi));
  CHECK(big.x_hi - big.x_lo == doctest::Approx(2 * std::ldexp(1e8 + 0.5, -20)));
}

TEST_CASE("a value range whose spread overflows float is refused for pre-integration") {
  const TransferFunction tf = TransferFunction::from_points({{-3e38, {1, 1, 1, 0.1}}, {3e38, {1, 1, 1, 0.2}}});
  try {
    build_preintegration_table(tf, -3e38, 3e38, 1.0);
    FAIL("expected an error");
  } catch (const InputError& e) {
    CHECK(std::string(e.what()).find("spans more than float holds") != std::string::npos);
  }
}

}  // TEST_SUITE
