// The transfer function as the kernel reads it (docs/model.md section 5): for a label map,
// each label's colour, the opacity and premultiplied colour of one full step and log(1 - a)
// for the shadow rays; for control points, the points and, when tabulated (model 5(d)),
// the table's full-step entries and log(1 - a). And what a pre-integration table was built
// from, so the frame rebuilds it only when that changes.
#pragma once

#include <cstdint>
#include <utility>
#include <vector>

#include "../../../kernels/shared/raycast_params.h"
#include "transfer_table.h"
#include "volcast/scene.h"

namespace volcast::ocl {

struct KernelTransfer {
  std::vector<float> values;            // control-point values (labels: one unused 0)
  std::vector<float> colors;            // RGBA per point (then per value row) or per label from params.transfer.label_min
  std::vector<float> full_step{0, 0, 0, 0};  // premultiplied RGB and alpha of one full step (per label, node or value row)
  std::vector<float> log1m{0};          // log(1 - a) per label or table node (-inf when opaque)
  std::vector<std::int32_t> slot_points;     // by label (model 5(g)): per slot, its first value and colour, count, kind
};

// `table` is the frame's tabulated classification of control points, or null
// `slot_tables`, by label (model 5(g)), each slot's table, concatenated in slot order
KernelTransfer kernel_transfer(const Scene& scene, const VcRenderParams& params, const TransferTable* table,
                               const std::vector<TransferTable>* slot_tables = nullptr);

// Pre-classification of an integer volume through control points (model 5(e)): the value
// rows' range, label_min and label_count, set to `range` (the volume's values) where the
// kernel pre-classifies the native voxels of dtype (VC_DTYPE_*), from a buffer or read exactly
// from the sampler image; kernel_transfer then classifies every value of it once, the kernel
// reading a voxel's row for its class
void put_value_rows(VcRenderParams& params, int dtype, std::pair<double, double> range);

// What a pre-integration table depends on: the control points, the opacity unit, the step
// and the volume's value range
struct PreintegrationKey {
  std::vector<ControlPoint> points;
  double step = 0, unit = 0;
  std::pair<double, double> range{0, 0};
  static PreintegrationKey of(const Scene& scene, std::pair<double, double> range);
  bool operator==(const PreintegrationKey& o) const;
};

}  // namespace volcast::ocl
