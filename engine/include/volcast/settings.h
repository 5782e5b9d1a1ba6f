// Render settings: sampling step, interpolation, early termination, background, precision.
#pragma once

#include <optional>
#include <string>
#include <string_view>

#include "volcast/vec.h"

namespace volcast {

enum class Interpolation { nearest, trilinear };
enum class Precision { float32, float64 };
enum class RenderMode { composite, isosurface, mip, minip, average };

std::string_view to_string(Interpolation interpolation);
Interpolation parse_interpolation(std::string_view name);
std::string_view to_string(Precision precision);
Precision parse_precision(std::string_view name);
std::string_view to_string(RenderMode mode);
RenderMode parse_render_mode(std::string_view name);

constexpr int kMaxDepthLimit = 8;  // the deepest Whitted recursion (the kernel's stack bound)

constexpr double kDefaultEarlyTermination = 0.99;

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

  // Throws InputError naming the key (prefixed by `where`).
  void validate(const std::string& where = "render") const;
};

}  // namespace volcast
