// The render settings whose values are structured (settings_table.h): the level of a
// multiscale volume, the clip planes and the crop box, for the table in settings_table.cpp.
#include <cmath>
#include <initializer_list>
#include <string>
#include <utility>

#include "format.h"
#include "settings_table.h"

namespace volcast::table {

using json = nlohmann::json;
using json_read::Where;
using Kind = RenderKey::Kind;

// render.level (docs/model.md 15.2): an integer, "auto" or {"auto": PIXELS}; on the CLI
// --data-level (napari's name: --level is the transfer function's window/level)
RenderKey level_key() {
  RenderKey k = make_key("level", "sampling", Kind::level,
                     "N | auto | auto:PIXELS: the level of a multiscale volume (0 = full resolution)",
                     "the level of a multiscale volume the scene renders (an OME-Zarr store's pyramid, docs/model.md "
                     "section 15.2): `0` (default, full resolution), a level `N` (each level half the last along every "
                     "axis), `\"auto\"`: the coarsest level whose voxel projects to at most one pixel anywhere in the "
                     "box, with the camera and image size the scene has when it is loaded or updated, or "
                     "`{\"auto\": PIXELS}` for at most that many pixels. A volume of one level (every other file) is "
                     "level 0. On the CLI `--data-level N|auto|auto:PIXELS` (`--level` is the window/level's)");
  k.flag_name = "--data-level";
  k.read = [](RenderSettings& s, const json& v, const Where& at) {
    const std::string expected = "a level (an integer in [0, " + std::to_string(kMaxLevel) +
                                 "]), \"auto\" or {\"auto\": PIXELS}";
    if (v.is_string() && v.get<std::string>() == "auto") {
      s.level = 0;
      s.level_auto = 1.0;
    } else if (v.is_object()) {
      json_read::check_keys(v, at, {"auto"});
      if (!v.contains("auto")) (at / "auto").fail("is required: the pixels a voxel may cover on screen, a number > 0");
      const double pixels = json_read::as_number(v["auto"], at / "auto");
      if (!(std::isfinite(pixels) && pixels > 0))
        (at / "auto").fail("the pixels a voxel may cover must be a finite number > 0, got " + num(pixels));
      s.level = 0;
      s.level_auto = pixels;
    } else if (v.is_number_integer()) {
      const std::int64_t n = v.is_number_unsigned() && v.get<std::uint64_t>() > std::uint64_t(kMaxLevel) ? kMaxLevel + 1
                                                                                                          : v.get<std::int64_t>();
      if (n < 0 || n > kMaxLevel) at.fail("expected " + expected + ", got " + v.dump());
      s.level = int(n);
      s.level_auto.reset();
    } else {
      at.fail("expected " + expected + ", got " + (v.is_string() ? "'" + v.get<std::string>() + "'" : v.dump()));
    }
  };
  k.value = [](const RenderSettings& s) {
    if (!s.level_auto) return json(s.level);
    return *s.level_auto == 1.0 ? json("auto") : json{{"auto", *s.level_auto}};
  };
  k.show = [value = k.value](const RenderSettings& s) { return value(s).dump(); };
  return k;
}

// An object-valued setting's JSON: false for null (the setting unset); otherwise an object
// of `keys` only, with each of `required` present (the error adds the key's hint)
bool settings_object(const json& v, const Where& at, std::initializer_list<const char*> keys,
                     std::initializer_list<std::pair<const char*, const char*>> required) {
  if (v.is_null()) return false;
  json_read::require_object(v, at);
  json_read::check_keys(v, at, keys);
  for (const auto& [key, hint] : required)
    if (!v.contains(key)) (at / key).fail(std::string("is required") + hint);
  return true;
}

RenderKey clip_planes_key() {
  RenderKey k = make_key("clip_planes", "sampling", Kind::json,
                     "JSON [{\"point\": [x,y,z], \"normal\": [x,y,z]}, ...]: keep each normal's side",
                     "`[{\"point\": [x, y, z], \"normal\": [x, y, z]}, ...]`, at most 8 (default none): world "
                     "planes, each keeping the side its normal points to; every ray's interval is clipped "
                     "analytically, so cut faces have no stair steps (docs/model.md section 3); on the CLI the "
                     "JSON text");
  k.read = [](RenderSettings& s, const json& v, const Where& at) {
    if (!v.is_array()) at.fail("expected an array of {\"point\", \"normal\"} objects, got " + json_read::type_name(v));
    s.clip_planes.clear();
    for (std::size_t i = 0; i < v.size(); ++i) {
      const Where e = at[i];
      json_read::require_object(v[i], e);
      json_read::check_keys(v[i], e, {"point", "normal"});
      if (!v[i].contains("point")) (e / "point").fail("is required");
      if (!v[i].contains("normal")) (e / "normal").fail("is required");
      ClipPlane plane;
      plane.point = json_read::as_vec3(v[i]["point"], e / "point");
      plane.normal = json_read::as_vec3(v[i]["normal"], e / "normal");
      s.clip_planes.push_back(plane);
    }
  };
  k.show = [](const RenderSettings& s) {
    json out = json::array();
    for (const ClipPlane& p : s.clip_planes)
      out.push_back({{"point", {p.point.x, p.point.y, p.point.z}}, {"normal", {p.normal.x, p.normal.y, p.normal.z}}});
    return out.dump();
  };
  k.value = [show = k.show](const RenderSettings& s) { return json::parse(show(s)); };
  return k;
}

RenderKey crop_key() {
  RenderKey k = make_key("crop", "sampling", Kind::json, "JSON {\"min\": [x,y,z], \"max\": [x,y,z], \"invert\": false} or null",
                     "`{\"min\": [x, y, z], \"max\": [x, y, z], \"invert\": false}` or null (default): a world box "
                     "that keeps the volume inside it, or with `invert` true cuts it away (the cut-away view); clipped "
                     "analytically like the planes (docs/model.md section 3); on the CLI the JSON text");
  k.read = [](RenderSettings& s, const json& v, const Where& at) {
    if (!settings_object(v, at, {"min", "max", "invert"}, {{"min", ""}, {"max", ""}})) {
      s.crop.reset();
      return;
    }
    CropBox box;
    box.min = json_read::as_vec3(v["min"], at / "min");
    box.max = json_read::as_vec3(v["max"], at / "max");
    if (v.contains("invert")) box.invert = json_read::as_bool(v["invert"], at / "invert");
    s.crop = box;
  };
  k.show = [](const RenderSettings& s) {
    if (!s.crop) return std::string("null");
    const CropBox& b = *s.crop;
    return json{{"min", {b.min.x, b.min.y, b.min.z}}, {"max", {b.max.x, b.max.y, b.max.z}}, {"invert", b.invert}}.dump();
  };
  k.value = [show = k.show](const RenderSettings& s) { return s.crop ? json::parse(show(s)) : json(); };
  return k;
}

}  // namespace volcast::table
