// The portability suite's comparison of a device's image with the oracle's: the limits a case
// is held to, and the colour and depth metrics against them (check/tolerances.h).
#include <algorithm>
#include <cmath>
#include <functional>
#include <vector>

#include "check/tolerances.h"
#include "volcast/check.h"
#include "volcast/image.h"
#include "volcast/scene.h"

namespace volcast::check {

Tolerance limits(Kind kind, Measured measured, std::size_t pixels, bool hardware_filtering) {
  if (kind == Kind::image && hardware_filtering) return {2e-2, 2e-3, 0, 2e-2};
  Tolerance t{std::max(kHeadroom * measured.max_abs, kMaxAbsFloor), std::max(kHeadroom * measured.rmse, kRmseFloor),
              0, 0};
  if (kind == Kind::discrete) {
    t.outliers = 1 + pixels / 16384;
    t.outlier_max_abs = 0.35;
  } else if (kind == Kind::surface) {
    t.outliers = 1 + pixels / 4096;
    t.outlier_max_abs = 1;
  }
  t.outlier_max_abs = std::max(t.outlier_max_abs, t.max_abs);
  return t;
}

void compare_colour(const Image& expected, const Image& actual, const Tolerance& t, CaseResult& r) {
  const std::size_t n = expected.rgba().size() / 4;
  std::vector<double> worst(n, 0.0);  // each pixel's largest channel difference
  for (std::size_t i = 0; i < n; ++i)
    for (std::size_t c = 0; c < 4; ++c)
      worst[i] = std::max(worst[i], double(std::abs(expected.rgba()[4 * i + c] - actual.rgba()[4 * i + c])));
  // The outliers are the pixels beyond the limit, at most `t.outliers` of them taken out of
  // the max and the RMSE (the worst ones)
  std::vector<std::size_t> order(n);
  for (std::size_t i = 0; i < n; ++i) order[i] = i;
  std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return worst[a] > worst[b]; });
  r.outliers = std::size_t(std::count_if(worst.begin(), worst.end(), [&](double w) { return w > t.max_abs; }));
  const std::size_t skip = std::min(r.outliers, t.outliers);
  r.outlier_max_abs = n ? worst[order[0]] : 0;
  r.max_abs = skip < n ? worst[order[skip]] : 0;
  double sum = 0;
  for (std::size_t k = skip; k < n; ++k)
    for (std::size_t c = 0; c < 4; ++c) {
      const double d = expected.rgba()[4 * order[k] + c] - actual.rgba()[4 * order[k] + c];
      sum += d * d;
    }
  r.rmse = n > skip ? std::sqrt(sum / double(4 * (n - skip))) : 0;
  r.max_abs_limit = t.max_abs;
  r.rmse_limit = t.rmse;
  r.outlier_limit = t.outliers;
  r.outlier_cap = t.outlier_max_abs;
}

void compare_depth(const Image& expected, const Image& actual, const Scene& scene, CaseResult& r) {
  const double diagonal = length(scene.volume->box_hi() - scene.volume->box_lo());
  std::vector<double> differences;
  double largest = 0;
  std::size_t mismatched = 0;
  for (std::size_t i = 0; i < expected.depth().size(); ++i) {
    const double a = expected.depth()[i], b = actual.depth()[i];
    if (std::isfinite(a) != std::isfinite(b)) {
      ++mismatched;
    } else if (std::isfinite(a)) {
      differences.push_back(std::abs(a - b));
      largest = std::max(largest, std::abs(a));
    }
  }
  const std::size_t n = expected.depth().size();
  std::sort(differences.begin(), differences.end(), std::greater<double>());
  const std::size_t skip = std::min(differences.size(), std::size_t(kDepthOutliers * double(n)));
  r.depth_limit = kDepthRelative * std::max(largest, diagonal);
  r.depth_cap = scene.render.step + 1e-4 * diagonal;
  r.depth_worst = differences.empty() ? 0 : differences.front();
  r.depth_max_abs = skip < differences.size() ? differences[skip] : 0;
  r.depth_mismatch = n ? double(mismatched) / double(n) : 0;
}

}  // namespace volcast::check

namespace volcast {

double CaseResult::severity() const {
  if (!error.empty()) return INFINITY;
  return std::max({max_abs / max_abs_limit, rmse / rmse_limit, outlier_max_abs / outlier_cap,
                   double(outliers > outlier_limit ? outliers : 0) / double(std::max<std::size_t>(outlier_limit, 1)),
                   depth_max_abs / depth_limit, depth_worst / depth_cap, depth_mismatch / check::kDepthOutliers});
}

}  // namespace volcast
