// A scene file's "volume" section: a generator, a raw file or a volume file (scene_volume.h).
#include "scene_volume.h"

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <optional>
#include <string>
#include <sys/stat.h>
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
// (`held`: the volume is held whole, so its bytes must fit memory; a brick read alone checks its own)
Grid parse_grid(const json& v, const Where& at, Dims default_dims, DataType type, bool held = true) {
  Grid grid;
  grid.dims = v.contains("dims") ? as_dims(v["dims"], at / "dims") : default_dims;
  if (v.contains("spacing")) grid.spacing = as_positive_vec3(v["spacing"], at / "spacing");
  if (v.contains("origin")) grid.origin = as_vec3(v["origin"], at / "origin");
  const std::string where = (at / "dims").prefix();
  const std::uint64_t bytes = checked_volume_bytes(grid.dims, type, where);
  if (held) check_fits_in_memory(bytes, where);
  return grid;
}

std::string resolve(const std::string& base_dir, const std::string& path) {
  if (path.empty() || path[0] == '/' || base_dir.empty()) return path;
  return base_dir.back() == '/' ? base_dir + path : base_dir + "/" + path;  // ("/" + "a": "/a", not "//a")
}

// The most steps a series may have (a pattern stops counting there)
constexpr std::int64_t kMaxTimeSteps = 100000;

bool path_exists(const std::string& path) {
  struct stat st {};
  return ::stat(path.c_str(), &st) == 0;
}

// A numbered file name: one %d or %0Nd (N 1 to 9) for the step number, %% for a '%'
struct Pattern {
  std::string before, after;
  int width = 0;
  std::string name(std::int64_t n) const {
    std::string digits = std::to_string(n);
    if (int(digits.size()) < width) digits.insert(0, std::size_t(width) - digits.size(), '0');
    return before + digits + after;
  }
};

Pattern parse_pattern(const std::string& text, const Where& at) {
  Pattern p;
  std::string* part = &p.before;
  bool found = false;
  for (std::size_t i = 0; i < text.size(); ++i) {
    if (text[i] != '%') {
      *part += text[i];
      continue;
    }
    if (i + 1 < text.size() && text[i + 1] == '%') {
      *part += '%';
      ++i;
      continue;
    }
    std::size_t j = i + 1;
    int width = 0;
    if (j + 1 < text.size() && text[j] == '0' && text[j + 1] >= '1' && text[j + 1] <= '9') {
      width = text[j + 1] - '0';
      j += 2;
    }
    if (j >= text.size() || text[j] != 'd')
      at.fail("'" + text + "': the '%' at character " + std::to_string(i) +
              " starts neither %d, %0Nd (N from 1 to 9) nor %% (a '%' in a name)");
    if (found) at.fail("'" + text + "' has two step numbers; a pattern has one %d or %0Nd");
    found = true;
    p.width = width;
    part = &p.after;
    i = j;
  }
  if (!found)
    at.fail("'" + text + "' has no step number: a pattern numbers its files with %d or %0Nd "
            "(\"ct_%03d.nrrd\": ct_000.nrrd, ct_001.nrrd, ...); or give a list of files");
  return p;
}

// The files of volume.files: a list, or a pattern counted from volume.first (volume.count
// of them, or as many consecutive files as exist)
std::vector<std::string> step_paths(const json& v, const char* key, const Where& at, const std::string& base_dir) {
  const json& files = v[key];
  const Where fat = at / key;
  std::vector<std::string> paths;
  if (files.is_array()) {
    for (const char* number : {"first", "count"})
      if (v.contains(number)) (at / number).fail("numbers the files of a pattern string in 'files', not of a list");
    if (files.empty()) fat.fail("is empty; expected the time steps' files, at least one");
    if (std::int64_t(files.size()) > kMaxTimeSteps)
      fat.fail("has " + std::to_string(files.size()) + " files; a series has at most " + std::to_string(kMaxTimeSteps));
    for (std::size_t i = 0; i < files.size(); ++i) {
      paths.push_back(resolve(base_dir, as_string(files[i], fat[i])));
      if (!path_exists(paths.back())) fat[i].fail("'" + paths.back() + "' does not exist");
    }
    return paths;
  }
  if (!files.is_string())
    fat.fail("expected a list of files or a numbered pattern string (\"ct_%03d.nrrd\"), got " + type_name(files));
  Pattern pattern = parse_pattern(files.get<std::string>(), fat);
  // (the scene's directory prepended after parsing: it may hold a '%' of its own)
  const std::string given = files.get<std::string>();
  if (!base_dir.empty() && !given.empty() && given[0] != '/')
    pattern.before = (base_dir.back() == '/' ? base_dir : base_dir + "/") + pattern.before;
  const std::int64_t first = v.contains("first") ? as_integer(v["first"], at / "first", 0, 999999999) : 0;
  if (v.contains("count")) {
    const std::int64_t count = as_integer(v["count"], at / "count", 1, kMaxTimeSteps);
    for (std::int64_t n = first; n < first + count; ++n) {
      paths.push_back(pattern.name(n));
      if (!path_exists(paths.back()))
        fat.fail("time step " + std::to_string(n - first) + "'s file '" + paths.back() + "' does not exist (volume.count = " +
                 std::to_string(count) + " files numbered from " + std::to_string(first) + ")");
    }
    return paths;
  }
  for (std::int64_t n = first; std::int64_t(paths.size()) < kMaxTimeSteps && path_exists(pattern.name(n)); ++n)
    paths.push_back(pattern.name(n));
  if (paths.empty())
    fat.fail("no file matches: the first, '" + pattern.name(first) + "', does not exist" +
             (path_exists(pattern.name(first + 1)) ? "; the numbers start at " + std::to_string(first + 1) + ": set volume.first"
                                                   : ""));
  return paths;
}

// "nrrd", "raw data", ... for messages about a series of mixed formats
std::string format_name(const std::string& format) { return format.empty() ? "raw data" : format; }

}  // namespace

namespace {

// A raw file's keys: dtype, endian, offset and the grid (dims, spacing, origin)
void read_raw_keys(const json& v, const Where& at, RawFileSpec& spec, bool held = true) {
  spec.type = as_choice(v["dtype"], at / "dtype", parse_data_type);
  if (v.contains("endian")) {
    const std::string e = as_string(v["endian"], at / "endian");
    if (e == "little") spec.endian = Endian::little;
    else if (e == "big") spec.endian = Endian::big;
    else (at / "endian").fail("unknown endian '" + e + "', expected one of: little, big");
  }
  if (v.contains("offset"))
    spec.offset = std::uint64_t(as_integer(v["offset"], at / "offset", 0, std::numeric_limits<std::int64_t>::max()));
  spec.grid = parse_grid(v, at, {}, spec.type, held);
}

}  // namespace

std::optional<RawFileSpec> raw_volume_spec(const json& v, const Where& at, const std::string& base_dir) {
  if (!v.is_object() || !v.contains("file") || v.contains("generator") || v.contains("files") || !v["file"].is_string())
    return std::nullopt;
  if (!v.contains("dims") || !v.contains("dtype")) return std::nullopt;
  const std::string path = resolve(base_dir, v["file"].get<std::string>());
  if (path.find('%') != std::string::npos && !path_exists(path)) return std::nullopt;  // (a numbered series)
  const std::string format = io::format_of(path);
  if (!format.empty() && format != "dicom") return std::nullopt;
  check_keys(v, at, {"file", "time", "dims", "dtype", "spacing", "origin", "endian", "offset"});
  if (v.contains("time") && as_integer(v["time"], at / "time", 0, std::numeric_limits<int>::max()) != 0)
    (at / "time").fail("time step " + v["time"].dump() + " is past the last, 0 (this volume is one step)");
  RawFileSpec spec;
  spec.path = path;
  read_raw_keys(v, at, spec, false);
  return spec;
}

std::optional<VolumeFileSpec> volume_file_spec(const json& v, const std::string& base_dir) {
  if (!v.is_object() || !v.contains("file") || !v["file"].is_string()) return std::nullopt;
  for (const auto& item : v.items())
    if (item.key() != "file" && item.key() != "time" && item.key() != "level" && item.key() != "channel") return std::nullopt;
  VolumeFileSpec spec;
  for (const char* key : {"level", "channel"})
    if (v.contains(key)) {
      if (!v[key].is_number_integer() || v[key].get<std::int64_t>() < 0 || v[key].get<std::int64_t>() > 1000000)
        return std::nullopt;
      (std::string(key) == "level" ? spec.pick.level : spec.pick.channel) = v[key].get<int>();
    }
  if (v.contains("time")) {
    if (!v["time"].is_number_integer() || v["time"].get<std::int64_t>() < 0 ||
        v["time"].get<std::int64_t>() > std::numeric_limits<int>::max())
      return std::nullopt;
    spec.time = v["time"].get<int>();
  }
  spec.path = resolve(base_dir, v["file"].get<std::string>());
  if (io::format_of(spec.path).empty() || !path_exists(spec.path)) return std::nullopt;
  if ((v.contains("level") || v.contains("channel")) && io::format_of(spec.path) != "zarr") return std::nullopt;
  return spec;
}

namespace {

using TimeSeriesRead = std::function<Volume(int t, std::vector<std::string>* warnings)>;

// A 4D NIfTI's time steps (dim[4]), at most kMaxTimeSteps
std::int64_t nifti_steps(const std::string& path, const Where& fat) {
  std::int64_t steps = 0;
  try {
    steps = std::int64_t(std::min<std::uint64_t>(io::volume_time_steps(path), kMaxTimeSteps + 1));
  } catch (const InputError& e) {
    throw InputError(fat.prefix() + ": " + e.what());
  }
  if (steps > kMaxTimeSteps)
    fat.fail("'" + path + "' holds more than " + std::to_string(kMaxTimeSteps) + " time steps (dim[4]), more than a series may have");
  return steps;
}

// volume.time: a step of the `steps` there are
int parse_time(const json& t, const Where& at, std::int64_t steps) {
  const int time = int(as_integer(t, at, 0, std::numeric_limits<int>::max()));
  if (time >= steps)
    at.fail("time step " + std::to_string(time) + " is past the last, " + std::to_string(steps - 1) +
            (steps == 1 ? " (this volume is one step; a series is volume.files or a 4D NIfTI)"
                        : " (the series has " + std::to_string(steps) + " steps)"));
  return time;
}

// How step t of a file volume is read: a raw file by `raw`'s keys, else the file's format; its
// errors name where step t is
TimeSeriesRead step_reader(std::vector<std::string> paths, std::vector<std::string> step_at, std::string format,
                           std::optional<RawFileSpec> raw, bool nifti_series, bool series, io::ZarrPick pick) {
  return [paths, step_at, format, raw, nifti_series, series, pick](int t, std::vector<std::string>* w) {
    const std::string& path = nifti_series ? paths[0] : paths[std::size_t(t)];
    const std::string& where = step_at[nifti_series ? 0 : std::size_t(t)];
    if (raw) {
      RawFileSpec one = *raw;
      one.path = path;
      return load_raw(one, where, w);
    }
    try {
      // (a series of files holds one volume a file)
      if (!nifti_series && (format == "nifti" || format == "zarr") && series) {
        const std::uint64_t n = io::volume_time_steps(path);
        if (n > 1)
          throw InputError("'" + path + "' holds " + std::to_string(n) + " time steps (" +
                           (format == "nifti" ? "dim[4]" : "its time axis") +
                           "); each file of volume.files is one step (a 4D NIfTI or an OME-Zarr with a time axis is a "
                           "series on its own: volume.file)");
      }
      return io::read_volume_file(path, w, nifti_series ? t : -1, pick);
    } catch (const InputError& e) {
      throw InputError(where + ": " + e.what());
    }
  };
}

// A volume section's file, files or numbered pattern: one volume or a time series
ParsedVolume parse_file_volume(const json& v, const Where& at, const std::string& base_dir,
                               std::vector<std::string>* warnings) {
  const bool has_file = v.contains("file"), has_files = v.contains("files");
  ParsedVolume out;
  const char* key = has_files ? "files" : "file";
  // A numbered pattern in "file" ("step_%04d.raw", no file of that name itself): a series
  // as volume.files
  const bool file_pattern = has_file && v["file"].is_string() && v["file"].get<std::string>().find('%') != std::string::npos &&
                            !path_exists(resolve(base_dir, v["file"].get<std::string>()));
  const bool many = has_files || file_pattern;
  const std::vector<std::string> paths =
      many ? step_paths(v, key, at, base_dir) : std::vector<std::string>{resolve(base_dir, as_string(v["file"], at / "file"))};
  const Where fat = at / key;
  const bool list = has_files && v["files"].is_array();
  // Where step t's errors point: the list's entry, the pattern (with the step), the file
  std::vector<std::string> step_at;
  for (std::size_t t = 0; t < paths.size(); ++t)
    step_at.push_back(list ? fat[t].prefix() : many ? fat.prefix() + " (time step " + std::to_string(t) + ", '" + paths[t] + "')" : fat.prefix());

  // A format that carries its own geometry (NRRD, MetaImage, NIfTI, DICOM): nothing else. A
  // directory (DICOM) given with raw keys stays a raw file, which it cannot be
  const std::string format = io::format_of(paths[0]);
  const bool raw = format.empty() || (format == "dicom" && (v.contains("dims") || v.contains("dtype")));
  for (std::size_t t = 1; t < paths.size(); ++t)
    if (io::format_of(paths[t]) != format)
      throw InputError(step_at[t] + ": '" + paths[t] + "' is " + format_name(io::format_of(paths[t])) + " but time step 0 ('" +
                       paths[0] + "') is " + format_name(format) + "; the steps of a series are of one format");
  std::vector<std::string> keys{key, "time"};
  if (many && !list) keys.insert(keys.end(), {"first", "count"});
  if (raw) keys.insert(keys.end(), {"dims", "dtype", "spacing", "origin", "endian", "offset"});
  if (format == "zarr") keys.insert(keys.end(), {"level", "channel"});
  check_keys(v, at, keys);
  // An OME-Zarr store's level (0: full resolution) and channel, each checked by the read
  io::ZarrPick pick;
  if (v.contains("level")) pick.level = int(as_integer(v["level"], at / "level", 0, 1000000));
  if (v.contains("channel")) pick.channel = int(as_integer(v["channel"], at / "channel", 0, 1000000));

  RawFileSpec spec;
  if (raw) {
    if (!v.contains("dims")) (at / "dims").fail("is required for a raw volume file");
    if (!v.contains("dtype")) (at / "dtype").fail("is required for a raw volume file (uint8, uint16, int16, float32)");
    read_raw_keys(v, at, spec);
  }

  // The time steps: one a file, or a 4D NIfTI's dim[4], or an OME-Zarr's time axis
  const bool nifti_series = !many && (format == "nifti" || format == "zarr");
  const std::int64_t steps = nifti_series ? nifti_steps(paths[0], fat) : std::int64_t(paths.size());
  if (v.contains("time")) out.time = parse_time(v["time"], at / "time", steps);
  const bool series = many || steps > 1;
  const TimeSeriesRead read = step_reader(paths, step_at, format, raw ? std::optional<RawFileSpec>(spec) : std::nullopt,
                                          nifti_series, series, pick);
  out.volume = std::make_shared<const Volume>(read(out.time, warnings));
  out.source = paths[nifti_series ? 0 : std::size_t(out.time)];
  out.step_files = paths;
  if (series) {
    auto ts = std::make_shared<TimeSeries>();
    for (std::int64_t t = 0; t < steps; ++t)
      ts->steps.push_back(nifti_series ? paths[0] + " (time step " + std::to_string(t) + ")" : paths[std::size_t(t)]);
    ts->read = read;
    out.series = std::move(ts);
  }
  return out;
}

// A volume section's generator and its parameters
ParsedVolume parse_generated_volume(const json& v, const Where& at) {
  ParsedVolume out;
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

}  // namespace

ParsedVolume parse_volume(const json& v, const Where& at, const std::string& base_dir,
                          std::vector<std::string>* warnings) {
  require_object(v, at);
  const bool has_gen = v.contains("generator"), has_file = v.contains("file"), has_files = v.contains("files");
  if (int(has_gen) + int(has_file) + int(has_files) != 1)
    at.fail("expected exactly one of 'generator', 'file' or 'files' (a time series)");
  return has_gen ? parse_generated_volume(v, at) : parse_file_volume(v, at, base_dir, warnings);
}

}  // namespace volcast
