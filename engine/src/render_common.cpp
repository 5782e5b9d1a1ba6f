// Scene checks and image metadata shared by the backends.
#include "render_common.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <string>
#include <utility>
#include <vector>

#include "format.h"
#include "gradient_volume.h"
#include "volume_range.h"
#include "volcast/error.h"
#include "volcast/version.h"

namespace volcast {

namespace {

constexpr double kPi = 3.14159265358979323846;

// The largest value the Beckmann D of model 7 takes over all half vectors:
// D = exp(-tan^2 / m^2) / (m^2 cos^4); with t = tan^2 it is exp(-t / m^2) (1 + t)^2 / m^2,
// largest at t = 0 (1 / m^2) when m^2 <= 1/2, else at t = 2 m^2 - 1 (4 m^2 exp(1 / m^2 - 2))
double beckmann_max(double m) {
  const double m2 = m * m;
  return m2 <= 0.5 ? 1 / m2 : 4 * m2 * std::exp(1 / m2 - 2);
}

// Throws InputError when a pixel could overflow the renderer's arithmetic: a bound of every
// colour the model can produce, derived term by term from docs/model.md (classification,
// sections 7-9), must stay below `limit`, and so must each factor of it
void check_value_bounds(const Scene& scene, bool float_arithmetic) {
  // The image is float on every renderer (and so is the arithmetic of the OpenCL kernel and
  // the float oracle): 1e30 leaves room below float's 3.4e38 for the products of the terms
  const double limit = 1e30;
  auto refuse = [&](const std::string& key, const std::string& what, double bound) {
    throw InputError(key + ": " + what + " could reach " + num(bound) + ", beyond the " + num(limit) +
                     " that float images (and float arithmetic) keep finite with room for products; scale the "
                     "values down");
  };
  // Values: float arithmetic divides by the spans between control points and over the value
  // range, and the average mode integrates value x length; each must stay below FLT_MAX
  const double flt_max = double(std::numeric_limits<float>::max());
  auto refuse_value = [&](const std::string& key, const std::string& what, double bound) {
    throw InputError(key + ": " + what + " is " + num(bound) + ", beyond float's largest value " + num(flt_max) +
                     ", which float renderers (OpenCL, precision float) compute with; rescale the volume (or use "
                     "the scalar renderer in double)");
  };
  const TransferFunction& t = scene.transfer;
  // The classification's largest colour component, and where it comes from
  double colour = 0;
  std::string colour_key = "transfer";
  auto see = [&](const Rgba& c, const std::string& key) {
    const double m = std::max({c.r, c.g, c.b});
    if (m > colour) colour = m, colour_key = key;
  };
  if (t.kind() == TransferFunction::Kind::points) {
    for (std::size_t i = 0; i < t.points().size(); ++i) see(t.points()[i].rgba, "transfer.points[" + std::to_string(i) + "]");
    // Interpolation divides by the spans between points; the table by the sample range
    for (std::size_t i = 1; i < t.points().size() && float_arithmetic; ++i) {
      const double span = t.points()[i].value - t.points()[i - 1].value;
      if (span > flt_max) refuse_value("transfer.points[" + std::to_string(i) + "]", "the span from the previous point", span);
    }
  } else if (t.kind() == TransferFunction::Kind::boxes) {
    for (std::size_t i = 0; i < t.boxes().size(); ++i) see(t.boxes()[i].rgba, "transfer.boxes[" + std::to_string(i) + "]");
  } else {
    for (const auto& entry : t.labels()) see(entry.second, "transfer.labels." + std::to_string(entry.first));
  }
  if (colour > limit) refuse(colour_key, "the colour", colour);
  if (float_arithmetic) {
    const auto [lo, hi] = remembered_range(*scene.volume);
    if (hi - lo > flt_max) refuse_value("volume", "the value range (max - min)", hi - lo);
    const Vec3d extent = scene.volume->box_hi() - scene.volume->box_lo();
    const double integral = std::max(std::abs(lo), std::abs(hi)) * std::hypot(extent.x, extent.y, extent.z);
    if (scene.render.mode == RenderMode::average && integral > flt_max)
      refuse_value("render.mode", "average integrates value x length along a ray: its bound max|value| x diagonal",
                   integral);
  }
  if (scene.render.background) {
    const Vec3d& b = *scene.render.background;
    if (std::max({b.x, b.y, b.z}) > limit) refuse("render.background", "the background", std::max({b.x, b.y, b.z}));
  }
  if (!scene.shading_enabled() && scene.render.mode != RenderMode::isosurface) return;
  // Shaded: ka Ia c + sum_i S_i I_i falloff_i (kd c (N.L) + spec), spec <= ks F D G / (pi 1e-4)
  // with F, G <= 1 (Cook-Torrance) or ks (Blinn-Phong); falloff 1 / d^2 with d at least the
  // light's distance to the box (a light inside the box is left to the final guard)
  const Material& m = scene.material;
  const double spec = m.model == SpecularModel::cook_torrance ? m.ks * beckmann_max(m.roughness) / (kPi * 1e-4) : m.ks;
  if (spec > limit) refuse("material.roughness", "the specular term ks D / (pi 1e-4)", spec);
  double total = m.ka * std::max({scene.ambient.x, scene.ambient.y, scene.ambient.z}) * colour;
  if (total > limit) refuse("ambient", "ka x ambient x colour", total);
  for (std::size_t i = 0; i < scene.lights.size(); ++i) {
    const Light& l = scene.lights[i];
    double falloff = 1;
    if (l.type == Light::Type::point) {
      Vec3d gap;
      for (int a = 0; a < 3; ++a)
        gap[a] = std::max({scene.volume->box_lo()[a] - l.position[a], 0.0, l.position[a] - scene.volume->box_hi()[a]});
      const double d = std::hypot(gap.x, gap.y, gap.z);
      falloff = d > 0 ? 1 / (d * d) : 1;
    }
    const double intensity = std::max({l.intensity.x, l.intensity.y, l.intensity.z}) * falloff;
    const double term = intensity * (m.kd * colour + spec);
    const std::string key = "lights[" + std::to_string(i) + "].intensity";
    if (intensity > limit) refuse(key, "the intensity at the volume", intensity);
    if (term > limit) refuse(key, "the light's term I (kd c + spec)", term);
    total += term;
  }
  // Whitted isosurfaces add ks and kt times the traced colours, max_depth times over
  if (scene.render.mode == RenderMode::isosurface) {
    const double gain = m.ks + m.kt;
    double sum = 1, power = 1;
    for (int d = 0; d < scene.render.max_depth; ++d) sum += (power *= gain);
    total *= sum;
  }
  if (total > limit) refuse(scene.lights.empty() ? "ambient" : "lights", "a shaded colour", total);
}

// Several volumes (model 14): how many, and each one's voxels and transfer function (what they
// combine with is the compatibility table's); InputError naming the key
void check_volumes(const Scene& scene) {
  auto refuse = [](const std::string& key, const std::string& why) {
    throw InputError(key + ": " + why + " (several volumes, docs/model.md section 14)");
  };
  if (scene.more_volumes.size() + 1 > kMaxVolumes)
    refuse("volumes", "at most " + std::to_string(kMaxVolumes) + " volumes are supported");
  for (std::size_t i = 0; i < scene.more_volumes.size(); ++i) {
    const SceneVolume& v = scene.more_volumes[i];
    const std::string at = "volumes[" + std::to_string(i + 1) + "]";
    if (!v.volume) refuse(at + ".volume", "the volume is null");
    if (v.transfer.kind() == TransferFunction::Kind::points && v.transfer.points().empty())
      refuse(at + ".transfer", "at least one control point is needed");
    if (v.transfer.kind() == TransferFunction::Kind::labels && !is_integer(v.volume->type()))
      refuse(at + ".transfer.labels", "a label map needs an integer volume (uint8, uint16, int16), the volume is " +
                                          std::string(to_string(v.volume->type())));
    for (int a = 0; a < 3; ++a)
      if (v.volume->dims()[std::size_t(a)] < 2)
        refuse(at + ".volume.dims[" + std::to_string(a) + "]", "a volume needs at least 2 voxels on every axis");
  }
}

// Transfer functions by label (model 5(g)): integer labels on the volume's grid
void check_by_label(const Scene& scene) {
  if (!scene.by_label->labels) throw InputError("label_volume: the label volume is null");
  const Volume& l = *scene.by_label->labels;
  const Volume& v = *scene.volume;
  if (!is_integer(l.type()))
    throw InputError("label_volume: expected integer labels (uint8, uint16, int16), got " + std::string(to_string(l.type())));
  if (l.dims() != v.dims() || l.spacing() != v.spacing() || l.origin() != v.origin())
    throw InputError("label_volume: its grid (dims, spacing, origin) is not the volume's; the labels must lie on the "
                     "volume's grid");
  if (scene.by_label->functions.size() > kMaxLabelFunctions)
    throw InputError("transfer.by_label: at most " + std::to_string(kMaxLabelFunctions) + " labels are supported");
  // A label's label map (model 5(g)) colours the intensity's exact integers
  for (const auto& [label, f] : scene.by_label->functions)
    if (f.kind() == TransferFunction::Kind::labels && !is_integer(v.type()))
      throw InputError("transfer.by_label." + std::to_string(label) + ".labels: a label map needs an integer volume, the "
                       "volume is " + std::string(to_string(v.type())));
}

}  // namespace

void check_renderable_as_given(const Scene& scene, bool float_arithmetic);

void check_renderable(const Scene& scene, bool float_arithmetic) {
  try {
    check_renderable_as_given(scene, float_arithmetic);
  } catch (const InputError& e) {
    // An error about a value the scene never wrote says that it is volcast's default
    const std::string m = e.what();
    for (const std::string& key : scene.defaulted)
      if (m.rfind(key, 0) == 0 && m.size() > key.size() && (m[key.size()] == '.' || m[key.size()] == '[' || m[key.size()] == ':'))
        throw InputError(m + " (the scene does not set '" + key + "': this is volcast's default for the volume; set '" +
                         key + "' in the scene)");
    throw;
  }
}

namespace {

// What float renderers (OpenCL, precision float) compute with: control-point values and
// box bounds float holds as they are, axes float voxel coordinates address exactly, and
// lengths with room for their reciprocals and squares; InputError naming the key
void check_float_range(const Scene& scene) {
  const Volume& v = *scene.volume;
  // Control-point values float holds as they are: not beyond its range, and not so small a
  // device may flush them to 0 (the kernel would classify another transfer function)
  for (std::size_t i = 0; i < scene.transfer.boxes().size(); ++i) {
    const TransferBox& b = scene.transfer.boxes()[i];
    for (double x : {b.value_lo, b.value_hi, b.gradient_lo})
      if (std::abs(x) > double(std::numeric_limits<float>::max()))
        throw InputError("transfer.boxes[" + std::to_string(i) + "]: the bound " + num(x) +
                         " is beyond float's range (3.4e38), which float renderers compute with");
  }
  auto float_points = [](const TransferFunction& t, const std::string& key) {
    for (std::size_t i = 0; i < t.points().size(); ++i) {
      const double x = t.points()[i].value, m = std::abs(x);
      if (m != 0 && (m < double(std::numeric_limits<float>::min()) || m > double(std::numeric_limits<float>::max())))
        throw InputError(key + ".points[" + std::to_string(i) + "]: the value " + num(x) +
                         " is outside float's normal range (1.2e-38 to 3.4e38), which float renderers (OpenCL, "
                         "precision float) compute with");
    }
  };
  if (scene.transfer.kind() == TransferFunction::Kind::points && !scene.by_label) float_points(scene.transfer, "transfer");
  if (scene.by_label)
    for (const auto& [label, f] : scene.by_label->functions) float_points(f, "transfer.by_label." + std::to_string(label));
  for (int a = 0; a < 3; ++a)
    if (v.dims()[std::size_t(a)] > (std::uint64_t(1) << 24))
      throw InputError("volume.dims[" + std::to_string(a) + "]: " + std::to_string(v.dims()[std::size_t(a)]) +
                       " voxels exceed the 2^24 = 16777216 per axis that float voxel coordinates address exactly");
  // Lengths float holds with room for their reciprocals and squares
  auto in_float_range = [](const char* key, double x) {
    const double m = std::abs(x);
    if (m != 0 && (m < 1e-30 || m > 1e30))
      throw InputError(std::string(key) + ": " + num(x) +
                       " is outside [1e-30, 1e30], the range float renderers (OpenCL, precision float) compute with");
  };
  for (int a = 0; a < 3; ++a) {
    in_float_range("volume.spacing", v.spacing()[a]);
    in_float_range("volume box", v.box_hi()[a] - v.box_lo()[a]);
    in_float_range("camera.eye", scene.camera.eye[a] - v.box_centre()[a]);
  }
  // Positions relative to the box centre (the renderers' frame), and the lights
  const Vec3d b = v.box_centre();
  for (int a = 0; a < 3; ++a) in_float_range("camera.center", scene.camera.center[a] - b[a]);
  for (std::size_t i = 0; i < scene.lights.size(); ++i)
    for (int a = 0; a < 3; ++a) {
      in_float_range(("lights[" + std::to_string(i) + "].position").c_str(), scene.lights[i].position[a] - b[a]);
      in_float_range(("lights[" + std::to_string(i) + "].intensity").c_str(), scene.lights[i].intensity[a]);
    }
  in_float_range("render.step", scene.render.step);
  in_float_range("render.shadow_step", scene.shadow_step());
  in_float_range("transfer.opacity_unit_distance", scene.transfer.opacity_unit_distance());
  if (scene.camera.projection == Projection::orthographic) in_float_range("camera.view_height", scene.camera.view_height);
}

}  // namespace

void check_renderable_as_given(const Scene& scene, bool float_arithmetic) {
  if (!scene.volume) throw InputError("scene has no volume");
  scene.validate();
  const Volume& v = *scene.volume;
  // The box spans the voxel centres (model 1): one voxel along an axis gives it no thickness,
  // so no ray would have a segment in it and the image would be empty
  for (int a = 0; a < 3; ++a)
    if (v.dims()[std::size_t(a)] < 2)
      throw InputError("volume.dims[" + std::to_string(a) + "]: the volume has one voxel along " + std::string(1, "xyz"[a]) +
                       " (" + std::to_string(v.dims()[0]) + " x " + std::to_string(v.dims()[1]) + " x " +
                       std::to_string(v.dims()[2]) + "); its box, from the first to the last voxel centre, has no "
                       "thickness there, so there is nothing to render (docs/model.md section 1): a single slice is "
                       "an image; volcast renders volumes of at least 2 voxels on every axis");
  if (scene.transfer.kind() == TransferFunction::Kind::labels && !is_integer(v.type()))
    throw InputError("transfer.labels: a label map needs an integer volume, the volume is float32");
  if (scene.transfer.kind() == TransferFunction::Kind::points && scene.transfer.points().empty())
    throw InputError("transfer.points: at least one control point is needed");
  if (scene.by_label) check_by_label(scene);
  if (!scene.more_volumes.empty()) check_volumes(scene);
  // Segments per ray: the longest chord is the box diagonal
  const Vec3d extent = v.box_hi() - v.box_lo();
  const double diagonal = std::hypot(extent.x, extent.y, extent.z);
  const double limit = kMaxSegmentsPerRay;
  const char* why = " segments; volcast renders at most 2^24 = 16777216 per ray (float renderers place no more "
                    "exactly, and the double oracle would take hours): use a larger step";
  for (auto [key, step] : {std::pair<const char*, double>{"render.step", scene.render.step},
                           {"render.shadow_step", scene.shadow_step()}})
    if (diagonal / step > limit)
      throw InputError(std::string(key) + ": " + num(step) + " is too small for this volume: a ray could take " +
                       num(diagonal / step) + why);
  check_value_bounds(scene, float_arithmetic);
  // Each label's function as the scene's (model 5(g)), named by its label
  if (scene.by_label)
    for (const auto& [label, f] : scene.by_label->functions) {
      Scene one = scene;
      one.by_label = nullptr;
      one.transfer = f;
      try {
        check_value_bounds(one, float_arithmetic);
      } catch (const InputError& e) {
        const std::string m = e.what();
        if (m.rfind("transfer", 0) != 0) throw;
        throw InputError("transfer.by_label." + std::to_string(label) + m.substr(std::string("transfer").size()));
      }
    }
  // Each further volume as a scene of its own (model 14), named by its entry
  for (std::size_t i = 0; i < scene.more_volumes.size(); ++i) {
    Scene one = scene;
    one.more_volumes.clear();
    one.volume = scene.more_volumes[i].volume;
    one.transfer = scene.more_volumes[i].transfer;
    try {
      check_value_bounds(one, float_arithmetic);
    } catch (const InputError& e) {
      throw InputError("volumes[" + std::to_string(i + 1) + "]: " + e.what());
    }
  }
  if (float_arithmetic) check_float_range(scene);
}

void refuse_brick_scene(const Scene& scene) {
  if (scene.brick_of)
    throw InputError("the scene holds one brick of a larger volume (a data-parallel frame's, docs/scaling.md): only "
                     "the ranks of that frame render it, together");
}

void refuse_streamed_scene(const Scene& scene, const std::string& what) {
  if (!scene.streamed) return;
  const StreamedVolume& s = *scene.streamed;
  throw InputError("volume: the volume file '" + s.path + "' needs " + std::to_string(s.bytes) +
                   " bytes, more than the memory budget of " + std::to_string(s.budget) +
                   " bytes, so it stays in its file and only the OpenCL renderer streams it brick by brick (docs/model.md "
                   "section 15.1); " + what + " reads the volume whole: render with --backend opencl, or raise the "
                   "memory budget (more memory, or VOLCAST_MAX_MEMORY_BYTES)");
}

void check_finite_image(const Image& image, const std::string& renderer) {
  const std::vector<float>& rgba = image.rgba();
  const std::vector<float>& depth = image.depth();
  // A branch-free pass first (it vectorises: an exponent of all ones is infinity or NaN, and
  // NaN is the only depth that fails); the count and the first place only when one is found
  auto exponent_all_ones = [](const std::vector<float>& v, bool nan_only) {
    std::uint32_t any = 0;
    for (float x : v) {
      std::uint32_t bits;
      std::memcpy(&bits, &x, sizeof bits);
      any |= std::uint32_t((bits & 0x7f800000u) == 0x7f800000u && (!nan_only || (bits & 0x007fffffu) != 0));
    }
    return any != 0;
  };
  if (!exponent_all_ones(rgba, false) && !exponent_all_ones(depth, true)) return;
  std::uint64_t bad = 0;
  std::size_t first = 0;
  std::string first_what;
  for (std::size_t i = 0; i < rgba.size(); ++i)
    if (!std::isfinite(rgba[i]) && bad++ == 0) {
      first = i / 4;
      first_what = std::string(1, "RGBA"[i % 4]) + " = " + num(double(rgba[i]));
    }
  for (std::size_t i = 0; i < depth.size(); ++i)
    if (std::isnan(depth[i]) && bad++ == 0) {
      first = i;
      first_what = "Z = nan";
    }
  if (bad == 0) return;
  const std::size_t w = std::size_t(std::max(image.width(), 1));
  throw RuntimeError("the " + renderer + " renderer produced " + std::to_string(bad) +
                     " non-finite values (NaN or infinity); the first at pixel (" + std::to_string(first % w) + ", " +
                     std::to_string(first / w) + "), " + first_what +
                     ". Nothing was written: the scene holds values beyond what this renderer's arithmetic holds "
                     "that validation did not refuse; please report it with the scene");
}

void fill_metadata(Image& image, const Scene& scene, const RenderStats& stats, const std::string& renderer) {
  ImageMetadata& m = image.metadata;
  m.strings["renderer"] = renderer;
  m.strings["version"] = VOLCAST_VERSION;
  m.strings["device"] = stats.device;
  m.strings["interpolation"] = std::string(to_string(scene.render.interpolation));
  m.strings["projection"] = std::string(to_string(scene.camera.projection));
  m.strings["scene"] = scene.source;
  m.numbers["step"] = scene.render.step;
  m.numbers["early_termination"] = scene.render.early_termination;
  m.numbers["width"] = scene.camera.width;
  m.numbers["height"] = scene.camera.height;
  m.numbers["render_time_s"] = stats.seconds;
  m.numbers["samples"] = double(stats.samples);
  if ((scene.levels && scene.levels->grids.size() > 1) || scene.render.level || scene.render.level_auto)
    m.strings["level"] = describe_level(scene);
  if (!stats.build_options.empty()) {
    m.strings["build_options"] = stats.build_options;
    m.numbers["kernel_time_s"] = stats.kernel_seconds;
    m.numbers["build_time_s"] = stats.build_seconds;
    m.strings["precision"] = "float";
    if (!stats.bricks.empty()) m.strings["bricks"] = stats.bricks;
  } else {
    m.strings["precision"] = std::string(to_string(scene.render.precision));
  }
}

}  // namespace volcast
