// The device-portability suite: a matrix of scenes rendered on OpenCL devices and compared
// with the scalar oracle (double precision), image against image.
#pragma once

#include <functional>
#include <string>
#include <vector>

#include "volcast/devices.h"

namespace volcast {

struct CaseResult {
  std::string name;        // e.g. "paper/perspective/labels/step1/96x96"
  double max_abs = 0;      // over all channels of all pixels
  double rmse = 0;
  double max_abs_limit = 0;
  double rmse_limit = 0;
  // Depth (Z): the largest difference where both images have a finite depth, in world
  // units, and the fraction of pixels where only one of them does
  double depth_max_abs = 0;
  double depth_mismatch = 0;
  double depth_limit = 0;  // one step (a crossing can move by one segment) plus 1e-4 of the box
  // The fraction of pixels, finite in both, whose depths differ by more than 1% of a step
  // (plus 1e-5 of the box): a crossing moved by a segment is rare; a depth off by half a
  // step everywhere (a wrong formula) makes every pixel one
  double depth_outliers = 0;
  bool pass = false;
  std::string error;       // a render that threw: its message (then pass is false)

  // max(max_abs / limit, rmse / limit): 1 is at the tolerance
  double severity() const;
};

struct DeviceReport {
  DeviceInfo device;
  std::vector<CaseResult> cases;
  bool pass() const;
  const CaseResult* worst() const;  // the case of highest severity (or the first error)
  std::string verdict() const;      // one line: PASS/FAIL, the device, the worst metric
};

// The scenes of the matrix, by name (for listing and for tests).
std::vector<std::string> portability_case_names();

// Runs the matrix on each device (indices from list_devices()); the oracle renders once per
// case. When failure_dir is not empty, every failing case writes NAME.expected.exr,
// NAME.actual.exr and NAME.diff.exr there. `on_case` is called after each comparison.
std::vector<DeviceReport> check_devices(const std::vector<int>& device_indices, const std::string& failure_dir = "",
                                        const std::function<void(const DeviceInfo&, const CaseResult&)>& on_case = {});

}  // namespace volcast
