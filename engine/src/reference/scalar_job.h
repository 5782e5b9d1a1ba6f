// The oracle's frame of one scene (docs/model.md): ScalarJob holds what every pixel of it reads
// (the volume, its classifiers and tables, lights, clip, several volumes) and renders a row,
// each pixel by the steps of reference.h, shading.h and several_volumes.h. Part of the oracle
// (reference_renderer.cpp includes it); positions are box-centred.
#pragma once

#include <algorithm>
#include <cstdint>
#include <limits>
#include <optional>
#include <utility>
#include <vector>

#include "reference/by_label.h"
#include "reference/lazy_gradients.h"
#include "reference/reference.h"
#include "reference/several_volumes.h"
#include "reference/shading.h"
#include "preintegration.h"
#include "transfer_table.h"
#include "gradient_volume.h"
#include "label_slots.h"
#include "occlusion_directions.h"
#include "render_common.h"
#include "sampled_volume.h"
#include "volcast/image.h"
#include "volcast/scene.h"

namespace volcast::reference {

template <class Real, class Voxel>
class ScalarJob {
 public:
  // Positions are box-centred (docs/model.md section 2): world minus the box centre
  // `sampled` is what the renderer samples: the scene's volume or one derived from it
  // `gradients`: the sampled volume's decoded gradients where the caller has them (else made here)
  ScalarJob(const Scene& scene, const Volume& sampled, Image& image,
            std::shared_ptr<const DecodedGradients> gradients = nullptr)
      : scene_(scene),
        image_(image),
        centre_(scene.volume->box_centre()),
        grid_(sampled.data_as<Voxel>(), shifted(sampled.grid(), centre_)),
        rays_(scene.camera, centre_, centre_),
        lo_(scene.volume->box_lo() - centre_),
        hi_(scene.volume->box_hi() - centre_),
        step_(Real(scene.render.step)),
        early_termination_(Real(scene.render.early_termination)),
        unit_(Real(scene.transfer.opacity_unit_distance())),
        labels_(scene.transfer.kind() == TransferFunction::Kind::labels),
        gradient_filter_(labels_ ? Interpolation::trilinear : scene.render.interpolation),
        shading_(scene.shading_enabled()),
        lighting_(shifted(scene.lights, centre_), scene.ambient, scene.material),
        gradient_threshold_(Real(scene.gradient_threshold())),
        shadow_step_(Real(scene.shadow_step())),
        min_spacing_(Real(std::min({scene.volume->spacing().x, scene.volume->spacing().y, scene.volume->spacing().z}))),
        pre_(scene.render.classification == Classification::pre ||
             scene.render.classification == Classification::pre_weighted) {
    // Transfer functions by label (model 5(g)): each voxel's slot, and each slot's function
    if (scene.by_label) by_label_.emplace(scene, grid_, shifted(scene.volume->grid(), centre_));
    if (labels_) label_classifier_.emplace(scene.transfer, scene.volume->type());
    else if (scene.transfer.kind() == TransferFunction::Kind::boxes) boxes_classifier_.emplace(scene.transfer);
    else points_classifier_.emplace(scene.transfer);
    if (scene.render.classification == Classification::preintegrated) {
      const auto [lo, hi] = scene.volume->range();
      preintegration_.emplace(build_preintegration_table(scene.transfer, lo, hi, scene.render.step));
    }
    // Model 5(d): full steps of composite rays read the tabulated control points
    // (by label where every label's function is control points)
    if (scene.transfer.kind() == TransferFunction::Kind::points && scene.render.transfer_table > 0 &&
        scene.render.mode == RenderMode::composite && scene.render.classification == Classification::post &&
        (!scene.by_label || label_slots_tabulated(scene))) {
      const auto [lo, hi] = sample_range(sampled.range(), scene.render.interpolation == Interpolation::catmull_rom);
      // By label: one table a slot, on one node grid (model 5(g))
      if (scene.by_label) slot_tables_ = label_slot_tables(scene, lo, hi);
      else table_.emplace(build_transfer_table(scene.transfer, lo, hi, scene.render.step, scene.render.transfer_table));
    }
    if (scene.render.background) background_ = Vec3<Real>(*scene.render.background);
    // Clipping (model 3), box-centred like every position here
    for (const ClipPlane& plane : scene.render.clip_planes) {
      const Vec3d n = normalize(plane.normal);
      clip_.planes.push_back({Vec3<Real>(n), Real(dot(n, plane.point - centre_))});
    }
    if (scene.render.crop) {
      clip_.crop = true;
      clip_.invert = scene.render.crop->invert;
      clip_.lo = Vec3<Real>(scene.render.crop->min - centre_);
      clip_.hi = Vec3<Real>(scene.render.crop->max - centre_);
    }
    if (scene.render.ambient_occlusion) {
      occlusion_radius_ = Real(scene.render.ambient_occlusion->radius);
      for (const Vec3d& d : occlusion_directions(scene.render.ambient_occlusion->directions))
        occlusion_directions_.push_back(Vec3<Real>(d));
    }
    // Several volumes (model 14): every volume as a float grid in the same box-centred frame;
    // the isosurface's epsilon from the finest spacing of them all
    if (!scene.more_volumes.empty()) {
      volumes_.emplace(scene, centre_, clip_, lighting_, occlusion_directions_, occlusion_radius_);
      min_spacing_ = volumes_->finest_spacing();
    }
    // Model 7: precomputed gradients, the half-rounded voxel differences decoded to float
    // (several volumes precompute each their own, model 14)
    if (!volumes_ && uses_precomputed_gradients(scene)) {
      gradients_ = gradients ? std::move(gradients) : decode_gradients(sampled);
      gradient_unscale_ = Real(gradients_->unscale);
      for (int a = 0; a < 3 && !gradients_->data[0].empty(); ++a)
        gradient_grids_.emplace_back(gradients_->data[a].data(), shifted(sampled.grid(), centre_));
    }
  }

  // Renders row py; returns the number of primary samples.
  std::uint64_t render_row(int py) const {
    std::uint64_t samples = 0;
    for (int px = 0; px < scene_.camera.width; ++px) samples += render_at(px, py, image_.pixel(px, py), &image_.depth(px, py));
    return samples;
  }

  // Renders pixel (px, py) into out[0..3] and *depth, the volume's remaining transmittance
  // (before the host's layer and the background) into *transmittance where given; returns
  // the number of primary samples (the error estimate's rays, error_estimate.h, take this)
  std::uint64_t render_at(int px, int py, float* out, float* depth_out, double* transmittance = nullptr) const {
    const Pixel r = render_pixel(px, py);
    if (transmittance) *transmittance = double(r.transmittance);
    Vec3<Real> c = r.color;
    Real alpha = 1 - r.transmittance, behind = r.transmittance;  // T, then T (1 - A_h)
    Real depth = r.depth;
    // The host's colour under the volume, then its depth where the volume has none (model 10)
    if (host_) {
      const std::size_t i = std::size_t(py) * std::size_t(scene_.camera.width) + std::size_t(px);
      if (!host_->rgba.empty()) {
        const float* h = &host_->rgba[4 * i];
        c = c + r.transmittance * Vec3<Real>(Real(h[0]), Real(h[1]), Real(h[2]));
        behind = r.transmittance * (1 - Real(h[3]));
        alpha = 1 - behind;
      }
      if (!(depth < std::numeric_limits<Real>::infinity())) depth = Real(host_->depth[i]);
    }
    // Composite the background under the volume: C += T * background, A = 1
    if (scene_.render.background) {
      c = c + behind * background_;
      alpha = 1;
    }
    out[0] = float(c.x);
    out[1] = float(c.y);
    out[2] = float(c.z);
    out[3] = float(alpha);
    *depth_out = float(depth);
    return r.samples;
  }

 private:
  struct Pixel {
    Vec3<Real> color{0, 0, 0};  // premultiplied
    Real transmittance = 1;
    Real depth = std::numeric_limits<Real>::infinity();
    std::uint64_t samples = 0;
  };

  Pixel render_pixel(int px, int py) const {
    // Generate the camera ray and clip it to the volume box
    const reference::Ray<Real> ray = rays_.ray(px, py);
    // The host's surface ends the primary ray (model 10), in the ray's parameter
    const Real t_host = host_ ? Real(host_->depth[std::size_t(py) * std::size_t(scene_.camera.width) + std::size_t(px)]) -
                                    ray.t_offset
                              : std::numeric_limits<Real>::infinity();
    if (scene_.render.mode == RenderMode::isosurface) return isosurface_pixel(ray, t_host);
    if (volumes_) return volumes_pixel(ray, t_host, px, py);
    auto chord = reference::intersect_box(ray, lo_, hi_);
    if (!chord) return {};
    chord->t_out = std::min(chord->t_out, t_host);
    if (!(chord->t_out > chord->t_in)) return {};
    const std::vector<reference::Chord<Real>> pieces = pieces_of(ray, *chord);
    if (pieces.empty()) return {};
    if (scene_.render.mode == RenderMode::composite) return composite_pixel(ray, pieces, px, py);
    return projection_pixel(ray, pieces);
  }

  // The chord, or what the clip planes and the crop box keep of it (model 3)
  std::vector<reference::Chord<Real>> pieces_of(const reference::Ray<Real>& ray, const reference::Chord<Real>& chord) const {
    if (!clip_.any()) return {chord};
    return reference::clip_chord(clip_, ray, chord.t_in, chord.t_out);
  }

  // Several volumes (model 14): their chords, clipped, cut at every piece end; in each
  // interval the optical depths of the volumes over it added; or each volume's projection
  // (reference/several_volumes.h)
  Pixel volumes_pixel(const reference::Ray<Real>& ray, Real t_host, int px, int py) const {
    const reference::RayResult<Real> r = scene_.render.mode == RenderMode::composite
                                             ? volumes_->march(ray, t_host, sample_fraction(px, py))
                                             : volumes_->project(ray, t_host);
    return {r.color, r.transmittance, r.depth + ray.t_offset, r.samples};
  }

  // Where in its segment a sample sits (model section 4, quadrature)
  Real sample_fraction(int px, int py) const {
    switch (scene_.render.quadrature) {
      case Quadrature::midpoint: return Real(0.5);
      case Quadrature::left: return Real(0);
      case Quadrature::jittered:
        return Real(reference::jitter_fraction(px, py, scene_.camera.width, scene_.render.seed));
    }
    return Real(0.5);
  }

  // Model sections 4-8: segments, classification, shading, compositing
  Pixel composite_pixel(const reference::Ray<Real>& ray, const std::vector<reference::Chord<Real>>& pieces, int px,
                        int py) const {
    const bool optical_depth = scene_.render.accumulation == Accumulation::optical_depth;
    reference::MarchState<Real> state;
    if (preintegration_) {
      // Model 5(c): segment [t, t + d] from the value at its start to the value at its end;
      // the table gives premultiplied colour, integrate_ray wants it straight; shaded, the
      // straight colour is shaded at the segment's midpoint, where post takes its sample
      auto segment = [&](Real t, Real d) {
        const Real front = sample(ray.origin + t * ray.direction), back = sample(ray.origin + (t + d) * ray.direction);
        const auto s = lookup_preintegrated<Real>(*preintegration_, front, back, d);
        if (!(s.alpha > 0)) return std::make_pair(Vec3<Real>(0, 0, 0), s.alpha);
        const Vec3<Real> c = (1 / s.alpha) * s.color;
        if (!shading_) return std::make_pair(c, s.alpha);
        return std::make_pair(shade(c, ray.origin + (t + Real(0.5) * d) * ray.direction, -ray.direction), s.alpha);
      };
      std::uint64_t fronts = 0;  // each piece samples its entry once more
      for (const auto& piece : pieces) {
        const std::uint64_t before = state.result.samples;
        reference::integrate_interval(state, piece.t_in, piece.t_out, step_, early_termination_, segment, Real(0),
                                      optical_depth);
        if (state.result.samples > before) ++fronts;
      }
      const auto& r = state.result;
      return {r.color, r.transmittance, r.depth + ray.t_offset, r.samples + fronts};
    }
    auto segment = [&](Real t_mid, Real d) {
      const Vec3<Real> p = ray.origin + t_mid * ray.direction;
      const TransferTable* table = table_at(p);
      if (table && d == step_) {
        // A full step: premultiplied colour and full-step opacity from the table
        const TableSample<Real> s = lookup_table<Real>(*table, sample(p));
        if (!(s.alpha > 0)) return std::make_pair(Vec3<Real>(0, 0, 0), Real(0));
        const Vec3<Real> c(s.color.x / s.alpha, s.color.y / s.alpha, s.color.z / s.alpha);
        return std::make_pair(shading_ ? shade(c, p, -ray.direction) : c, s.alpha);
      }
      const reference::Sample<Real> s = classify(p);
      const Real alpha = reference::segment_alpha(s.opacity, d, unit_);
      if (!shading_ || !(alpha > 0)) return std::make_pair(s.color, alpha);
      return std::make_pair(shade(s.color, p, -ray.direction), alpha);
    };
    for (const auto& piece : pieces)
      reference::integrate_interval(state, piece.t_in, piece.t_out, step_, early_termination_, segment,
                                    sample_fraction(px, py), optical_depth);
    const auto& r = state.result;
    return {r.color, r.transmittance, r.depth + ray.t_offset, r.samples};
  }

  // c' = (1 - w) c + w L_out(c), w = min(1, |g| / g_t) (model 7)
  Vec3<Real> shade(const Vec3<Real>& c, const Vec3<Real>& p, const Vec3<Real>& V) const {
    const Vec3<Real> g = gradient(p);
    const Real w = std::min(Real(1), length(g) / gradient_threshold_);
    if (!(w > 0)) return c;
    const Vec3<Real> N = reference::facing_normal(g, V);
    // The transmittance towards a light (model 8) or over an occlusion direction (model 7)
    auto transmittance = [&](const Vec3<Real>& L, Real distance) {
      auto alpha = [&](const Vec3<Real>& q, Real d) {
        // Tabulated: log(1 - a) from the table, alpha = -expm1((d / unit) log(1 - a))
        if (const TransferTable* table = table_at(q)) return -std::expm1((d / unit_) * lookup_log1m<Real>(*table, sample(q)));
        return reference::segment_alpha(classify(q).opacity, d, unit_);
      };
      return reference::shadow_transmittance(p, L, distance, lo_, hi_, shadow_step_, early_termination_, alpha, &clip_);
    };
    auto shadow = [&](std::size_t, const Vec3<Real>& L, Real distance) {
      return scene_.render.shadows ? transmittance(L, distance) : Real(1);
    };
    Real f = 1;
    if (!occlusion_directions_.empty()) {
      Real sum = 0;
      for (const Vec3<Real>& d : occlusion_directions_) sum += transmittance(d, occlusion_radius_);
      f = sum / Real(occlusion_directions_.size());
    }
    const Vec3<Real> lit = reference::local_illumination(c, p, N, V, lighting_, shadow, f);
    return (1 - w) * c + w * lit;
  }

  // Model section 9: mip, minip, average, classified with the straight opacity (by label, model
  // 5(g): by the label at the point the depth reports, the extreme's sample or the midpoint)
  Pixel projection_pixel(const reference::Ray<Real>& ray, const std::vector<reference::Chord<Real>>& pieces) const {
    // (by label each sample as its label's function reads it: a label map's the nearest voxel)
    auto value = [&](Real t) { return sample_by_label(ray.origin + t * ray.direction); };
    const auto proj = reference::project_pieces(scene_.render.mode, pieces, step_, value);
    const reference::Sample<Real> s = classify_value_at(proj.value, ray.origin + proj.depth * ray.direction);
    return {s.opacity * s.color, 1 - s.opacity, proj.depth + ray.t_offset, proj.samples};
  }

  // Model section 9: the isosurface with Whitted recursion
  Pixel isosurface_pixel(const reference::Ray<Real>& ray, Real t_host) const {
    Pixel px;
    Real depth = std::numeric_limits<Real>::infinity();
    const auto colour = trace(ray, ray.t_min, 0, &depth, &px.samples, t_host);
    if (!(depth < std::numeric_limits<Real>::infinity())) return px;  // a miss: the background
    px.color = colour;
    px.transmittance = 0;
    px.depth = depth + ray.t_offset;
    return px;
  }

  // The first crossing of iso_value along the ray from t_start to the box exit
  std::optional<Real> iso_hit(const reference::Ray<Real>& ray, Real t_start, Real t_max, std::uint64_t* samples) const {
    const auto chord = reference::intersect_box(ray, lo_, hi_);
    if (!chord) return std::nullopt;
    const Real t_lo = std::max(chord->t_in, t_start), t_hi = std::min(chord->t_out, t_max);
    auto value = [&](Real t) { return sample(ray.origin + t * ray.direction); };
    if (!clip_.any())
      return reference::find_iso_hit(t_lo, t_hi, step_, Real(scene_.render.iso_value), scene_.render.iso_refinements,
                                     value, samples);
    // Clipped (model 3): the pieces in t order, each searched from its entry
    if (!(t_hi > t_lo)) return std::nullopt;
    for (const auto& piece : reference::clip_chord(clip_, ray, t_lo, t_hi))
      if (const auto t = reference::find_iso_hit(piece.t_in, piece.t_out, step_, Real(scene_.render.iso_value),
                                                 scene_.render.iso_refinements, value, samples))
        return t;
    return std::nullopt;
  }

  // The first crossing of iso_value: the volume's, or the nearest of several volumes' (model
  // 14; `which`: the volume)
  std::optional<Real> surface_hit(const reference::Ray<Real>& ray, Real t_start, Real t_max, std::uint64_t* samples,
                                  std::size_t* which = nullptr) const {
    if (!volumes_) return iso_hit(ray, t_start, t_max, samples);
    const auto hit =
        volumes_->iso_hit(ray, t_start, t_max, Real(scene_.render.iso_value), scene_.render.iso_refinements, samples);
    if (!hit) return std::nullopt;
    if (which) *which = hit->second;
    return hit->first;
  }

  // `t_max`: where the primary ray meets the host's surface (model 10); the others run on
  Vec3<Real> trace(const reference::Ray<Real>& ray, Real t_start, int depth, Real* hit_depth, std::uint64_t* samples,
                   Real t_max = std::numeric_limits<Real>::infinity()) const {
    if (depth > scene_.render.max_depth) return {0, 0, 0};
    std::size_t which = 0;  // several volumes: the one hit, its gradient and colour (model 14)
    const auto t = surface_hit(ray, t_start, t_max, samples, &which);
    if (!t) return background_;
    if (hit_depth) *hit_depth = *t;
    const Vec3<Real> p = ray.origin + *t * ray.direction;
    const Vec3<Real> V = -ray.direction;
    const Real iso = Real(scene_.render.iso_value);
    const Vec3<Real> g = volumes_ ? volumes_->surface_gradient(which, p) : gradient(p);
    // A surface is always shaded; where the gradient vanishes the normal faces the ray
    const Vec3<Real> N = length(g) > 0 ? reference::facing_normal(g, V) : V;
    const Vec3<Real> c = volumes_ ? volumes_->surface_colour(which, iso, p) : classify_value_at(iso, p).color;
    const Real epsilon = Real(0.01) * min_spacing_;
    auto shadow = [&](std::size_t, const Vec3<Real>& L, Real distance) {
      if (!scene_.render.shadows) return Real(1);
      return surface_hit({p, L}, epsilon, distance, nullptr) ? Real(0) : Real(1);
    };
    // Ambient occlusion at a surface: the hemisphere around N, binary like its shadows
    Real f = 1;
    if (!occlusion_directions_.empty()) {
      Real open = 0;
      for (const Vec3<Real>& d : occlusion_directions_) {
        const Vec3<Real> e = dot(d, N) < 0 ? -d : d;
        if (!surface_hit({p, e}, epsilon, occlusion_radius_, nullptr)) open += 1;
      }
      f = open / Real(occlusion_directions_.size());
    }
    // The transmitted highlight (model 9): beta = eta behind / eta of the incoming ray's region
    Real beta = 0;
    if (scene_.material.transmitted_highlight && lighting_.kt > 0)
      beta = dot(g, ray.direction) > 0 ? lighting_.ior : 1 / lighting_.ior;
    Vec3<Real> colour = reference::local_illumination(c, p, N, V, lighting_, shadow, f, beta);
    if (lighting_.ks > 0)
      colour = colour + lighting_.ks * trace({p, reference::reflect(ray.direction, N)}, epsilon, depth + 1, nullptr, nullptr);
    if (lighting_.kt > 0) {
      // Entering the region f > iso when the field grows along the ray
      const Real eta = dot(g, ray.direction) > 0 ? 1 / lighting_.ior : lighting_.ior;
      if (const auto T = reference::refract(ray.direction, N, eta))
        colour = colour + lighting_.kt * trace({p, *T}, epsilon, depth + 1, nullptr, nullptr);
    }
    return colour;
  }

  // Model 7: the gradient of the sampling filter, or the precomputed differences
  // interpolated trilinearly, D / (2 s spacing)
  Vec3<Real> gradient(const Vec3<Real>& p) const {
    if (gradients_ && gradients_->data[0].empty())  // (computed where read, reference/lazy_gradients.h)
      return reference::precomputed_gradient_at(grid_, p, gradients_->scale, gradient_unscale_);
    if (gradient_grids_.empty()) return reference::gradient(grid_, p, gradient_filter_);
    Vec3<Real> g;
    for (int a = 0; a < 3; ++a)
      g[a] = reference::sample_trilinear(gradient_grids_[std::size_t(a)], p) * gradient_unscale_ / grid_.spacing[a];
    return g;
  }

  Real sample(const Vec3<Real>& p) const {
    // Labels are looked up with nearest sampling so they never blend
    if (labels_ || scene_.render.interpolation == Interpolation::nearest) return reference::sample_nearest(grid_, p);
    if (scene_.render.interpolation == Interpolation::catmull_rom) return reference::sample_catmull_rom(grid_, p);
    if (scene_.render.interpolation == Interpolation::bspline) return reference::sample_bspline(grid_, p);
    return reference::sample_trilinear(grid_, p);
  }

  // The table that classifies full steps at p (model 5(d)): the scene's, by label the slot's
  // (model 5(g)), or none
  const TransferTable* table_at(const Vec3<Real>& p) const {
    if (table_) return &*table_;
    if (slot_tables_.empty()) return nullptr;
    return &slot_tables_[by_label_->slot(p)];
  }

  reference::Sample<Real> classify_value(Real value) const {
    return labels_ ? (*label_classifier_)(value) : (*points_classifier_)(value);
  }

  // Value `value` classified at p: by label (model 5(g)) by the function of the label volume's
  // nearest voxel to p, else by the scene's function
  // (a label's 2D boxes at gradient 0 here: the table keeps boxes out of the modes that classify
  // one value, model 5(f); composite samples take theirs in classify)
  reference::Sample<Real> classify_value_at(Real value, const Vec3<Real>& p) const {
    if (by_label_) return (*by_label_)(by_label_->slot(p), value, Real(0));
    return classify_value(value);
  }

  // The sample at p as its label's function reads it (by label: a label map's nearest voxel)
  Real sample_by_label(const Vec3<Real>& p) const {
    if (by_label_ && by_label_->is_labels(by_label_->slot(p))) return by_label_->label_map_value(p);
    return sample(p);
  }

  // Post-classification classifies the sampled value; pre-classification (model 5(e)) blends
  // the classified voxels of the trilinear cell (with nearest sampling both are the same)
  reference::Sample<Real> classify(const Vec3<Real>& p) const {
    // A 2D transfer function (model 5(f)): the value and the gradient's magnitude (model 7)
    if (boxes_classifier_) return (*boxes_classifier_)(sample(p), length(gradient(p)));
    // By label (model 5(g)): the function of the label volume's nearest voxel, 2D boxes with the
    // gradient's magnitude
    if (by_label_) {
      const std::size_t slot = by_label_->slot(p);
      if (by_label_->is_labels(slot)) return (*by_label_)(slot, by_label_->label_map_value(p), Real(0));
      return (*by_label_)(slot, sample(p), by_label_->is_boxes(slot) ? length(gradient(p)) : Real(0));
    }
    if (pre_ && scene_.render.interpolation == Interpolation::trilinear)
      return reference::preclassify(grid_, p, scene_.render.classification == Classification::pre_weighted,
                                    [this](Real v) { return classify_value(v); });
    return classify_value(sample(p));
  }

  static Grid shifted(Grid g, const Vec3d& by) {
    g.origin = g.origin - by;
    return g;
  }
  static std::vector<Light> shifted(std::vector<Light> lights, const Vec3d& by) {
    for (Light& l : lights) l.position = l.position - by;
    return lights;
  }

  const Scene& scene_;
  const HostLayer* host_ = scene_.host.get();  // the host's opaque geometry, model 10 (null: none)
  Image& image_;
  Vec3d centre_;
  GridView<Real, Voxel> grid_;
  CameraRays<Real> rays_;
  Vec3<Real> lo_, hi_;
  Real step_, early_termination_, unit_;
  bool labels_;
  Interpolation gradient_filter_;  // labels: trilinear; else the sampling filter
  bool shading_;
  reference::Lighting<Real> lighting_;
  Real gradient_threshold_, shadow_step_, min_spacing_;
  bool pre_;  // pre-classification, model 5(e)
  std::vector<Vec3<Real>> occlusion_directions_;  // ambient occlusion, model 7 (empty: f = 1)
  reference::Clip<Real> clip_;                     // clip planes and crop box, model 3
  Real occlusion_radius_ = 0;
  Vec3<Real> background_{0, 0, 0};
  std::optional<reference::PointsClassifier<Real>> points_classifier_;
  std::optional<reference::LabelClassifier<Real>> label_classifier_;
  std::optional<reference::BoxesClassifier<Real>> boxes_classifier_;
  std::optional<reference::ByLabel<Real, Voxel>> by_label_;  // by label (model 5(g))
  std::optional<PreintegrationTable> preintegration_;
  std::optional<TransferTable> table_;
  std::vector<TransferTable> slot_tables_;  // by label: each slot's table
  std::optional<reference::SeveralVolumes<Real>> volumes_;  // several volumes (model 14)
  std::shared_ptr<const DecodedGradients> gradients_;  // precomputed gradients: s D per axis
  std::vector<GridView<Real, float>> gradient_grids_;
  Real gradient_unscale_ = 1;
};

}  // namespace volcast::reference
