// The scenes of the device-portability matrix, each with how it samples and what it measured
// on PoCL (check/tolerances.h sets its limits from those).
#pragma once

#include <string>
#include <vector>

#include "check/tolerances.h"

namespace volcast::check {

struct Case {
  std::string name;
  std::string json;         // the scene
  Kind kind;                // how it samples: the outliers float rounding may make
  Measured measured;        // on PoCL: its limits are this times kHeadroom
  bool specialise = true;   // false: the generic program
  bool host = false;        // rendered over a host's tilted plane (host_plane)
  bool series = false;      // a time series: step 1 rendered after step 0 (with_second_step)
};

// Paper, homogeneous, linear ramps and Marschner-Lobb; both projections, every
// interpolation, classification, output mode and transfer-function kind, every voxel type,
// steps 0.25 to 2 voxels, odd image sizes, background and early termination on and off,
// clipping, host depth, labels, several volumes, time series, and generic builds.
std::vector<Case> portability_cases();

}  // namespace volcast::check
