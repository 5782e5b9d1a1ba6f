// The transfer function as the kernel reads it (transfer_buffers.h).
#include "opencl/transfer_buffers.h"

#include "invariant.h"
#include "label_slots.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace volcast::ocl {

namespace {

// 2D boxes (model 5(f)): four floats a box (value lo, hi, gradient lo, hi) and its colour
void append_boxes(const TransferFunction& f, KernelTransfer& t) {
  for (const TransferBox& b : f.boxes()) {
    for (double v : {b.value_lo, b.value_hi, b.gradient_lo, std::min(b.gradient_hi, 1e300)})
      t.values.push_back(float(v));  // (a bound beyond float's range becomes infinity)
    for (double ch : {b.rgba.r, b.rgba.g, b.rgba.b, b.rgba.a}) t.colors.push_back(float(ch));
  }
}

// A label's label map (model 5(g)): a row of straight RGBA per label from its smallest listed
// label to its largest (those not listed transparent), and the slot's entry: that smallest label
// in place of the first value, the first row, the rows, VC_TRANSFER_LABELS
void append_label_map(const TransferFunction& f, KernelTransfer& t) {
  const std::int64_t lo = f.labels().empty() ? 0 : f.labels().begin()->first;
  const std::int64_t rows = f.labels().empty() ? 0 : f.labels().rbegin()->first - lo + 1;
  for (std::int32_t v : {std::int32_t(lo), std::int32_t(t.colors.size() / 4), std::int32_t(rows), VC_TRANSFER_LABELS})
    t.slot_points.push_back(v);
  const std::size_t first = t.colors.size();
  t.colors.resize(first + 4 * std::size_t(rows), 0.0f);
  for (const auto& [label, c] : f.labels()) {
    const std::size_t i = first + 4 * std::size_t(label - lo);
    t.colors[i] = float(c.r), t.colors[i + 1] = float(c.g), t.colors[i + 2] = float(c.b), t.colors[i + 3] = float(c.a);
  }
}

// The control points as the kernel gets them: values rounded to float, those below float's
// normal range 0 (a device may flush them), as empty-space skipping takes them
TransferFunction points_as_kernel_gets(const TransferFunction& tf) {
  std::vector<ControlPoint> points = tf.points();
  for (ControlPoint& p : points) {
    const float f = float(p.value);
    p.value = std::abs(f) < std::numeric_limits<float>::min() ? 0.0 : double(f);
  }
  return TransferFunction::from_points(std::move(points), tf.opacity_unit_distance());
}

void value_rows(const Scene& scene, const VcRenderParams& params, KernelTransfer& t) {
  // Each value's straight colour and opacity in double, rounded to float, after the points'
  // colours; its full step (premultiplied colour, 1 - (1 - a)^(step / unit)) in place of the
  // table, which pre-classification does not read
  const TransferFunction points = points_as_kernel_gets(scene.transfer);
  const double d_over_unit = scene.render.step / scene.transfer.opacity_unit_distance();
  const std::size_t count = std::size_t(params.transfer.label_count);
  t.colors.reserve(t.colors.size() + 4 * count);
  t.full_step.assign(4 * count, 0.0f);
  for (std::size_t i = 0; i < count; ++i) {
    const Rgba c = points.lookup(double(params.transfer.label_min) + double(i));
    for (double ch : {c.r, c.g, c.b, c.a}) t.colors.push_back(float(ch));
    const double alpha = c.a >= 1 ? 1.0 : -std::expm1(d_over_unit * std::log1p(-c.a));
    const float full[4] = {float(c.r * alpha), float(c.g * alpha), float(c.b * alpha), float(alpha)};
    std::copy(full, full + 4, t.full_step.begin() + std::ptrdiff_t(4 * i));
  }
}

}  // namespace

KernelTransfer kernel_transfer(const Scene& scene, const VcRenderParams& params, const TransferTable* table,
                               const std::vector<TransferTable>* slot_tables) {
  KernelTransfer t;
  if (params.transfer.kind == VC_TRANSFER_LABELS) {
    t.values.push_back(0.0f);
    t.colors.assign(4 * std::size_t(params.transfer.label_count), 0.0f);
    t.full_step.assign(4 * std::size_t(params.transfer.label_count), 0.0f);
    t.log1m.assign(std::size_t(params.transfer.label_count), 0.0f);
    const double d_over_unit = scene.render.step / scene.transfer.opacity_unit_distance();
    for (const auto& [label, c] : scene.transfer.labels()) {
      const std::int64_t i = label - params.transfer.label_min;
      if (i < 0 || i >= params.transfer.label_count) continue;
      const float rgba[4] = {float(c.r), float(c.g), float(c.b), float(c.a)};
      std::copy(rgba, rgba + 4, t.colors.begin() + 4 * i);
      // The opacity of one full step, 1 - (1 - a)^(step / unit), and the premultiplied colour
      const double alpha = c.a >= 1 ? 1.0 : -std::expm1(d_over_unit * std::log1p(-c.a));
      const float full[4] = {float(c.r * alpha), float(c.g * alpha), float(c.b * alpha), float(alpha)};
      std::copy(full, full + 4, t.full_step.begin() + 4 * i);
      // log(1 - a) for the shadow rays' logarithmic transmittance (-inf when opaque)
      t.log1m[std::size_t(i)] = c.a >= 1 ? -std::numeric_limits<float>::infinity() : float(std::log1p(-c.a));
    }
    return t;
  }
  if (params.transfer.kind == VC_TRANSFER_BOXES) {
    append_boxes(scene.transfer, t);
    return t;
  }
  if (params.transfer.kind == VC_TRANSFER_BY_LABEL) {
    // By label (model 5(g)): every slot's control points, 2D boxes or label map one after
    // another, each slot's first value, first colour, count and kind
    for (const TransferFunction& f : label_slot_functions(scene)) {
      if (f.kind() == TransferFunction::Kind::labels) {
        append_label_map(f, t);
        continue;
      }
      const bool boxes = f.kind() == TransferFunction::Kind::boxes;
      t.slot_points.push_back(std::int32_t(t.values.size()));
      t.slot_points.push_back(std::int32_t(t.colors.size() / 4));
      t.slot_points.push_back(std::int32_t(boxes ? f.boxes().size() : f.points().size()));
      t.slot_points.push_back(boxes ? VC_TRANSFER_BOXES : VC_TRANSFER_POINTS);
      if (boxes) append_boxes(f, t);
      for (const ControlPoint& cp : f.points()) {
        t.values.push_back(float(cp.value));
        for (double ch : {cp.rgba.r, cp.rgba.g, cp.rgba.b, cp.rgba.a}) t.colors.push_back(float(ch));
      }
    }
    if (t.values.empty()) t.values.push_back(0.0f);  // (label maps alone: no values, a stand-in)
    if (t.colors.empty()) t.colors.assign(4, 0.0f);
    if (slot_tables) {
      t.full_step.clear();
      t.log1m.clear();
      for (const TransferTable& st : *slot_tables) {
        VOLCAST_CHECK_EQ(st.size, params.table.size);
        const std::vector<float> rgba = st.rgba_float(), log1m = st.log1m_float();
        t.full_step.insert(t.full_step.end(), rgba.begin(), rgba.end());
        t.log1m.insert(t.log1m.end(), log1m.begin(), log1m.end());
      }
    }
    return t;
  }
  for (const ControlPoint& cp : scene.transfer.points()) {
    t.values.push_back(float(cp.value));
    for (double ch : {cp.rgba.r, cp.rgba.g, cp.rgba.b, cp.rgba.a}) t.colors.push_back(float(ch));
  }
  if (table) {
    t.full_step = table->rgba_float();
    t.log1m = table->log1m_float();
    VOLCAST_CHECK_EQ(t.full_step.size(), 4 * std::size_t(params.table.size));
  }
  VOLCAST_CHECK_EQ(t.colors.size(), 4 * t.values.size());
  if (params.transfer.preclassified != 0 && params.transfer.label_count > 0) {
    VOLCAST_CHECK(!table);
    value_rows(scene, params, t);
  }
  return t;
}

void put_value_rows(VcRenderParams& params, int dtype, std::pair<double, double> range) {
  const bool integer = dtype == VC_DTYPE_UINT8 || dtype == VC_DTYPE_UINT16 || dtype == VC_DTYPE_INT16;
  if (params.transfer.preclassified == 0 || params.transfer.kind != VC_TRANSFER_POINTS || !integer) return;
  // (integer voxels: the range's ends are integers, at most 65536 values apart)
  params.transfer.label_min = vc_i32(range.first);
  params.transfer.label_count = vc_i32(range.second - range.first + 1);
}

PreintegrationKey PreintegrationKey::of(const Scene& scene, std::pair<double, double> range) {
  return {scene.transfer.points(), scene.render.step, scene.transfer.opacity_unit_distance(), range};
}

bool PreintegrationKey::operator==(const PreintegrationKey& o) const {
  return step == o.step && range == o.range && unit == o.unit && points.size() == o.points.size() &&
         std::equal(points.begin(), points.end(), o.points.begin(), [](const ControlPoint& a, const ControlPoint& b) {
           return a.value == b.value && a.rgba.r == b.rgba.r && a.rgba.g == b.rgba.g && a.rgba.b == b.rgba.b &&
                  a.rgba.a == b.rgba.a;
         });
}

}  // namespace volcast::ocl
