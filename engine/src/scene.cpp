// Scene files: JSON parsing with key paths in every error, and the defaults (the volume
// section is scene_volume.cpp, the transfer section scene_transfer.cpp, reading files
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
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <sys/stat.h>
#include <vector>

#include "format.h"
#include "label_slots.h"
#include "io/volume_io.h"
#include "volume_range.h"
#include "json_read.h"
#include "volcast/compatibility.h"
#include "scene_parse.h"
#include "scene_volume.h"
#include "settings_table.h"
#include "volcast/error.h"

namespace volcast {

using nlohmann::json;
using namespace json_read;

namespace {

Camera parse_camera(const json& c, const Where& at, const Volume& volume) {
  require_object(c, at);
  check_keys(c, at, {"eye", "center", "up", "projection", "view_height", "fov_y", "width", "height"});
  Camera cam = default_camera(volume);
  if (c.contains("projection")) cam.projection = as_choice(c["projection"], at / "projection", parse_projection);
  if (c.contains("center")) cam.center = as_vec3(c["center"], at / "center");
  if (c.contains("eye")) {
    cam.eye = as_vec3(c["eye"], at / "eye");
  } else if (c.contains("center")) {
    // Keep the default viewing direction and distance around the given centre
    const Camera d = default_camera(volume);
    cam.eye = cam.center + (d.eye - d.center);
  }
  if (c.contains("up")) cam.up = as_vec3(c["up"], at / "up");
  if (c.contains("view_height")) cam.view_height = as_number(c["view_height"], at / "view_height");
  if (c.contains("fov_y")) cam.fov_y = as_number(c["fov_y"], at / "fov_y");
  if (c.contains("width")) cam.width = int(as_integer(c["width"], at / "width", 1, 1 << 16));
  if (c.contains("height")) cam.height = int(as_integer(c["height"], at / "height", 1, 1 << 16));
  cam.validate(at.prefix());
  return cam;
}

// The settings of `r` over `base` (a scene's current settings), or over the defaults
RenderSettings parse_render(const json& r, const Where& at, const Volume& volume, const RenderSettings* base = nullptr) {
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

std::vector<Light> parse_lights(const json& l, const Where& at) {
  if (!l.is_array()) at.fail("expected an array of lights, got " + type_name(l));
  std::vector<Light> lights;
  for (std::size_t i = 0; i < l.size(); ++i) {
    const Where li = at[i];
    require_object(l[i], li);
    check_keys(l[i], li, {"type", "position", "direction", "intensity"});
    Light light;
    const std::string type = l[i].contains("type") ? as_string(l[i]["type"], li / "type") : "point";
    if (type == "point") {
      light.type = Light::Type::point;
      if (!l[i].contains("position")) (li / "position").fail("is required for a point light");
      if (l[i].contains("direction")) (li / "direction").fail("applies to directional lights, this one is a point light");
      light.position = as_vec3(l[i]["position"], li / "position");
    } else if (type == "directional") {
      light.type = Light::Type::directional;
      if (!l[i].contains("direction")) (li / "direction").fail("is required for a directional light");
      if (l[i].contains("position")) (li / "position").fail("applies to point lights, this one is directional");
      light.direction = as_vec3(l[i]["direction"], li / "direction");
      if (length(light.direction) == 0) (li / "direction").fail("must not be the zero vector");
    } else {
      (li / "type").fail("unknown light type '" + type + "', expected one of: point, directional");
    }
    if (l[i].contains("intensity")) light.intensity = as_colour(l[i]["intensity"], li / "intensity");
    lights.push_back(light);
  }
  return lights;
}

Material parse_material(const json& m, const Where& at) {
  require_object(m, at);
  check_keys(m, at, {"model", "ka", "kd", "ks", "kt", "roughness", "ior", "f0", "shininess", "transmitted_highlight"});
  Material mat;
  if (m.contains("model")) mat.model = as_choice(m["model"], at / "model", parse_specular_model);
  if (m.contains("ior") && m.contains("f0")) at.fail("give one of 'ior' and 'f0', not both");
  for (auto [key, field] : {std::pair<const char*, double*>{"ka", &mat.ka}, {"kd", &mat.kd}, {"ks", &mat.ks},
                            {"kt", &mat.kt}, {"roughness", &mat.roughness}, {"f0", &mat.f0},
                            {"shininess", &mat.shininess}})
    if (m.contains(key)) *field = as_number(m[key], at / key);
  if (m.contains("ior")) mat.ior = as_number(m["ior"], at / "ior");
  if (m.contains("transmitted_highlight"))
    mat.transmitted_highlight = as_bool(m["transmitted_highlight"], at / "transmitted_highlight");
  mat.validate(at.prefix());
  return mat;
}

}  // namespace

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

double Scene::gradient_threshold() const { return volume_gradient_threshold(*this, *volume); }

double volume_gradient_threshold(const Scene& scene, const Volume& volume) {
  if (scene.render.gradient_threshold) return *scene.render.gradient_threshold;
  return default_gradient_threshold(remembered_range(volume), volume.spacing());
}

double default_gradient_threshold(std::pair<double, double> range, const Vec3d& sp) {
  const double r = range.second - range.first;
  return r > 0 ? 0.01 * r / std::min({sp.x, sp.y, sp.z}) : 1.0;
}


namespace {

// The sections after the volumes: camera (its defaults framing `box`), render (its defaults
// from `volume`), lights, ambient, material
void parse_view(const json& root, const Where& top, const Volume& box, const Volume& volume, Scene& scene) {
  scene.camera = root.contains("camera") ? parse_camera(root["camera"], top / "camera", box) : default_camera(box);
  scene.render = parse_render(root.contains("render") ? root["render"] : json::object(), top / "render", volume);
  if (root.contains("lights")) scene.lights = parse_lights(root["lights"], top / "lights");
  if (root.contains("ambient")) scene.ambient = as_colour(root["ambient"], top / "ambient");
  if (root.contains("material")) scene.material = parse_material(root["material"], top / "material");
}

// Several volumes (model 14): each entry a volume and its control points; the first becomes
// `volume` and `transfer`. Returns a stand-in spanning every box (for the camera's defaults)
// and sets `finest` to the finest spacing (the default step)
Volume parse_volumes(const json& root, const Where& top, const std::string& base_dir, Scene& scene, double& finest) {
  const Where vat = top / "volumes";
  for (const char* key : {"volume", "transfer", "label_volume"})
    if (root.contains(key))
      (top / key).fail("is not allowed with 'volumes': each entry of volumes has its own volume and transfer");
  const json& list = root["volumes"];
  if (!list.is_array() || list.size() < 2 || list.size() > kMaxVolumes)
    vat.fail("expected a list of 2 to " + std::to_string(kMaxVolumes) +
             " entries {\"volume\": {...}, \"transfer\": {...}}, got " + type_name(list));
  Vec3d lo(1e300, 1e300, 1e300), hi(-1e300, -1e300, -1e300);
  finest = 1e300;
  for (std::size_t i = 0; i < list.size(); ++i) {
    const Where eat = vat[i];
    require_object(list[i], eat);
    check_keys(list[i], eat, {"volume", "transfer"});
    if (!list[i].contains("volume")) eat.fail("needs 'volume': a volume section");
    ParsedVolume pv = parse_volume(list[i]["volume"], eat / "volume", base_dir, &scene.warnings);
    if (pv.series) throw InputError(top.file + ": " + refusal_of("several volumes", "time series", (eat / "volume").path));
    SceneVolume sv;
    sv.volume = pv.volume;
    sv.source = pv.source;
    if (list[i].contains("transfer")) {
      sv.transfer = parse_transfer(list[i]["transfer"], eat / "transfer", *pv.volume);
    } else {
      sv.transfer = default_transfer(*pv.volume, &scene.notes.emplace_back());
      scene.notes.back() = "volumes[" + std::to_string(i) + "]: " + scene.notes.back();
    }
    lo = Vec3d(std::min(lo.x, pv.volume->box_lo().x), std::min(lo.y, pv.volume->box_lo().y), std::min(lo.z, pv.volume->box_lo().z));
    hi = Vec3d(std::max(hi.x, pv.volume->box_hi().x), std::max(hi.y, pv.volume->box_hi().y), std::max(hi.z, pv.volume->box_hi().z));
    const Vec3d sp = pv.volume->spacing();
    finest = std::min({finest, sp.x, sp.y, sp.z});
    if (i == 0) {
      scene.volume = sv.volume;
      scene.volume_source = sv.source;
      scene.transfer = sv.transfer;
    } else {
      scene.more_volumes.push_back(std::move(sv));
    }
  }
  Grid g;
  g.dims = {2, 2, 2};
  g.origin = lo;
  g.spacing = Vec3d(std::max(hi.x - lo.x, 1e-12), std::max(hi.y - lo.y, 1e-12), std::max(hi.z - lo.z, 1e-12));
  const std::uint8_t zeros[8] = {};
  return Volume::copy(DataType::uint8, g, zeros);
}

// A segmentation over the volume (model 5(g)): integer labels on the volume's grid, and
// transfer.by_label the function of each label
void parse_label_volume(const json& root, const Where& top, const std::string& base_dir, Scene& scene) {
  const bool by_label = root.contains("transfer") && root["transfer"].is_object() && root["transfer"].contains("by_label");
  if (!root.contains("label_volume")) {
    if (by_label) (top / "transfer" / "by_label").fail("needs a label_volume: the labels that pick each sample's function");
    return;
  }
  const Where lat = top / "label_volume";
  if (!by_label) lat.fail("needs transfer.by_label: the transfer function of each label");
  ParsedVolume lv = parse_volume(root["label_volume"], lat, base_dir, &scene.warnings);
  if (lv.series) lat.fail("is one volume; a time series of labels is not supported");
  if (!is_integer(lv.volume->type()))
    lat.fail("expected integer labels (uint8, uint16, int16), got " + std::string(to_string(lv.volume->type())) + " voxels");
  std::map<std::int64_t, TransferFunction> functions;
  parse_by_label(root["transfer"], top / "transfer", *scene.volume, *lv.volume, functions);
  try {
    set_label_transfer(scene, lv.volume, std::move(functions), lv.source);
  } catch (const InputError& e) {
    throw InputError(top.file + ": " + e.what());
  }
}

ParsedVolume in_memory(std::shared_ptr<const Volume> volume, const char* source, bool paper) {
  ParsedVolume p;
  p.volume = std::move(volume);
  p.source = source;
  p.paper = paper;
  return p;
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
    const Volume box = parse_volumes(root, top, base_dir, scene, finest);
    parse_view(root, top, box, *scene.volume, scene);
    if (!step_given) scene.render.step = finest;
    scene.inputs = recorder.files;
    if (!root.contains("camera")) scene.defaulted.push_back("camera");
    if (!step_given) scene.defaulted.push_back("render.step");
    return scene;
  }
  ParsedVolume v = given                   ? in_memory(std::move(given), "host memory", false)
                   : root.contains("volume") ? parse_volume(root["volume"], top / "volume", base_dir, &scene.warnings)
                                             : in_memory(std::make_shared<const Volume>(generate(GeneratorParams{})), "paper", true);
  scene.volume = v.volume;
  scene.volume_source = v.source;
  scene.series = v.series;
  scene.time = v.time;
  parse_label_volume(root, top, base_dir, scene);
  if (!scene.by_label)
    scene.transfer = root.contains("transfer") ? parse_transfer(root["transfer"], top / "transfer", *scene.volume)
                     : v.paper                 ? paper_transfer_function()
                                               : default_transfer(*scene.volume, &scene.notes.emplace_back());
  parse_view(root, top, *scene.volume, *scene.volume, scene);
  scene.inputs = recorder.files;
  // Every step's file, read now or later, is an input no output may overwrite
  for (const std::string& f : v.step_files)
    if (std::find(scene.inputs.begin(), scene.inputs.end(), f) == scene.inputs.end()) scene.inputs.push_back(f);
  // What the scene left to volcast, so errors about those values can say so
  for (const char* key : {"transfer", "camera"})
    if (!root.contains(key)) scene.defaulted.push_back(key);
  if (!step_given) scene.defaulted.push_back("render.step");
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
    updated.defaulted.erase(std::remove(updated.defaulted.begin(), updated.defaulted.end(), "transfer"), updated.defaulted.end());
  }
  if (root.contains("render"))
    updated.render = parse_render(root["render"], top / "render", *scene.volume, &scene.render);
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
  // A pair the compatibility table refuses (a label map beside another volume) is refused now,
  // the scene left as it was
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
  auto next = std::make_shared<const Volume>(scene.series->read(t, warnings));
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
