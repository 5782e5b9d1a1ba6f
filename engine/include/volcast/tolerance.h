// A tolerance picks the settings (docs/model.md 18.1): from the error estimate's parts at the
// scene's settings, the cheapest step, early termination and transfer table predicted to keep
// the image's RMSE against the converged integral under the tolerance, the keys the scene gives
// (Scene::given) kept; re-estimated and refined at most three times.
#pragma once

#include <string>
#include <vector>

#include "volcast/error_estimate.h"
#include "volcast/scene.h"

namespace volcast {

struct ToleranceOptions {
  int rays = 0;                  // EstimateOptions::rays of every estimate
  std::uint32_t seed = 0;        // EstimateOptions::seed
  bool float_arithmetic = true;  // the frame is computed in float (OpenCL; the scalar renderer in float)
  int max_rounds = 3;            // estimates after the first, in [1, 8]
  // Keys kept besides Scene::given ("render.step", "render.early_termination", "render.transfer_table")
  std::vector<std::string> keep;
};

struct ToleranceChoice {
  Scene scene;             // the scene with the chosen settings (render.tolerance as given)
  ErrorEstimate estimate;  // at the chosen settings
  ErrorEstimate first;     // at the scene's own settings
  bool met = false;        // the estimate at the chosen settings is at most 3/4 of the tolerance
  int rounds = 0;          // estimates made after the first
  std::vector<std::string> kept;  // the knobs the scene gives ("render.step")
  RenderSettings was_render;      // the scene's own settings
  // "step 0.25 (was 1), early_termination 1 (was 0.99), transfer_table 4096 (kept), 2 rounds, met"
  std::string describe() const;
};

// Throws InputError for a tolerance that is not a finite number > 0 (naming render.tolerance),
// for bad options, or for a scene the estimate refuses (estimate_error's errors)
ToleranceChoice choose_settings_for_tolerance(const Scene& scene, double tolerance, const ToleranceOptions& options = {});

}  // namespace volcast
