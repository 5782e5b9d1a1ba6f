// Every render setting, defined once (issue 18 item 2): its key under the scene file's
// "render", the CLI flag made from it (`--` and the key with '-' for '_'), the kind of value
// and its range or choices, a one-line help, the README's documentation, and how it reads
// from JSON into RenderSettings and prints from it. The scene parser (parse_render), the
// CLI (which turns its flags into a "render" object for update_scene, as Python's keyword
// settings are), `volcast settings` and the README's settings reference all come from it.
// Adding a render setting touches settings.h (the field and its validation), this table,
// the renderers that implement it and the docs; nothing else.
#pragma once

#include <cstdint>
#include <functional>
#include <initializer_list>
#include <utility>
#include <string>
#include <vector>

#include "json_read.h"
#include "volcast/settings.h"

namespace volcast {

struct RenderKey {
  enum class Kind { number, integer, boolean, choice, colour, occlusion, json, level };
  std::string key;       // under "render"
  std::string group;     // the README's group: "sampling", "accuracy" or "modes"
  Kind kind = Kind::number;
  std::int64_t lo = 0, hi = 0;       // integers
  std::vector<std::string> choices;  // choices, from enum_names.h
  std::string help;                  // one line for the CLI
  std::string doc;                   // the README's entry (Markdown)
  std::function<void(RenderSettings&, const nlohmann::json&, const json_read::Where&)> read;
  std::function<std::string(const RenderSettings&)> show;  // the value, as the JSON would spell it
  // The value as JSON, exact (numbers round-trip); null where unset (derived, or none): the
  // key left out then reads the same (scene_state_json)
  std::function<nlohmann::json(const RenderSettings&)> value;
  bool derived_default = false;  // the scene derives the default from the volume (step: one voxel)

  std::string flag_name;         // the CLI flag where it is not made from the key
  std::string flag() const;  // "--early-termination", or flag_name
};

const std::vector<RenderKey>& render_keys();

// What the table is made of: a key's fields, and the keys whose values are structured
// (settings_keys.cpp: render.level, clip_planes, crop)
namespace table {
RenderKey make_key(const char* key, const char* group, RenderKey::Kind kind, const char* help, const char* doc);
RenderKey level_key();
RenderKey clip_planes_key();
RenderKey crop_key();
// An object-valued setting's JSON: false for null (the setting unset); otherwise an object
// of `keys` only, with each of `required` present (the error adds the key's hint)
bool settings_object(const nlohmann::json& v, const json_read::Where& at, std::initializer_list<const char*> keys,
                     std::initializer_list<std::pair<const char*, const char*>> required);
}  // namespace table
std::vector<std::string> render_key_names();

// A flag's text as the JSON value of its key ("0.5" -> 0.5, "mip" -> "mip", "true" -> true,
// "0.1,0.2,0.3" -> [0.1, 0.2, 0.3], "none" -> null, "2,16" -> {"radius": 2, "directions": 16}
// for ambient occlusion, JSON text as itself for the structured keys); InputError naming the flag
nlohmann::json flag_value(const RenderKey& key, const std::string& text);

// The README's reference of the render keys (between its "render keys" markers)
std::string render_keys_markdown();

}  // namespace volcast
