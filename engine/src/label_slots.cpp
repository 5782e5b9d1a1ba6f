// Each voxel's transfer function by label (label_slots.h).
#include "label_slots.h"

#include <unordered_map>

#include "invariant.h"

namespace volcast {

namespace {

template <class Label>
void assign_slots(const Volume& labels, const std::unordered_map<std::int64_t, std::uint8_t>& slot_of,
                  std::vector<std::uint8_t>& out) {
  const Label* v = labels.data_as<Label>();
  out.resize(std::size_t(labels.voxel_count()));
  for (std::size_t i = 0; i < out.size(); ++i) {
    const auto it = slot_of.find(std::int64_t(v[i]));
    out[i] = it == slot_of.end() ? 0 : it->second;
  }
}

}  // namespace

std::vector<TransferFunction> label_slot_functions(const Scene& scene) {
  VOLCAST_CHECK(scene.by_label != nullptr);
  // Slot 0: label 0's function (its control points are the scene's transfer), or transparent
  const auto zero = scene.by_label->functions.find(0);
  const bool own0 = zero != scene.by_label->functions.end() && zero->second.kind() != TransferFunction::Kind::points;
  std::vector<TransferFunction> functions{own0 ? zero->second : scene.transfer};
  for (const auto& [label, f] : scene.by_label->functions)
    if (label != 0) functions.push_back(f);
  return functions;
}

TransferFunction unlisted_label_transfer(const std::map<std::int64_t, TransferFunction>& functions, double unit) {
  const auto zero = functions.find(0);
  if (zero != functions.end() && zero->second.kind() == TransferFunction::Kind::points) return zero->second;
  return TransferFunction::from_points({ControlPoint{0.0, Rgba{0, 0, 0, 0}}}, unit);
}

bool label_slots_tabulated(const Scene& scene) {
  for (const TransferFunction& f : label_slot_functions(scene))
    if (f.kind() != TransferFunction::Kind::points) return false;
  return true;
}

std::vector<TransferTable> label_slot_tables(const Scene& scene, double lo, double hi) {
  std::vector<TransferTable> tables;
  for (const TransferFunction& f : label_slot_functions(scene)) {
    // Constant beyond its ends, so points there with the end values change nothing
    std::vector<ControlPoint> p = f.points();
    if (lo < p.front().value) p.insert(p.begin(), ControlPoint{lo, p.front().rgba});
    if (hi > p.back().value) p.push_back(ControlPoint{hi, p.back().rgba});
    tables.push_back(build_transfer_table(TransferFunction::from_points(std::move(p), f.opacity_unit_distance()), lo, hi,
                                          scene.render.step, scene.render.transfer_table));
  }
  for (const TransferTable& t : tables) {
    VOLCAST_CHECK_EQ(t.x_lo, tables.front().x_lo);
    VOLCAST_CHECK_EQ(t.scale, tables.front().scale);
  }
  return tables;
}

LabelSlots label_slots(const Scene& scene) {
  VOLCAST_CHECK(scene.by_label != nullptr);
  const LabelTransfer& lt = *scene.by_label;
  LabelSlots s;
  s.functions = label_slot_functions(scene);
  std::unordered_map<std::int64_t, std::uint8_t> slot_of;
  int next = 1;
  for (const auto& entry : lt.functions)
    if (entry.first != 0) slot_of[entry.first] = std::uint8_t(next++);
  const Volume& l = *lt.labels;
  switch (l.type()) {
    case DataType::uint8: assign_slots<std::uint8_t>(l, slot_of, s.slot); break;
    case DataType::uint16: assign_slots<std::uint16_t>(l, slot_of, s.slot); break;
    case DataType::int16: assign_slots<std::int16_t>(l, slot_of, s.slot); break;
    case DataType::float32: VOLCAST_UNREACHABLE("float labels are refused when the scene is read");
  }
  return s;
}

}  // namespace volcast
