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

TransferFunction TransferFunction::from_boxes(std::vector<TransferBox> boxes, double unit) {
  check_unit(unit);
  if (boxes.empty()) throw InputError("boxes: at least one box is needed");
  for (std::size_t i = 0; i < boxes.size(); ++i) {
    const std::string where = "boxes[" + std::to_string(i) + "]";
    const TransferBox& b = boxes[i];
    if (!(std::isfinite(b.value_lo) && std::isfinite(b.value_hi) && b.value_lo <= b.value_hi))
      throw InputError(where + ".value: expected finite [lo, hi] with lo <= hi, got [" + num(b.value_lo) + ", " +
                       num(b.value_hi) + "]");
    if (!(std::isfinite(b.gradient_lo) && b.gradient_lo >= 0 && b.gradient_hi >= b.gradient_lo && !std::isnan(b.gradient_hi)))
      throw InputError(where + ".gradient: expected [lo, hi] with 0 <= lo <= hi (value units per world unit), got [" +
                       num(b.gradient_lo) + ", " + num(b.gradient_hi) + "]");
    check_rgba(b.rgba, where + ".rgba");
  }
  TransferFunction tf;
  tf.kind_ = Kind::boxes;
  tf.boxes_ = std::move(boxes);
  tf.unit_ = unit;
  return tf;
}

namespace {

// Model 5(f): the boxes holding value x (and, unless `any_gradient`, gradient magnitude m) in
// list order: opacities as independent media, colours weighted by opacity
Rgba combine_boxes(const std::vector<TransferBox>& boxes, double x, double m, bool any_gradient) {
  double transmit = 1, weight = 0, r = 0, g = 0, b = 0;
  for (const TransferBox& box : boxes)
    if (x >= box.value_lo && x <= box.value_hi && (any_gradient || (m >= box.gradient_lo && m <= box.gradient_hi))) {
      transmit *= 1 - box.rgba.a;
      weight += box.rgba.a;
      r += box.rgba.a * box.rgba.r, g += box.rgba.a * box.rgba.g, b += box.rgba.a * box.rgba.b;
    }
  if (!(weight > 0)) return {};
  return {r / weight, g / weight, b / weight, 1 - transmit};
}

}  // namespace

Rgba TransferFunction::lookup(double x, double gradient) const {
  if (kind_ != Kind::boxes) return lookup(x);
  return combine_boxes(boxes_, x, gradient, false);
}

Rgba TransferFunction::lookup(double x) const {
  if (kind_ == Kind::boxes) return combine_boxes(boxes_, x, 0, true);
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
  if (kind_ == Kind::boxes) {
    // Every box whose value range meets [lo, hi], at any gradient: an upper bound
    double transmit = 1;
    for (const TransferBox& b : boxes_)
      if (b.value_lo <= hi && b.value_hi >= lo) transmit *= 1 - b.rgba.a;
    return 1 - transmit;
  }
  double m = std::max(lookup(lo).a, lookup(hi).a);
  for (const ControlPoint& p : points_)
    if (p.value >= lo && p.value <= hi) m = std::max(m, p.rgba.a);
  return m;
}

namespace {
bool same_rgba(const Rgba& a, const Rgba& b) { return a.r == b.r && a.g == b.g && a.b == b.b && a.a == b.a; }
}  // namespace

bool TransferFunction::operator==(const TransferFunction& o) const {
  if (kind_ != o.kind_ || unit_ != o.unit_ || points_.size() != o.points_.size() || labels_.size() != o.labels_.size() ||
      boxes_.size() != o.boxes_.size())
    return false;
  for (std::size_t i = 0; i < points_.size(); ++i)
    if (points_[i].value != o.points_[i].value || !same_rgba(points_[i].rgba, o.points_[i].rgba)) return false;
  for (auto a = labels_.begin(), b = o.labels_.begin(); a != labels_.end(); ++a, ++b)
    if (a->first != b->first || !same_rgba(a->second, b->second)) return false;
  for (std::size_t i = 0; i < boxes_.size(); ++i) {
    const TransferBox &x = boxes_[i], &y = o.boxes_[i];
    if (x.value_lo != y.value_lo || x.value_hi != y.value_hi || x.gradient_lo != y.gradient_lo ||
        x.gradient_hi != y.gradient_hi || !same_rgba(x.rgba, y.rgba))
      return false;
  }
  return true;
}

}  // namespace volcast
