// Scene files: JSON parsing with key paths in every error, and the defaults (the volume
// section is scene_volume.cpp, the transfer section scene_transfer.cpp, several volumes and the
// label volume scene_sources.cpp, reading files
// scene_files.cpp, the state as JSON scene_state.cpp, raw files io/raw_file.cpp).
#include "volcast/scene.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <fstream>
#include <initializer_list>
#include <iostream>
#include <limits>
#include <map>
#include <optional>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <sys/stat.h>
#include <vector>

#include "format.h"
#include "invariant.h"
#include "label_slots.h"
#include "io/volume_io.h"
#include "volume_range.h"
#include "json_read.h"
#include "volcast/compatibility.h"
#include "scene_parse.h"
#include "scene_volume.h"
#include "scene_stream.h"
#include "settings_table.h"
#include "volcast/defaults.h"
#include "volcast/error.h"
#include "volcast/views.h"

namespace volcast {

using nlohmann::json;
using namespace json_read;

namespace {

}  // namespace

// The settings of `r` over `base` (a scene's current settings), or over the defaults
RenderSettings parse_render(const json& r, const Where& at, const Volume& volume, const RenderSettings* base) {
  require_object(r, at);
  check_keys(r, at, render_key_names());
  RenderSettings s;
  const Vec3d sp = volume.spacing();
  s.step = std::min({sp.x, sp.y, sp.z});
  if (base) s = *base;
  for (const RenderKey& k : render_keys())
    if (r.contains(k.key)) k.read(s, r[k.key], at / k.key);
  if (!r.contains("iso_value") && s.mode == RenderMode::isosurface && !(base && base->mode == RenderMode::isosurface))
    (at / "iso_value").fail("is required in isosurface mode");
  s.validate(at.prefix());
  return s;
}

Camera default_camera(const Volume& volume) {
  const Vec3d lo = volume.box_lo(), hi = volume.box_hi();
  const Vec3d extent = hi - lo;
  Camera cam;
  cam.center = 0.5 * (lo + hi);
  // The bounding sphere (hypot: no overflow), whatever the box's size: the floor is relative
  // to the centre's magnitude, where the eye would round onto the centre (an absolute 1e-6
  // framed boxes under 2e-6 world units as a speck), and DBL_MIN only against a zero radius
  const double magnitude = std::max({std::abs(cam.center.x), std::abs(cam.center.y), std::abs(cam.center.z)});
  const double radius = std::max({0.5 * std::hypot(extent.x, extent.y, extent.z), 1e-12 * magnitude,
                                  std::numeric_limits<double>::min()});
  cam.up = {0, 0, 1};
  cam.projection = Projection::perspective;
  cam.fov_y = 30.0;
  // Distance at which the bounding sphere just fits the vertical field of view
  const double distance = radius / std::sin(cam.fov_y * 3.14159265358979323846 / 360.0);
  cam.eye = cam.center + distance * normalize(Vec3d(1.0, 0.75, 0.6));
  cam.view_height = 2 * radius;
  cam.width = cam.height = 512;
  return cam;
}

void Scene::validate() const {
  camera.validate();
  render.validate();
  validate_lights(lights);
  material.validate();
  if (!is_finite(ambient) || ambient.x < 0 || ambient.y < 0 || ambient.z < 0)
    throw InputError("ambient: must be finite and >= 0");
  check_combinations(*this);
  if (host) host->validate(camera.width, camera.height);
  if (render.passes > 0) {  // (the passes are jittered frames of the same scene: each must be one it takes)
    Scene pass = *this;
    pass.render.passes = 0;
    pass.render.quadrature = Quadrature::jittered;
    try {
      pass.validate();
    } catch (const InputError& e) {
      throw InputError("render.passes: " + std::to_string(render.passes) +
                       " jittered passes (render.quadrature jittered) of this scene: " + e.what());
    }
  }
}

void HostLayer::validate(int width, int height, const std::string& where) const {
  const std::size_t pixels = std::size_t(width) * std::size_t(height);
  auto at = [&](std::size_t i) {
    return " at pixel (" + std::to_string(i % std::size_t(width)) + ", " + std::to_string(i / std::size_t(width)) + ")";
  };
  if (depth.size() != pixels)
    throw InputError(where + ": the depth has " + std::to_string(depth.size()) + " values; the image of " +
                     std::to_string(width) + " x " + std::to_string(height) + " pixels needs " + std::to_string(pixels));
  if (!rgba.empty() && rgba.size() != 4 * pixels)
    throw InputError(where + ": the colour has " + std::to_string(rgba.size()) + " values; the image needs 4 x " +
                     std::to_string(pixels) + " = " + std::to_string(4 * pixels) + " (RGBA a pixel), or none");
  for (std::size_t i = 0; i < pixels; ++i)
    if (!(depth[i] >= 0))
      throw InputError(where + ": depth " + std::to_string(depth[i]) + at(i) +
                       "; expected t >= 0 along the primary ray (+inf where the host drew nothing), in world units "
                       "as volcast's Z (docs/model.md section 10), not a normalised depth-buffer value");
  for (std::size_t i = 0; i < rgba.size(); ++i) {
    const float c = rgba[i];
    const bool alpha = i % 4 == 3;
    if (!std::isfinite(c) || (alpha && !(c >= 0 && c <= 1)))
      throw InputError(where + ": colour " + std::string(1, "RGBA"[i % 4]) + " = " + std::to_string(c) + at(i / 4) +
                       (alpha ? "; expected an alpha in [0, 1]" : "; expected a finite premultiplied colour"));
  }
}

double Scene::gradient_threshold() const {
  // (a streamed volume's stand-in has its range, not its spacing: model 15.1)
  if (streamed && !render.gradient_threshold) return default_gradient_threshold(streamed->value_range, streamed->grid.spacing);
  return volume_gradient_threshold(*this, *volume);
}

double volume_gradient_threshold(const Scene& scene, const Volume& volume) {
  if (scene.render.gradient_threshold) return *scene.render.gradient_threshold;
  return default_gradient_threshold(remembered_range(volume), volume.spacing());
}

double default_gradient_threshold(std::pair<double, double> range, const Vec3d& sp) {
  const double r = range.second - range.first;
  return r > 0 ? 0.01 * r / std::min({sp.x, sp.y, sp.z}) : 1.0;
}


// The volume's file or directory ("" for a generator or host memory): what it says of itself
std::string file_of(const ParsedVolume& v) {
  struct stat st {};
  return !v.paper && ::stat(v.source.c_str(), &st) == 0 ? v.source : "";
}

namespace {

ParsedVolume in_memory(std::shared_ptr<const Volume> volume, const char* source, bool paper) {
  ParsedVolume p;
  p.volume = std::move(volume);
  p.source = source;
  p.paper = paper;
  return p;
}

// The render keys `root` gives, added to Scene::given once each
void note_given_render(const json& root, Scene& scene) {
  if (!root.contains("render") || !root["render"].is_object()) return;
  for (const auto& item : root["render"].items()) {
    const std::string key = "render." + item.key();
    if (std::find(scene.given.begin(), scene.given.end(), key) == scene.given.end()) scene.given.push_back(key);
  }
}

}  // namespace

Scene parse_scene_with(const std::string& text, const std::string& name, const std::string& base_dir,
                       std::shared_ptr<const Volume> given) {
  io::InputRecorder recorder;
  const json root = parse_text(text, name);
  const Where top{name, ""};
  require_object(root, top);
  check_keys(root, top, {"volume", "volumes", "label_volume", "transfer", "camera", "render", "lights", "ambient", "material"});

  Scene scene;
  scene.source = name;
  for (const char* key : {"volume", "volumes"})
    if (given && root.contains(key)) (top / key).fail("is not allowed here: the volume is given by the caller");
  const bool step_given = root.contains("render") && root["render"].contains("step");
  if (root.contains("volumes")) {
    double finest = 0;
    std::vector<std::string> steps;
    const Volume box = parse_volumes(root, top, base_dir, scene, finest, steps);
    parse_view(root, top, box, *scene.volume, scene);
    if (!step_given) scene.render.step = finest;
    scene.inputs = recorder.files;
    // (the first volume's series: every step's file is an input no output may overwrite)
    for (const std::string& f : steps)
      if (std::find(scene.inputs.begin(), scene.inputs.end(), f) == scene.inputs.end()) scene.inputs.push_back(f);
    if (!root.contains("camera")) scene.defaulted.push_back("camera");
    if (!step_given) scene.defaulted.push_back("render.step");
    note_given_render(root, scene);
    LevelPlan plan = one_level("a scene of several volumes gives each its level (volumes[i].level, an OME-Zarr store's)");
    finish_levels(plan, scene);
    return scene;
  }
  // The volume section at the level render.level reads first (model 15.2); a volume file
  // larger than the memory budget stays in its file (model 15.1)
  LevelPlan plan = given                     ? one_level("the volume is the host's (one level)")
                   : root.contains("volume") ? plan_levels(root, top, base_dir)
                                             : one_level("");
  ParsedVolume v = given                     ? in_memory(std::move(given), "host memory", false)
                   : root.contains("volume") ? read_volume_section(root, plan.section, top, base_dir, scene)
                                             : in_memory(std::make_shared<const Volume>(generate(GeneratorParams{})), "paper", true);
  scene.volume = v.volume;
  scene.volume_source = v.source;
  scene.series = v.series;
  scene.time = v.time;
  parse_label_volume(root, top, base_dir, scene);
  std::string preset;
  if (!scene.by_label)
    scene.transfer = root.contains("transfer") ? parse_transfer(root["transfer"], top / "transfer", *scene.volume)
                     : v.paper                 ? paper_transfer_function()
                                               : default_transfer_for(*scene.volume, file_of(v), &scene.notes.emplace_back(), &preset);
  if (!scene.by_label && root.contains("transfer") && root["transfer"].is_object() && root["transfer"].contains("preset"))
    preset = root["transfer"]["preset"].get<std::string>();
  if (!preset.empty()) scene.transfer_preset = Scene::PresetOrigin{preset, scene.transfer};
  parse_view(root, top, *scene.volume, *scene.volume, scene, !v.paper);
  if (scene.streamed && !step_given) {  // (the stand-in's spacing is the whole box)
    const Vec3d sp = scene.streamed->grid.spacing;
    scene.render.step = std::min({sp.x, sp.y, sp.z});
  }
  scene.inputs = recorder.files;
  if (scene.streamed && std::find(scene.inputs.begin(), scene.inputs.end(), scene.streamed->path) == scene.inputs.end())
    scene.inputs.push_back(scene.streamed->path);
  // Every step's file, read now or later, is an input no output may overwrite
  for (const std::string& f : v.step_files)
    if (std::find(scene.inputs.begin(), scene.inputs.end(), f) == scene.inputs.end()) scene.inputs.push_back(f);
  // What the scene left to volcast, so errors about those values can say so
  for (const char* key : {"transfer", "camera"})
    if (!root.contains(key)) scene.defaulted.push_back(key);
  if (!step_given) scene.defaulted.push_back("render.step");
  note_given_render(root, scene);
  finish_levels(plan, scene);
  return scene;
}

Scene parse_scene(const std::string& text, const std::string& name, const std::string& base_dir) {
  return parse_scene_with(text, name, base_dir, nullptr);
}

void update_scene(Scene& scene, const std::string& json_text, const std::string& name) {
  const json root = parse_text(json_text, name);
  const Where top{name, ""};
  require_object(root, top);
  check_keys(root, top, {"render", "transfer", "lights", "ambient", "material"});
  Scene updated = scene;
  if (root.contains("transfer")) {
    // The scene's one transfer function (a scene of several volumes or functions by label has
    // one a volume or a label, set where they are made)
    if (scene.by_label || !scene.more_volumes.empty())
      (top / "transfer")
          .fail(std::string("this scene has ") + (scene.by_label ? "a transfer function per label (transfer.by_label)"
                                                                 : "a transfer function per volume (volumes[i].transfer)") +
                ", which one transfer function cannot replace");
    updated.transfer = parse_transfer(root["transfer"], top / "transfer", *scene.volume);
    if (root["transfer"].contains("preset"))
      updated.transfer_preset = Scene::PresetOrigin{root["transfer"]["preset"].get<std::string>(), updated.transfer};
    updated.defaulted.erase(std::remove(updated.defaulted.begin(), updated.defaulted.end(), "transfer"), updated.defaulted.end());
  }
  if (root.contains("lights"))
    updated.defaulted.erase(std::remove(updated.defaulted.begin(), updated.defaulted.end(), "lights"), updated.defaulted.end());
  if (root.contains("render"))
    updated.render = parse_render(root["render"], top / "render", *scene.volume, &scene.render);
  note_given_render(root, updated);
  // (a level asked for is read now, with the camera the scene has: model 15.2)
  if (root.contains("render") && root["render"].contains("level")) try {
      apply_level(updated);
    } catch (const InputError& e) {
      throw InputError(name + ": " + e.what());
    }
  if (root.contains("lights")) updated.lights = parse_lights(root["lights"], top / "lights");
  if (root.contains("ambient")) updated.ambient = as_colour(root["ambient"], top / "ambient");
  if (root.contains("material")) updated.material = parse_material(root["material"], top / "material");
  updated.validate();
  scene = std::move(updated);
}

void set_label_transfer(Scene& scene, std::shared_ptr<const Volume> labels, std::map<std::int64_t, TransferFunction> functions,
                        const std::string& source) {
  if (!labels) throw InputError("label_volume: the label volume is null");
  if (!scene.volume) throw InputError("label_volume: the scene has no volume to lay the labels over");
  const Volume& l = *labels;
  const Volume& iv = *scene.volume;
  if (!is_integer(l.type()))
    throw InputError("label_volume: expected integer labels (uint8, uint16, int16), got " + std::string(to_string(l.type())) +
                     " voxels");
  const std::string grid = "; the labels lie on the volume's grid";
  if (l.dims() != iv.dims()) throw InputError("label_volume: has dims " + dims_text(l.dims()) + ", the volume " + dims_text(iv.dims()) + grid);
  if (l.spacing() != iv.spacing())
    throw InputError("label_volume: has spacing " + vec_text(l.spacing()) + ", the volume " + vec_text(iv.spacing()) + grid);
  if (l.origin() != iv.origin())
    throw InputError("label_volume: has origin " + vec_text(l.origin()) + ", the volume " + vec_text(iv.origin()) + grid);
  if (functions.empty()) throw InputError("transfer.by_label: no label has a transfer function");
  if (functions.size() > kMaxLabelFunctions)
    throw InputError("transfer.by_label: has " + std::to_string(functions.size()) + " labels; at most " +
                     std::to_string(kMaxLabelFunctions) + " are supported");
  const double unit = functions.begin()->second.opacity_unit_distance();
  const auto [lo, hi] = type_limits(l.type());
  for (const auto& [label, f] : functions) {
    const std::string at = "transfer.by_label." + std::to_string(label);
    if (double(label) < lo || double(label) > hi)
      throw InputError(at + ": label " + std::to_string(label) + " is outside the range of " +
                       std::string(to_string(l.type())) + " [" + std::to_string(std::int64_t(lo)) + ", " +
                       std::to_string(std::int64_t(hi)) + "]");
    if (f.kind() == TransferFunction::Kind::points && f.points().empty())
      throw InputError(at + ": at least one control point is needed");
    if (f.kind() == TransferFunction::Kind::labels && !is_integer(iv.type()))
      throw InputError(at + ".labels: a label map needs an integer volume, the volume is " + std::string(to_string(iv.type())));
    if (f.opacity_unit_distance() != unit)
      throw InputError(at + ": opacity_unit_distance " + num(f.opacity_unit_distance()) + " differs from label " +
                       std::to_string(functions.begin()->first) + "'s " + num(unit) + "; the labels share one");
  }
  auto lt = std::make_shared<LabelTransfer>();
  lt->labels = std::move(labels);
  lt->source = source;
  lt->functions = std::move(functions);
  // A pair the compatibility table refuses (a label's 2D boxes in a mip) is refused now, as given
  Scene with = scene;
  with.transfer = unlisted_label_transfer(lt->functions, unit);
  with.by_label = std::move(lt);
  if (const std::string why = refusal(with); !why.empty()) throw InputError(why);
  scene = std::move(with);
}

void add_volume(Scene& scene, std::shared_ptr<const Volume> volume, TransferFunction transfer, const std::string& source) {
  const std::string at = "volumes[" + std::to_string(scene.more_volumes.size() + 1) + "]";
  if (!volume) throw InputError(at + ".volume: the volume is null");
  if (scene.more_volumes.size() + 1 >= kMaxVolumes)
    throw InputError(at + ": a scene holds at most " + std::to_string(kMaxVolumes) + " volumes");
  if (transfer.kind() == TransferFunction::Kind::points && transfer.points().empty())
    throw InputError(at + ".transfer: at least one control point is needed");
  if (transfer.kind() == TransferFunction::Kind::labels && !is_integer(volume->type()))
    throw InputError(at + ".transfer.labels: a label map needs an integer volume (uint8, uint16, int16), the volume is " +
                     std::string(to_string(volume->type())));
  // A pair the compatibility table refuses (a label map with half storage) is refused now, the
  // scene left as it was
  Scene with = scene;
  with.more_volumes.push_back({std::move(volume), std::move(transfer), source});
  if (const std::string why = refusal(with); !why.empty()) throw InputError(why);
  scene = std::move(with);
}

void set_time_series(Scene& scene, std::vector<std::shared_ptr<const Volume>> steps, int time) {
  if (steps.empty()) throw InputError("time series: no time steps given");
  if (time < 0 || std::size_t(time) >= steps.size())
    throw InputError("time series: time step " + std::to_string(time) + " is outside the steps 0 to " +
                     std::to_string(steps.size() - 1));
  for (std::size_t t = 0; t < steps.size(); ++t) {
    if (!steps[t]) throw InputError("time series: time step " + std::to_string(t) + " is null");
    const Volume& a = *steps[t];
    const Volume& first = *steps[0];
    if (a.dims() != first.dims() || a.type() != first.type() || a.spacing() != first.spacing() || a.origin() != first.origin())
      throw InputError("time series: time step " + std::to_string(t) + " (" + dims_text(a.dims()) + " " +
                       std::string(to_string(a.type())) + ") is not on step 0's grid (" + dims_text(first.dims()) + " " +
                       std::string(to_string(first.type())) + ", with its spacing and origin); every step of a series "
                       "has one grid and voxel type");
  }
  auto series = std::make_shared<TimeSeries>();
  for (std::size_t t = 0; t < steps.size(); ++t) series->steps.push_back("host memory (time step " + std::to_string(t) + ")");
  // (each step wrapped, not copied: its owner kept alive by the series)
  series->read = [steps](int t, std::vector<std::string>*) {
    const std::shared_ptr<const Volume>& v = steps[std::size_t(t)];
    return Volume::wrap(v->type(), v->grid(), v->data(), v);
  };
  scene.volume = steps[std::size_t(time)];
  scene.series = std::move(series);
  scene.time = time;
  scene.volume_source = scene.series->steps[std::size_t(time)];
}

void set_time(Scene& scene, int t, std::vector<std::string>* warnings) {
  const int n = scene.time_steps();
  if (t < 0 || t >= n)
    throw InputError(scene.source + ": time step " + std::to_string(t) +
                     (n == 1 ? " does not exist: the volume is one step (0); a series is volume.files or a 4D NIfTI"
                             : " is outside the series' steps 0 to " + std::to_string(n - 1)));
  if (t == scene.time) return;
  set_time(scene, t, std::make_shared<const Volume>(scene.series->read(t, warnings)));
}

void set_time(Scene& scene, int t, std::shared_ptr<const Volume> next) {
  VOLCAST_CHECK(scene.series && next && t >= 0 && t < scene.time_steps());
  // Every step on the grid of the others: the camera, step and skipping were made for it
  const Volume& now = *scene.volume;
  auto close = [](const Vec3d& a, const Vec3d& b) {
    auto one = [](double x, double y) { return std::abs(x - y) <= 1e-6 * std::max({1.0, std::abs(x), std::abs(y)}); };
    return one(a.x, b.x) && one(a.y, b.y) && one(a.z, b.z);
  };
  std::string differs;
  if (next->dims() != now.dims()) differs = "dims " + dims_text(next->dims()) + ", the series' are " + dims_text(now.dims());
  else if (next->type() != now.type())
    differs = "voxel type " + std::string(to_string(next->type())) + ", the series' is " + std::string(to_string(now.type()));
  else if (!close(next->spacing(), now.spacing()))
    differs = "spacing " + vec_text(next->spacing()) + ", the series' is " + vec_text(now.spacing());
  else if (!close(next->origin(), now.origin()))
    differs = "origin " + vec_text(next->origin()) + ", the series' is " + vec_text(now.origin());
  if (!differs.empty())
    throw InputError(scene.source + ": volume: time step " + std::to_string(t) + " ('" + scene.series->steps[std::size_t(t)] +
                     "') has " + differs + " (time step " + std::to_string(scene.time) +
                     "'s); every step of a series has one grid and voxel type");
  scene.volume = std::move(next);
  scene.time = t;
  scene.volume_source = scene.series->steps[std::size_t(t)];
}

Scene make_scene(std::shared_ptr<const Volume> volume, const std::string& json_text, const std::string& name) {
  if (!volume) throw InputError(name + ": the volume is null");
  return parse_scene_with(json_text, name, "", std::move(volume));
}

}  // namespace volcast
