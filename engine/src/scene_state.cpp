// A scene's state as JSON (scene_state_json, volcast/scene.h): the camera, transfer function,
// lights, material and render settings a scene file would need to render it again.
#include <nlohmann/json.hpp>
#include <string>

#include "settings_table.h"
#include "volcast/scene.h"

namespace volcast {

using nlohmann::json;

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

}  // namespace volcast
