// Closed-form references written independently of the renderer: camera rays and chord
// lengths in long double, straight from docs/model.md.
#pragma once

#include <cmath>
#include <optional>
#include <utility>

#include "volcast/camera.h"

namespace volcast::test {

struct RayL {
  long double o[3], d[3];
};

inline void normalize_l(long double v[3]) {
  const long double n = std::sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
  for (int i = 0; i < 3; ++i) v[i] /= n;
}

inline void cross_l(const long double a[3], const long double b[3], long double out[3]) {
  out[0] = a[1] * b[2] - a[2] * b[1];
  out[1] = a[2] * b[0] - a[0] * b[2];
  out[2] = a[0] * b[1] - a[1] * b[0];
}

// The camera ray through the centre of pixel (px, py), model section 2, in long double.
inline RayL camera_ray_l(const Camera& c, int px, int py) {
  long double w[3] = {c.eye.x - c.center.x, c.eye.y - c.center.y, c.eye.z - c.center.z};
  normalize_l(w);
  const long double up[3] = {c.up.x, c.up.y, c.up.z};
  long double u[3], v[3];
  cross_l(up, w, u);
  normalize_l(u);
  cross_l(w, u, v);
  const long double sx = 2 * (px + 0.5L) / c.width - 1, sy = 1 - 2 * (py + 0.5L) / c.height;
  const long double aspect = (long double)c.width / c.height;
  RayL r{};
  const long double e[3] = {c.eye.x, c.eye.y, c.eye.z};
  if (c.projection == Projection::orthographic) {
    const long double h = c.view_height / 2.0L;
    for (int i = 0; i < 3; ++i) {
      r.o[i] = e[i] + sx * aspect * h * u[i] + sy * h * v[i];
      r.d[i] = -w[i];
    }
  } else {
    const long double h = std::tan((long double)c.fov_y * 3.14159265358979323846264338327950288L / 360);
    for (int i = 0; i < 3; ++i) {
      r.o[i] = e[i];
      r.d[i] = -w[i] + sx * aspect * h * u[i] + sy * h * v[i];
    }
    normalize_l(r.d);
  }
  return r;
}

// The parameter interval [t0, t1] (t >= 0) of the ray inside the closed box [lo, hi], by
// clipping it against each of the six half-spaces (Cyrus-Beck); t1 <= t0 on a miss.
inline std::pair<long double, long double> chord_l(const RayL& r, const long double lo[3], const long double hi[3]) {
  long double t0 = 0, t1 = INFINITY;
  for (int a = 0; a < 3; ++a) {
    // Half-space x_a >= lo_a: o + t d >= lo; and x_a <= hi_a
    const long double half_spaces[2][2] = {{r.d[a], r.o[a] - lo[a]}, {-r.d[a], hi[a] - r.o[a]}};
    for (const auto& hs : half_spaces) {
      const long double slope = hs[0], offset = hs[1];  // offset + t * slope >= 0
      if (slope == 0) {
        if (offset < 0) return {1, 0};
      } else if (slope > 0) {
        t0 = std::max(t0, -offset / slope);
      } else {
        t1 = std::min(t1, -offset / slope);
      }
    }
  }
  return {t0, t1};
}

// Length of the part of the ray (t >= 0) inside the closed box, 0 on a miss.
inline long double chord_length_l(const RayL& r, const long double lo[3], const long double hi[3]) {
  const auto [t0, t1] = chord_l(r, lo, hi);
  return t1 > t0 ? t1 - t0 : 0;
}

}  // namespace volcast::test
