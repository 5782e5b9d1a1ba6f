// The oracle's march of several volumes (docs/model.md section 14): each volume's chord cut
// by the clip planes and the crop box, the union of the pieces cut at every piece end, and
// each interval marched with the optical depths of the volumes over it added, along camera
// rays, shadow rays and ambient occlusion rays alike; each volume projected alone for mip,
// minip and average; the nearest of the volumes' isosurfaces; each volume's voxels as sampled
// (half-rounded under storage half) and its own precomputed gradients where asked; each volume
// classified by its own control points, label map (its voxels, nearest) or 2D boxes (its value
// and its own gradient's magnitude), the first also by label. Part of the
// oracle (reference_renderer.cpp includes it); positions are box-centred on the first volume's box.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <memory>
#include <optional>
#include <utility>
#include <vector>

#include "gradient_volume.h"
#include "label_slots.h"
#include "reference/reference.h"
#include "reference/shading.h"
#include "sampled_volume.h"
#include "volcast/scene.h"

namespace volcast::reference {

// An interval between consecutive cuts and the volumes over it (bit i: volume i)
template <class Real>
struct CoveredInterval {
  Real t0, t1;
  unsigned volumes;
};

// Each volume's pieces of `ray` up to t_max (model 14): its box's chord, ended at t_max, cut
// by the clip into at most two pieces (clip_chord, model 3); none where the ray misses it
template <class Real>
std::vector<std::vector<Chord<Real>>> clipped_pieces(const std::vector<std::pair<Vec3<Real>, Vec3<Real>>>& boxes,
                                                    const Clip<Real>& clip, const Ray<Real>& ray, Real t_max) {
  std::vector<std::vector<Chord<Real>>> pieces(boxes.size());
  for (std::size_t i = 0; i < boxes.size(); ++i) {
    const auto chord = intersect_box(ray, boxes[i].first, boxes[i].second);
    if (!chord) continue;
    const Real t_out = std::min(chord->t_out, t_max);
    if (!(t_out > chord->t_in)) continue;
    pieces[i] = clip.any() ? clip_chord(clip, ray, chord->t_in, t_out) : std::vector<Chord<Real>>{{chord->t_in, t_out}};
  }
  return pieces;
}

// The intervals of `ray` up to t_max (model 14): the union of every volume's pieces
// (clipped_pieces) cut at every piece end, each interval with the volumes that have a piece
// over it (intervals with none are left out), in t order
template <class Real>
std::vector<CoveredInterval<Real>> covered_intervals(const std::vector<std::pair<Vec3<Real>, Vec3<Real>>>& boxes,
                                                     const Clip<Real>& clip, const Ray<Real>& ray, Real t_max) {
  const std::vector<std::vector<Chord<Real>>> pieces = clipped_pieces(boxes, clip, ray, t_max);
  std::vector<Real> cuts;
  for (const std::vector<Chord<Real>>& p : pieces)
    for (const Chord<Real>& c : p) {
      cuts.push_back(c.t_in);
      cuts.push_back(c.t_out);
    }
  std::sort(cuts.begin(), cuts.end());
  std::vector<CoveredInterval<Real>> out;
  for (std::size_t k = 0; k + 1 < cuts.size(); ++k) {
    const Real c0 = cuts[k], c1 = cuts[k + 1];
    if (!(c1 > c0)) continue;
    unsigned set = 0;
    for (std::size_t i = 0; i < pieces.size(); ++i)
      for (const Chord<Real>& c : pieces[i])
        if (c.t_in <= c0 && c.t_out >= c1) set |= 1u << i;
    if (set) out.push_back({c0, c1, set});
  }
  return out;
}

// Every volume of a scene of several (model 14), the first included, as float grids
template <class Real>
class SeveralVolumes {
 public:
  // `clip`, `lighting` and the occlusion directions in the box-centred frame of `centre`
  SeveralVolumes(const Scene& scene, const Vec3d& centre, const Clip<Real>& clip, const Lighting<Real>& lighting,
                 const std::vector<Vec3<Real>>& occlusion_directions, Real occlusion_radius)
      : clip_(clip),
        lighting_(lighting),
        occlusion_directions_(occlusion_directions),
        occlusion_radius_(occlusion_radius),
        step_(Real(scene.render.step)),
        shadow_step_(Real(scene.shadow_step())),
        early_termination_(Real(scene.render.early_termination)),
        interpolation_(scene.render.interpolation),
        mode_(scene.render.mode),
        shading_(scene.shading_enabled()),
        shadows_(scene.shading_enabled() && scene.render.shadows),
        optical_depth_(scene.render.accumulation == Accumulation::optical_depth) {
    volumes_.reserve(scene.more_volumes.size() + 1);
    // (each volume's own B-spline coefficients where the filter is bspline, its values rounded
    // to half under storage half, its own precomputed gradients where asked: model 14)
    const bool precomputed = scene.render.gradients == Gradients::precomputed;
    // (a label map's volume is sampled as it is, nearest: model 5(b))
    auto add = [&](const std::shared_ptr<const Volume>& volume, const TransferFunction& tf, std::size_t index) {
      const Volume& v = *volume;
      const std::shared_ptr<const Volume> sampled =
          tf.kind() == TransferFunction::Kind::labels ? volume : sampled_volume_of(volume, scene.render, index);
      One& one = volumes_.emplace_back(as_floats(*sampled), tf, v.type(), Real(tf.opacity_unit_distance()),
                                       Real(volume_gradient_threshold(scene, v)));
      Grid g = v.grid();
      g.origin = g.origin - centre;
      one.grid.emplace(one.data.data(), g);
      if (precomputed) precompute_gradients(one, *sampled, g);
      // The first volume's functions by label (model 5(g)): its label volume's slots on its grid
      if (index == 0 && scene.by_label) {
        LabelSlots slots = label_slots(scene);
        one.slots = std::move(slots.slot);
        for (const TransferFunction& f : slots.functions) one.slot_classifiers.emplace_back(f);
        one.slot_grid.emplace(one.slots.data(), g);
      }
      boxes_.emplace_back(Vec3<Real>(v.box_lo() - centre), Vec3<Real>(v.box_hi() - centre));
    };
    add(scene.volume, scene.transfer, 0);
    for (std::size_t i = 0; i < scene.more_volumes.size(); ++i)
      add(scene.more_volumes[i].volume, scene.more_volumes[i].transfer, i + 1);
  }

  // A camera ray's march (models 6 and 14) up to the host's surface at t_host (model 10), each
  // segment sampled at t_k + fraction d_k (model 4's quadrature)
  RayResult<Real> march(const Ray<Real>& ray, Real t_host, Real fraction) const {
    MarchState<Real> state;
    const Vec3<Real> V = -ray.direction;
    for (const CoveredInterval<Real>& in : covered_intervals(boxes_, clip_, ray, t_host)) {
      auto segment = [&](Real t_mid, Real d) {
        const Vec3<Real> p = ray.origin + t_mid * ray.direction;
        Mix mix;
        for (std::size_t i = 0; i < volumes_.size(); ++i)
          if ((in.volumes >> i) & 1u) mix.add(shaded(volumes_[i], p, V), volumes_[i].unit);
        return mix.segment(d);
      };
      integrate_interval(state, in.t0, in.t1, step_, early_termination_, segment, fraction, optical_depth_);
    }
    return state.result;
  }

  // A camera ray's projection (models 9 and 14): each volume's own mip, minip or average over
  // its own pieces, classified by its own function; the pixel the most opaque of them (the
  // first on ties), its depth that volume's, its samples every volume's
  RayResult<Real> project(const Ray<Real>& ray, Real t_host) const {
    RayResult<Real> r;
    const std::vector<std::vector<Chord<Real>>> pieces = clipped_pieces(boxes_, clip_, ray, t_host);
    Real best = -1;
    for (std::size_t i = 0; i < volumes_.size(); ++i) {
      if (pieces[i].empty()) continue;
      const One& v = volumes_[i];
      auto value = [&](Real t) { return sample(v, ray.origin + t * ray.direction); };
      const Projection<Real> p = project_pieces(mode_, pieces[i], step_, value);
      r.samples += p.samples;
      // (by label, the function of the label at its depth's point: model 5(g))
      const Sample<Real> s = v.classify_value_at(p.value, ray.origin + p.depth * ray.direction);
      if (s.opacity > best) {
        best = s.opacity;
        r.color = s.opacity * s.color;
        r.transmittance = 1 - s.opacity;
        r.depth = p.depth;
      }
    }
    return r;
  }

  // The nearest crossing of iso along `ray` over [t_start, t_max] of any volume (models 9 and
  // 14): each volume's chord from t_start, ended at t_max and clipped, its pieces searched in
  // order as one volume's are; the smallest t (the first volume on ties) and which volume's
  std::optional<std::pair<Real, std::size_t>> iso_hit(const Ray<Real>& ray, Real t_start, Real t_max, Real iso,
                                                      int refinements, std::uint64_t* samples) const {
    std::optional<std::pair<Real, std::size_t>> hit;
    for (std::size_t i = 0; i < volumes_.size(); ++i) {
      const auto chord = intersect_box(ray, boxes_[i].first, boxes_[i].second);
      if (!chord) continue;
      const Real t_lo = std::max(chord->t_in, t_start), t_hi = std::min(chord->t_out, t_max);
      if (!(t_hi > t_lo)) continue;
      auto value = [&](Real t) { return sample(volumes_[i], ray.origin + t * ray.direction); };
      const std::vector<Chord<Real>> pieces = clip_.any() ? clip_chord(clip_, ray, t_lo, t_hi)
                                                          : std::vector<Chord<Real>>{{t_lo, t_hi}};
      for (const Chord<Real>& piece : pieces)
        if (const auto t = find_iso_hit(piece.t_in, piece.t_out, step_, iso, refinements, value, samples)) {
          if (!hit || *t < hit->first) hit = std::make_pair(*t, i);
          break;
        }
    }
    return hit;
  }

  // Volume i's surface at p (model 14): its gradient (its filter's) and its colour at iso (by
  // label, its label's at p)
  Vec3<Real> surface_gradient(std::size_t i, const Vec3<Real>& p) const { return volume_gradient(volumes_[i], p); }
  Vec3<Real> surface_colour(std::size_t i, Real iso, const Vec3<Real>& p) const {
    return volumes_[i].classify_value_at(iso, p).color;
  }

  // The finest spacing of all the volumes (model 14's epsilon)
  Real finest_spacing() const {
    Real finest = std::numeric_limits<Real>::infinity();
    for (const One& v : volumes_)
      for (int a = 0; a < 3; ++a) finest = std::min(finest, v.grid->spacing[a]);
    return finest;
  }

  // The transmittance S of [0, distance] from p along the unit direction L through every
  // volume (models 8 and 14): their optical depths add, the clip cuts every chord
  Real transmittance(const Vec3<Real>& p, const Vec3<Real>& L, Real distance) const {
    const Ray<Real> ray{p, L};
    MarchState<Real> state;
    for (const CoveredInterval<Real>& in : covered_intervals(boxes_, clip_, ray, distance)) {
      auto segment = [&](Real t_mid, Real d) {
        const Vec3<Real> q = p + t_mid * L;
        Mix mix;
        for (std::size_t i = 0; i < volumes_.size(); ++i)
          if ((in.volumes >> i) & 1u) mix.add(classified(volumes_[i], q), volumes_[i].unit);
        return mix.segment(d);
      };
      integrate_interval(state, in.t0, in.t1, shadow_step_, early_termination_, segment);
    }
    return state.result.transmittance;
  }

 private:
  struct One {
    One(std::vector<float> voxels, const TransferFunction& tf, DataType type, Real u, Real threshold)
        : data(std::move(voxels)), points(tf), unit(u), gradient_threshold(threshold) {
      if (tf.kind() == TransferFunction::Kind::labels) labels.emplace(tf, type);
      if (tf.kind() == TransferFunction::Kind::boxes) boxes.emplace(tf);
    }
    std::vector<float> data;
    std::optional<GridView<Real, float>> grid;
    // Its function (model 14): control points, a label map (model 5(b)) or 2D boxes (5(f))
    PointsClassifier<Real> points;
    std::optional<LabelClassifier<Real>> labels;
    std::optional<BoxesClassifier<Real>> boxes;
    // By label (the first volume, model 5(g)): each voxel's slot and each slot's function
    std::vector<std::uint8_t> slots;
    std::optional<GridView<Real, std::uint8_t>> slot_grid;
    std::vector<PointsClassifier<Real>> slot_classifiers;
    // A value at p classified by its control points, its label map or, by label, the function of
    // the label of p (not boxes: they need the gradient)
    Sample<Real> classify_value_at(Real x, const Vec3<Real>& p) const {
      if (slot_grid) return slot_classifiers[std::size_t(sample_nearest(*slot_grid, p))](x);
      return labels ? (*labels)(x) : points(x);
    }
    Real unit;
    Real gradient_threshold;  // its own, as Scene::gradient_threshold of it
    // Precomputed (model 14, as model 7): its own s D per axis, decoded from the halves, on its
    // grid, and 1 / (2 s); none on the fly
    std::vector<float> differences[3];
    std::optional<GridView<Real, float>> difference_grids[3];
    Real unscale = 0;
  };

  // Volume `one`'s precomputed gradients (model 14): build_gradient_volume of its sampled
  // voxels, with its own scale, as one volume's (model 7), on its box-centred grid g
  static void precompute_gradients(One& one, const Volume& sampled, const Grid& g) {
    const GradientVolume gv = build_gradient_volume(sampled);
    for (std::size_t a = 0; a < 3; ++a) {
      one.differences[a].resize(std::size_t(sampled.voxel_count()));
      for (std::size_t i = 0; i < one.differences[a].size(); ++i) one.differences[a][i] = half_value(gv.halves[4 * i + a]);
      one.difference_grids[a].emplace(one.differences[a].data(), g);
    }
    one.unscale = Real(1 / (2 * gv.scale));
  }

  // Volume v's gradient at p (models 7 and 14): its precomputed differences interpolated
  // trilinearly, D / (2 s spacing), or its filter's on the fly (a label map's: the central
  // differences of its trilinear field, as one volume's, model 7)
  Vec3<Real> volume_gradient(const One& v, const Vec3<Real>& p) const {
    if (!v.difference_grids[0]) return gradient(*v.grid, p, v.labels ? Interpolation::trilinear : interpolation_);
    Vec3<Real> g;
    for (std::size_t a = 0; a < 3; ++a)
      g[int(a)] = sample_trilinear(*v.difference_grids[a], p) * v.unscale / v.grid->spacing[int(a)];
    return g;
  }

  // The media of one segment (model 14): w_i = -log(1 - a_i) / u_i added, colours weighted
  // by w_i; where some a_i = 1, alpha = 1 and the mean of those volumes' colours
  struct Mix {
    Real extinction = 0;
    Vec3<Real> c{0, 0, 0}, c_opaque{0, 0, 0};
    int opaque = 0;
    void add(const Sample<Real>& s, Real unit) {
      if (s.opacity >= 1) {
        ++opaque;
        c_opaque = c_opaque + s.color;
      } else if (s.opacity > 0) {
        const Real w = -std::log1p(-s.opacity) / unit;
        extinction += w;
        c = c + w * s.color;
      }
    }
    std::pair<Vec3<Real>, Real> segment(Real d) const {
      if (opaque > 0) return {(Real(1) / Real(opaque)) * c_opaque, Real(1)};
      if (!(extinction > 0)) return {Vec3<Real>(0, 0, 0), Real(0)};
      return {(Real(1) / extinction) * c, -std::expm1(-extinction * d)};
    }
  };

  // Volume v's value at p with the scene's filter (model 4) on its own grid; a label map's
  // nearest, so labels never blend (model 5(b))
  Real sample(const One& v, const Vec3<Real>& p) const {
    if (v.labels) return sample_nearest(*v.grid, p);
    switch (interpolation_) {
      case Interpolation::nearest: return sample_nearest(*v.grid, p);
      case Interpolation::catmull_rom: return sample_catmull_rom(*v.grid, p);
      case Interpolation::bspline: return sample_bspline(*v.grid, p);
      case Interpolation::trilinear: break;
    }
    return sample_trilinear(*v.grid, p);
  }

  // Volume v's straight colour and opacity at p (model 14): its control points or label map at
  // its value, its 2D boxes at its value and its own gradient's magnitude (model 5(f))
  Sample<Real> classified(const One& v, const Vec3<Real>& p) const {
    if (v.boxes) return (*v.boxes)(sample(v, p), length(volume_gradient(v, p)));
    return v.classify_value_at(sample(v, p), p);
  }

  // Volume v's sample shaded by its own gradient (model 14: its filter's on the fly or its own
  // precomputed, its own fade), lit with the shadows and occlusion of every volume at p (model 14)
  Sample<Real> shaded(const One& v, const Vec3<Real>& p, const Vec3<Real>& V) const {
    Sample<Real> s = classified(v, p);
    if (!shading_ || !(s.opacity > 0)) return s;
    const Vec3<Real> g = volume_gradient(v, p);
    const Real w = std::min(Real(1), length(g) / v.gradient_threshold);
    if (!(w > 0)) return s;
    auto shadow = [&](std::size_t, const Vec3<Real>& L, Real distance) {
      return shadows_ ? transmittance(p, L, distance) : Real(1);
    };
    Real f = 1;
    if (!occlusion_directions_.empty()) {
      Real sum = 0;
      for (const Vec3<Real>& d : occlusion_directions_) sum += transmittance(p, d, occlusion_radius_);
      f = sum / Real(occlusion_directions_.size());
    }
    const Vec3<Real> lit = local_illumination(s.color, p, facing_normal(g, V), V, lighting_, shadow, f);
    s.color = (1 - w) * s.color + w * lit;
    return s;
  }

  static std::vector<float> as_floats(const Volume& v) {
    std::vector<float> out(std::size_t(v.voxel_count()));
    auto copy = [&](auto* data) {
      for (std::size_t i = 0; i < out.size(); ++i) out[i] = float(data[i]);
    };
    switch (v.type()) {
      case DataType::uint8: copy(v.data_as<std::uint8_t>()); break;
      case DataType::uint16: copy(v.data_as<std::uint16_t>()); break;
      case DataType::int16: copy(v.data_as<std::int16_t>()); break;
      case DataType::float32: copy(v.data_as<float>()); break;
    }
    return out;
  }

  std::vector<One> volumes_;
  std::vector<std::pair<Vec3<Real>, Vec3<Real>>> boxes_;  // each volume's box
  Clip<Real> clip_;
  Lighting<Real> lighting_;
  std::vector<Vec3<Real>> occlusion_directions_;  // ambient occlusion (empty: f = 1)
  Real occlusion_radius_;
  Real step_, shadow_step_, early_termination_;
  Interpolation interpolation_;
  RenderMode mode_;
  bool shading_, shadows_, optical_depth_;
};

}  // namespace volcast::reference
