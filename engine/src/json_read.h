// The scene reader's kit (issue 18 item 3): where a value sits (file and key path), and
// the typed reads of JSON values that name it in every error ("scene.json: camera.eye[1]:
// expected a number, got string \"x\""). Used by the scene parser and the render-settings
// table.
#pragma once

#include <cstdint>
#include <initializer_list>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "volcast/error.h"
#include "volcast/vec.h"
#include "volcast/volume.h"

namespace volcast::json_read {

using json = nlohmann::json;

// Where a value sits: the scene file and the key path inside it ("camera.eye[1]").
struct Where {
  const std::string& file;
  std::string path;

  Where operator/(const std::string& key) const { return {file, path.empty() ? key : path + "." + key}; }
  Where operator[](std::size_t i) const { return {file, path + "[" + std::to_string(i) + "]"}; }
  [[noreturn]] void fail(const std::string& what) const {
    throw InputError(file + ": " + (path.empty() ? std::string("top level") : path) + ": " + what);
  }
  std::string prefix() const { return file + ": " + path; }
};

// "integer 3", "string \"x\"", "an array of 2", ...
std::string type_name(const json& j);
std::string join(std::initializer_list<const char*> keys);

// Text checks before and after nlohmann's parse: a NUL byte (which ended nlohmann's input)
// and a key twice in one object (nlohmann keeps the last silently), with byte offsets
void check_no_nul(const std::string& text, const std::string& name);
void check_duplicate_keys(const std::string& text, const std::string& name);
// The JSON text parsed with both checks, its errors naming `name` and the byte
json parse_text(const std::string& text, const std::string& name);

const json& require_object(const json& j, const Where& at);
// Unknown keys are errors: a typo must not be silently ignored
void check_keys(const json& obj, const Where& at, std::initializer_list<const char*> allowed);
void check_keys(const json& obj, const Where& at, const std::vector<std::string>& allowed);

double as_number(const json& j, const Where& at);  // finite
std::string as_string(const json& j, const Where& at);
std::int64_t as_integer(const json& j, const Where& at, std::int64_t lo, std::int64_t hi);
bool as_bool(const json& j, const Where& at);
const json& as_array(const json& j, const Where& at, std::size_t n);
Vec3d as_vec3(const json& j, const Where& at);
Vec3d as_colour(const json& j, const Where& at);         // a number (grey) or [r, g, b], each >= 0
Vec3d as_positive_vec3(const json& j, const Where& at);  // each > 0
Dims as_dims(const json& j, const Where& at);             // 3 integers >= 1

// A string parsed by `parse` (a parse_* of settings.h), its error under the key path
template <class Parse>
auto as_choice(const json& j, const Where& at, Parse parse) {
  const std::string s = as_string(j, at);
  try {
    return parse(s);
  } catch (const InputError& e) {
    at.fail(e.what());
  }
}

}  // namespace volcast::json_read
