// Batches of frames (volcast/frames.h)
#include "volcast/frames.h"

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>

#include "settings_table.h"
#include "volcast/error.h"

namespace volcast {
namespace {

constexpr int kMaxFrames = 1000000;  // a batch's frames (their numbers are file names)

std::vector<std::string> split(const std::string& text, char sep) {
  std::vector<std::string> parts;
  std::size_t begin = 0;
  for (;;) {
    const std::size_t at = text.find(sep, begin);
    parts.push_back(text.substr(begin, at == std::string::npos ? std::string::npos : at - begin));
    if (at == std::string::npos) return parts;
    begin = at + 1;
  }
}

double parse_real(const std::string& text, const std::string& where, const char* what) {
  errno = 0;
  char* end = nullptr;
  const double v = text.empty() ? NAN : std::strtod(text.c_str(), &end);
  if (text.empty() || end != text.c_str() + text.size() || errno == ERANGE || !std::isfinite(v))
    throw InputError(where + ": " + what + ": expected a finite number, got '" + text + "'");
  return v;
}

int parse_count(const std::string& text, const std::string& where, const char* what, int lo) {
  errno = 0;
  char* end = nullptr;
  const long v = text.empty() ? 0 : std::strtol(text.c_str(), &end, 10);
  if (text.empty() || end != text.c_str() + text.size() || errno == ERANGE || v < lo || v > kMaxFrames)
    throw InputError(where + ": " + what + ": expected an integer from " + std::to_string(lo) + " to " +
                     std::to_string(kMaxFrames) + ", got '" + text + "'");
  return int(v);
}

// An integer key's end must be an integer in the key's range: a fractional end was rounded
// silently, and one beyond int64 became -9223372036854775808 in the conversion
void check_integer_end(double v, const std::string& text, const RenderKey& key, const std::string& where,
                       const char* what) {
  if (v == std::floor(v) && v >= double(key.lo) && v <= double(key.hi)) return;
  throw InputError(where + ": " + what + ": render." + key.key + " is an integer from " + std::to_string(key.lo) +
                   " to " + std::to_string(key.hi) + ", got '" + text + "'" +
                   (v == std::floor(v) ? " (out of range)" : " (not a whole number)"));
}

// v turned by `radians` about the unit axis k (Rodrigues)
Vec3d rotate(const Vec3d& v, const Vec3d& k, double radians) {
  const double c = std::cos(radians), s = std::sin(radians);
  return c * v + s * cross(k, v) + (1 - c) * dot(k, v) * k;
}

std::string number(double v) {
  char text[32];
  std::snprintf(text, sizeof text, "%.6g", v);
  return text;
}

}  // namespace

FrameBatch::FrameBatch(const std::string& spec, const Scene& scene, const std::string& where)
    : spec_(spec), where_(where), camera_(scene.camera), lights_(scene.lights), transfer_(scene.transfer) {
  const std::vector<std::string> parts = split(spec, ':');
  const std::string at = where + " '" + spec + "'";
  const std::string forms = "orbit:N[:DEGREES], KEY:A:B:N (a render setting), shift:A:B:N or time";
  if (parts[0] == "orbit") {
    if (parts.size() < 2 || parts.size() > 3) throw InputError(at + ": expected orbit:N or orbit:N:DEGREES");
    kind_ = Kind::orbit;
    count_ = parse_count(parts[1], at, "the frame count N", 1);
    if (parts.size() == 3) degrees_ = parse_real(parts[2], at, "DEGREES");
    return;
  }
  if (parts[0] == "time") {
    if (parts.size() != 1) throw InputError(at + ": 'time' takes no arguments (every step of the series)");
    kind_ = Kind::time;
    count_ = scene.time_steps();
    return;
  }
  if (parts.size() != 4)
    throw InputError(at + ": expected " + forms + "; '" + parts[0] + "' is none of them");
  a_ = parse_real(parts[1], at, "A (the first frame's value)");
  b_ = parse_real(parts[2], at, "B (the last frame's value)");
  count_ = parse_count(parts[3], at, "the frame count N", 1);
  if (parts[0] == "shift") {
    kind_ = Kind::shift;
    if (scene.by_label) throw InputError(at + ": shift moves the scene's transfer function; transfer.by_label has one per label");
    if (transfer_.kind() == TransferFunction::Kind::labels)
      throw InputError(at + ": shift slides control points or 2D boxes along the value axis; a label map's colours are per label");
    Scene probe = scene;  // both ends must give a valid function (finite values)
    apply(probe, 0);
    apply(probe, count_ - 1);
    return;
  }
  kind_ = Kind::setting;
  key_ = parts[0];
  const RenderKey* found = nullptr;
  for (const RenderKey& k : render_keys())
    if (k.key == key_) found = &k;
  if (!found)
    throw InputError(at + ": '" + key_ + "' is not a render setting (volcast settings lists them), nor orbit, shift or time");
  if (found->kind != RenderKey::Kind::number && found->kind != RenderKey::Kind::integer)
    throw InputError(at + ": render." + key_ + " is not a number; a sweep goes over a number or integer setting");
  if (key_ == "tolerance")  // (docs/model.md 18.1: a batch keeps one choice, made before its frames)
    throw InputError(at + ": render.tolerance is not swept: a batch chooses its settings once for every frame; "
                          "render one batch per tolerance (--tolerance E)");
  integer_ = found->kind == RenderKey::Kind::integer;
  if (integer_) {  // the ends as given, before any conversion (1e300 to int64 overflows)
    check_integer_end(a_, parts[1], *found, at, "A (the first frame's value)");
    check_integer_end(b_, parts[2], *found, at, "B (the last frame's value)");
  }
  Scene probe = scene;  // both ends checked now, before any frame renders
  apply(probe, 0);
  apply(probe, count_ - 1);
}

double FrameBatch::value(int i) const {
  // The ends exactly as given; integer settings take the nearest integer, ends included
  const double v = count_ == 1 || i == 0 ? a_ : i == count_ - 1 ? b_ : a_ + (b_ - a_) * double(i) / double(count_ - 1);
  return integer_ ? std::round(v) : v;
}

std::string FrameBatch::describe(int i) const {
  switch (kind_) {
    case Kind::orbit: return "orbit " + number(degrees_ * double(i) / double(count_)) + " degrees";
    case Kind::setting: return "render." + key_ + " " + number(value(i));
    case Kind::shift: return "transfer shifted by " + number(value(i));
    case Kind::time: return "time step " + std::to_string(i);
  }
  return "";
}

void FrameBatch::apply(Scene& scene, int i, std::vector<std::string>* warnings) const {
  if (i < 0 || i >= count_)
    throw InputError("frame " + std::to_string(i) + " of '" + spec_ + "' does not exist: the batch has frames 0 to " +
                     std::to_string(count_ - 1));
  switch (kind_) {
    case Kind::orbit: {
      const Vec3d axis = normalize(camera_.up);
      const double radians = degrees_ * double(i) / double(count_) * (M_PI / 180.0);
      scene.camera.eye = camera_.center + rotate(camera_.eye - camera_.center, axis, radians);
      scene.lights = lights_;
      for (Light& l : scene.lights) {
        l.position = camera_.center + rotate(l.position - camera_.center, axis, radians);
        l.direction = rotate(l.direction, axis, radians);
      }
      return;
    }
    case Kind::setting: {
      const double v = value(i);
      nlohmann::json render;
      if (integer_) render[key_] = std::int64_t(v);
      else render[key_] = v;
      update_scene(scene, nlohmann::json{{"render", render}}.dump(), where_ + " '" + spec_ + "', frame " + std::to_string(i));
      return;
    }
    case Kind::shift: {
      const double d = value(i);
      if (transfer_.kind() == TransferFunction::Kind::boxes) {
        std::vector<TransferBox> boxes = transfer_.boxes();
        for (TransferBox& b : boxes) b.value_lo += d, b.value_hi += d;
        scene.transfer = TransferFunction::from_boxes(boxes, transfer_.opacity_unit_distance());
      } else {
        std::vector<ControlPoint> points = transfer_.points();
        for (ControlPoint& p : points) p.value += d;
        scene.transfer = TransferFunction::from_points(points, transfer_.opacity_unit_distance());
      }
      return;
    }
    case Kind::time: set_time(scene, i, warnings); return;
  }
}

Shard parse_shard(const std::string& text, const std::string& where) {
  const std::vector<std::string> parts = split(text, '/');
  const std::string at = where + " '" + text + "'";
  if (parts.size() != 2) throw InputError(at + ": expected K/N, shard K (from 0) of N");
  Shard s;
  s.count = parse_count(parts[1], at, "the shard count N", 1);
  s.index = parse_count(parts[0], at, "the shard K", 0);
  if (s.index >= s.count)
    throw InputError(at + ": shard K counts from 0, so K must be below N = " + std::to_string(s.count));
  return s;
}

std::vector<int> shard_frames(int count, const Shard& shard) {
  std::vector<int> frames;
  for (int i = shard.index; i < count; i += shard.count) frames.push_back(i);
  return frames;
}

}  // namespace volcast
