// Each voxel's transfer function by label (label_slots.h).
#include "label_slots.h"

#include <unordered_map>

#include "invariant.h"

namespace volcast {

namespace {

template <class Label>
void assign_slots(const Volume& labels, const std::unordered_map<std::int64_t, std::uint16_t>& slot_of,
                  std::vector<std::uint16_t>& out) {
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
  std::vector<TransferFunction> functions{scene.transfer};  // slot 0: label 0's function, or transparent
  for (const auto& [label, f] : scene.by_label->functions)
    if (label != 0) functions.push_back(f);
  return functions;
}

LabelSlots label_slots(const Scene& scene) {
  VOLCAST_CHECK(scene.by_label != nullptr);
  const LabelTransfer& lt = *scene.by_label;
  LabelSlots s;
  s.functions = label_slot_functions(scene);
  std::unordered_map<std::int64_t, std::uint16_t> slot_of;
  std::uint16_t next = 1;
  for (const auto& entry : lt.functions)
    if (entry.first != 0) slot_of[entry.first] = next++;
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
