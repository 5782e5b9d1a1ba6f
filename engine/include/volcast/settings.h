// Render settings: sampling step, interpolation, early termination, background, precision.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "volcast/vec.h"

namespace volcast {

enum class Interpolation { nearest, trilinear, catmull_rom, bspline };
enum class Precision { float32, float64 };
enum class RenderMode { composite, isosurface, mip, minip, average };
enum class Quadrature { midpoint, left, jittered };
enum class Accumulation { product, optical_depth };
enum class KernelMath { standard, fast, native };
enum class Classification { post, preintegrated, pre, pre_weighted };
enum class Storage { native, half };
enum class Sampler { buffer, image };
enum class Gradients { automatic, on_the_fly, precomputed };

std::string_view to_string(Interpolation interpolation);
Interpolation parse_interpolation(std::string_view name);
std::string_view to_string(Precision precision);
Precision parse_precision(std::string_view name);
std::string_view to_string(RenderMode mode);
RenderMode parse_render_mode(std::string_view name);
std::string_view to_string(Quadrature q);         // "midpoint", "left", "jittered"
Quadrature parse_quadrature(std::string_view name);
std::string_view to_string(Accumulation a);       // "product", "optical-depth"
Accumulation parse_accumulation(std::string_view name);
std::string_view to_string(KernelMath m);         // "default", "fast", "native"
KernelMath parse_kernel_math(std::string_view name);
std::string_view to_string(Classification c);     // "post", "preintegrated", "pre", "pre-weighted"
Classification parse_classification(std::string_view name);
std::string_view to_string(Storage s);            // "native", "half"
Storage parse_storage(std::string_view name);
std::string_view to_string(Sampler s);            // "buffer", "image"
Sampler parse_sampler(std::string_view name);
std::string_view to_string(Gradients g);          // "auto", "on-the-fly", "precomputed"
Gradients parse_gradients(std::string_view name);

constexpr int kMaxDepthLimit = 8;  // the deepest Whitted recursion (the kernel's stack bound)

constexpr double kDefaultEarlyTermination = 0.99;
constexpr std::uint64_t kMaxPrecomputedGradientBytes = std::uint64_t(1) << 30;  // gradients auto: 1 GiB

// Quality presets, measured by bench/bench_accuracy (docs/accuracy.md): the cheapest
// configuration whose worst max abs error over the smooth benchmark scenes meets a tier.
enum class Quality { draft, interactive, reference };
std::string_view to_string(Quality q);
Quality parse_quality(std::string_view name);

// Local ambient occlusion (docs/model.md section 7): the ambient term's occlusion
// coefficient f, the mean transmittance over `directions` fixed directions of the
// neighbourhood of radius `radius` (world units)
struct AmbientOcclusion {
  double radius = 1;
  int directions = 16;
};
constexpr int kMaxOcclusionDirections = 256;

// Clipping (docs/model.md section 3): half-spaces that keep the side the normal points to,
// and a world-space crop box that keeps its inside (or, inverted, cuts it away)
struct ClipPlane {
  Vec3d point{0, 0, 0};
  Vec3d normal{0, 0, 1};
};
struct CropBox {
  Vec3d min{0, 0, 0}, max{1, 1, 1};
  bool invert = false;
};
constexpr int kMaxClipPlanes = 8;
constexpr int kMaxLevel = 64;  // render.level: a pyramid has at most this many levels past the first

struct RenderSettings {
  double step = 1.0;  // world units along the ray, > 0
  Interpolation interpolation = Interpolation::trilinear;
  double early_termination = kDefaultEarlyTermination;  // in (0, 1]; 1 = exact integral
  std::optional<Vec3d> background;  // composited under the volume when set
  Precision precision = Precision::float64;  // arithmetic of the scalar renderer
  int threads = 0;  // scalar renderer worker threads; 0 = all hardware threads

  RenderMode mode = RenderMode::composite;
  double iso_value = 0;        // isosurface mode
  int iso_refinements = 8;     // bisections of the bracket before the final interpolation
  int max_depth = 3;           // Whitted recursion depth, [0, kMaxDepthLimit]
  bool shadows = false;
  std::optional<double> shadow_step;         // default: step
  std::optional<bool> shading;               // default: on when the scene has lights
  std::optional<double> gradient_threshold;  // default: from the volume (docs/model.md 7)
  std::optional<AmbientOcclusion> ambient_occlusion;  // absent: f = 1 (docs/model.md 7)
  std::vector<ClipPlane> clip_planes;  // at most kMaxClipPlanes (docs/model.md 3)
  std::optional<CropBox> crop;

  // Accuracy knobs (docs/model.md sections 4, 6 and 10)
  Quadrature quadrature = Quadrature::midpoint;
  std::uint32_t seed = 0;  // jittered quadrature
  int passes = 0;          // jittered passes averaged with the frame (render_passes; volcast view's refinement)
  Accumulation accumulation = Accumulation::product;
  KernelMath kernel_math = KernelMath::standard;  // OpenCL only
  Classification classification = Classification::post;
  Storage storage = Storage::native;  // the voxels the renderers sample: own type or half floats
  Sampler sampler = Sampler::buffer;  // OpenCL only: software interpolation or a 3D image

  // Empty-space skipping (OpenCL, composite mode with post-classification): the side in
  // voxels of the blocks whose transparency is decided per transfer function; a power of
  // two in [2, 64], or 0 for off. Exact: the image does not change (docs/model.md 6).
  int empty_space_block = 4;

  // Tabulated classification (docs/model.md 5(d); composite mode, post-classification,
  // control points): full steps read the transfer function's premultiplied colour and
  // full-step opacity from a table of this many nodes over the sample range, linearly
  // interpolated; 0 evaluates the control points and the opacity correction per sample
  // (exact). In [2, 65536] or 0.
  int transfer_table = 4096;

  // The shading gradient of the trilinear field (docs/model.md 7): central differences one
  // voxel apart sampled on the fly (6 trilinear samples), or precomputed per voxel (half
  // floats, 8 bytes a voxel) and interpolated (1 trilinear fetch); auto precomputes for
  // shaded composites when they take at most kMaxPrecomputedGradientBytes.
  Gradients gradients = Gradients::automatic;

  // The most bytes the volume may take on an OpenCL device (its voxels as sampled, and the
  // precomputed gradients where used); a volume beyond it, or beyond the device's largest
  // allocation, is rendered brick by brick (docs/model.md 15). 0: the device's limits only.
  std::uint64_t max_device_bytes = 0;

  // OpenCL: the most bytes the host brick cache of a volume streamed from its file may hold
  // (docs/model.md 15.1: a volume file larger than the memory budget); 0: a quarter of the
  // memory budget, at most half of what the budget leaves beside the frame. Bricks are sized so
  // what one brick takes (its read, host and device copies) fits it.
  std::uint64_t cache_bytes = 0;

  // An RMSE bound against the converged integral (docs/model.md 18.1): finite, > 0, or 0 for
  // off. The renderers ignore it; choose_settings_for_tolerance (volcast/tolerance.h) and
  // `volcast render` choose the step, early termination and transfer table to meet it.
  double tolerance = 0;

  // Which level of a multiscale volume (an OME-Zarr store's pyramid) the scene renders
  // (docs/model.md 15.2): `level` (0: full resolution), or with `level_auto` set the coarsest
  // level whose voxel projects to at most `*level_auto` pixels (render.level "auto": 1). The
  // renderers ignore it: the scene reads the level (volcast/levels.h).
  int level = 0;
  std::optional<double> level_auto;

  // Throws InputError naming the key (prefixed by `where`).
  void validate(const std::string& where = "render") const;

  // Sets step (in units of `voxel`, the finest spacing), interpolation, early termination
  // and quadrature to the preset: draft = step 1 voxel, trilinear, early termination 0.99;
  // interactive = step 0.5 voxel, no early termination; reference = step 0.125 voxel, no
  // early termination; all midpoint quadrature.
  void apply_quality(Quality quality, double voxel);
};

}  // namespace volcast
