// Transfer functions: scalar value -> colour (r, g, b >= 0, HDR) and opacity a in [0, 1].
//
// docs/model.md section 5: piecewise-linear control points, or a label map for integer
// volumes; `a` is the opacity of a slab of thickness opacity_unit_distance (world units).
#pragma once

#include <cstdint>
#include <map>
#include <string>
#include <utility>
#include <vector>

namespace volcast {

struct Rgba {
  double r = 0, g = 0, b = 0, a = 0;
};

struct ControlPoint {
  double value = 0;
  Rgba rgba;
};

// A 2D transfer-function box (docs/model.md section 5(f)): samples whose value lies in
// [value_lo, value_hi] and whose gradient magnitude (value units per world unit) lies in
// [gradient_lo, gradient_hi] take `rgba`; where boxes overlap, optical depths add.
struct TransferBox {
  double value_lo = 0, value_hi = 0;
  double gradient_lo = 0, gradient_hi = 1e300;
  Rgba rgba;
};

class TransferFunction {
 public:
  enum class Kind { points, labels, boxes };

  // Throws InputError unless there is at least one point, values are finite and
  // non-decreasing, colours >= 0 and opacities in [0, 1], and unit > 0.
  static TransferFunction from_points(std::vector<ControlPoint> points, double opacity_unit_distance = 1.0);
  // Labels absent from the map are transparent.
  static TransferFunction from_labels(std::map<std::int64_t, Rgba> labels, double opacity_unit_distance = 1.0);
  // Throws InputError unless there is at least one box, every bound is finite (gradient_hi
  // may be +inf) with lo <= hi, gradient_lo >= 0 and the colour as for points.
  static TransferFunction from_boxes(std::vector<TransferBox> boxes, double opacity_unit_distance = 1.0);

  Kind kind() const { return kind_; }
  const std::vector<ControlPoint>& points() const { return points_; }
  const std::map<std::int64_t, Rgba>& labels() const { return labels_; }
  const std::vector<TransferBox>& boxes() const { return boxes_; }
  double opacity_unit_distance() const { return unit_; }
  // The same kind, points, labels or boxes and unit, value for value
  bool operator==(const TransferFunction& o) const;
  bool operator!=(const TransferFunction& o) const { return !(*this == o); }

  // Classification of one value (labels: the value rounded to the nearest integer; boxes:
  // every box holding the value, whatever the gradient, the most opaque it can be).
  Rgba lookup(double value) const;
  // Boxes: the classification of a value with gradient magnitude `gradient` (model 5(f)):
  // a = 1 - prod (1 - a_i), c = sum a_i c_i / sum a_i over the boxes holding both.
  Rgba lookup(double value, double gradient) const;
  // The largest opacity lookup() gives on [lo, hi] (lo <= hi): control points interpolate
  // linearly between points and clamp outside them, so it is the largest of the ends and of
  // the points inside; labels: the largest over the labels [round(lo), round(hi)]. What
  // empty-space skipping asks of the model (docs/model.md section 6).
  double max_opacity_on(double lo, double hi) const;

 private:
  Kind kind_ = Kind::points;
  std::vector<ControlPoint> points_;
  std::map<std::int64_t, Rgba> labels_;
  std::vector<TransferBox> boxes_;
  double unit_ = 1.0;
};

// A named transfer function (docs/model.md section 5, "Presets"): CT presets in Hounsfield
// units, the others over fractions [0, 1] of the volume's value range. `level` and `window`
// are the preset's own: the span of its non-constant part (HU), or 0.5 and 1.
struct TransferPreset {
  std::string name, description;
  bool hounsfield = false;
  double level = 0.5, window = 1;
  std::vector<ControlPoint> points;  // colours linear (the sources' sRGB decoded)
};

// Every preset, in the order `volcast presets` lists them.
const std::vector<TransferPreset>& transfer_presets();
// The preset named `name`; throws InputError listing the names when there is none.
const TransferPreset& find_preset(const std::string& name);
// Where a scene file's {"preset": name} without range, level or window puts the preset over a
// volume of values [lo, hi]: a Hounsfield preset at its own level and window, the others over
// the value range (level the middle, window the span, 1 if empty)
std::pair<double, double> preset_level_window(const TransferPreset& preset, double lo, double hi);
// The preset's points moved and scaled from its own level and window to `level` and
// `window` (> 0): x' = level + (x - L0) window / W0, colours and opacities unchanged.
TransferFunction preset_transfer(const TransferPreset& preset, double level, double window, double opacity_unit_distance = 1);
// Whether a volume of values [lo, hi] looks like a CT in Hounsfield units: signed or float
// (`float_or_signed`), with air at -500 or below but not below -3100, and bone at 300 or above
// but not beyond 32767.
bool looks_like_hounsfield(double lo, double hi, bool float_or_signed);
// The transfer function of a value range alone, and one line saying which and why: the ct-bone
// preset where looks_like_hounsfield, else a white opacity ramp over [lo, hi]. A scene without a
// transfer function takes default_transfer_for (volcast/defaults.h), which reads the voxels
// (label maps, MRIs, the robust range) and uses the same Hounsfield rule.
TransferFunction default_transfer(double lo, double hi, bool float_or_signed, std::string* note = nullptr);

}  // namespace volcast
