// Tabulated classification (docs/model.md section 5(d)): the table and its error bound.
#include "transfer_table.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

#include "format.h"
#include "volcast/error.h"

namespace volcast {

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

// The straight colour and opacity just below (left) or at and above (right) value x: the
// limits of the piecewise-linear function, which differ only at a step; the model's value at
// x is the right limit (the later point wins at a step), except at x_0, which is point 0
// (value())
struct Rgba {
  double c[3];
  double a;
  bool operator!=(const Rgba& o) const { return c[0] != o.c[0] || c[1] != o.c[1] || c[2] != o.c[2] || a != o.a; }
};

Rgba limit(const std::vector<ControlPoint>& p, double x, bool right) {
  auto of = [](const ControlPoint& q) { return Rgba{{q.rgba.r, q.rgba.g, q.rgba.b}, q.rgba.a}; };
  const auto less = [](const ControlPoint& q, double v) { return q.value < v; };
  const auto greater = [](double v, const ControlPoint& q) { return v < q.value; };
  const std::size_t n = p.size();
  std::size_t i = right ? std::size_t(std::upper_bound(p.begin(), p.end(), x, greater) - p.begin())
                        : std::size_t(std::lower_bound(p.begin(), p.end(), x, less) - p.begin());
  if (i == 0) return of(p.front());
  if (i == n) return of(p.back());
  if (!right && p[i].value == x) return of(p[i]);         // the first point at x
  if (right && p[i - 1].value == x) return of(p[i - 1]);  // the last point at x
  const double f = (x - p[i - 1].value) / (p[i].value - p[i - 1].value);
  Rgba r;
  for (int c = 0; c < 3; ++c) r.c[c] = (1 - f) * of(p[i - 1]).c[c] + f * of(p[i]).c[c];
  r.a = (1 - f) * p[i - 1].rgba.a + f * p[i].rgba.a;
  return r;
}

// The model's classification of x (5(a)): point 0 for x <= x_0, else the right limit
Rgba value(const std::vector<ControlPoint>& p, double x) {
  if (x <= p.front().value) return limit(p, p.front().value, false);
  return limit(p, x, true);
}

double full_step_alpha(double a, double r) { return a >= 1 ? 1.0 : -std::expm1(r * std::log1p(-a)); }
double log1m_of(double a) { return a >= 1 ? kLog1mOpaque : std::log1p(-a); }

// The table's five channels of a straight colour and opacity: premultiplied r, g, b, alpha, log(1 - a)
void channels(const Rgba& s, double r, double out[5]) {
  const double alpha = full_step_alpha(s.a, r);
  for (int c = 0; c < 3; ++c) out[c] = s.c[c] * alpha;
  out[3] = alpha;
  out[4] = log1m_of(s.a);
}

// Bounds of the five channels' |interpolant - exact| on the cell [u0, u1] (docs/model.md 5(d))
void cell_bounds(const std::vector<ControlPoint>& p, double u0, double u1, double r, const double e0[5],
                 const double e1[5], bool whole, double out[5]) {
  // Oscillation: the interpolant lies between the node entries, the exact value between the
  // channel's extremes over the cell; on each linear piece a and c are monotone (alpha and
  // log(1 - a) monotone in a, premultiplied c alpha between the products of the extremes)
  double lo[5], hi[5];
  for (int k = 0; k < 5; ++k) lo[k] = hi[k] = e0[k];
  auto include = [&](const Rgba& s) {
    const double alpha = full_step_alpha(s.a, r), l = s.a >= 1 ? -kInf : std::log1p(-s.a);
    lo[3] = std::min(lo[3], alpha), hi[3] = std::max(hi[3], alpha);
    lo[4] = std::min(lo[4], l), hi[4] = std::max(hi[4], l);
    return alpha;
  };
  // Piece ends: the cell's ends and every control point inside it, both limits
  std::vector<Rgba> ends{limit(p, u0, true)};
  bool smooth = !(value(p, u0) != ends.front());  // one linear piece of the function over the whole cell
  for (const ControlPoint& q : p)
    if (q.value > u0 && q.value < u1) {
      ends.push_back(limit(p, q.value, false));
      ends.push_back(limit(p, q.value, true));
      smooth = false;
    }
  ends.push_back(limit(p, u1, false));
  const Rgba at_u1 = value(p, u1);
  if (at_u1 != ends.back()) smooth = false;  // a step at the cell's far node
  ends.push_back(at_u1);
  // Pieces are consecutive pairs [ends[0], ends[1]], [ends[2], ends[3]], ...; the last
  // entry is the node value itself
  for (std::size_t k = 0; k + 1 < ends.size(); k += 2) {
    const Rgba& a = ends[k];
    const Rgba& b = ends[k + 1];
    const double alpha_a = include(a), alpha_b = include(b);
    const double amin = std::min(alpha_a, alpha_b), amax = std::max(alpha_a, alpha_b);
    for (int c = 0; c < 3; ++c) {
      const double cmin = std::min(a.c[c], b.c[c]), cmax = std::max(a.c[c], b.c[c]);
      lo[c] = std::min(lo[c], cmin * amin);
      hi[c] = std::max(hi[c], cmax * amax);
    }
  }
  include(at_u1);
  for (int k = 0; k < 5; ++k) {
    lo[k] = std::min(lo[k], e1[k]);
    hi[k] = std::max(hi[k], e1[k]);
    out[k] = hi[k] - lo[k];
  }
  if (!smooth || !whole) return;  // a cell clipped to the samples' range: the interpolant spans more
  // One linear piece: |e| <= h^2 / 8 max|g''| with a = a0 + s x', c = c0 + k x'
  const Rgba& a = ends[0];
  const Rgba& b = ends[1];
  const double h = u1 - u0;
  const double s = (b.a - a.a) / h;
  const double amin = std::min(a.a, b.a), amax = std::max(a.a, b.a);
  auto pw = [](double base, double e) { return base <= 0 ? (e < 0 ? kInf : e == 0 ? 1.0 : 0.0) : std::pow(base, e); };
  // alpha = 1 - (1 - a)^r: alpha' = r (1 - a)^(r - 1) s, alpha'' = -r (r - 1) (1 - a)^(r - 2) s^2;
  // (1 - a)^e is largest at the largest a for e < 0, at the smallest for e >= 0
  const double d1 = std::abs(r * s) * (r < 1 ? pw(1 - amax, r - 1) : pw(1 - amin, r - 1));
  const double d2 = std::abs(r * (r - 1)) * s * s * (r < 2 ? pw(1 - amax, r - 2) : pw(1 - amin, r - 2));
  const double h2 = h * h / 8;
  auto take = [&](int k, double second) {
    if (std::isfinite(second)) out[k] = std::min(out[k], h2 * second);
  };
  take(3, s == 0 ? 0.0 : d2);
  for (int c = 0; c < 3; ++c) {
    // (c alpha)'' = 2 c' alpha' + c alpha''
    const double k = (b.c[c] - a.c[c]) / h;
    const double cmax = std::max(std::abs(a.c[c]), std::abs(b.c[c]));
    take(c, s == 0 ? 0.0 : 2 * std::abs(k) * d1 + cmax * d2);
  }
  // log(1 - a)'' = -s^2 / (1 - a)^2, largest at the largest a
  take(4, s == 0 ? 0.0 : s * s / ((1 - amax) * (1 - amax)));
}

}  // namespace

std::vector<float> TransferTable::rgba_float() const { return std::vector<float>(rgba.begin(), rgba.end()); }
std::vector<float> TransferTable::log1m_float() const { return std::vector<float>(log1m.begin(), log1m.end()); }

std::pair<int, int> TransferTable::visible_nodes() const {
  int first = -1, last = -1;
  for (int i = 0; i < size; ++i)
    if (float(rgba[4 * std::size_t(i) + 3]) > 0) last = i, first = first < 0 ? i : first;
  return {first, last};
}

std::pair<double, double> sample_range(std::pair<double, double> r, bool catmull_rom) {
  if (!catmull_rom) return r;
  const double spread = r.second - r.first;
  return {r.first - 0.5 * spread, r.second + 0.5 * spread};
}

TransferTable build_transfer_table(const TransferFunction& tf, double v_lo, double v_hi, double step, int size) {
  if (tf.kind() != TransferFunction::Kind::points)
    throw InputError("render.transfer_table: a label map is already a table; only control points are tabulated");
  if (size < 2 || size > kMaxTransferTableSize)
    throw InputError("render.transfer_table: must be 0 (exact) or in [2, " + std::to_string(kMaxTransferTableSize) +
                     "], got " + std::to_string(size));
  if (!(std::isfinite(v_lo) && std::isfinite(v_hi) && v_lo <= v_hi))
    throw InputError("render.transfer_table: the value range [" + num(v_lo) + ", " + num(v_hi) +
                     "] must be finite and not reversed");
  const double r = step / tf.opacity_unit_distance();
  if (!(std::isfinite(r) && r > 0))
    throw InputError("render.transfer_table: step / opacity_unit_distance must be finite and > 0, got " + num(r));
  const std::vector<ControlPoint>& p = tf.points();
  TransferTable t;
  t.size = size;
  t.step = step;
  // Outside the points' span the function is constant: the table spans at most that
  t.v_lo = std::clamp(v_lo, p.front().value, p.back().value);
  t.v_hi = std::clamp(v_hi, p.front().value, p.back().value);
  t.x_lo = t.v_lo;
  t.x_hi = t.v_hi;
  // Degenerate in float (a constant function over the samples included): widen; nodes
  // beyond [v_lo, v_hi] are classified at its ends, so the entries stay the samples' values
  if (!(float(t.x_lo) < float(t.x_hi))) {
    const double m = t.x_lo + (t.x_hi - t.x_lo) / 2, w = std::max(0.5, std::ldexp(std::abs(m), -20));
    t.x_lo = m - w;
    t.x_hi = m + w;
  }
  t.scale = double(size - 1) / (t.x_hi - t.x_lo);
  t.rgba.resize(4 * std::size_t(size));
  t.log1m.resize(std::size_t(size));
  std::vector<double> entry(5 * std::size_t(size));
  for (int i = 0; i < size; ++i) {
    double* e = &entry[5 * std::size_t(i)];
    channels(value(p, std::clamp(t.node(i), t.v_lo, t.v_hi)), r, e);
    std::copy(e, e + 4, t.rgba.begin() + 4 * i);
    t.log1m[std::size_t(i)] = e[4];
  }
  t.cell_bound.resize(std::size_t(size - 1));
  for (int i = 0; i + 1 < size; ++i) {
    const double u0 = std::clamp(t.node(i), t.v_lo, t.v_hi), u1 = std::clamp(t.node(i + 1), t.v_lo, t.v_hi);
    double b[5] = {0, 0, 0, 0, 0};
    if (u1 > u0)
      cell_bounds(p, u0, u1, r, &entry[5 * std::size_t(i)], &entry[5 * std::size_t(i + 1)],
                  u0 == t.node(i) && u1 == t.node(i + 1), b);
    t.cell_bound[std::size_t(i)] = std::max({b[0], b[1], b[2], b[3]});
    t.error_bound = std::max(t.error_bound, t.cell_bound[std::size_t(i)]);
    t.log1m_error_bound = std::max(t.log1m_error_bound, b[4]);
  }
  return t;
}

}  // namespace volcast
