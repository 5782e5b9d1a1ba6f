// Render settings: names and validation.
#include "volcast/settings.h"

#include <cmath>
#include <string>

#include "format.h"
#include "volcast/error.h"
#include "invariant.h"

namespace volcast {

std::string_view to_string(Interpolation interpolation) {
  switch (interpolation) {
    case Interpolation::nearest: return "nearest";
    case Interpolation::trilinear: return "trilinear";
    case Interpolation::catmull_rom: return "catmull-rom";
    case Interpolation::bspline: return "bspline";
  }
  VOLCAST_UNREACHABLE("an enumerator outside the enumeration");
}

Interpolation parse_interpolation(std::string_view name) {
  for (Interpolation i : {Interpolation::nearest, Interpolation::trilinear, Interpolation::catmull_rom,
                          Interpolation::bspline})
    if (name == to_string(i)) return i;
  throw InputError("unknown interpolation '" + std::string(name) +
                   "', expected one of: nearest, trilinear, catmull-rom, bspline");
}

std::string_view to_string(Precision precision) {
  return precision == Precision::float32 ? "float" : "double";
}

Precision parse_precision(std::string_view name) {
  if (name == "float") return Precision::float32;
  if (name == "double") return Precision::float64;
  throw InputError("unknown precision '" + std::string(name) + "', expected one of: float, double");
}

std::string_view to_string(RenderMode mode) {
  switch (mode) {
    case RenderMode::composite: return "composite";
    case RenderMode::isosurface: return "isosurface";
    case RenderMode::mip: return "mip";
    case RenderMode::minip: return "minip";
    case RenderMode::average: return "average";
  }
  VOLCAST_UNREACHABLE("an enumerator outside the enumeration");
}

RenderMode parse_render_mode(std::string_view name) {
  for (RenderMode m : {RenderMode::composite, RenderMode::isosurface, RenderMode::mip, RenderMode::minip,
                       RenderMode::average})
    if (name == to_string(m)) return m;
  throw InputError("unknown mode '" + std::string(name) +
                   "', expected one of: composite, isosurface, mip, minip, average");
}

std::string_view to_string(Quadrature q) {
  return q == Quadrature::midpoint ? "midpoint" : q == Quadrature::left ? "left" : "jittered";
}

Quadrature parse_quadrature(std::string_view name) {
  for (Quadrature q : {Quadrature::midpoint, Quadrature::left, Quadrature::jittered})
    if (name == to_string(q)) return q;
  throw InputError("unknown quadrature '" + std::string(name) + "', expected one of: midpoint, left, jittered");
}

std::string_view to_string(Accumulation a) { return a == Accumulation::product ? "product" : "optical-depth"; }

Accumulation parse_accumulation(std::string_view name) {
  if (name == "product") return Accumulation::product;
  if (name == "optical-depth") return Accumulation::optical_depth;
  throw InputError("unknown accumulation '" + std::string(name) + "', expected one of: product, optical-depth");
}

std::string_view to_string(KernelMath m) {
  return m == KernelMath::standard ? "default" : m == KernelMath::fast ? "fast" : "native";
}

KernelMath parse_kernel_math(std::string_view name) {
  for (KernelMath m : {KernelMath::standard, KernelMath::fast, KernelMath::native})
    if (name == to_string(m)) return m;
  throw InputError("unknown kernel_math '" + std::string(name) + "', expected one of: default, fast, native");
}

std::string_view to_string(Classification c) { return c == Classification::post ? "post" : "preintegrated"; }

Classification parse_classification(std::string_view name) {
  if (name == "post") return Classification::post;
  if (name == "preintegrated") return Classification::preintegrated;
  throw InputError("unknown classification '" + std::string(name) + "', expected one of: post, preintegrated");
}

std::string_view to_string(Storage s) { return s == Storage::native ? "native" : "half"; }

Storage parse_storage(std::string_view name) {
  if (name == "native") return Storage::native;
  if (name == "half") return Storage::half;
  throw InputError("unknown storage '" + std::string(name) + "', expected one of: native, half");
}

std::string_view to_string(Sampler s) { return s == Sampler::buffer ? "buffer" : "image"; }

Sampler parse_sampler(std::string_view name) {
  if (name == "buffer") return Sampler::buffer;
  if (name == "image") return Sampler::image;
  throw InputError("unknown sampler '" + std::string(name) + "', expected one of: buffer, image");
}

std::string_view to_string(Gradients g) {
  return g == Gradients::automatic ? "auto" : g == Gradients::on_the_fly ? "on-the-fly" : "precomputed";
}

Gradients parse_gradients(std::string_view name) {
  for (Gradients g : {Gradients::automatic, Gradients::on_the_fly, Gradients::precomputed})
    if (name == to_string(g)) return g;
  throw InputError("unknown gradients '" + std::string(name) + "', expected one of: auto, on-the-fly, precomputed");
}

std::string_view to_string(Quality q) {
  return q == Quality::draft ? "draft" : q == Quality::interactive ? "interactive" : "reference";
}

Quality parse_quality(std::string_view name) {
  for (Quality q : {Quality::draft, Quality::interactive, Quality::reference})
    if (name == to_string(q)) return q;
  throw InputError("unknown quality '" + std::string(name) + "', expected one of: draft, interactive, reference");
}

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
}

}  // namespace volcast
