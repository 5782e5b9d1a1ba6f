// Tabulated classification of control points (docs/model.md section 5(d)): the transfer
// function's premultiplied colour and full-step opacity on a uniform grid of values, read
// by linear interpolation, with a bound on its error against the exact evaluation.
//
// Conventions: values are raw scalar values (the transfer function's axis); `step` and
// `opacity_unit_distance` are world units. Entry i holds, at node value x_i, the
// premultiplied colour c(x_i) alpha(x_i) and alpha(x_i) = 1 - (1 - a(x_i))^(step / unit) at
// rgba[4 i + channel], and log(1 - a(x_i)) (the shadow rays' per-unit log transmittance,
// kLog1mOpaque where a = 1) at log1m[i].
#pragma once

#include <algorithm>
#include <cmath>
#include <utility>
#include <vector>

#include "volcast/transfer_function.h"
#include "volcast/vec.h"

namespace volcast {

constexpr int kDefaultTransferTableSize = 4096;
constexpr int kMaxTransferTableSize = 65536;
// log(1 - a) stored for a = 1: finite, so that blends stay finite; d * this / unit still
// rounds exp() to 0 for every step the renderers accept
constexpr double kLog1mOpaque = -1e30;

struct TransferTable {
  int size = 0;       // N >= 2 nodes
  double x_lo = 0;    // node 0; node N - 1 is x_hi; x_lo < x_hi, also after rounding to float
  double x_hi = 1;
  double scale = 1;   // (N - 1) / (x_hi - x_lo): node coordinate per value unit
  double v_lo = 0;    // the values the table stands for: nodes are classified at clamp(x_i, v_lo, v_hi)
  double v_hi = 1;
  double step = 1;    // d: the full segment length of every entry's opacity
  std::vector<double> rgba;   // 4 N: premultiplied r, g, b and the full-step alpha
  std::vector<double> log1m;  // N: log(1 - a), kLog1mOpaque for a = 1
  // The largest |table - exact| over values in [v_lo, v_hi]: of the premultiplied colour
  // channels and alpha (error_bound), and of log(1 - a) (log1m_error_bound; infinite where
  // a cell touches a = 1). Per cell: the smaller of the oscillation bound and h^2 / 8 max|g''|.
  double error_bound = 0;
  double log1m_error_bound = 0;
  std::vector<double> cell_bound;  // N - 1: error_bound of each cell

  double node(int i) const { return i == size - 1 ? x_hi : x_lo + double(i) * ((x_hi - x_lo) / double(size - 1)); }
  std::vector<float> rgba_float() const;   // 4 N floats: the kernel's buffer
  std::vector<float> log1m_float() const;  // N floats
  // The first and last node whose alpha, rounded to float as the kernel reads it, is > 0;
  // {-1, -1} when none is. Samples blending only nodes outside them are transparent.
  std::pair<int, int> visible_nodes() const;
};

// The values a sample of `sampled` (the voxels the renderer reads, B-spline coefficients
// included) can take under `interpolation`: the voxels' range, for Catmull-Rom widened by half
// its spread on each side (its tensor weights' positive sum stays below 1.5).
std::pair<double, double> sample_range(std::pair<double, double> sampled_range, bool catmull_rom);

// Tabulates the control points `tf` over the sample range [v_lo, v_hi] (clipped to the
// control points' span, outside which the function is constant) with N = size nodes, for
// segments of length `step`. Throws InputError for a label map, size outside
// [2, kMaxTransferTableSize], a reversed or non-finite range, step / unit not finite and > 0.
TransferTable build_transfer_table(const TransferFunction& tf, double v_lo, double v_hi, double step, int size);

template <class Real>
struct TableSample {
  Vec3<Real> color;  // premultiplied
  Real alpha;
};

// The node coordinate q = (x - x_lo) scale clamped to [0, N - 1] (NaN to 0), its cell i
// (at most N - 2) and fraction f; all in Real, as the kernel computes it in float.
template <class Real>
void table_coordinate(const TransferTable& t, Real x, int& i, Real& f) {
  const Real last = Real(t.size - 1);
  Real q = (x - Real(t.x_lo)) * Real(t.scale);
  q = q > 0 ? q : Real(0);
  q = q < last ? q : last;
  i = std::min(int(q), t.size - 2);
  f = q - Real(i);
}

// The full-step premultiplied colour and opacity of value x: linear between nodes i and
// i + 1, from the entries rounded to Real; alpha at most 1.
template <class Real>
TableSample<Real> lookup_table(const TransferTable& t, Real x) {
  int i = 0;
  Real f = 0;
  table_coordinate(t, x, i, f);
  const double* a = &t.rgba[4 * std::size_t(i)];
  Real v[4];
  for (int c = 0; c < 4; ++c) v[c] = Real(a[c]) + (Real(a[c + 4]) - Real(a[c])) * f;
  return {{v[0], v[1], v[2]}, v[3] < 1 ? v[3] : Real(1)};
}

// log(1 - a(x)), linear between the nodes (<= kLog1mOpaque / 2 counts as opaque)
template <class Real>
Real lookup_log1m(const TransferTable& t, Real x) {
  int i = 0;
  Real f = 0;
  table_coordinate(t, x, i, f);
  const Real a = Real(t.log1m[std::size_t(i)]), b = Real(t.log1m[std::size_t(i) + 1]);
  return a + (b - a) * f;
}

}  // namespace volcast
