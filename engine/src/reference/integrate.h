// The oracle's segments and compositing (docs/model.md sections 4 and 6): a segment's
// opacity, the jitter of a pixel, and the march of an interval front to back, with early
// termination and both accumulations. Part of the oracle (reference/reference.h includes it).
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>

#include "volcast/vec.h"

namespace volcast::reference {

// Opacity of a segment of length d: 1 - (1 - a)^(d / unit), model section 5.
template <class Real>
Real segment_alpha(Real a, Real d, Real unit) {
  return -std::expm1((d / unit) * std::log1p(-a));
}

template <class Real>
struct RayResult {
  Vec3<Real> color{0, 0, 0};  // premultiplied
  Real transmittance = 1;
  std::uint64_t samples = 0;
  // Midpoint of the first segment after which 1 - T >= 0.5 (model section 10)
  Real depth = std::numeric_limits<Real>::infinity();
};

// The jitter of pixel (px, py): the lowbias32 hash of (px + width py) XOR (seed 0x9E3779B9),
// its top 24 bits as a fraction in [0, 1) (model section 4).
inline double jitter_fraction(int px, int py, int width, std::uint32_t seed) {
  std::uint32_t x = (std::uint32_t(px) + std::uint32_t(width) * std::uint32_t(py)) ^ (seed * 0x9E3779B9u);
  x ^= x >> 16;
  x *= 0x7feb352du;
  x ^= x >> 15;
  x *= 0x846ca68bu;
  x ^= x >> 16;
  return double(x >> 8) * (1.0 / 16777216.0);
}

// Segments over [t_in, t_out] and front-to-back compositing, model sections 4 and 6.
// Segment k is sampled at t_k + fraction d_k (1/2: midpoint, 0: left, a jitter in [0, 1));
// `segment(t, d)` returns the colour and alpha of the segment of length d sampled at t.
// `optical_depth` accumulates tau = sum -log1p(-alpha) with Kahan compensation, T = exp(-tau);
// otherwise T -= T alpha, compensated the same way (`attenuate`).
//
// `integrate_interval` continues a march in `state` (a clipped chord's next piece, model
// section 3): the same segments from this interval's entry, the same transmittance.
template <class Real>
struct MarchState {
  RayResult<Real> result;
  Real tau = 0, compensation = 0;
  bool stopped = false;  // early termination reached
};

// The product accumulation's T (1 - alpha) (model section 6) as T -= T alpha, with what the
// rounding of each decrement dropped kept in `e` and taken with the next one, so the product
// does not drift over millions of segments in float; |e| is at most half a unit in the last
// place of T, so alpha = 1 leaves T within that of 0 (1 - T rounds to 1) and the march stops.
template <class Real>
Real attenuate(Real T, Real alpha, Real& e) {
  const Real y = T * alpha + e;
  const Real t = T - y;
  e = (t - T) + y;
  return t;
}

template <class Real, class SegmentFn>
void integrate_interval(MarchState<Real>& state, Real t_in, Real t_out, Real step, Real early_termination,
                        SegmentFn&& segment, Real fraction = Real(0.5), bool optical_depth = false) {
  if (state.stopped) return;
  RayResult<Real>& result = state.result;
  Real& tau = state.tau;
  Real& compensation = state.compensation;
  const Real chord = t_out - t_in;
  const std::uint64_t n = static_cast<std::uint64_t>(std::ceil(chord / step));
  for (std::uint64_t k = 0; k < n; ++k) {
    // Segment k: [t_k, t_k + d_k], the last one shorter
    const Real t_k = t_in + Real(k) * step;
    const Real d_k = std::min(step, t_out - t_k);
    if (!(d_k > 0)) continue;
    const Real m_k = t_k + fraction * d_k;
    const auto [c, alpha] = segment(m_k, d_k);
    // C += T alpha c, then T -= T alpha compensated (or tau += -log(1 - alpha), T = exp(-tau))
    result.color = result.color + (result.transmittance * alpha) * c;
    if (optical_depth) {
      const Real y = -std::log1p(-alpha) - compensation;
      const Real sum = tau + y;
      compensation = (sum - tau) - y;
      tau = sum;
      result.transmittance = std::exp(-tau);
    } else {
      result.transmittance = attenuate(result.transmittance, alpha, compensation);
    }
    ++result.samples;
    if (!(result.depth < std::numeric_limits<Real>::infinity()) && 1 - result.transmittance >= Real(0.5))
      result.depth = m_k;
    // (1 - early_termination, kept below 1 when it rounds to 1: the first segment that lowers
    // T stops the ray, not the state before any segment; model 6)
    if (result.transmittance <= std::min(Real(1) - early_termination, std::nextafter(Real(1), Real(0)))) {
      state.stopped = true;
      break;
    }
  }
}

template <class Real, class SegmentFn>
RayResult<Real> integrate_ray(Real t_in, Real t_out, Real step, Real early_termination, SegmentFn&& segment,
                              Real fraction = Real(0.5), bool optical_depth = false) {
  MarchState<Real> state;
  integrate_interval(state, t_in, t_out, step, early_termination, segment, fraction, optical_depth);
  return state.result;
}

}  // namespace volcast::reference
