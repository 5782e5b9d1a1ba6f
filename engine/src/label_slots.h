// Transfer functions by label (docs/model.md section 5(g)) as both renderers read them: each
// voxel's slot, the index of its label's function, with slot 0 the function of the labels not
// listed (label 0's, or transparent) and slots 1.. the other listed labels in order.
#pragma once

#include <cstdint>
#include <vector>

#include "transfer_table.h"
#include "volcast/scene.h"

namespace volcast {

struct LabelSlots {
  std::vector<std::uint8_t> slot;             // per voxel of the label volume, x fastest
  std::vector<TransferFunction> functions;    // per slot: control points or 2D boxes
};

LabelSlots label_slots(const Scene& scene);
// The scene's `transfer` by label: label 0's control points, or transparent (label 0's 2D boxes
// or label map stay in by_label, where label_slot_functions reads them)
TransferFunction unlisted_label_transfer(const std::map<std::int64_t, TransferFunction>& functions, double unit);
// The slots' functions alone, in slot order (without the per-voxel pass)
std::vector<TransferFunction> label_slot_functions(const Scene& scene);
// Whether every slot's function is control points, so the transfer table (model 5(d)) applies
// per slot; with 2D boxes among them every sample is classified exactly
bool label_slots_tabulated(const Scene& scene);
// Each slot's tabulated classification (model 5(d)) over the sample range [lo, hi], every table
// on one node grid (the functions extended, unchanged, to span [lo, hi]), so one node
// coordinate serves them all: slot s's nodes follow slot s - 1's
std::vector<TransferTable> label_slot_tables(const Scene& scene, double lo, double hi);

}  // namespace volcast
