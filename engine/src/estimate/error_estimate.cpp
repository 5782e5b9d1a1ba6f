// The error estimate (volcast/error_estimate.h; docs/model.md, "Error estimate"): the scene's
// sampled pixels rendered by the oracle at step h, h / 2 and h / 4 with exact knobs, and under
// each knob the scene sets, combined per pixel and channel.
#include "volcast/error_estimate.h"

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "estimate/estimate_pixels.h"
#include "gradient_volume.h"
#include "reference/pixel_list.h"
#include "volcast/error.h"

namespace volcast {

namespace {

using reference::PixelAt;
using reference::RenderedPixel;
using Rays = std::vector<RenderedPixel>;

// p of error(h) ~ C h^p (docs/model.md, "Error estimate"): 2 for the midpoint rule and for
// pre-integrated segments on smooth data; 1 for the left and jittered rules, for nearest
// samples and label maps (a step in the integrand), and for extremes and isosurface hits
int step_order(const Scene& scene) {
  const RenderSettings& r = scene.render;
  const bool labels = scene.transfer.kind() == TransferFunction::Kind::labels;
  if (labels || r.interpolation == Interpolation::nearest) return 1;
  if (r.mode == RenderMode::average) return 2;
  if (r.mode != RenderMode::composite) return 1;
  if (r.classification == Classification::preintegrated) return 2;
  return r.quadrature == Quadrature::midpoint ? 2 : 1;
}

// The pixels asked for, or the mode's default (docs/model.md 17)
int rays_for(const Scene& scene, int rays) {
  if (rays > 0) return rays;
  return scene.render.mode == RenderMode::isosurface ? 4096 : 256;
}

// The scene with every knob but the step at its exact value (docs/accuracy.md's references)
Scene exact_knobs(const Scene& scene) {
  Scene s = scene;
  s.render.early_termination = 1;
  s.render.transfer_table = 0;
  s.render.storage = Storage::native;
  s.render.gradients = Gradients::on_the_fly;
  s.render.precision = Precision::float64;
  s.render.passes = 0;
  return s;
}

struct Renders {
  std::uint64_t samples = 0;
  reference::PixelCache cache;  // the sampled volumes and gradients, made once for every render
  Rays operator()(const Scene& s, const std::vector<PixelAt>& pixels) {
    std::uint64_t n = 0;
    Rays r = reference::render_pixels(s, pixels, &n, &cache);
    samples += n;
    return r;
  }
};

using Errors = std::vector<std::array<double, 4>>;  // per pixel and channel, signed

Errors difference(const Rays& a, const Rays& b) {
  Errors e(a.size());
  for (std::size_t i = 0; i < a.size(); ++i)
    for (int c = 0; c < 4; ++c) e[i][std::size_t(c)] = double(a[i].rgba[c]) - double(b[i].rgba[c]);
  return e;
}

// The weighted RMSE over the pixels' four channels (each pixel stands for `w` pixels of the
// image) and the largest channel error
ErrorPart part_of(const Errors& e, const std::vector<double>& w) {
  ErrorPart p;
  double sum = 0, weight = 0;
  for (std::size_t i = 0; i < e.size(); ++i) {
    for (double x : e[i]) {
      sum += w[i] * x * x;
      p.max = std::max(p.max, std::abs(x));
    }
    weight += 4 * w[i];
  }
  p.rmse = weight > 0 ? std::sqrt(sum / weight) : 0;
  return p;
}

void add(Errors& to, const Errors& e) {
  for (std::size_t i = 0; i < to.size(); ++i)
    for (std::size_t c = 0; c < 4; ++c) to[i][c] += e[i][c];
}

double dot(const Errors& x, const Errors& y, const std::vector<double>& w) {
  double sum = 0;
  for (std::size_t i = 0; i < x.size(); ++i)
    for (std::size_t c = 0; c < 4; ++c) sum += w[i] * x[i][c] * y[i][c];
  return sum;
}

// The factor k of error(h) ~ k (I_h - I_{h/2}) (docs/model.md section 18): with errors of order
// p whose successive halvings correlate by c, E[d1^2] = s^2 (1 + b - 2 c a) and
// E[d1 d2] = s^2 (c a - c^2 b - b + c a b), a = 2^-p, b = 4^-p, s^2 = E[e_h^2]; c solved from the
// sampled r = E[d1 d2] / E[d1^2]. c = 1 is Richardson's 2^p / (2^p - 1).
struct StepFactor {
  double k, p, c;
};

StepFactor factor_for(double p, double r) {
  const double a = std::exp2(-p), b = a * a;
  const double half = a * (1 + b + 2 * r), disc = half * half - 4 * b * (b + r * (1 + b));
  const double c = disc < 0 ? 1 : std::clamp((half - std::sqrt(disc)) / (2 * b), -1.0, 1.0);
  return {1 / std::sqrt(1 + b - 2 * c * a), p, c};
}

// The model's p and the observed p' = log2(E[d1^2] / E[d2^2]) / 2 (in [1/2, 4]): where they
// disagree, the one giving the larger factor
StepFactor step_factor(const Errors& d1, const Errors& d2, const std::vector<double>& w, int order) {
  const double s11 = dot(d1, d1, w), s22 = dot(d2, d2, w), s12 = dot(d1, d2, w);
  if (!(s11 > 0) || !(s22 > 0)) return {std::ldexp(1.0, order) / (std::ldexp(1.0, order) - 1), double(order), 1};
  const double observed = std::clamp(0.5 * std::log2(s11 / s22), 0.5, 4.0);
  const StepFactor model = factor_for(order, s12 / s11), seen = factor_for(observed, s12 / s11);
  return seen.k > model.k ? seen : model;
}

// The step's part: k (I_h - I_{h/2}); without the order check Richardson's k for the model's p
Errors step_errors(const Scene& exact, const Rays& at_h, int p, bool check, const estimate::PixelSample& sample,
                   Renders& render, ErrorEstimate& est) {
  const std::vector<PixelAt>& pixels = sample.pixels;
  Scene half = exact;
  half.render.step = exact.render.step / 2;
  const Rays at_half = render(half, pixels);
  Errors e = difference(at_h, at_half);
  StepFactor f{std::ldexp(1.0, p) / (std::ldexp(1.0, p) - 1), double(p), 1};
  if (check) {
    Scene quarter = exact;
    quarter.render.step = exact.render.step / 4;
    f = step_factor(e, difference(at_half, render(quarter, pixels)), sample.weights, p);
  }
  for (auto& px : e)
    for (double& x : px) x *= f.k;
  est.observed_order = f.p;
  est.step_correlation = f.c;
  est.step_factor = f.k;
  return e;
}

// The knobs the scene sets away from their exact values, each alone over the exact scene
struct KnobRenders {
  Errors termination, table, storage, all;  // each against the exact render at h
  Rays full;  // the double oracle under the scene's settings
  double bound = 0;
};

// The largest transmittance left where a ray's march stopped under `early_termination`
double termination_bound(const Rays& rays, double early_termination) {
  double bound = 0;
  for (const RenderedPixel& px : rays)
    if (px.transmittance <= 1 - early_termination) bound = std::max(bound, px.transmittance);
  return bound;
}

// Each knob alone where `per_source` (else only all of them together)
KnobRenders knob_errors(const Scene& scene, const Scene& exact, const Rays& at_h, const std::vector<PixelAt>& pixels,
                        bool per_source, Renders& render) {
  KnobRenders k;
  k.termination = k.table = k.storage = k.all = Errors(pixels.size(), {0, 0, 0, 0});
  const RenderSettings& r = scene.render;
  const bool termination = r.early_termination < 1;
  const bool table = r.transfer_table > 0 && r.mode == RenderMode::composite &&
                     r.classification == Classification::post && scene.transfer.kind() != TransferFunction::Kind::labels;
  const bool storage = r.storage == Storage::half || uses_precomputed_gradients(scene);
  const int knobs = int(termination) + int(table) + int(storage);
  auto alone = [&](auto&& set, Errors& part) {
    Scene s = exact;
    set(s.render);
    k.full = render(s, pixels);
    part = difference(k.full, at_h);
    return k.full;
  };
  k.full = at_h;
  if (per_source && termination)
    k.bound = termination_bound(alone([&](RenderSettings& x) { x.early_termination = r.early_termination; }, k.termination),
                                r.early_termination);
  if (per_source && table) alone([&](RenderSettings& x) { x.transfer_table = r.transfer_table; }, k.table);
  if (per_source && storage)
    alone([&](RenderSettings& x) {
      x.storage = r.storage;
      x.gradients = r.gradients;
    }, k.storage);
  if (knobs > 1 || (!per_source && knobs == 1)) {
    Scene s = scene;
    s.render.precision = Precision::float64;
    s.render.passes = 0;
    k.full = render(s, pixels);
    if (!per_source && termination) k.bound = termination_bound(k.full, r.early_termination);
  }
  k.all = difference(k.full, at_h);
  return k;
}

}  // namespace

void EstimateOptions::validate(const std::string& where) const {
  if (rays != 0 && (rays < 16 || rays > 65536))
    throw InputError(where + ".rays: " + std::to_string(rays) + " pixels; expected 16 to 65536 (or 0: the mode's default)");
}

ErrorEstimate estimate_error(const Scene& scene, const EstimateOptions& options) {
  options.validate();
  const auto start = std::chrono::steady_clock::now();
  ErrorEstimate est;
  if (options.frame && (options.frame->width() != scene.camera.width || options.frame->height() != scene.camera.height))
    throw InputError("estimate.frame: " + std::to_string(options.frame->width()) + "x" +
                     std::to_string(options.frame->height()) + "; expected the camera's " +
                     std::to_string(scene.camera.width) + "x" + std::to_string(scene.camera.height));
  const estimate::PixelSample sample =
      estimate::sample_pixels(scene.camera.width, scene.camera.height, rays_for(scene, options.rays), options.seed,
                              options.frame);
  const std::vector<PixelAt>& pixels = sample.pixels;
  const std::vector<double>& w = sample.weights;
  est.rays = int(pixels.size());
  est.order = step_order(scene);
  Renders render;
  const Scene exact = exact_knobs(scene);
  const Rays at_h = render(exact, pixels);
  Errors total = step_errors(exact, at_h, est.order, options.check_order, sample, render, est);
  est.step = part_of(total, w);
  const KnobRenders knobs = knob_errors(scene, exact, at_h, pixels, options.per_source, render);
  est.early_termination = part_of(knobs.termination, w);
  est.transfer_table = part_of(knobs.table, w);
  est.storage = part_of(knobs.storage, w);
  est.early_termination_bound = knobs.bound;
  add(total, knobs.all);
  if (options.float_arithmetic) {
    // Float against double, both under the scene's settings
    Scene single = scene;
    single.render.precision = Precision::float32;
    single.render.passes = 0;
    const Errors precision = difference(render(single, pixels), knobs.full);
    est.precision = part_of(precision, w);
    add(total, precision);
  }
  const ErrorPart all = part_of(total, w);
  est.rmse = all.rmse;
  est.max = all.max;
  est.samples = render.samples;
  est.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return est;
}

std::string describe_estimate(const ErrorEstimate& e) {
  char text[64];
  std::snprintf(text, sizeof text, "rmse %.3e max %.3e", e.rmse, e.max);
  return text;
}

}  // namespace volcast
