// The error estimate on the command line (volcast/error_estimate.h): `volcast render` records
// it in each frame's EXR header and summary line unless --no-estimate; `volcast info SCENE
// --estimate` prints it per error source (apps/volcast_estimate.cpp).
#pragma once

#include <string>

#include "volcast/error_estimate.h"
#include "volcast/renderer.h"
#include "volcast/scene.h"
#include "volcast/tolerance.h"

// Estimates the frame of `scene` that `backend` ("scalar", "opencl", ...) rendered into
// `result` and records it in the image's metadata: volcast:error_estimate ("rmse R max M") and
// volcast:error_estimate_time_s. A scene the estimate cannot take (a brick of a data-parallel
// frame, one the oracle refuses) gets no attribute: returns why, for a note ("" when recorded).
// `estimate`, where given, gets the estimate.
std::string record_estimate(const volcast::Scene& scene, const std::string& backend, volcast::RenderResult& result,
                            volcast::ErrorEstimate* estimate = nullptr);

// --error-channel (docs/model.md section 18, "Per pixel"): `renderer` renders `scene` again at
// half the step, and the image in `result` gets its per-pixel estimate (Image::error) from the
// two frames and `estimate`'s step factor, and the metadata volcast:error_channel (what it holds)
// and volcast:error_channel_time_s (its cost)
void add_error_channel(volcast::Renderer& renderer, const volcast::Scene& scene, const volcast::ErrorEstimate& estimate,
                       volcast::RenderResult& result);

// What the summary line adds: ", error estimate rmse R max M (S s)", or "" without one
std::string estimate_summary(const volcast::RenderResult& result);

// volcast info --estimate: the estimate from `rays` pixels (0: the default) and each source's
// part, to standard output; returns 0 (the exit status)
int print_estimate(const volcast::Scene& scene, int rays);

// volcast render with render.tolerance (docs/model.md 18.1): the settings chosen for it set in
// `scene` (once, before any frame: a batch keeps one choice), for frames `backend` ("auto",
// "scalar", "opencl") renders; returns the choice. A brick of a data-parallel frame is refused.
volcast::ToleranceChoice apply_tolerance(volcast::Scene& scene, const std::string& backend);

// The choice in a frame's metadata: volcast:tolerance, volcast:tolerance_choice and
// volcast:transfer_table
void record_tolerance(const volcast::ToleranceChoice& choice, volcast::RenderResult& result);
