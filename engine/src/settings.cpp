// Render settings: names and validation.
#include "volcast/settings.h"

#include <cmath>
#include <string>

#include "format.h"
#include "volcast/error.h"
#include "enum_names.h"

namespace volcast {

std::string_view to_string(Interpolation v) { return names::name(v); }
Interpolation parse_interpolation(std::string_view s) { return names::parse<Interpolation>(s, "interpolation"); }
std::string_view to_string(Precision v) { return names::name(v); }
Precision parse_precision(std::string_view s) { return names::parse<Precision>(s, "precision"); }
std::string_view to_string(RenderMode v) { return names::name(v); }
RenderMode parse_render_mode(std::string_view s) { return names::parse<RenderMode>(s, "mode"); }
std::string_view to_string(Quadrature v) { return names::name(v); }
Quadrature parse_quadrature(std::string_view s) { return names::parse<Quadrature>(s, "quadrature"); }
std::string_view to_string(Accumulation v) { return names::name(v); }
Accumulation parse_accumulation(std::string_view s) { return names::parse<Accumulation>(s, "accumulation"); }
std::string_view to_string(KernelMath v) { return names::name(v); }
KernelMath parse_kernel_math(std::string_view s) { return names::parse<KernelMath>(s, "kernel_math"); }
std::string_view to_string(Classification v) { return names::name(v); }
Classification parse_classification(std::string_view s) { return names::parse<Classification>(s, "classification"); }
std::string_view to_string(Storage v) { return names::name(v); }
Storage parse_storage(std::string_view s) { return names::parse<Storage>(s, "storage"); }
std::string_view to_string(Sampler v) { return names::name(v); }
Sampler parse_sampler(std::string_view s) { return names::parse<Sampler>(s, "sampler"); }
std::string_view to_string(Gradients v) { return names::name(v); }
Gradients parse_gradients(std::string_view s) { return names::parse<Gradients>(s, "gradients"); }
std::string_view to_string(Quality v) { return names::name(v); }
Quality parse_quality(std::string_view s) { return names::parse<Quality>(s, "quality"); }

void RenderSettings::apply_quality(Quality quality, double voxel) {
  // From the Pareto fronts of bench/run_accuracy.sh (docs/accuracy.md, 2026-12-12): worst
  // max abs against the voxels' converged render, over the smooth scenes, 0.046 / 0.0092 /
  // 0.00069 (draft: early termination 1 at step 1 also meets its tier, 0.040, at a kernel
  // time within the noise; runs pick either, and 0.99 keeps the saving on opaque data)
  interpolation = Interpolation::trilinear;
  quadrature = Quadrature::midpoint;
  switch (quality) {
    case Quality::draft:
      step = 1.0 * voxel;
      early_termination = kDefaultEarlyTermination;
      break;
    case Quality::interactive:
      step = 0.5 * voxel;
      early_termination = 1.0;
      break;
    case Quality::reference:
      step = 0.125 * voxel;
      early_termination = 1.0;
      break;
  }
}

void RenderSettings::validate(const std::string& where) const {
  auto fail = [&](const std::string& key, const std::string& what) {
    throw InputError(where + "." + key + ": " + what);
  };
  if (!(std::isfinite(step) && step > 0)) fail("step", "must be a finite number > 0, got " + num(step));
  if (!(std::isfinite(early_termination) && early_termination > 0 && early_termination <= 1))
    fail("early_termination", "must be in (0, 1], got " + num(early_termination));
  if (background) {
    if (!is_finite(*background) || background->x < 0 || background->y < 0 || background->z < 0)
      fail("background", "must be three finite numbers >= 0");
  }
  if (threads < 0) fail("threads", "must be >= 0 (0 = all hardware threads), got " + std::to_string(threads));
  if (!std::isfinite(iso_value)) fail("iso_value", "must be a finite number");
  if (iso_refinements < 0 || iso_refinements > 64)
    fail("iso_refinements", "must be in [0, 64], got " + std::to_string(iso_refinements));
  if (max_depth < 0 || max_depth > kMaxDepthLimit)
    fail("max_depth", "must be in [0, " + std::to_string(kMaxDepthLimit) + "], got " + std::to_string(max_depth));
  if (shadow_step && !(std::isfinite(*shadow_step) && *shadow_step > 0))
    fail("shadow_step", "must be a finite number > 0, got " + num(*shadow_step));
  if (empty_space_block != 0 &&
      (empty_space_block < 2 || empty_space_block > 64 || (empty_space_block & (empty_space_block - 1)) != 0))
    fail("empty_space_block", "must be 0 (off) or a power of two in [2, 64], got " + std::to_string(empty_space_block));
  if (transfer_table != 0 && (transfer_table < 2 || transfer_table > 65536))
    fail("transfer_table", "must be 0 (exact evaluation) or a node count in [2, 65536], got " + std::to_string(transfer_table));
  if (gradient_threshold && !(std::isfinite(*gradient_threshold) && *gradient_threshold > 0))
    fail("gradient_threshold", "must be a finite number > 0, got " + num(*gradient_threshold));
  if (clip_planes.size() > std::size_t(kMaxClipPlanes))
    fail("clip_planes", "at most " + std::to_string(kMaxClipPlanes) + " planes, got " + std::to_string(clip_planes.size()));
  for (std::size_t i = 0; i < clip_planes.size(); ++i) {
    const std::string key = "clip_planes[" + std::to_string(i) + "]";
    if (!is_finite(clip_planes[i].point)) fail(key + ".point", "must be three finite numbers");
    if (!is_finite(clip_planes[i].normal) || !(length(clip_planes[i].normal) > 0))
      fail(key + ".normal", "must be three finite numbers, not all 0");
  }
  if (crop) {
    if (!is_finite(crop->min) || !is_finite(crop->max)) fail("crop", "min and max must be three finite numbers each");
    for (int a = 0; a < 3; ++a)
      if (!(crop->min[a] < crop->max[a]))
        fail("crop", std::string("min must be below max on every axis; on ") + "xyz"[a] + " min is " + num(crop->min[a]) +
                         " and max " + num(crop->max[a]));
  }
  if (!(std::isfinite(tolerance) && tolerance >= 0))
    fail("tolerance", "must be a finite number > 0 (an RMSE bound), or 0 for off, got " + num(tolerance));
  if (level < 0 || level > kMaxLevel) fail("level", "must be an integer in [0, " + std::to_string(kMaxLevel) + "], got " + std::to_string(level));
  if (level_auto && !(std::isfinite(*level_auto) && *level_auto > 0))
    fail("level", "auto's pixels a voxel may cover must be a finite number > 0, got " + num(*level_auto));
  if (level_auto && level != 0) fail("level", "give a level or auto, not both");
  if (ambient_occlusion) {
    if (!(std::isfinite(ambient_occlusion->radius) && ambient_occlusion->radius > 0))
      fail("ambient_occlusion.radius", "must be a finite number > 0 (world units), got " + num(ambient_occlusion->radius));
    if (ambient_occlusion->directions < 1 || ambient_occlusion->directions > kMaxOcclusionDirections)
      fail("ambient_occlusion.directions", "must be in [1, " + std::to_string(kMaxOcclusionDirections) + "], got " +
                                               std::to_string(ambient_occlusion->directions));
  }
}

}  // namespace volcast
