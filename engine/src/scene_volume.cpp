// A scene file's "volume" section: a generator, a raw file or a volume file (scene_volume.h).
#include "scene_volume.h"

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "format.h"
#include "io/volume_io.h"
#include "volcast/error.h"
#include "volcast/generators.h"
#include "volcast/scene.h"

namespace volcast {

using nlohmann::json;
using namespace json_read;

namespace {

// Reads dims, dtype, spacing and origin and checks the size and memory before anything
// is allocated.
Grid parse_grid(const json& v, const Where& at, Dims default_dims, DataType type) {
  Grid grid;
  grid.dims = v.contains("dims") ? as_dims(v["dims"], at / "dims") : default_dims;
  if (v.contains("spacing")) grid.spacing = as_positive_vec3(v["spacing"], at / "spacing");
  if (v.contains("origin")) grid.origin = as_vec3(v["origin"], at / "origin");
  const std::string where = (at / "dims").prefix();
  try {
    check_fits_in_memory(checked_volume_bytes(grid.dims, type, where), where);
  } catch (const InputError& e) {
    throw InputError(e.what());
  }
  return grid;
}

std::string resolve(const std::string& base_dir, const std::string& path) {
  if (path.empty() || path[0] == '/' || base_dir.empty()) return path;
  return base_dir + "/" + path;
}

}  // namespace

ParsedVolume parse_volume(const json& v, const Where& at, const std::string& base_dir,
                          std::vector<std::string>* warnings) {
  require_object(v, at);
  const bool has_gen = v.contains("generator"), has_file = v.contains("file");
  if (has_gen == has_file) at.fail("expected exactly one of 'generator' or 'file'");
  ParsedVolume out;

  // A format that carries its own geometry (NRRD, MetaImage, NIfTI, DICOM): nothing else. A
  // directory (DICOM) given with raw keys stays a raw file, which it cannot be
  const std::string format = has_file ? io::format_of(resolve(base_dir, as_string(v["file"], at / "file"))) : "";
  if (!format.empty() && !(format == "dicom" && (v.contains("dims") || v.contains("dtype")))) {
    check_keys(v, at, {"file"});
    const std::string path = resolve(base_dir, as_string(v["file"], at / "file"));
    try {
      out.volume = std::make_shared<const Volume>(io::read_volume_file(path, warnings));
    } catch (const InputError& e) {
      throw InputError((at / "file").prefix() + ": " + e.what());
    }
    out.source = path;
    return out;
  }
  if (has_file) {
    check_keys(v, at, {"file", "dims", "dtype", "spacing", "origin", "endian", "offset"});
    RawFileSpec spec;
    spec.path = resolve(base_dir, as_string(v["file"], at / "file"));
    if (!v.contains("dims")) (at / "dims").fail("is required for a raw volume file");
    if (!v.contains("dtype")) (at / "dtype").fail("is required for a raw volume file (uint8, uint16, int16, float32)");
    spec.type = as_choice(v["dtype"], at / "dtype", parse_data_type);
    if (v.contains("endian")) {
      const std::string e = as_string(v["endian"], at / "endian");
      if (e == "little") spec.endian = Endian::little;
      else if (e == "big") spec.endian = Endian::big;
      else (at / "endian").fail("unknown endian '" + e + "', expected one of: little, big");
    }
    if (v.contains("offset"))
      spec.offset = std::uint64_t(as_integer(v["offset"], at / "offset", 0, std::numeric_limits<std::int64_t>::max()));
    spec.grid = parse_grid(v, at, {}, spec.type);
    out.volume = std::make_shared<const Volume>(load_raw(spec, (at / "file").prefix(), warnings));
    out.source = spec.path;
    return out;
  }

  const GeneratorKind kind = as_choice(v["generator"], at / "generator", parse_generator_kind);
  switch (kind) {
    case GeneratorKind::paper: check_keys(v, at, {"generator", "dims", "dtype", "spacing", "origin"}); break;
    case GeneratorKind::constant: check_keys(v, at, {"generator", "dims", "dtype", "spacing", "origin", "value"}); break;
    case GeneratorKind::sphere:
      check_keys(v, at, {"generator", "dims", "dtype", "spacing", "origin", "value", "center", "radius"});
      break;
    case GeneratorKind::linear:
      check_keys(v, at, {"generator", "dims", "dtype", "spacing", "origin", "axis", "v0", "v1"});
      break;
    case GeneratorKind::marschner_lobb: check_keys(v, at, {"generator", "dims", "dtype", "spacing", "origin"}); break;
    case GeneratorKind::gaussian: check_keys(v, at, {"generator", "dims", "dtype", "spacing", "origin", "sigma"}); break;
  }
  GeneratorParams p;
  p.kind = kind;
  const bool paper = kind == GeneratorKind::paper;
  p.type = v.contains("dtype") ? as_choice(v["dtype"], at / "dtype", parse_data_type)
                               : (paper ? DataType::uint8 : DataType::float32);
  p.grid = parse_grid(v, at, paper ? Dims{256, 256, 256} : Dims{64, 64, 64}, p.type);
  if (v.contains("value")) p.value = as_number(v["value"], at / "value");
  if (v.contains("center")) p.center = as_vec3(v["center"], at / "center");
  if (v.contains("radius")) {
    p.radius = as_number(v["radius"], at / "radius");
    if (!(*p.radius > 0)) (at / "radius").fail("expected a number > 0, got " + v["radius"].dump());
  }
  if (v.contains("axis")) {
    const json& a = v["axis"];
    if (a.is_string()) {
      const std::string s = a.get<std::string>();
      if (s == "x") p.axis = 0;
      else if (s == "y") p.axis = 1;
      else if (s == "z") p.axis = 2;
      else (at / "axis").fail("unknown axis '" + s + "', expected one of: x, y, z, 0, 1, 2");
    } else {
      p.axis = int(as_integer(a, at / "axis", 0, 2));
    }
  }
  if (v.contains("v0")) p.v0 = as_number(v["v0"], at / "v0");
  if (v.contains("v1")) p.v1 = as_number(v["v1"], at / "v1");
  if (v.contains("sigma")) {
    p.sigma = as_number(v["sigma"], at / "sigma");
    if (!(p.sigma > 0)) (at / "sigma").fail("expected a number > 0, got " + v["sigma"].dump());
  }
  // Values the voxel type cannot hold are errors, not silent clamps
  const auto [type_lo, type_hi] = type_limits(p.type);
  for (const char* key : {"value", "v0", "v1"})
    if (v.contains(key)) {
      const double x = v[key].get<double>();
      if (x < type_lo || x > type_hi)
        (at / key).fail(num(x) + " is outside the range of " + std::string(to_string(p.type)) + " [" + num(type_lo) +
                        ", " + num(type_hi) + "]");
    }
  out.volume = std::make_shared<const Volume>(generate(p));
  out.source = std::string(to_string(kind));
  out.paper = paper;
  return out;
}

}  // namespace volcast
