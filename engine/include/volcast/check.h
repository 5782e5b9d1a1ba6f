// The device-portability suite: a matrix of scenes rendered on OpenCL devices and compared
// with the scalar oracle (double precision), image against image.
#pragma once

#include <cstddef>
#include <functional>
#include <string>
#include <vector>

#include "volcast/devices.h"

namespace volcast {

struct CaseResult {
  std::string name;        // e.g. "paper/perspective/labels/step1/96x96", with " [one ray]" for the
                           // one-ray driver on a device whose default is packets of rays
  // Colour: the largest difference over the channels of the pixels that are not outliers
  // (the `outlier_limit` pixels of largest difference), the RMSE over those channels, and
  // the largest difference of any pixel
  double max_abs = 0;
  double rmse = 0;
  double max_abs_limit = 0;
  double rmse_limit = 0;
  std::size_t outliers = 0;       // pixels beyond max_abs_limit
  std::size_t outlier_limit = 0;  // how many may be (label boundaries, grazing rays)
  double outlier_max_abs = 0;     // the largest difference of any pixel
  double outlier_cap = 0;         // its limit
  // Depth (Z), where both images have a finite depth, in world units: the largest
  // difference over the pixels but the worst 0.5%, against 4e-6 of the largest depth; the
  // largest of all, against one step (a crossing can move by one segment) plus 1e-4 of the
  // box; and the fraction of pixels where only one image has a finite depth
  double depth_max_abs = 0;
  double depth_limit = 0;
  double depth_worst = 0;
  double depth_cap = 0;
  double depth_mismatch = 0;
  bool pass = false;
  std::string error;       // a render that threw: its message (then pass is false)

  // The largest of each metric over its limit: 1 is at the limit
  double severity() const;
};

struct DeviceReport {
  DeviceInfo device;
  std::vector<CaseResult> cases;
  bool pass() const;
  const CaseResult* worst() const;  // the case of highest severity (or the first error)
  std::string verdict() const;      // one line: PASS/FAIL, the device, the worst metric
};

// Whether `device` is PoCL's: the cases' recorded measurements are PoCL's, and it filters the
// sampler image in float (any other device is allowed hardware filtering's error)
bool is_pocl(const DeviceInfo& device);

// Every metric of a case beside its limit, on one line
std::string describe(const CaseResult& c);

// The scenes of the matrix, by name (for listing and for tests). On a CPU device each runs
// twice, on the default driver (packets of rays where they cover the scene) and with one
// ray per work-item (the driver GPUs run), the second named NAME " [one ray]".
std::vector<std::string> portability_case_names();

// Runs the matrix on each device (indices from list_devices()); the oracle renders once per
// case. When failure_dir is not empty, every failing case writes NAME.expected.exr,
// NAME.actual.exr and NAME.diff.exr there. `on_case` is called after each comparison.
std::vector<DeviceReport> check_devices(const std::vector<int>& device_indices, const std::string& failure_dir = "",
                                        const std::function<void(const DeviceInfo&, const CaseResult&)>& on_case = {});

}  // namespace volcast
