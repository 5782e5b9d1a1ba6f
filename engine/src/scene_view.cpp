// The scene's view sections (scene_parse.h): camera, lights, material, and their defaults.
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "json_read.h"
#include "scene_parse.h"
#include "volcast/defaults.h"
#include "volcast/error.h"
#include "volcast/views.h"

namespace volcast {

using nlohmann::json;
using namespace json_read;

namespace {

// A camera section: the keys it gives over `base` (the framing of the box's bounding sphere:
// a scene that gives a camera, even in part, keeps the camera it had before the defaults of
// docs/model.md section 16, which are for scenes without one)
Camera parse_camera(const json& c, const Where& at, const Camera& base) {
  require_object(c, at);
  check_keys(c, at, {"eye", "center", "up", "projection", "view_height", "fov_y", "width", "height"});
  Camera cam = base;
  if (c.contains("projection")) cam.projection = as_choice(c["projection"], at / "projection", parse_projection);
  if (c.contains("center")) cam.center = as_vec3(c["center"], at / "center");
  if (c.contains("eye")) {
    cam.eye = as_vec3(c["eye"], at / "eye");
  } else if (c.contains("center")) {
    // Keep the default viewing direction and distance around the given centre
    cam.eye = cam.center + (base.eye - base.center);
  }
  if (c.contains("up")) cam.up = as_vec3(c["up"], at / "up");
  if (c.contains("view_height")) cam.view_height = as_number(c["view_height"], at / "view_height");
  if (c.contains("fov_y")) cam.fov_y = as_number(c["fov_y"], at / "fov_y");
  if (c.contains("width")) cam.width = int(as_integer(c["width"], at / "width", 1, 1 << 16));
  if (c.contains("height")) cam.height = int(as_integer(c["height"], at / "height", 1, 1 << 16));
  cam.validate(at.prefix());
  return cam;
}

}  // namespace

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

// The sections after the volumes: camera (its defaults framing `box`, or for one volume its
// visible content from the patient frame's default view: `defaults`), render (its defaults
// from `volume`), lights (one volume: a headlight by default), ambient, material
void parse_view(const json& root, const Where& top, const Volume& box, const Volume& volume, Scene& scene,
                bool defaults) {
  if (root.contains("camera")) {
    scene.camera = parse_camera(root["camera"], top / "camera", default_camera(box));
  } else if (defaults) {
    scene.camera = default_view_camera(volume, scene.by_label ? nullptr : &scene.transfer,
                                       volume_file_frame(scene.volume_source), &scene.notes.emplace_back());
  } else {
    scene.camera = default_camera(box);
  }
  scene.render = parse_render(root.contains("render") ? root["render"] : json::object(), top / "render", volume);
  if (root.contains("lights")) {
    scene.lights = parse_lights(root["lights"], top / "lights");
  } else if (defaults) {
    scene.lights = {headlight(scene.camera)};
    scene.defaulted.push_back("lights");
    if (scene.render.shading.value_or(true))
      scene.notes.push_back("lights: a headlight (one directional light along the view; the scene gives no lights); "
                            "--light none, \"lights\" or render.shading false in a scene choose another");
  }
  if (root.contains("ambient")) scene.ambient = as_colour(root["ambient"], top / "ambient");
  if (root.contains("material")) scene.material = parse_material(root["material"], top / "material");
}

}  // namespace volcast
