// The limits of the device-portability suite (a float OpenCL kernel against the double
// oracle). Each case carries what it measured on PoCL (the larger of the pthread and basic
// devices, both kernel drivers: `volcast check -v`), and its limits are that measurement times
// kHeadroom, so a systematic error far below the old class-wide limits (1e-4 on a case that
// measures 1e-6) fails the case it touches; tests/test_opencl.cpp holds every limit within
// 100x of what PoCL measures. What float rounding can legitimately do beyond that, a label
// boundary flipped or a ray grazing a surface, is an outlier count with its own cap, not a
// wider limit for every pixel.
#pragma once

#include <cstddef>

namespace volcast {
struct CaseResult;
class Image;
struct Scene;
}  // namespace volcast

namespace volcast::check {

// What a case measured on PoCL: the largest pixel error (over the pixels that are not
// outliers) and the RMSE over their channels
struct Measured {
  double max_abs;
  double rmse;
};

// How a case samples, which sets what float rounding may do beyond the measured error
enum class Kind {
  smooth,    // trilinear or cubic interpolation: every pixel moves by rounding only
  discrete,  // nearest sampling, label maps, 2D boxes: a sample within rounding of a voxel or
             // box boundary picks the other side, one pixel changes by up to one segment
  surface,   // isosurfaces: a ray grazing the surface may hit in double and miss in float
  image,     // the sampler image: hardware filtering on GPUs
};

struct Tolerance {
  double max_abs;          // every pixel but the outliers, every channel
  double rmse;             // over the channels of the pixels that are not outliers
  std::size_t outliers;    // pixels allowed beyond max_abs (the worst ones)
  double outlier_max_abs;  // and the most any of them may differ
};

// Limits are the PoCL measurement times this: room for another device's float rounding (a
// different exp or log, other contractions into fused multiply-adds, measured 1-3x apart
// across PoCL's CPU builds) while staying within 100x of the measurement
constexpr double kHeadroom = 16;
// A pixel's error cannot be measured below the rounding of the float output (half a unit in
// the last place of values near 1 is 6e-8): limits are at least these
constexpr double kMaxAbsFloor = 1e-6;
constexpr double kRmseFloor = 1e-7;
// ... and a measurement is taken as at least these when a limit is held within 100x of it
constexpr double kMeasurableMaxAbs = 6e-8;
constexpr double kMeasurableRmse = 1e-8;
constexpr double kMaxRatio = 100;

// The limits of a case of `kind` that measured `measured` on PoCL, over an image of `pixels`
// pixels. `hardware_filtering`: the device filters the sampler image in hardware (any device
// but PoCL, which filters in float): GPUs compute the filter weights with 8 fractional bits (a
// weight error up to 1/512), so a sample may be off by 1/512 of the difference between
// neighbouring voxels; through the steep transfer functions of the image cases (opacity slope
// ~4 per value unit, neighbour differences ~0.3) that is ~2e-3 per sample, ~1e-2 accumulated
// over a ray in the worst pixel: 2e-2 and RMSE 2e-3, while a wrong coordinate (half a voxel
// off) still fails by ~0.1.
//
// Discrete cases allow one outlier pixel per 16384 (at least one), each within 0.35: a sample
// lands within rounding (1e-5 voxel) of a boundary about once in 1e5, and the pixel then
// differs by one segment's contribution, up to that segment's opacity (0.3 for the paper's
// core; measured 0.146 on the 513x257 paper case). Surface cases allow one per 4096 (at least
// one), each within 1: a flipped silhouette pixel swaps the surface's colour for the
// background. A wrong formula moves every pixel and fails the limits over the rest.
Tolerance limits(Kind kind, Measured measured, std::size_t pixels, bool hardware_filtering);

// Depth: where both images have a finite depth, every pixel but the worst 0.5% agrees within
// 4e-6 of the largest finite depth (32 units in the last place of a float depth; measured at
// most 6), and those within one step plus 1e-4 of the box's diagonal (the crossing segment
// may differ by one where 1 - T reaches 0.5 within rounding, or a ray grazes a surface); at
// most 0.5% of the pixels may be finite in one image and infinite in the other. A depth off
// by half a step at every pixel fails.
constexpr double kDepthOutliers = 0.005;
constexpr double kDepthRelative = 4e-6;

// Fills r's colour metrics (max_abs, rmse, outliers, outlier_max_abs) against t
void compare_colour(const Image& expected, const Image& actual, const Tolerance& t, CaseResult& r);
// Fills r's depth metrics (depth_max_abs, depth_limit, depth_worst, depth_cap, depth_mismatch)
void compare_depth(const Image& expected, const Image& actual, const Scene& scene, CaseResult& r);

}  // namespace volcast::check
