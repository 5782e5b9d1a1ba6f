// An error estimate for any render (docs/model.md, "Error estimate"): from the scene and a
// stratified sample of its pixels, rendered by the double oracle under the scene's settings
// and under exact ones, the image's RMSE (over R, G, B, A, as `volcast diff` computes it) and
// largest error against the converged integral, and the part of each error source.
#pragma once

#include <cstdint>
#include <string>

#include "volcast/image.h"
#include "volcast/scene.h"

namespace volcast {

struct EstimateOptions {
  // Pixels sampled, one per cell of a grid over the image, in [16, 65536]; 0: the mode's default,
  // 256, or 4096 for isosurfaces (their error sits in the few pixels where a hit comes or goes)
  int rays = 0;
  std::uint32_t seed = 0;     // which pixel of each cell
  bool check_order = true;    // also render at step / 4: the observed order and correlation set the step's factor
  bool float_arithmetic = true;  // the frame is computed in float (OpenCL; the oracle's float32)
  // Each knob's part rendered alone (volcast info); false: only the total (volcast render's
  // header), two renders fewer with the default knobs; the knobs' parts are then 0
  bool per_source = true;
  // The frame rendered at the scene's settings, when there is one (volcast render's): each
  // cell's pixel is drawn where the frame changes most, weighted to stay unbiased (model 18).
  // Null: uniformly in its cell. Not owned; must match the camera's size.
  const Image* frame = nullptr;
  // Throws InputError naming the option (prefixed by `where`)
  void validate(const std::string& where = "estimate") const;
};

// One error source's part: RMSE over the sampled pixels' four channels, and its largest
struct ErrorPart {
  double rmse = 0, max = 0;
};

struct ErrorEstimate {
  double rmse = 0, max = 0;  // of every source together
  ErrorPart step;            // the quadrature: Richardson extrapolation of step h against h / 2
  ErrorPart early_termination;  // exact on the sampled rays (the march without termination)
  ErrorPart transfer_table;  // the tabulated classification against the control points
  ErrorPart storage;         // half-float voxels and precomputed gradients against the voxels
  ErrorPart precision;       // float arithmetic against double (when float_arithmetic)
  // The largest transmittance left where a sampled ray's march ended under the scene's early
  // termination: it bounds each sampled ray's alpha error from termination (and, with colours
  // in [0, 1], every channel's); no ray anywhere stops with more than 1 - early_termination
  double early_termination_bound = 0;
  int order = 2;  // the model's p of the step's error, error(h) ~ C h^p
  // The order check's findings: p as used (the model's, or the smaller observed), the
  // correlation of the errors of successive halvings (1: smooth, Richardson's regime; near 0
  // or below: erratic, as at jumps), and the factor k of step part = k (I_h - I_{h/2})
  double observed_order = 2, step_correlation = 1, step_factor = 4.0 / 3;
  int rays = 0;   // pixels sampled
  std::uint64_t samples = 0;  // oracle samples taken, every render together
  double seconds = 0;
};

// Throws InputError for bad options, or for a scene the scalar oracle cannot render (a brick
// of a data-parallel frame, say)
ErrorEstimate estimate_error(const Scene& scene, const EstimateOptions& options = {});

// "rmse 1.234e-03 max 5.678e-02": the EXR attribute volcast:error_estimate and the summary line's
std::string describe_estimate(const ErrorEstimate& e);

}  // namespace volcast
