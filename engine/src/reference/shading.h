// The oracle's shading, shadows, projections and isosurface search (docs/model.md sections
// 7 to 10), one function per step, templated on the arithmetic.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <optional>
#include <vector>

#include "reference/reference.h"
#include "volcast/lighting.h"
#include "volcast/settings.h"

namespace volcast::reference {

constexpr double kPi = 3.14159265358979323846;

// Central differences of the trilinear field one voxel apart per axis, world units (model 7).
template <class Real, class Voxel>
Vec3<Real> gradient(const GridView<Real, Voxel>& grid, const Vec3<Real>& p) {
  Vec3<Real> g;
  for (int a = 0; a < 3; ++a) {
    Vec3<Real> e(0, 0, 0);
    e[a] = grid.spacing[a];
    g[a] = (sample_trilinear(grid, p + e) - sample_trilinear(grid, p - e)) / (2 * grid.spacing[a]);
  }
  return g;
}

// The gradient of the sampling filter at p (model 7): the analytic gradient of the tricubic
// filters, else central differences of the trilinear field.
template <class Real, class Voxel>
Vec3<Real> gradient(const GridView<Real, Voxel>& grid, const Vec3<Real>& p, Interpolation interpolation) {
  if (interpolation == Interpolation::catmull_rom || interpolation == Interpolation::bspline) {
    Vec3<Real> g;
    sample_cubic(grid, p, interpolation == Interpolation::bspline ? Cubic::bspline : Cubic::catmull_rom, &g);
    return g;
  }
  return gradient(grid, p);
}

// The lights and material of a scene, in Real.
template <class Real>
struct Lighting {
  struct LightR {
    bool point;
    Vec3<Real> position;      // point
    Vec3<Real> to_light;      // directional: -normalize(direction)
    Vec3<Real> intensity;
  };
  std::vector<LightR> lights;
  Vec3<Real> ambient;
  SpecularModel model;
  Real ka, kd, ks, kt, roughness, f0, shininess, ior;

  Lighting(const std::vector<Light>& scene_lights, const Vec3d& ambient_in, const Material& m)
      : ambient(ambient_in), model(m.model), ka(Real(m.ka)), kd(Real(m.kd)), ks(Real(m.ks)), kt(Real(m.kt)),
        roughness(Real(m.roughness)), f0(Real(m.fresnel_f0())), shininess(Real(m.shininess)),
        ior(Real(m.refraction_index())) {
    for (const Light& l : scene_lights)
      lights.push_back({l.type == Light::Type::point, Vec3<Real>(l.position),
                        -normalize(Vec3<Real>(l.direction)), Vec3<Real>(l.intensity)});
  }
};

// Direction to the light L, its distance (inf for directional) and the falloff 1 / d^2.
template <class Real>
struct LightAt {
  Vec3<Real> L;
  Real distance;
  Real falloff;
};

template <class Real>
LightAt<Real> light_at(const typename Lighting<Real>::LightR& light, const Vec3<Real>& p) {
  if (!light.point) return {light.to_light, std::numeric_limits<Real>::infinity(), Real(1)};
  const Vec3<Real> to = light.position - p;
  const Real d = length(to);
  return {(Real(1) / d) * to, d, Real(1) / (d * d)};
}

// Cook-Torrance specular with the (N.L) of the local model folded in (model 7):
// ks F D G / (pi max(N.V, 1e-4)), Schlick F, Beckmann D, Cook-Torrance G.
template <class Real>
Real cook_torrance_specular(Real n_dot_v, Real n_dot_l, Real n_dot_h, Real v_dot_h, Real ks, Real f0, Real m) {
  if (n_dot_h <= 0 || v_dot_h <= 0) return 0;
  const Real F = f0 + (1 - f0) * std::pow(1 - v_dot_h, Real(5));
  const Real cos2 = n_dot_h * n_dot_h;
  const Real tan2 = (1 - cos2) / cos2;
  const Real D = std::exp(-tan2 / (m * m)) / (m * m * cos2 * cos2);
  const Real G = std::min({Real(1), 2 * n_dot_h * n_dot_v / v_dot_h, 2 * n_dot_h * n_dot_l / v_dot_h});
  return ks * F * D * G / (Real(kPi) * std::max(n_dot_v, Real(1e-4)));
}

template <class Real>
Real blinn_phong_specular(Real n_dot_h, Real ks, Real shininess) {
  return ks * std::pow(std::max(n_dot_h, Real(0)), shininess);
}

// The transmitted highlight's weight kt Rt max(N.H', 0)^m of a light behind the surface
// (model 9): H' = sign(1 - beta) normalize(V + beta L), beta = eta_behind / eta_viewer;
// 0 where there is no refracting facet (beta = 1, or V + beta L = 0)
template <class Real>
Real transmitted_highlight(const Vec3<Real>& N, const Vec3<Real>& V, const Vec3<Real>& L, Real beta,
                           const Lighting<Real>& lt) {
  const Vec3<Real> h = V + beta * L;
  const Real len = length(h);
  if (beta == 1 || !(len > 0)) return 0;
  const Vec3<Real> H = ((beta < 1 ? Real(1) : Real(-1)) / len) * h;
  const Real one_minus = 1 - std::abs(dot(V, H));
  const Real F = lt.f0 + (1 - lt.f0) * (one_minus * one_minus * one_minus * one_minus * one_minus);
  return lt.kt * (1 - F) * std::pow(std::max(dot(N, H), Real(0)), lt.shininess);
}

// L_out = f ka Ia c + sum S_i I_i (kd c (N.L) + spec) / d^2 over lights with N.L > 0
// (model 7). N faces the viewer; V points towards the ray origin; shadow(i, L, distance)
// gives S_i; `occlusion` is the ambient occlusion coefficient f (1 without occlusion);
// `beta` > 0 adds the transmitted highlight of lights with N.L < 0 (model 9; 0: none).
template <class Real, class ShadowFn>
Vec3<Real> local_illumination(const Vec3<Real>& c, const Vec3<Real>& p, const Vec3<Real>& N, const Vec3<Real>& V,
                              const Lighting<Real>& lt, ShadowFn&& shadow, Real occlusion = 1, Real beta = 0) {
  Vec3<Real> out = (lt.ka * occlusion) * (lt.ambient * c);
  for (std::size_t i = 0; i < lt.lights.size(); ++i) {
    const LightAt<Real> at = light_at<Real>(lt.lights[i], p);
    const Real n_dot_l = dot(N, at.L);
    if (beta > 0 && n_dot_l < 0) {
      const Real S = shadow(i, at.L, at.distance);
      if (S > 0) {
        const Real t = transmitted_highlight(N, V, at.L, beta, lt);
        out = out + ((S * at.falloff) * lt.lights[i].intensity) * Vec3<Real>(t, t, t);
      }
    }
    if (!(n_dot_l > 0)) continue;
    const Real S = shadow(i, at.L, at.distance);
    if (!(S > 0)) continue;
    const Vec3<Real> H = normalize(at.L + V);
    const Real n_dot_h = dot(N, H);
    const Real spec = lt.model == SpecularModel::cook_torrance
                          ? cook_torrance_specular(dot(N, V), n_dot_l, n_dot_h, dot(V, H), lt.ks, lt.f0, lt.roughness)
                          : blinn_phong_specular(n_dot_h, lt.ks, lt.shininess);
    const Vec3<Real> diffuse = (lt.kd * n_dot_l) * c;
    out = out + ((S * at.falloff) * lt.lights[i].intensity) * (diffuse + Vec3<Real>(spec, spec, spec));
  }
  return out;
}

// The unit normal -g / |g|, flipped to face V (two-sided lighting).
template <class Real>
Vec3<Real> facing_normal(const Vec3<Real>& g, const Vec3<Real>& V) {
  Vec3<Real> N = (Real(-1) / length(g)) * g;
  return dot(N, V) < 0 ? -N : N;
}

// Volumetric shadow: prod (1 - alpha_k) over midpoint segments of [0, t_end] from p towards
// the light, t_end the box exit or the light's distance (model 8). alpha(q, d) classifies.
template <class Real, class AlphaFn>
Real shadow_transmittance(const Vec3<Real>& p, const Vec3<Real>& L, Real light_distance, const Vec3<Real>& lo,
                          const Vec3<Real>& hi, Real step, Real early_termination, AlphaFn&& alpha,
                          const Clip<Real>* clip = nullptr) {
  const Ray<Real> ray{p, L};
  const auto chord = intersect_box(ray, lo, hi);
  if (!chord) return 1;
  const Real t_end = std::min(chord->t_out, light_distance);
  if (!(t_end > chord->t_in)) return 1;
  auto segment = [&](Real t_mid, Real d) { return std::make_pair(Vec3<Real>(0, 0, 0), alpha(p + t_mid * L, d)); };
  if (!clip || !clip->any()) return integrate_ray(chord->t_in, t_end, step, early_termination, segment).transmittance;
  // Clipped (model 3): what is cut away casts no shadow
  MarchState<Real> state;
  for (const Chord<Real>& piece : clip_chord(*clip, ray, chord->t_in, t_end))
    integrate_interval(state, piece.t_in, piece.t_out, step, early_termination, segment);
  return state.result.transmittance;
}

template <class Real>
struct Projection {
  Real value = 0;
  Real depth = std::numeric_limits<Real>::infinity();
  std::uint64_t samples = 0;
};

// mip / minip: the extreme over the chord ends and the segment midpoints, the first one in
// t order; average: sum f(m_k) d_k / L (model 9). value(t) samples the field.
template <class Real, class ValueFn>
Projection<Real> project(RenderMode mode, Real t_in, Real t_out, Real step, ValueFn&& value) {
  Projection<Real> r;
  const Real chord = t_out - t_in;
  const std::uint64_t n = static_cast<std::uint64_t>(std::ceil(chord / step));
  Real sum = 0;
  auto consider = [&](Real t, Real v, bool first) {
    const bool better = mode == RenderMode::mip ? v > r.value : v < r.value;
    if (first || better) {
      r.value = v;
      r.depth = t;
    }
  };
  if (mode != RenderMode::average) consider(t_in, value(t_in), true);
  for (std::uint64_t k = 0; k < n; ++k) {
    const Real t_k = t_in + Real(k) * step;
    const Real d_k = std::min(step, t_out - t_k);
    if (!(d_k > 0)) continue;
    const Real m_k = t_k + d_k / 2;
    const Real v = value(m_k);
    ++r.samples;
    if (mode == RenderMode::average) sum += v * d_k;
    else consider(m_k, v, false);
  }
  if (mode == RenderMode::average) {
    r.value = sum / chord;
    r.depth = t_in + chord / 2;
  } else {
    consider(t_out, value(t_out), false);
  }
  return r;
}

// The projection over the pieces of a clipped chord (model 3): mip / minip the extreme over
// the pieces (the first in t order on ties), average the length-weighted mean, its depth the
// midpoint from the first entry to the last exit; one piece is project() itself
template <class Real, class ValueFn>
Projection<Real> project_pieces(RenderMode mode, const std::vector<Chord<Real>>& pieces, Real step, ValueFn&& value) {
  if (pieces.size() == 1) return project(mode, pieces[0].t_in, pieces[0].t_out, step, value);
  Projection<Real> r;
  Real sum = 0, length = 0;
  for (std::size_t i = 0; i < pieces.size(); ++i) {
    const Projection<Real> p = project(mode, pieces[i].t_in, pieces[i].t_out, step, value);
    r.samples += p.samples;
    const Real len = pieces[i].t_out - pieces[i].t_in;
    if (mode == RenderMode::average) {
      sum += p.value * len;
      length += len;
    } else if (i == 0 || (mode == RenderMode::mip ? p.value > r.value : p.value < r.value)) {
      r.value = p.value;
      r.depth = p.depth;
    }
  }
  if (mode == RenderMode::average && !pieces.empty()) {
    r.value = sum / length;
    r.depth = (pieces.front().t_in + pieces.back().t_out) / 2;
  }
  return r;
}

// The first crossing of iso on [t_start, t_end] sampled every step, refined by bisection and
// a final linear interpolation (model 9). `samples` counts the coarse samples taken.
template <class Real, class ValueFn>
std::optional<Real> find_iso_hit(Real t_start, Real t_end, Real step, Real iso, int refinements, ValueFn&& value,
                                 std::uint64_t* samples = nullptr) {
  if (!(t_end > t_start)) return std::nullopt;
  Real t_prev = t_start, f_prev = value(t_start);
  const std::uint64_t n = static_cast<std::uint64_t>(std::ceil((t_end - t_start) / step));
  if (samples) ++*samples;
  for (std::uint64_t j = 1; j <= n; ++j) {
    const Real t_j = std::min(t_start + Real(j) * step, t_end);
    const Real f_j = value(t_j);
    if (samples) ++*samples;
    if ((f_j >= iso) != (f_prev >= iso)) {
      // Bisect the bracket [a, b], keeping the half whose ends still differ
      Real a = t_prev, fa = f_prev, b = t_j, fb = f_j;
      for (int r = 0; r < refinements; ++r) {
        const Real mid = (a + b) / 2, fm = value(mid);
        if ((fm >= iso) == (fa >= iso)) {
          a = mid;
          fa = fm;
        } else {
          b = mid;
          fb = fm;
        }
      }
      if (fa == fb) return a;
      return std::clamp(a + (b - a) * (iso - fa) / (fb - fa), a, b);
    }
    t_prev = t_j;
    f_prev = f_j;
  }
  return std::nullopt;
}

template <class Real>
Vec3<Real> reflect(const Vec3<Real>& D, const Vec3<Real>& N) {
  return D - (2 * dot(D, N)) * N;
}

// Snell's law, N facing the incoming ray (D.N <= 0); nullopt under total internal reflection.
template <class Real>
std::optional<Vec3<Real>> refract(const Vec3<Real>& D, const Vec3<Real>& N, Real eta) {
  const Real c1 = -dot(D, N);
  const Real k = 1 - eta * eta * (1 - c1 * c1);
  if (k < 0) return std::nullopt;
  return normalize(eta * D + (eta * c1 - std::sqrt(k)) * N);
}

}  // namespace volcast::reference
