// The oracle's functions by label (docs/model.md section 5(g)): each voxel's slot, and each
// slot's function, control points, 2D boxes (5(f)) or a label map (5(b)). Part of the oracle
// (scalar_job.h includes it); positions are box-centred.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <optional>
#include <vector>

#include "label_slots.h"
#include "reference/reference.h"
#include "volcast/scene.h"

namespace volcast::reference {

template <class Real, class Voxel>
class ByLabel {
 public:
  // `grid`: what the oracle samples (B-spline coefficients for the B-spline); `slot_grid`: the
  // label volume's grid in the same box-centred frame
  ByLabel(const Scene& scene, const GridView<Real, Voxel>& grid, const Grid& slot_grid)
      : grid_(grid), bspline_(scene.render.interpolation == Interpolation::bspline) {
    LabelSlots slots = label_slots(scene);
    slots_ = std::move(slots.slot);
    for (const TransferFunction& f : slots.functions) classifiers_.emplace_back(f, scene.volume->type());
    slot_grid_.emplace(slots_.data(), slot_grid);
    const auto [lo, hi] = type_limits(scene.volume->type());
    lo_ = Real(lo), hi_ = Real(hi);
  }
  ByLabel(const ByLabel&) = delete;  // (slot_grid_ views slots_)
  ByLabel& operator=(const ByLabel&) = delete;

  // The slot of the label volume's nearest voxel to p
  std::size_t slot(const Vec3<Real>& p) const { return std::size_t(sample_nearest(*slot_grid_, p)); }
  bool is_boxes(std::size_t slot) const { return classifiers_[slot].boxes.has_value(); }
  bool is_labels(std::size_t slot) const { return classifiers_[slot].labels.has_value(); }

  // The value a label map classifies at p: the intensity's nearest voxel; with the B-spline,
  // whose grid holds coefficients, its interpolant at that voxel, which is the voxel's value,
  // rounded to the integer it is
  Real label_map_value(const Vec3<Real>& p) const {
    if (!bspline_) return sample_nearest(grid_, p);
    const Vec3<Real> q = grid_.voxel_coord(p);
    Vec3<Real> vertex;
    for (int a = 0; a < 3; ++a)
      vertex[a] = grid_.origin[a] + std::min(std::floor(q[a] + Real(0.5)), Real(grid_.n[a] - 1)) * grid_.spacing[a];
    return std::clamp(std::floor(sample_bspline(grid_, vertex) + Real(0.5)), lo_, hi_);
  }

  // Value x (gradient magnitude m, for 2D boxes) classified by slot s's function
  Sample<Real> operator()(std::size_t s, Real x, Real m) const {
    const SlotClassifier& c = classifiers_[s];
    return c.boxes ? (*c.boxes)(x, m) : c.labels ? (*c.labels)(x) : (*c.points)(x);
  }

 private:
  struct SlotClassifier {
    SlotClassifier(const TransferFunction& f, DataType type) {
      if (f.kind() == TransferFunction::Kind::boxes) boxes.emplace(f);
      else if (f.kind() == TransferFunction::Kind::labels) labels.emplace(f, type);
      else points.emplace(f);
    }
    std::optional<PointsClassifier<Real>> points;
    std::optional<BoxesClassifier<Real>> boxes;
    std::optional<LabelClassifier<Real>> labels;
  };

  GridView<Real, Voxel> grid_;
  bool bspline_;
  Real lo_ = 0, hi_ = 0;  // the intensity's type range (a label map's rounded value stays in it)
  std::vector<std::uint8_t> slots_;
  std::optional<GridView<Real, std::uint8_t>> slot_grid_;
  std::vector<SlotClassifier> classifiers_;
};

}  // namespace volcast::reference
