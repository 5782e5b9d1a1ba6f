// Transfer functions: scalar value -> colour (r, g, b >= 0, HDR) and opacity a in [0, 1].
//
// docs/model.md section 5: piecewise-linear control points, or a label map for integer
// volumes; `a` is the opacity of a slab of thickness opacity_unit_distance (world units).
#pragma once

#include <cstdint>
#include <map>
#include <vector>

namespace volcast {

struct Rgba {
  double r = 0, g = 0, b = 0, a = 0;
};

struct ControlPoint {
  double value = 0;
  Rgba rgba;
};

class TransferFunction {
 public:
  enum class Kind { points, labels };

  // Throws InputError unless there is at least one point, values are finite and
  // non-decreasing, colours >= 0 and opacities in [0, 1], and unit > 0.
  static TransferFunction from_points(std::vector<ControlPoint> points, double opacity_unit_distance = 1.0);
  // Labels absent from the map are transparent.
  static TransferFunction from_labels(std::map<std::int64_t, Rgba> labels, double opacity_unit_distance = 1.0);

  Kind kind() const { return kind_; }
  const std::vector<ControlPoint>& points() const { return points_; }
  const std::map<std::int64_t, Rgba>& labels() const { return labels_; }
  double opacity_unit_distance() const { return unit_; }

  // Classification of one value (labels: the value rounded to the nearest integer).
  Rgba lookup(double value) const;
  // The largest opacity lookup() gives on [lo, hi] (lo <= hi): control points interpolate
  // linearly between points and clamp outside them, so it is the largest of the ends and of
  // the points inside; labels: the largest over the labels [round(lo), round(hi)]. What
  // empty-space skipping asks of the model (docs/model.md section 6).
  double max_opacity_on(double lo, double hi) const;

 private:
  Kind kind_ = Kind::points;
  std::vector<ControlPoint> points_;
  std::map<std::int64_t, Rgba> labels_;
  double unit_ = 1.0;
};

}  // namespace volcast
