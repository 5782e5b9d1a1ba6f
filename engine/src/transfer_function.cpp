// Transfer function construction, validation and the reference lookup (docs/model.md 5).
#include "volcast/transfer_function.h"

#include <algorithm>
#include <cmath>
#include <string>

#include "format.h"
#include "volcast/error.h"

namespace volcast {

namespace {

void check_unit(double unit) {
  if (!(std::isfinite(unit) && unit > 0))
    throw InputError("opacity_unit_distance must be a finite number > 0, got " + num(unit));
}

// `where` names the entry, e.g. "points[2]" or "labels.\"3\"".
void check_rgba(const Rgba& c, const std::string& where) {
  const double ch[4] = {c.r, c.g, c.b, c.a};
  for (int i = 0; i < 4; ++i)
    if (!std::isfinite(ch[i])) throw InputError(where + ": colour and opacity must be finite numbers");
  if (c.r < 0 || c.g < 0 || c.b < 0)
    throw InputError(where + ": colour channels must be >= 0");
  if (c.a < 0 || c.a > 1)
    throw InputError(where + ": opacity must be in [0, 1], got " + num(c.a));
}

}  // namespace

TransferFunction TransferFunction::from_points(std::vector<ControlPoint> points, double unit) {
  check_unit(unit);
  if (points.empty()) throw InputError("points: at least one control point is needed");
  for (std::size_t i = 0; i < points.size(); ++i) {
    const std::string where = "points[" + std::to_string(i) + "]";
    if (!std::isfinite(points[i].value)) throw InputError(where + ": value must be finite");
    check_rgba(points[i].rgba, where);
    if (i > 0 && points[i].value < points[i - 1].value)
      throw InputError(where + ": values must be non-decreasing, got " + num(points[i].value) +
                       " after " + num(points[i - 1].value));
  }
  TransferFunction tf;
  tf.kind_ = Kind::points;
  tf.points_ = std::move(points);
  tf.unit_ = unit;
  return tf;
}

TransferFunction TransferFunction::from_labels(std::map<std::int64_t, Rgba> labels, double unit) {
  check_unit(unit);
  for (const auto& [label, rgba] : labels) check_rgba(rgba, "labels.\"" + std::to_string(label) + "\"");
  TransferFunction tf;
  tf.kind_ = Kind::labels;
  tf.labels_ = std::move(labels);
  tf.unit_ = unit;
  return tf;
}

Rgba TransferFunction::lookup(double x) const {
  if (kind_ == Kind::labels) {
    auto it = labels_.find(static_cast<std::int64_t>(std::floor(x + 0.5)));
    return it == labels_.end() ? Rgba{} : it->second;
  }
  // Clamp outside the first and last points
  if (x <= points_.front().value) return points_.front().rgba;
  if (x >= points_.back().value) return points_.back().rgba;
  // Find i with x_{i-1} <= x < x_i and interpolate every channel linearly
  std::size_t i = 1;
  while (!(x < points_[i].value)) ++i;
  const ControlPoint& p0 = points_[i - 1];
  const ControlPoint& p1 = points_[i];
  const double f = (x - p0.value) / (p1.value - p0.value);
  auto mix = [f](double c0, double c1) { return (1 - f) * c0 + f * c1; };
  return {mix(p0.rgba.r, p1.rgba.r), mix(p0.rgba.g, p1.rgba.g), mix(p0.rgba.b, p1.rgba.b),
          mix(p0.rgba.a, p1.rgba.a)};
}

double TransferFunction::max_opacity_on(double lo, double hi) const {
  if (kind_ == Kind::labels) {
    double m = 0;
    const auto first = labels_.lower_bound(static_cast<std::int64_t>(std::floor(lo + 0.5)));
    const auto last = labels_.upper_bound(static_cast<std::int64_t>(std::floor(hi + 0.5)));
    for (auto it = first; it != last; ++it) m = std::max(m, it->second.a);
    return m;
  }
  double m = std::max(lookup(lo).a, lookup(hi).a);
  for (const ControlPoint& p : points_)
    if (p.value >= lo && p.value <= hi) m = std::max(m, p.rgba.a);
  return m;
}

}  // namespace volcast
