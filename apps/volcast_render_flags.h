// volcast render's flags (apps/volcast_render_flags.cpp): their values parsed, and applied over
// the scene as the scene file's keys (through update_scene), errors naming the flag and the key.
#pragma once

#include <map>
#include <nlohmann/json.hpp>
#include <string>
#include <utility>

#include "volcast/error.h"
#include "volcast/scene.h"
#include "volcast_render.h"

// Parses a flag's value with `parse`, naming the flag in the error.
template <class Parse>
auto parse_flag(const char* name, Parse parse, const std::string& value) {
  try {
    return parse(value);
  } catch (const volcast::InputError& e) {
    throw volcast::InputError(std::string(name) + ": " + e.what());
  }
}

// "WxH" with W, H >= 1
std::pair<int, int> parse_size(const std::string& s);
// --time's step: an integer in [0, steps)
int parse_time(const std::string& text, int steps);

// An update_scene from the command line, its errors naming the flag beside the key:
// `flags` maps a key path ("transfer.preset") to its flag
void update_from_flags(volcast::Scene& scene, const nlohmann::json& sections,
                       const std::map<std::string, std::string>& flags);

// The render-setting flags given (--step, --mode, ...), as the scene file's "render" object
void apply_setting_flags(const RenderArgs& a, volcast::Scene& scene);
// --preset NAME, --window W, --level L: the scene file's {"transfer": {"preset": ...}}
void apply_transfer_flags(const RenderArgs& a, volcast::Scene& scene);
// --light headlight | none: the scene's lights replaced
void apply_light_flag(const RenderArgs& a, volcast::Scene& scene);
