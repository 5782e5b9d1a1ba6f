// A tolerance picks the settings (volcast/tolerance.h, docs/model.md 18.1).
#include "volcast/tolerance.h"

#include <algorithm>
#include <cmath>
#include <optional>
#include <string>
#include <tuple>
#include <utility>

#include "format.h"
#include "volcast/error.h"

namespace volcast {

namespace {

constexpr double kSafety = 0.6;        // the budget: s E
constexpr double kAccept = 0.8;        // an estimate at most 4 E / 5 is accepted
constexpr double kWasteful = 0.3;      // one under 3 E / 10 with the step free to grow is refined
constexpr double kKnobShare = 0.1;     // early termination's and the table's parts: at most E / 10
constexpr double kStepCap = 2;         // the step: at most 2 finest voxels
constexpr double kStepFloor = 1.0 / 64;  // and at least 1/64 of one

bool kept(const Scene& scene, const ToleranceOptions& o, const std::string& key) {
  auto has = [&](const std::vector<std::string>& v) { return std::find(v.begin(), v.end(), key) != v.end(); };
  return has(scene.given) || has(o.keep);
}

double finest_spacing(const Scene& scene) {
  const Vec3d s = scene.geometry().spacing;
  double finest = std::min({s.x, s.y, s.z});
  for (const SceneVolume& v : scene.more_volumes) {
    const Vec3d m = v.volume->grid().spacing;
    finest = std::min({finest, m.x, m.y, m.z});
  }
  return finest;
}

EstimateOptions estimate_options(const ToleranceOptions& o) {
  EstimateOptions e;
  e.rays = o.rays;
  e.seed = o.seed;
  e.float_arithmetic = o.float_arithmetic;
  e.per_source = true;
  e.check_order = true;
  return e;
}

// Early termination: its part is about proportional to 1 - t (the transmittance left where rays
// stop, its bound); brought under E / 10, 1 where that is above 0.9999. Returns the predicted part.
double choose_termination(RenderSettings& r, const ErrorEstimate& e, double tol) {
  const double part = e.early_termination.rmse, target = kKnobShare * tol;
  if (r.early_termination >= 1 || part <= target) return part;
  const double t = 1 - (1 - r.early_termination) * target / part;
  r.early_termination = t > 0.9999 ? 1.0 : std::max(t, r.early_termination);
  return r.early_termination >= 1 ? 0.0 : target;
}

// The transfer table: off (exact) where its part is above E / 10. Returns the predicted part.
double choose_table(RenderSettings& r, const ErrorEstimate& e, double tol) {
  if (r.transfer_table == 0 || e.transfer_table.rmse <= kKnobShare * tol) return e.transfer_table.rmse;
  r.transfer_table = 0;
  return 0;
}

// The step: h' = h (B / e_h)^(1/p), the conservative order, capped and floored
double choose_step(double h, const ErrorEstimate& e, double budget, double voxel) {
  const double cap = kStepCap * voxel, floor = kStepFloor * voxel;
  const double part = e.step.rmse;
  if (!(part > 0)) return std::max(h, cap);
  const double lo = std::min(double(e.order), e.observed_order), hi = std::max(double(e.order), e.observed_order);
  const double p = budget < part ? lo : hi;
  const double next = h * std::pow(budget / part, 1 / p);
  return std::clamp(next, floor, std::max(cap, floor));
}

// One round of the choice (model 18.1's step 2) from the estimate `e` at `scene`'s settings
void choose_round(Scene& scene, const ErrorEstimate& e, double tol, const ToleranceOptions& o) {
  RenderSettings& r = scene.render;
  const double et = kept(scene, o, "render.early_termination") ? e.early_termination.rmse : choose_termination(r, e, tol);
  const double tt = kept(scene, o, "render.transfer_table") ? e.transfer_table.rmse : choose_table(r, e, tol);
  if (kept(scene, o, "render.step")) return;
  const double fixed = e.storage.rmse + e.precision.rmse + et + tt;
  const double budget = std::max(kSafety * tol - fixed, kSafety * tol * kKnobShare);
  r.step = choose_step(r.step, e, budget, finest_spacing(scene));
}

// An estimate far under the tolerance where the step could still grow: the choice was too careful
bool wasteful(const ToleranceChoice& c, double tol, const ToleranceOptions& o) {
  return c.estimate.rmse < kWasteful * tol && !kept(c.scene, o, "render.step") &&
         c.scene.render.step < kStepCap * finest_spacing(c.scene) * (1 - 1e-9);
}

std::string setting(const char* key, double now, double was, bool keep) {
  std::string s = std::string(key) + " " + num(now);
  if (keep) return s + " (kept)";
  return now == was ? s : s + " (was " + num(was) + ")";
}

}  // namespace

std::string ToleranceChoice::describe() const {
  const RenderSettings& r = scene.render;
  auto has = [&](const char* key) { return std::find(kept.begin(), kept.end(), key) != kept.end(); };
  const RenderSettings& was = was_render;
  std::string s = setting("step", r.step, was.step, has("render.step")) + ", " +
                  setting("early_termination", r.early_termination, was.early_termination, has("render.early_termination")) +
                  ", " + setting("transfer_table", r.transfer_table, was.transfer_table, has("render.transfer_table"));
  s += ", " + std::to_string(rounds) + (rounds == 1 ? " round, " : " rounds, ");
  return s + (met ? "met" : "predicted missed");
}

ToleranceChoice choose_settings_for_tolerance(const Scene& scene, double tolerance, const ToleranceOptions& options) {
  if (!(std::isfinite(tolerance) && tolerance > 0))
    throw InputError("render.tolerance: must be a finite number > 0 (an RMSE bound), got " + num(tolerance));
  if (options.max_rounds < 1 || options.max_rounds > 8)
    throw InputError("tolerance.max_rounds: must be in [1, 8], got " + std::to_string(options.max_rounds));
  const EstimateOptions eo = estimate_options(options);
  ToleranceChoice c;
  c.scene = scene;
  c.was_render = scene.render;
  for (const char* key : {"render.step", "render.early_termination", "render.transfer_table"})
    if (kept(scene, options, key)) c.kept.push_back(key);
  c.first = estimate_error(scene, eo);
  c.estimate = c.first;
  // The last accepted settings and their estimate: a round that grows a wasteful choice too far
  // and runs out of rounds falls back to them
  std::optional<std::pair<RenderSettings, ErrorEstimate>> accepted;
  auto ok = [&] { return c.estimate.rmse <= kAccept * tolerance; };
  while (c.rounds < options.max_rounds) {
    const RenderSettings before = c.scene.render;
    choose_round(c.scene, c.estimate, tolerance, options);
    const bool same = before.step == c.scene.render.step && before.early_termination == c.scene.render.early_termination &&
                      before.transfer_table == c.scene.render.transfer_table;
    if (same) break;  // (nothing left to change: the last estimate stands)
    c.estimate = estimate_error(c.scene, eo);
    ++c.rounds;
    if (ok()) accepted = std::make_pair(c.scene.render, c.estimate);
    if (ok() && !wasteful(c, tolerance, options)) break;
  }
  if (!ok() && accepted) std::tie(c.scene.render, c.estimate) = *accepted;
  c.met = ok();
  return c;
}

}  // namespace volcast
