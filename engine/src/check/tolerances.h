// The tolerances of the device-portability suite (a float OpenCL kernel against the double
// oracle), each beside its reason, set a few times above what was measured (issue 18).
// Measured on PoCL 3.1 (CPU), AMD EPYC, 2026-12-17, worst over the matrix (`volcast check
// -v`): smooth cases max abs 7.7e-6, RMSE 4.0e-7; isosurfaces with Whitted terms max abs
// 5.6e-5, RMSE 1.0e-6; discrete cases max abs 0.146 (one pixel of the 513x257 paper case),
// RMSE 2.6e-4, all other discrete cases below 1e-6; depths within 4.6e-5 world units.
#pragma once

namespace volcast::check {

struct Tolerance {
  double max_abs;
  double rmse;
};

// Smooth cases (trilinear, or any interpolation of a constant field): the kernel computes
// in float. Positions carry a relative error near 1e-7 of the ray length (about 1e-5 voxel
// over a few hundred voxels), the transmittance product rounds once per segment (up to ~500
// segments: ~3e-5), and the camera frame is rounded to float; 5e-5 is 6.5x the 7.7e-6
// measured (RMSE 3e-6, 7.5x), room for another device's float rounding, while any wrong
// formula (a wrong opacity correction or a skipped last segment gives errors of 1e-2 and
// more) fails by orders of magnitude.
constexpr Tolerance kSmooth{5e-5, 3e-6};

// Discrete cases (nearest sampling, label maps): where a sample lies within rounding of the
// boundary between two voxels, float and double can pick different voxels. One pixel then
// differs by one segment's contribution, up to that segment's opacity (0.3 for the paper's
// core); such pixels are rare (a sample lands within 1e-5 voxel of a boundary about once in
// 1e5), so the RMSE stays small. A wrong formula shifts every pixel and fails the RMSE.
// (RMSE: 4x the 2.6e-4 measured on the worst case)
constexpr Tolerance kDiscrete{0.35, 1e-3};

// Isosurfaces (with Whitted recursion): hits agree to ~1e-5 world units, so colours agree
// to ~1e-5 (3.5e-5 measured on PoCL). A ray that grazes the surface could in principle hit it
// in double and miss it in float, swapping one pixel's colour for the background: that
// would exceed these limits, and the failure images show it as a single silhouette pixel.
// Wider limits would let a wrong refraction index through (it moves pixels by ~0.2). Set at
// 5x the 5.6e-5 measured (RMSE 10x the 1.0e-6): a flipped silhouette pixel on another
// device fails here and shows in the failure images.
constexpr Tolerance kSurface{3e-4, 1e-5};

// The sampler image (hardware linear filtering): GPUs compute the filter weights in low
// precision (NVIDIA and AMD: 8 fractional bits, a weight error up to 1/512), so a sample
// may be off by 1/512 of the difference between neighbouring voxels; through a steep
// transfer function (opacity slope ~4 per value unit in the cases below, neighbour
// differences ~0.3) that is ~2e-3 per sample, ~1e-2 accumulated over a ray in the worst
// pixel. PoCL filters in float and meets kSmooth; this tolerance admits the documented
// hardware while a wrong coordinate (half a voxel off) still fails by ~0.1.
constexpr Tolerance kImage{2e-2, 2e-3};

// Depth: the fraction of pixels whose depth may be finite in one image and infinite in the
// other (1 - T reaching 0.5 within rounding at the end of a chord, a ray grazing a surface),
// and the fraction whose depths differ by more than 1% of a step (the crossing segment may
// differ by one at such pixels; everywhere else depths agreed within 4.6e-5). Where both are
// finite they agree within one step. A depth off by half a step at every pixel fails.
constexpr double kDepthMismatch = 0.005;

}  // namespace volcast::check

#include "volcast/check.h"
#include "volcast/image.h"
#include "volcast/scene.h"

namespace volcast::check {

// Fills r's depth metrics (depth_max_abs, depth_limit, depth_mismatch, depth_outliers)
void compare_depth(const Image& expected, const Image& actual, const Scene& scene, CaseResult& r);

}  // namespace volcast::check
