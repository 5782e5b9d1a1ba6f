// Scene files: JSON parsing with key paths in every error, and the defaults (the volume
// section is scene_volume.cpp, raw files io/raw_file.cpp).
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
#include "io/volume_io.h"
#include "volume_range.h"
#include "json_read.h"
#include "scene_volume.h"
#include "settings_table.h"
#include "volcast/error.h"

namespace volcast {

using nlohmann::json;
using namespace json_read;

namespace {

Rgba as_rgba(const json& j, const Where& at) {
  as_array(j, at, 4);
  return {as_number(j[0], at[0]), as_number(j[1], at[1]), as_number(j[2], at[2]), as_number(j[3], at[3])};
}

// A preset moved and scaled by window and level, or by range (docs/model.md section 5)
TransferFunction parse_preset(const json& t, const Where& at, const Volume& volume, double unit) {
  const std::string name = as_string(t["preset"], at / "preset");
  const TransferPreset* preset = nullptr;
  try {
    preset = &find_preset(name);
  } catch (const InputError& e) {
    (at / "preset").fail(e.what());
  }
  const bool has_range = t.contains("range"), has_wl = t.contains("window") || t.contains("level");
  if (has_range && has_wl) at.fail("give either 'range' or 'window' and 'level', not both");
  const auto [lo, hi] = volume.range();
  auto [level, window] = preset_level_window(*preset, lo, hi);
  if (has_range) {
    as_array(t["range"], at / "range", 2);
    const double a = as_number(t["range"][0], (at / "range")[0]), b = as_number(t["range"][1], (at / "range")[1]);
    if (!(b > a)) (at / "range").fail("expected [lo, hi] with lo < hi, got " + t["range"].dump());
    level = 0.5 * (a + b);
    window = b - a;
  }
  if (t.contains("level")) level = as_number(t["level"], at / "level");
  if (t.contains("window")) {
    window = as_number(t["window"], at / "window");
    if (!(window > 0)) (at / "window").fail("expected a number > 0, got " + t["window"].dump());
  }
  // An overflow names the keys that moved the preset (or the preset, spread over the values)
  const Where moved = has_range ? at / "range" : t.contains("window") ? at / "window" : t.contains("level") ? at / "level" : at / "preset";
  try {
    return preset_transfer(*preset, level, window, unit);
  } catch (const InputError& e) {
    moved.fail(e.what());
  }
}

// 2D boxes over value and gradient magnitude (docs/model.md section 5(f))
TransferFunction parse_boxes(const json& boxes, const Where& at, double unit) {
  if (!boxes.is_array() || boxes.empty())
    at.fail("expected a non-empty array of {\"value\": [lo, hi], \"gradient\": [lo, hi], \"rgba\": [r, g, b, a]}, got " +
            type_name(boxes));
  std::vector<TransferBox> out;
  for (std::size_t i = 0; i < boxes.size(); ++i) {
    const Where bat = at[i];
    require_object(boxes[i], bat);
    check_keys(boxes[i], bat, {"value", "gradient", "rgba"});
    auto pair = [&](const char* key, double& lo, double& hi) {
      as_array(boxes[i][key], bat / key, 2);
      lo = as_number(boxes[i][key][0], (bat / key)[0]);
      hi = as_number(boxes[i][key][1], (bat / key)[1]);
    };
    TransferBox b;
    if (!boxes[i].contains("value")) bat.fail("needs 'value': [lo, hi]");
    if (!boxes[i].contains("rgba")) bat.fail("needs 'rgba': [r, g, b, a]");
    pair("value", b.value_lo, b.value_hi);
    if (boxes[i].contains("gradient")) pair("gradient", b.gradient_lo, b.gradient_hi);
    b.rgba = as_rgba(boxes[i]["rgba"], bat / "rgba");
    out.push_back(b);
  }
  try {
    return TransferFunction::from_boxes(std::move(out), unit);
  } catch (const InputError& e) {
    throw InputError(at.prefix() + std::string(e.what()).substr(std::string("boxes").size()));
  }
}

// A label map's key: an integer written plainly, within the range of the label voxels' type
std::int64_t parse_label_key(const std::string& key, const Where& kat, DataType type) {
  std::size_t used = 0;
  long long label = 0;
  try {
    label = std::stoll(key, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  if (used == 0 || used != key.size() || std::to_string(label) != key)
    kat.fail("label keys must be integers written plainly (\"3\", \"-2\"), got '" + key + "'");
  const auto [lo, hi] = type_limits(type);
  if (double(label) < lo || double(label) > hi)
    kat.fail("label " + key + " is outside the range of " + std::string(to_string(type)) + " [" +
             std::to_string(std::int64_t(lo)) + ", " + std::to_string(std::int64_t(hi)) + "]");
  return label;
}

TransferFunction parse_transfer(const json& t, const Where& at, const Volume& volume) {
  require_object(t, at);
  check_keys(t, at, {"points", "labels", "preset", "boxes", "window", "level", "range", "opacity_unit_distance"});
  const bool has_points = t.contains("points"), has_labels = t.contains("labels"), has_preset = t.contains("preset");
  const bool has_boxes = t.contains("boxes");
  if (int(has_points) + int(has_labels) + int(has_preset) + int(has_boxes) != 1)
    at.fail("expected exactly one of 'points', 'labels', 'preset' or 'boxes'");
  for (const char* key : {"window", "level", "range"})
    if (t.contains(key) && !has_preset) (at / key).fail("moves and scales a preset; it needs 'preset'");
  double unit = 1.0;
  if (t.contains("opacity_unit_distance")) {
    unit = as_number(t["opacity_unit_distance"], at / "opacity_unit_distance");
    if (!(unit > 0)) (at / "opacity_unit_distance").fail("expected a number > 0, got " + t["opacity_unit_distance"].dump());
  }
  if (has_preset) return parse_preset(t, at, volume, unit);
  if (has_boxes) return parse_boxes(t["boxes"], at / "boxes", unit);
  try {
    if (has_points) {
      const json& pts = t["points"];
      const Where pat = at / "points";
      if (!pts.is_array() || pts.empty()) pat.fail("expected a non-empty array of [value, r, g, b, a], got " + type_name(pts));
      std::vector<ControlPoint> points;
      for (std::size_t i = 0; i < pts.size(); ++i) {
        const json& p = pts[i];
        if (!p.is_array() || p.size() != 5) pat[i].fail("expected [value, r, g, b, a], got " + type_name(p));
        ControlPoint cp;
        cp.value = as_number(p[0], pat[i][0]);
        cp.rgba = {as_number(p[1], pat[i][1]), as_number(p[2], pat[i][2]), as_number(p[3], pat[i][3]),
                   as_number(p[4], pat[i][4])};
        points.push_back(cp);
      }
      return TransferFunction::from_points(std::move(points), unit);
    }
    const json& labels = t["labels"];
    const Where lat = at / "labels";
    if (!labels.is_object()) lat.fail("expected an object mapping label values to [r, g, b, a], got " + type_name(labels));
    if (!is_integer(volume.type()))
      lat.fail("a label map needs an integer volume (uint8, uint16, int16), the volume is " +
               std::string(to_string(volume.type())));
    std::map<std::int64_t, Rgba> map;
    for (auto it = labels.begin(); it != labels.end(); ++it)
      map[parse_label_key(it.key(), lat / it.key(), volume.type())] = as_rgba(it.value(), lat / it.key());
    return TransferFunction::from_labels(std::move(map), unit);
  } catch (const InputError& e) {
    // Messages from TransferFunction name the entry ("points[2]: ...") but not the file
    const std::string msg = e.what();
    if (msg.rfind(at.file + ":", 0) == 0) throw;
    throw InputError(at.prefix() + "." + msg);
  }
}

// transfer.by_label (docs/model.md section 5(g)): label -> a control-point function (points or a
// preset) of the intensity volume, all with the one transfer.opacity_unit_distance
void parse_by_label(const json& t, const Where& at, const Volume& volume, const Volume& labels,
                                std::map<std::int64_t, TransferFunction>& functions) {
  check_keys(t, at, {"by_label", "opacity_unit_distance"});
  double unit = 1.0;
  if (t.contains("opacity_unit_distance")) {
    unit = as_number(t["opacity_unit_distance"], at / "opacity_unit_distance");
    if (!(unit > 0)) (at / "opacity_unit_distance").fail("expected a number > 0, got " + t["opacity_unit_distance"].dump());
  }
  const json& map = t["by_label"];
  const Where mat = at / "by_label";
  if (!map.is_object() || map.empty())
    mat.fail("expected an object mapping labels to transfer functions ({\"1\": {\"points\": [...]}, ...}), got " +
             (map.is_object() ? std::string("an empty object") : type_name(map)));
  if (map.size() > kMaxLabelFunctions)
    mat.fail("has " + std::to_string(map.size()) + " labels; at most " + std::to_string(kMaxLabelFunctions) + " are supported");
  for (auto it = map.begin(); it != map.end(); ++it) {
    const Where kat = mat / it.key();
    const std::int64_t label = parse_label_key(it.key(), kat, labels.type());
    require_object(it.value(), kat);
    for (const char* key : {"labels", "boxes"})
      if (it.value().contains(key))
        (kat / key).fail("a label's function is control points ('points' or 'preset'); label maps and 2D boxes are not "
                         "supported by label");
    if (it.value().contains("opacity_unit_distance"))
      (kat / "opacity_unit_distance")
          .fail("is set once for every label, as transfer.opacity_unit_distance");
    const TransferFunction f = parse_transfer(it.value(), kat, volume);
    functions[label] = TransferFunction::from_points(f.points(), unit);
  }
}

// The scene's transfer function when it names none: a CT preset for Hounsfield-like values,
// else an opacity ramp (volcast/transfer_function.h); `note` says which
TransferFunction default_transfer(const Volume& volume, std::string* note) {
  const auto [lo, hi] = volume.range();
  const bool signed_or_float = volume.type() == DataType::int16 || volume.type() == DataType::float32;
  return volcast::default_transfer(lo, hi, signed_or_float, note);
}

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

// Render modes a label map cannot serve; "" when the combination is fine.
std::string mode_transfer_conflict(const Scene& scene) {
  if (scene.transfer.kind() == TransferFunction::Kind::boxes && scene.render.mode != RenderMode::composite)
    return "a 2D transfer function (transfer.boxes) classifies samples by their gradient, in composite mode only; "
           "the scene's mode is " + std::string(to_string(scene.render.mode));
  if (scene.transfer.kind() != TransferFunction::Kind::labels) return "";
  if (scene.render.mode == RenderMode::isosurface)
    return "isosurface needs a transfer function of control points (its colour at iso_value), not a label map";
  if (scene.render.mode == RenderMode::average)
    return "average blends values, and a blend of labels is no label: use control points, or mip / minip";
  return "";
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
  const std::string conflict = mode_transfer_conflict(*this);
  if (!conflict.empty()) throw InputError("render.mode: " + conflict);
  if (host) host->validate(camera.width, camera.height);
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
// A scene from JSON text; `given` (when set) is the volume, and the text must not have one
Scene parse_scene_with(const std::string& text, const std::string& name, const std::string& base_dir,
                       std::shared_ptr<const Volume> given) {
  io::InputRecorder recorder;
  const json root = parse_text(text, name);
  const Where top{name, ""};
  require_object(root, top);
  check_keys(root, top, {"volume", "volumes", "label_volume", "transfer", "camera", "render", "lights", "ambient", "material"});

  Scene scene;
  scene.source = name;
  if (given && root.contains("volume")) (top / "volume").fail("is not allowed here: the volume is given by the caller");
  // Several volumes (model 14): each entry a volume and its control points; the first becomes
  // `volume` and `transfer`
  std::optional<Volume> bounds;  // a stand-in spanning every box, for the camera's defaults
  if (root.contains("volumes")) {
    const Where vat = top / "volumes";
    if (given) vat.fail("is not allowed here: the volume is given by the caller");
    for (const char* key : {"volume", "transfer", "label_volume"})
      if (root.contains(key))
        (top / key).fail("is not allowed with 'volumes': each entry of volumes has its own volume and transfer");
    const json& list = root["volumes"];
    if (!list.is_array() || list.size() < 2 || list.size() > kMaxVolumes)
      vat.fail("expected a list of 2 to " + std::to_string(kMaxVolumes) +
               " entries {\"volume\": {...}, \"transfer\": {...}}, got " + type_name(list));
    Vec3d lo(1e300, 1e300, 1e300), hi(-1e300, -1e300, -1e300);
    double finest = 1e300;
    for (std::size_t i = 0; i < list.size(); ++i) {
      const Where eat = vat[i];
      require_object(list[i], eat);
      check_keys(list[i], eat, {"volume", "transfer"});
      if (!list[i].contains("volume")) eat.fail("needs 'volume': a volume section");
      ParsedVolume pv = parse_volume(list[i]["volume"], eat / "volume", base_dir, &scene.warnings);
      if (pv.series) (eat / "volume").fail("is one volume; time series are not supported with several volumes");
      SceneVolume sv;
      sv.volume = pv.volume;
      sv.source = pv.source;
      if (list[i].contains("transfer")) {
        sv.transfer = parse_transfer(list[i]["transfer"], eat / "transfer", *pv.volume);
        if (sv.transfer.kind() != TransferFunction::Kind::points)
          (eat / "transfer").fail("several volumes take control points ('points' or 'preset'); label maps and 2D boxes are "
                                  "not supported with them");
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
    bounds = Volume::copy(DataType::uint8, g, zeros);
    const Volume& box = *bounds;
    scene.camera = root.contains("camera") ? parse_camera(root["camera"], top / "camera", box) : default_camera(box);
    scene.render = parse_render(root.contains("render") ? root["render"] : json::object(), top / "render", *scene.volume);
    if (!root.contains("render") || !root["render"].contains("step")) scene.render.step = finest;
    if (root.contains("lights")) scene.lights = parse_lights(root["lights"], top / "lights");
    if (root.contains("ambient")) scene.ambient = as_colour(root["ambient"], top / "ambient");
    if (root.contains("material")) scene.material = parse_material(root["material"], top / "material");
    scene.inputs = recorder.files;
    if (!root.contains("camera")) scene.defaulted.push_back("camera");
    if (!root.contains("render") || !root["render"].contains("step")) scene.defaulted.push_back("render.step");
    return scene;
  }
  auto in_memory = [](std::shared_ptr<const Volume> volume, const char* source, bool paper) {
    ParsedVolume p;
    p.volume = std::move(volume);
    p.source = source;
    p.paper = paper;
    return p;
  };
  ParsedVolume v = given                   ? in_memory(std::move(given), "host memory", false)
                   : root.contains("volume") ? parse_volume(root["volume"], top / "volume", base_dir, &scene.warnings)
                                             : in_memory(std::make_shared<const Volume>(generate(GeneratorParams{})), "paper", true);
  scene.volume = v.volume;
  scene.volume_source = v.source;
  scene.series = v.series;
  scene.time = v.time;
  const bool by_label = root.contains("transfer") && root["transfer"].is_object() && root["transfer"].contains("by_label");
  if (root.contains("label_volume")) {
    // A segmentation over the volume (model 5(g)): integer labels on the volume's grid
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
      throw InputError(name + ": " + e.what());
    }
  } else if (by_label) {
    (top / "transfer" / "by_label").fail("needs a label_volume: the labels that pick each sample's function");
  }
  if (!scene.by_label)
    scene.transfer = root.contains("transfer") ? parse_transfer(root["transfer"], top / "transfer", *scene.volume)
                     : v.paper                 ? paper_transfer_function()
                                               : default_transfer(*scene.volume, &scene.notes.emplace_back());
  scene.camera = root.contains("camera") ? parse_camera(root["camera"], top / "camera", *scene.volume)
                                         : default_camera(*scene.volume);
  scene.render = parse_render(root.contains("render") ? root["render"] : json::object(), top / "render", *scene.volume);
  if (root.contains("lights")) scene.lights = parse_lights(root["lights"], top / "lights");
  if (root.contains("ambient")) scene.ambient = as_colour(root["ambient"], top / "ambient");
  if (root.contains("material")) scene.material = parse_material(root["material"], top / "material");
  const std::string conflict = mode_transfer_conflict(scene);
  if (!conflict.empty()) (top / "render" / "mode").fail(conflict);
  scene.inputs = recorder.files;
  // Every step's file, read now or later, is an input no output may overwrite
  for (const std::string& f : v.step_files)
    if (std::find(scene.inputs.begin(), scene.inputs.end(), f) == scene.inputs.end()) scene.inputs.push_back(f);
  // What the scene left to volcast, so errors about those values can say so
  for (const char* key : {"transfer", "camera"})
    if (!root.contains(key)) scene.defaulted.push_back(key);
  if (!root.contains("render") || !root["render"].contains("step")) scene.defaulted.push_back("render.step");
  return scene;
}
}  // namespace

Scene parse_scene(const std::string& text, const std::string& name, const std::string& base_dir) {
  return parse_scene_with(text, name, base_dir, nullptr);
}

void update_scene(Scene& scene, const std::string& json_text, const std::string& name) {
  const json root = parse_text(json_text, name);
  const Where top{name, ""};
  require_object(root, top);
  check_keys(root, top, {"render", "lights", "ambient", "material"});
  Scene updated = scene;
  if (root.contains("render"))
    updated.render = parse_render(root["render"], top / "render", *scene.volume, &scene.render);
  if (root.contains("lights")) updated.lights = parse_lights(root["lights"], top / "lights");
  if (root.contains("ambient")) updated.ambient = as_colour(root["ambient"], top / "ambient");
  if (root.contains("material")) updated.material = parse_material(root["material"], top / "material");
  const std::string conflict = mode_transfer_conflict(updated);
  if (!conflict.empty()) (top / "render" / "mode").fail(conflict);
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
    if (f.kind() != TransferFunction::Kind::points || f.points().empty())
      throw InputError(at + ": a label's function is control points; label maps and 2D boxes are not supported by label");
    if (f.opacity_unit_distance() != unit)
      throw InputError(at + ": opacity_unit_distance " + num(f.opacity_unit_distance()) + " differs from label " +
                       std::to_string(functions.begin()->first) + "'s " + num(unit) + "; the labels share one");
  }
  auto lt = std::make_shared<LabelTransfer>();
  lt->labels = std::move(labels);
  lt->source = source;
  const auto zero = functions.find(0);
  scene.transfer = zero != functions.end() ? zero->second
                                           : TransferFunction::from_points({ControlPoint{0.0, Rgba{0, 0, 0, 0}}}, unit);
  lt->functions = std::move(functions);
  scene.by_label = std::move(lt);
}

void add_volume(Scene& scene, std::shared_ptr<const Volume> volume, TransferFunction transfer, const std::string& source) {
  const std::string at = "volumes[" + std::to_string(scene.more_volumes.size() + 1) + "]";
  if (!volume) throw InputError(at + ".volume: the volume is null");
  if (scene.more_volumes.size() + 1 >= kMaxVolumes)
    throw InputError(at + ": a scene holds at most " + std::to_string(kMaxVolumes) + " volumes");
  if (transfer.kind() != TransferFunction::Kind::points || transfer.points().empty())
    throw InputError(at + ".transfer: several volumes take control points; label maps and 2D boxes are not supported with them");
  scene.more_volumes.push_back({std::move(volume), std::move(transfer), source});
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

namespace {
// The text of a scene, at most kMaxSceneBytes (a stream such as standard input has no size
// to check first)
std::string read_scene_text(std::istream& in, const std::string& name) {
  std::string text;
  char buf[1 << 16];
  while (in.read(buf, sizeof buf) || in.gcount() > 0) {
    text.append(buf, std::size_t(in.gcount()));
    if (text.size() > kMaxSceneBytes)
      throw InputError(name + ": a scene has at most " + std::to_string(kMaxSceneBytes) +
                       " bytes (volumes belong in volume files); this one has more");
  }
  return text;
}
}  // namespace

std::string scene_state_json(const Scene& s) {
  auto vec = [](const Vec3d& v) { return json::array({v.x, v.y, v.z}); };
  auto rgba = [](const Rgba& c) { return json::array({c.r, c.g, c.b, c.a}); };
  json out = json::object();
  const Camera& c = s.camera;
  out["camera"] = {{"eye", vec(c.eye)},          {"center", vec(c.center)},   {"up", vec(c.up)},
                   {"projection", std::string(to_string(c.projection))},     {"fov_y", c.fov_y},
                   {"view_height", c.view_height}, {"width", c.width},        {"height", c.height}};
  if (!s.by_label) {
    const TransferFunction& t = s.transfer;
    json tf = {{"opacity_unit_distance", t.opacity_unit_distance()}};
    switch (t.kind()) {
      case TransferFunction::Kind::points: {
        json pts = json::array();
        for (const ControlPoint& p : t.points()) pts.push_back({p.value, p.rgba.r, p.rgba.g, p.rgba.b, p.rgba.a});
        tf["points"] = pts;
        break;
      }
      case TransferFunction::Kind::labels: {
        json labels = json::object();
        for (const auto& entry : t.labels()) labels[std::to_string(entry.first)] = rgba(entry.second);
        tf["labels"] = labels;
        break;
      }
      case TransferFunction::Kind::boxes: {
        json boxes = json::array();
        for (const TransferBox& b : t.boxes())
          boxes.push_back({{"value", {b.value_lo, b.value_hi}}, {"gradient", {b.gradient_lo, b.gradient_hi}}, {"rgba", rgba(b.rgba)}});
        tf["boxes"] = boxes;
        break;
      }
    }
    out["transfer"] = tf;
  }
  json render = json::object();
  for (const RenderKey& k : render_keys())
    if (json v = k.value(s.render); !v.is_null()) render[k.key] = std::move(v);
  out["render"] = render;
  json lights = json::array();
  for (const Light& l : s.lights) {
    json j = {{"intensity", vec(l.intensity)}};
    if (l.type == Light::Type::point) {
      j["type"] = "point";
      j["position"] = vec(l.position);
    } else {
      j["type"] = "directional";
      j["direction"] = vec(l.direction);
    }
    lights.push_back(j);
  }
  out["lights"] = lights;
  out["ambient"] = vec(s.ambient);
  const Material& m = s.material;
  json mat = {{"model", std::string(to_string(m.model))}, {"ka", m.ka}, {"kd", m.kd}, {"ks", m.ks}, {"kt", m.kt},
              {"roughness", m.roughness}, {"shininess", m.shininess}, {"transmitted_highlight", m.transmitted_highlight}};
  if (m.ior) mat["ior"] = *m.ior;
  else mat["f0"] = m.f0;
  out["material"] = mat;
  return out.dump();
}

std::optional<Scene> load_scene_brick(const std::string& path,
                                      const std::function<std::pair<Dims, Dims>(const Grid& whole)>& choose,
                                      std::string* why_not) {
  auto no = [&](const std::string& why) {
    *why_not = why;
    return std::optional<Scene>();
  };
  if (path == "-" || !io::format_of(path).empty()) return no("the scene is not a scene file");
  const std::size_t slash = path.find_last_of('/');
  const std::string dir = slash == std::string::npos ? "" : slash == 0 ? "/" : path.substr(0, slash);
  const std::uint64_t size = io::check_input_file(path, "scene file");
  if (size > kMaxSceneBytes) return no("the scene file is too large");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path + ": cannot open scene file: " + std::strerror(errno));
  const std::string text = read_scene_text(in, path);
  json root = parse_text(text, path);
  const Where top{path, ""};
  require_object(root, top);
  if (!root.contains("volume")) return no("the scene has no volume section");
  for (const char* key : {"volumes", "label_volume"})
    if (root.contains(key)) return no(std::string("the scene has '") + key + "'");
  // One raw file (its dims and dtype given), or one NRRD, NIfTI or DICOM series (io::box_source)
  const std::optional<RawFileSpec> spec = raw_volume_spec(root["volume"], top / "volume", dir);
  std::optional<io::BoxSource> source;
  std::string volume_path = spec ? spec->path : "";
  if (!spec) {
    const std::optional<VolumeFileSpec> file = volume_file_spec(root["volume"], dir);
    if (!file) return no("its volume is not one raw, NRRD, NIfTI or DICOM file");
    volume_path = file->path;
    std::string why;
    source = io::box_source(file->path, file->time, &why);
    if (!source) return no(why);
  }
  const json* t = root.contains("transfer") ? &root["transfer"] : nullptr;
  if (!t || !t->is_object() || !(t->contains("points") || t->contains("labels") || t->contains("boxes")))
    return no("its transfer function is not given as points, labels or boxes (a default or a preset reads every voxel)");
  // The scene around a stand-in of 2 x 2 x 2 voxels spanning the whole box (its camera's
  // defaults), the whole grid's step, then the brick's voxels
  const Grid whole = spec ? spec->grid : source->grid;
  const DataType type = spec ? spec->type : source->kept;
  Grid stand_in;
  stand_in.dims = {2, 2, 2};
  stand_in.origin = whole.origin;
  const double s[3] = {whole.spacing.x, whole.spacing.y, whole.spacing.z};
  double span[3];
  for (int a = 0; a < 3; ++a) span[a] = whole.dims[std::size_t(a)] > 1 ? double(whole.dims[std::size_t(a)] - 1) * s[a] : s[a];
  stand_in.spacing = {span[0], span[1], span[2]};
  const std::uint8_t zeros[32] = {};
  const bool step_given = root.contains("render") && root["render"].is_object() && root["render"].contains("step");
  json rest = root;
  rest.erase("volume");
  Scene scene = parse_scene_with(rest.dump(), path, dir,
                                 std::make_shared<const Volume>(Volume::copy(type, stand_in, zeros)));
  if (!step_given) scene.render.step = std::min({s[0], s[1], s[2]});
  const auto [first, dims] = choose(whole);
  scene.volume = std::make_shared<const Volume>(spec ? load_raw_box(*spec, first, dims, (top / "volume" / "file").prefix())
                                                     : source->read(first, dims, &scene.warnings));
  auto brick = std::make_shared<BrickOf>();
  brick->whole = whole;
  brick->first = first;
  brick->value_range = brick->sample_range = scene.volume->range();
  scene.brick_of = brick;
  scene.source = path;
  scene.volume_source = volume_path;
  scene.inputs.insert(scene.inputs.begin(), {path, volume_path});
  if (source)  // (a detached NRRD's data file, a series' slices)
    for (const std::string& f : source->files)
      if (f != volume_path) scene.inputs.push_back(f);
  return scene;
}

Scene load_scene(const std::string& given) {
  // "-": the scene on standard input (relative paths from the working directory)
  if (given == "-") return parse_scene(read_scene_text(std::cin, "standard input"), "standard input", "");
  // (a directory's trailing slashes dropped, so that it has a name)
  std::string path = given;
  while (path.size() > 1 && path.back() == '/') path.pop_back();
  const std::size_t slash = path.find_last_of('/');
  // (a file in "/" has the directory "/", not "")
  const std::string dir = slash == std::string::npos ? "" : slash == 0 ? "/" : path.substr(0, slash);
  // A volume file on its own: the scene of defaults around it (README, "volume files")
  if (!io::format_of(path).empty()) {
    // (a dark background, so the default white opacity ramp shows)
    json scene = {{"volume", {{"file", slash == std::string::npos ? path : path == "/" ? "." : path.substr(slash + 1)}}},
                  {"render", {{"background", {0.02, 0.02, 0.03}}}}};
    return parse_scene(scene.dump(), path, dir);
  }
  const std::uint64_t size = io::check_input_file(path, "scene file");
  if (size > kMaxSceneBytes)
    throw InputError("scene file '" + path + "' has " + std::to_string(size) + " bytes, more than the " +
                     std::to_string(kMaxSceneBytes) + " a scene may have (volumes belong in volume files)");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path + ": cannot open scene file: " + std::strerror(errno));
  Scene scene = parse_scene(read_scene_text(in, path), path, dir);
  scene.inputs.insert(scene.inputs.begin(), path);
  return scene;
}

Scene default_scene() {
  Scene scene = parse_scene("{}", "built-in paper scene", "");
  // Closer than the generic default: the cube fills 0.8 of the box, so frame the cube
  scene.camera.eye = scene.camera.center + kPaperCubeHalf * (scene.camera.eye - scene.camera.center);
  // A dark background so the white cube shows in the preview
  scene.render.background = Vec3d(0.02, 0.02, 0.03);
  // Lit as in the paper: a point light above and to the left of the viewer, with shadows
  Light light;
  light.type = Light::Type::point;
  light.position = scene.camera.center + 255.0 / 256.0 * double(scene.volume->dims()[0]) * Vec3d(0.9, -0.6, 1.3);
  const double distance = length(light.position - scene.camera.center);
  light.intensity = Vec3d(4, 4, 4) * (distance * distance);  // 4 at the centre after 1/d^2
  scene.lights = {light};
  scene.render.shadows = true;
  scene.render.shadow_step = 2.0;
  scene.source = "built-in paper scene";
  return scene;
}

}  // namespace volcast
