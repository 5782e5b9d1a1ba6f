// The multi-device renderer's bands of rows (multi_device.h), free of OpenCL.
#pragma once

#include <vector>

namespace volcast::ocl {

// The rows [edges[i], edges[i + 1]) of device i among `height`, in proportion to the
// devices' measured rows per second (0: not measured yet, counted as the mean of those
// measured, or 1); every device gets at least one row when there are enough rows. Returns
// rows_per_second.size() + 1 non-decreasing edges from 0 to height.
std::vector<int> band_edges(const std::vector<double>& rows_per_second, int height);

}  // namespace volcast::ocl
