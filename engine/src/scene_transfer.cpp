// Scene files' transfer functions (docs/model.md section 5): control points, presets moved by
// window and level or a range, label maps, 2D boxes and functions by label, each error with
// its key path; and the default when a scene names none. (scene.cpp reads the rest.)
#include "scene_parse.h"

#include <cmath>
#include <cstdint>
#include <limits>
#include <map>
#include <string>
#include <vector>

#include "format.h"
#include "volcast/error.h"
#include "volcast/scene.h"
#include "volume_range.h"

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

}  // namespace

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
// preset), 2D boxes or a label map of the intensity volume, all with the one
// transfer.opacity_unit_distance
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
    if (it.value().contains("opacity_unit_distance"))
      (kat / "opacity_unit_distance")
          .fail("is set once for every label, as transfer.opacity_unit_distance");
    const TransferFunction f = parse_transfer(it.value(), kat, volume);
    functions[label] = f.kind() == TransferFunction::Kind::boxes    ? TransferFunction::from_boxes(f.boxes(), unit)
                       : f.kind() == TransferFunction::Kind::labels ? TransferFunction::from_labels(f.labels(), unit)
                                                                    : TransferFunction::from_points(f.points(), unit);
  }
}

}  // namespace volcast
