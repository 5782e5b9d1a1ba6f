// The scalar reference renderer's steps, one function per step of docs/model.md, templated
// on the arithmetic (float or double). This is the oracle: it is written to be read next to
// the model, not to be fast. Tests call these functions directly.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <optional>
#include <vector>

#include "reference/integrate.h"
#include "sampled_volume.h"
#include "volcast/camera.h"
#include "volcast/transfer_function.h"
#include "volcast/vec.h"
#include "volcast/volume.h"

namespace volcast::reference {

template <class Real>
struct Ray {
  Vec3<Real> origin;
  Vec3<Real> direction;  // unit length
  // The smallest parameter rendered (model section 3): 0 from the origin; for an anchored
  // camera ray -t_A, the eye's parameter.
  Real t_min = 0;
  // t (distance from the eye) = parameter + t_offset; t_A for anchored camera rays
  Real t_offset = 0;
};

// Camera rays, model section 2, anchored on the plane through `anchor` orthogonal to w (the
// box centre in the renderer; the eye gives rays that start at the eye plane), with every
// position expressed relative to `shift` (the box centre in the renderer: box-centred
// coordinates; 0 for world coordinates). The frame, the anchor point c' and its distance D
// are computed in double and then rounded to Real.
template <class Real>
class CameraRays {
 public:
  CameraRays(const Camera& camera, const Vec3d& anchor, const Vec3d& shift = Vec3d(0, 0, 0))
      : orthographic_(camera.projection == Projection::orthographic),
        width_(camera.width),
        height_(camera.height) {
    const Vec3d w_d = camera.w();
    w_ = Vec3<Real>(w_d);
    u_ = Vec3<Real>(camera.u());
    v_ = Vec3<Real>(camera.v());
    // c' = center - ((center - anchor) . w) w and D = |eye - center| + (center - anchor) . w:
    // the same as eye - D w and (eye - anchor) . w, without cancelling a far eye
    const double along = dot(camera.center - anchor, w_d);
    distance_ = length(camera.eye - camera.center) + along;
    plane_centre_ = Vec3<Real>((camera.center - shift) - along * w_d);
    aspect_ = Real(camera.width) / Real(camera.height);
    // Orthographic: half the view height in world units; perspective: tan(fov_y / 2)
    half_height_ = orthographic_ ? Real(camera.view_height) / 2
                                 : Real(std::tan(Real(camera.fov_y) * Real(3.14159265358979323846) / 360));
  }

  Ray<Real> ray(int px, int py) const {
    // Normalised image coordinates of the pixel centre; row 0 is the top
    const Real sx = 2 * (Real(px) + Real(0.5)) / Real(width_) - 1;
    const Real sy = 1 - 2 * (Real(py) + Real(0.5)) / Real(height_);
    const Real right = sx * aspect_ * half_height_;
    const Real up = sy * half_height_;
    const Vec3<Real> offset = right * u_ + up * v_;
    const Real D = Real(distance_);
    if (orthographic_) return {plane_centre_ + offset, -w_, -D, D};
    // A = c' + D o, direction = normalize(o - w), t_A = D |o - w|
    const Vec3<Real> towards = offset - w_;
    const Real t_a = D * length(towards);
    return {plane_centre_ + D * offset, normalize(towards), -t_a, t_a};
  }

 private:
  bool orthographic_;
  int width_, height_;
  Vec3<Real> u_, v_, w_;
  double distance_;
  Vec3<Real> plane_centre_;
  Real aspect_, half_height_;
};

template <class Real>
struct Chord {
  Real t_in, t_out;
};

// Robust slab test, model section 3. Axes with a zero direction component (either sign)
// are tested by containment, so no 0 * inf arises; t_in is clamped to ray.t_min.
template <class Real>
std::optional<Chord<Real>> intersect_box(const Ray<Real>& ray, const Vec3<Real>& lo, const Vec3<Real>& hi) {
  Real t_in = ray.t_min;
  Real t_out = std::numeric_limits<Real>::infinity();
  for (int a = 0; a < 3; ++a) {
    const Real o = ray.origin[a], d = ray.direction[a];
    if (d == 0) {
      // Parallel to this pair of faces: inside the slab (faces included) or a miss
      if (o < lo[a] || o > hi[a]) return std::nullopt;
      continue;
    }
    const Real t0 = (lo[a] - o) / d, t1 = (hi[a] - o) / d;
    t_in = std::max(t_in, std::min(t0, t1));
    t_out = std::min(t_out, std::max(t0, t1));
  }
  if (!(t_out > t_in)) return std::nullopt;
  return Chord<Real>{t_in, t_out};
}

// Clipping, model section 3: planes as (n, n . q) in the renderer's frame, and the crop box
template <class Real>
struct Clip {
  std::vector<std::pair<Vec3<Real>, Real>> planes;
  bool crop = false, invert = false;
  Vec3<Real> lo, hi;
  bool any() const { return !planes.empty() || crop; }
};

// The pieces of [t_in, t_out] the clip keeps, in t order: none, one or two (an inverted
// crop box may split it)
template <class Real>
std::vector<Chord<Real>> clip_chord(const Clip<Real>& clip, const Ray<Real>& ray, Real t_in, Real t_out) {
  for (const auto& [n, nq] : clip.planes) {
    const Real s = dot(n, ray.direction), c = nq - dot(n, ray.origin);
    if (s > 0) t_in = std::max(t_in, c / s);
    else if (s < 0) t_out = std::min(t_out, c / s);
    else if (c > 0) return {};
  }
  if (!(t_out > t_in)) return {};
  if (!clip.crop) return {{t_in, t_out}};
  Ray<Real> unbounded = ray;
  unbounded.t_min = -std::numeric_limits<Real>::infinity();
  const auto box = intersect_box(unbounded, clip.lo, clip.hi);
  std::vector<Chord<Real>> out;
  if (!clip.invert) {
    if (box && std::min(t_out, box->t_out) > std::max(t_in, box->t_in))
      out.push_back({std::max(t_in, box->t_in), std::min(t_out, box->t_out)});
    return out;
  }
  if (!box || box->t_out <= t_in || box->t_in >= t_out) return {{t_in, t_out}};
  if (box->t_in > t_in) out.push_back({t_in, box->t_in});
  if (box->t_out < t_out) out.push_back({box->t_out, t_out});
  return out;
}

// A read-only view of the voxels with the grid geometry in Real.
template <class Real, class Voxel>
struct GridView {
  const Voxel* data;
  std::uint64_t n[3];
  Vec3<Real> origin, spacing;

  GridView(const Voxel* voxels, const Grid& grid)
      : data(voxels), n{grid.dims[0], grid.dims[1], grid.dims[2]},
        origin(grid.origin), spacing(grid.spacing) {}

  Real voxel(std::uint64_t i, std::uint64_t j, std::uint64_t k) const {
    return Real(data[i + n[0] * (j + n[1] * k)]);
  }

  // Voxel coordinate q = (p - origin) / spacing, clamped per axis to [0, n - 1]
  Vec3<Real> voxel_coord(const Vec3<Real>& p) const {
    Vec3<Real> q = (p - origin) / spacing;
    for (int a = 0; a < 3; ++a) q[a] = std::clamp(q[a], Real(0), Real(n[a] - 1));
    return q;
  }
};

// Nearest: round(q) = floor(q + 0.5) per axis, model section 4.
template <class Real, class Voxel>
Real sample_nearest(const GridView<Real, Voxel>& grid, const Vec3<Real>& p) {
  const Vec3<Real> q = grid.voxel_coord(p);
  std::uint64_t idx[3];
  for (int a = 0; a < 3; ++a)
    idx[a] = std::min(static_cast<std::uint64_t>(std::floor(q[a] + Real(0.5))), grid.n[a] - 1);
  return grid.voxel(idx[0], idx[1], idx[2]);
}

// The trilinear cell of p, model section 4: per axis i = min(floor(q), n - 2), the
// neighbour i + 1 and the fraction f = q - i (an axis of one voxel: i = i + 1 = 0, f = 0)
struct TrilinearCell {
  std::uint64_t i0[3], i1[3];
};

template <class Real, class Voxel>
TrilinearCell trilinear_cell(const GridView<Real, Voxel>& grid, const Vec3<Real>& p, Real (&f)[3]) {
  const Vec3<Real> q = grid.voxel_coord(p);
  TrilinearCell c;
  for (int a = 0; a < 3; ++a) {
    if (grid.n[a] == 1) {
      c.i0[a] = c.i1[a] = 0;
      f[a] = 0;
      continue;
    }
    c.i0[a] = std::min(static_cast<std::uint64_t>(std::floor(q[a])), grid.n[a] - 2);
    c.i1[a] = c.i0[a] + 1;
    f[a] = q[a] - Real(c.i0[a]);
  }
  return c;
}

// Trilinear: the blend of the cell's 8 voxels, along x, then y, then z, model section 4.
template <class Real, class Voxel>
Real sample_trilinear(const GridView<Real, Voxel>& grid, const Vec3<Real>& p) {
  Real f[3];
  const TrilinearCell c = trilinear_cell(grid, p, f);
  const std::uint64_t* i0 = c.i0;
  const std::uint64_t* i1 = c.i1;
  auto lerp = [](Real a, Real b, Real t) { return (1 - t) * a + t * b; };
  const Real c00 = lerp(grid.voxel(i0[0], i0[1], i0[2]), grid.voxel(i1[0], i0[1], i0[2]), f[0]);
  const Real c10 = lerp(grid.voxel(i0[0], i1[1], i0[2]), grid.voxel(i1[0], i1[1], i0[2]), f[0]);
  const Real c01 = lerp(grid.voxel(i0[0], i0[1], i1[2]), grid.voxel(i1[0], i0[1], i1[2]), f[0]);
  const Real c11 = lerp(grid.voxel(i0[0], i1[1], i1[2]), grid.voxel(i1[0], i1[1], i1[2]), f[0]);
  return lerp(lerp(c00, c10, f[1]), lerp(c01, c11, f[1]), f[2]);
}

// The two tricubic filters (model section 4): Catmull-Rom over the voxels with clamped
// indices, and the cubic B-spline over its prefiltered coefficients with mirrored indices.
enum class Cubic { catmull_rom, bspline };

// Weights w[0..3] of the neighbours -1, 0, 1, 2 at fraction f, and their derivatives dw/df.
template <class Real>
void cubic_weights(Cubic kind, Real f, Real (&w)[4], Real (&dw)[4]) {
  const Real f2 = f * f, f3 = f2 * f;
  if (kind == Cubic::catmull_rom) {
    w[0] = (-f3 + 2 * f2 - f) / 2;
    w[1] = (3 * f3 - 5 * f2 + 2) / 2;
    w[2] = (-3 * f3 + 4 * f2 + f) / 2;
    w[3] = (f3 - f2) / 2;
    dw[0] = (-3 * f2 + 4 * f - 1) / 2;
    dw[1] = (9 * f2 - 10 * f) / 2;
    dw[2] = (-9 * f2 + 8 * f + 1) / 2;
    dw[3] = (3 * f2 - 2 * f) / 2;
  } else {
    const Real g = 1 - f;
    w[0] = g * g * g / 6;
    w[1] = (3 * f3 - 6 * f2 + 4) / 6;
    w[2] = (-3 * f3 + 3 * f2 + 3 * f + 1) / 6;
    w[3] = f3 / 6;
    dw[0] = -g * g / 2;
    dw[1] = (3 * f2 - 4 * f) / 2;
    dw[2] = (-3 * f2 + 2 * f + 1) / 2;
    dw[3] = f2 / 2;
  }
}

// Value and gradient (world units) of a tricubic filter at p: per axis i = floor(q)
// (n - 1 at the last voxel), f = q - i, the tensor product over voxels i-1 .. i+2.
template <class Real, class Voxel>
Real sample_cubic(const GridView<Real, Voxel>& grid, const Vec3<Real>& p, Cubic kind, Vec3<Real>* gradient = nullptr) {
  const Vec3<Real> q = grid.voxel_coord(p);
  std::uint64_t idx[3][4];
  Real w[3][4], dw[3][4];
  for (int a = 0; a < 3; ++a) {
    const std::uint64_t i = std::min(static_cast<std::uint64_t>(std::floor(q[a])), grid.n[a] - 1);
    cubic_weights(kind, q[a] - Real(i), w[a], dw[a]);
    const std::int64_t n = std::int64_t(grid.n[a]);
    for (int k = 0; k < 4; ++k) {
      const std::int64_t j = std::int64_t(i) + k - 1;
      idx[a][k] = std::uint64_t(kind == Cubic::catmull_rom ? std::clamp<std::int64_t>(j, 0, n - 1) : mirror_index(j, n));
    }
  }
  Real sum = 0, gx = 0, gy = 0, gz = 0;
  for (int z = 0; z < 4; ++z)
    for (int y = 0; y < 4; ++y)
      for (int x = 0; x < 4; ++x) {
        const Real v = grid.voxel(idx[0][x], idx[1][y], idx[2][z]);
        sum += w[0][x] * w[1][y] * w[2][z] * v;
        gx += dw[0][x] * w[1][y] * w[2][z] * v;
        gy += w[0][x] * dw[1][y] * w[2][z] * v;
        gz += w[0][x] * w[1][y] * dw[2][z] * v;
      }
  if (gradient) *gradient = Vec3<Real>(gx / grid.spacing.x, gy / grid.spacing.y, gz / grid.spacing.z);
  return sum;
}

// Catmull-Rom: indices clamped to [0, n - 1] (model section 4).
template <class Real, class Voxel>
Real sample_catmull_rom(const GridView<Real, Voxel>& grid, const Vec3<Real>& p) {
  return sample_cubic(grid, p, Cubic::catmull_rom);
}

// Cubic B-spline over a grid of prefiltered coefficients, indices mirrored (model section 4).
template <class Real, class Voxel>
Real sample_bspline(const GridView<Real, Voxel>& coefficients, const Vec3<Real>& p) {
  return sample_cubic(coefficients, p, Cubic::bspline);
}

template <class Real>
struct Sample {
  Vec3<Real> color;  // r, g, b (not premultiplied)
  Real opacity;      // per opacity_unit_distance
};

// Piecewise-linear control points, model section 5(a).
template <class Real>
class PointsClassifier {
 public:
  explicit PointsClassifier(const TransferFunction& tf) {
    for (const ControlPoint& p : tf.points()) {
      x_.push_back(Real(p.value));
      rgba_.push_back({Vec3<Real>(Real(p.rgba.r), Real(p.rgba.g), Real(p.rgba.b)), Real(p.rgba.a)});
    }
  }
  Sample<Real> operator()(Real x) const {
    if (x <= x_.front()) return rgba_.front();
    if (x >= x_.back()) return rgba_.back();
    // First i with x < x_i; then x_{i-1} <= x < x_i
    const std::size_t i = std::size_t(std::upper_bound(x_.begin(), x_.end(), x) - x_.begin());
    const Real f = (x - x_[i - 1]) / (x_[i] - x_[i - 1]);
    const Sample<Real>& a = rgba_[i - 1];
    const Sample<Real>& b = rgba_[i];
    return {(1 - f) * a.color + f * b.color, (1 - f) * a.opacity + f * b.opacity};
  }

 private:
  std::vector<Real> x_;
  std::vector<Sample<Real>> rgba_;
};

// 2D boxes over value and gradient magnitude, model section 5(f): in list order, the
// opacities of the boxes holding (x, m) combine as independent media, their colours weighted
// by opacity.
template <class Real>
class BoxesClassifier {
 public:
  explicit BoxesClassifier(const TransferFunction& tf) {
    for (const TransferBox& b : tf.boxes())
      boxes_.push_back({Real(b.value_lo), Real(b.value_hi), Real(b.gradient_lo), Real(b.gradient_hi),
                        Vec3<Real>(Real(b.rgba.r), Real(b.rgba.g), Real(b.rgba.b)), Real(b.rgba.a)});
  }
  Sample<Real> operator()(Real x, Real m) const {
    Real transmit = 1, weight = 0;
    Vec3<Real> c(0, 0, 0);
    for (const Box& b : boxes_)
      if (x >= b.v_lo && x <= b.v_hi && m >= b.g_lo && m <= b.g_hi) {
        transmit *= 1 - b.a;
        weight += b.a;
        c = c + b.a * b.c;
      }
    if (!(weight > 0)) return {{0, 0, 0}, 0};
    return {(1 / weight) * c, 1 - transmit};
  }

 private:
  struct Box {
    Real v_lo, v_hi, g_lo, g_hi;
    Vec3<Real> c;
    Real a;
  };
  std::vector<Box> boxes_;
};

// Label map, model section 5(b): a table over the integer type's whole range.
template <class Real>
class LabelClassifier {
 public:
  LabelClassifier(const TransferFunction& tf, DataType type) {
    const auto [lo, hi] = type_limits(type);
    lo_ = static_cast<std::int64_t>(lo);
    table_.assign(static_cast<std::size_t>(hi - lo + 1), Sample<Real>{{0, 0, 0}, 0});
    for (const auto& [label, c] : tf.labels())
      if (label >= lo_ && label <= static_cast<std::int64_t>(hi))
        table_[std::size_t(label - lo_)] = {Vec3<Real>(Real(c.r), Real(c.g), Real(c.b)), Real(c.a)};
  }
  // x is a voxel value taken with nearest sampling, so it is an integer of the type
  Sample<Real> operator()(Real x) const { return table_[std::size_t(std::int64_t(x) - lo_)]; }

 private:
  std::int64_t lo_ = 0;
  std::vector<Sample<Real>> table_;
};

// Pre-classification, model section 5(e): the cell's 8 voxels classified, then blended
// along x, then y, then z; `weighted` blends opacity-weighted colours (pre-weighted) and
// divides by the blended opacity, else colour and opacity blend independently (pre)
template <class Real, class Voxel, class Classify>
Sample<Real> preclassify(const GridView<Real, Voxel>& grid, const Vec3<Real>& p, bool weighted,
                         const Classify& classify) {
  Real f[3];
  const TrilinearCell c = trilinear_cell(grid, p, f);
  auto voxel = [&](int x, int y, int z) {
    Sample<Real> s = classify(grid.voxel(x ? c.i1[0] : c.i0[0], y ? c.i1[1] : c.i0[1], z ? c.i1[2] : c.i0[2]));
    if (weighted) s.color = s.opacity * s.color;
    return s;
  };
  auto lerp = [](const Sample<Real>& a, const Sample<Real>& b, Real t) {
    return Sample<Real>{(1 - t) * a.color + t * b.color, (1 - t) * a.opacity + t * b.opacity};
  };
  const Sample<Real> c00 = lerp(voxel(0, 0, 0), voxel(1, 0, 0), f[0]);
  const Sample<Real> c10 = lerp(voxel(0, 1, 0), voxel(1, 1, 0), f[0]);
  const Sample<Real> c01 = lerp(voxel(0, 0, 1), voxel(1, 0, 1), f[0]);
  const Sample<Real> c11 = lerp(voxel(0, 1, 1), voxel(1, 1, 1), f[0]);
  Sample<Real> s = lerp(lerp(c00, c10, f[1]), lerp(c01, c11, f[1]), f[2]);
  if (weighted) {
    const Real a = s.opacity;
    s.color = a > 0 ? Vec3<Real>(s.color.x / a, s.color.y / a, s.color.z / a) : Vec3<Real>(0, 0, 0);
  }
  return s;
}

}  // namespace volcast::reference
