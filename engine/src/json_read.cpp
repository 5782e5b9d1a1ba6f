// The scene reader's kit (json_read.h).
#include "json_read.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>

namespace volcast::json_read {

std::string type_name(const json& j) {
  if (j.is_number_integer()) return "integer " + j.dump();
  if (j.is_number()) return "number " + j.dump();
  if (j.is_string()) return "string " + j.dump();
  if (j.is_boolean()) return "boolean " + j.dump();
  if (j.is_null()) return "null";
  if (j.is_array()) return "an array of " + std::to_string(j.size());
  return "an object";
}

std::string join(std::initializer_list<const char*> keys) {
  std::string out;
  for (const char* k : keys) out += (out.empty() ? "" : ", ") + std::string(k);
  return out;
}

// Duplicate keys in valid JSON text: nlohmann keeps the last value silently, so a scene
// that sets "step" twice would render with whichever came last. A scan of the text (already
// parsed, so well formed) tracks each object's keys with their byte offsets.
// (nlohmann's lexer takes a NUL byte for the end of the input, so "{}\0anything" would
// parse as {})
void check_no_nul(const std::string& text, const std::string& name) {
  const std::size_t at = text.find('\0');
  if (at != std::string::npos)
    throw InputError(name + ": invalid JSON at byte " + std::to_string(at) +
                     ": a NUL byte (JSON text holds none; is this a binary file?)");
}

json parse_text(const std::string& text, const std::string& name) {
  check_no_nul(text, name);
  json root;
  try {
    root = json::parse(text);
  } catch (const json::parse_error& e) {
    // nlohmann's message names the byte; keep it, and the file
    throw InputError(name + ": invalid JSON at byte " + std::to_string(e.byte) + ": " + e.what());
  } catch (const json::out_of_range& e) {
    // A number beyond double's range (1e400): the message quotes the number
    throw InputError(name + ": invalid JSON: " + e.what() + " (numbers must lie within +-1.8e308)");
  }
  check_duplicate_keys(text, name);
  return root;
}

void check_duplicate_keys(const std::string& text, const std::string& name) {
  struct Frame {
    bool object = false;
    bool want_key = true;
    std::size_t index = 0;
    std::string key;
    std::map<std::string, std::size_t> seen;
  };
  std::vector<Frame> stack;
  auto line_of = [&](std::size_t at) { return 1 + std::count(text.begin(), text.begin() + std::ptrdiff_t(at), '\n'); };
  for (std::size_t i = 0; i < text.size(); ++i) {
    const char c = text[i];
    if (c == '"') {
      std::size_t j = i + 1;
      while (j < text.size() && text[j] != '"') j += text[j] == '\\' ? 2 : 1;
      if (!stack.empty() && stack.back().object && stack.back().want_key) {
        Frame& f = stack.back();
        const json decoded = json::parse(text.substr(i, j + 1 - i), nullptr, false);
        const std::string key = decoded.is_string() ? decoded.get<std::string>() : text.substr(i, j + 1 - i);
        if (const auto it = f.seen.find(key); it != f.seen.end()) {
          std::string path;
          for (std::size_t k = 0; k + 1 < stack.size(); ++k)
            path += stack[k].object ? (path.empty() ? "" : ".") + stack[k].key : "[" + std::to_string(stack[k].index) + "]";
          path += (path.empty() ? "" : ".") + key;
          throw InputError(name + ": " + path + ": the key appears twice, at byte " + std::to_string(it->second) +
                           " (line " + std::to_string(line_of(it->second)) + ") and at byte " + std::to_string(i) +
                           " (line " + std::to_string(line_of(i)) + "); keep one");
        }
        f.seen[key] = i;
        f.key = key;
        f.want_key = false;
      }
      i = j;
    } else if (c == '{' || c == '[') {
      stack.emplace_back();
      stack.back().object = c == '{';
    } else if ((c == '}' || c == ']') && !stack.empty()) {
      stack.pop_back();
    } else if (c == ',' && !stack.empty()) {
      if (stack.back().object) stack.back().want_key = true;
      else ++stack.back().index;
    }
  }
}

const json& require_object(const json& j, const Where& at) {
  if (!j.is_object()) at.fail("expected an object, got " + type_name(j));
  return j;
}

void check_keys(const json& obj, const Where& at, std::initializer_list<const char*> allowed) {
  check_keys(obj, at, std::vector<std::string>(allowed.begin(), allowed.end()));
}

void check_keys(const json& obj, const Where& at, const std::vector<std::string>& allowed) {
  for (auto it = obj.begin(); it != obj.end(); ++it) {
    if (std::find(allowed.begin(), allowed.end(), it.key()) != allowed.end()) continue;
    std::string list;
    for (const std::string& k : allowed) list += (list.empty() ? "" : ", ") + k;
    (at / it.key()).fail("unknown key '" + it.key() + "', expected one of: " + list);
  }
}

double as_number(const json& j, const Where& at) {
  if (!j.is_number()) at.fail("expected a number, got " + type_name(j));
  const double v = j.get<double>();
  if (!std::isfinite(v)) at.fail("expected a finite number");
  return v;
}

std::string as_string(const json& j, const Where& at) {
  if (!j.is_string()) at.fail("expected a string, got " + type_name(j));
  return j.get<std::string>();
}

std::int64_t as_integer(const json& j, const Where& at, std::int64_t lo, std::int64_t hi) {
  if (!j.is_number_integer()) at.fail("expected an integer, got " + type_name(j));
  if (j.is_number_unsigned() && j.get<std::uint64_t>() > std::uint64_t(std::numeric_limits<std::int64_t>::max()))
    at.fail("expected an integer in [" + std::to_string(lo) + ", " + std::to_string(hi) + "], got " + j.dump());
  const std::int64_t v = j.get<std::int64_t>();
  if (v < lo || v > hi)
    at.fail("expected an integer in [" + std::to_string(lo) + ", " + std::to_string(hi) + "], got " + j.dump());
  return v;
}

bool as_bool(const json& j, const Where& at) {
  if (!j.is_boolean()) at.fail("expected true or false, got " + type_name(j));
  return j.get<bool>();
}

const json& as_array(const json& j, const Where& at, std::size_t n) {
  if (!j.is_array() || j.size() != n)
    at.fail("expected an array of " + std::to_string(n) + " numbers, got " + type_name(j));
  return j;
}

Vec3d as_vec3(const json& j, const Where& at) {
  as_array(j, at, 3);
  return {as_number(j[0], at[0]), as_number(j[1], at[1]), as_number(j[2], at[2])};
}

Vec3d as_colour(const json& j, const Where& at) {
  const Vec3d c = j.is_number() ? Vec3d(as_number(j, at), as_number(j, at), as_number(j, at)) : as_vec3(j, at);
  if (c.x < 0 || c.y < 0 || c.z < 0) at.fail("expected values >= 0, got " + j.dump());
  return c;
}

Vec3d as_positive_vec3(const json& j, const Where& at) {
  const Vec3d v = as_vec3(j, at);
  for (std::size_t a = 0; a < 3; ++a)
    if (!(v[int(a)] > 0)) at[a].fail("expected a number > 0, got " + j[a].dump());
  return v;
}

Dims as_dims(const json& j, const Where& at) {
  if (!j.is_array() || j.size() != 3) at.fail("expected an array of 3 integers, got " + type_name(j));
  Dims d{};
  for (std::size_t a = 0; a < 3; ++a) {
    if (!j[a].is_number_integer()) at[a].fail("expected an integer >= 1, got " + type_name(j[a]));
    if (!j[a].is_number_unsigned() || j[a].get<std::uint64_t>() == 0)
      at[a].fail("expected an integer >= 1, got " + j[a].dump());
    d[a] = j[a].get<std::uint64_t>();
  }
  return d;
}

}  // namespace volcast::json_read
