// OME-Zarr metadata (zarr.h): the multiscales of a group's .zattrs (v0.4) or zarr.json (v0.5),
// and each level's .zarray (Zarr v2) or zarr.json (Zarr v3). Errors name the file and the
// key path in it, through json_read's Where.
#include <sys/stat.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <limits>

#include "format.h"
#include "io/zarr.h"
#include "json_read.h"

namespace volcast::io {

using json_read::json;
using json_read::Where;

namespace {

bool exists(const std::string& path) {
  struct stat st {};
  return ::stat(path.c_str(), &st) == 0;
}

json read_json(const std::string& path) {
  const std::vector<std::uint8_t> bytes = read_file_bytes(path, std::uint64_t(64) << 20);
  return json_read::parse_text(std::string(bytes.begin(), bytes.end()), path);
}

// A list of `n` (or any number, n = 0) non-negative integers, each at least `lo`
std::vector<std::uint64_t> as_counts(const json& j, const Where& at, std::size_t n, std::uint64_t lo) {
  if (!j.is_array()) at.fail("expected an array of integers, got " + json_read::type_name(j));
  if (n && j.size() != n)
    at.fail("expected " + std::to_string(n) + " integers (one an axis), got " + std::to_string(j.size()));
  std::vector<std::uint64_t> out;
  for (std::size_t i = 0; i < j.size(); ++i)
    out.push_back(std::uint64_t(json_read::as_integer(j[i], at[i], std::int64_t(lo), std::int64_t(1) << 48)));
  return out;
}

std::vector<double> as_numbers(const json& j, const Where& at, std::size_t n) {
  if (!j.is_array() || j.size() != n)
    at.fail("expected an array of " + std::to_string(n) + " numbers (one an axis), got " + json_read::type_name(j));
  std::vector<double> out;
  for (std::size_t i = 0; i < n; ++i) out.push_back(json_read::as_number(j[i], at[i]));
  return out;
}

const json& require(const json& obj, const char* key, const Where& at) {
  if (!obj.is_object()) at.fail("expected an object, got " + json_read::type_name(obj));
  if (!obj.contains(key)) (at / key).fail("is missing");
  return obj[key];
}

// A Zarr v2 dtype ("<u2", "|u1", ">f4") as a source type and byte order
void parse_v2_dtype(const json& j, const Where& at, ZarrArray& a) {
  const std::string d = json_read::as_string(j, at);
  static const struct { const char* code; SourceType type; } kTypes[] = {
      {"u1", SourceType::uint8},   {"i1", SourceType::int8},   {"u2", SourceType::uint16},  {"i2", SourceType::int16},
      {"u4", SourceType::uint32},  {"i4", SourceType::int32},  {"u8", SourceType::uint64},  {"i8", SourceType::int64},
      {"f4", SourceType::float32}, {"f8", SourceType::float64}};
  const char order = d.empty() ? '?' : d[0];
  for (const auto& t : kTypes)
    if (d.size() == 3 && d.compare(1, 2, t.code) == 0 && (order == '<' || order == '>' || order == '|') &&
        (order != '|' || source_bytes(t.type) == 1)) {
      a.type = t.type;
      a.endian = order == '>' ? Endian::big : Endian::little;
      a.dtype = d;
      return;
    }
  at.fail("unsupported dtype '" + d + "', expected one of |u1, |i1, <u2, <i2, <u4, <i4, <u8, <i8, <f4, <f8 (or > for "
          "big endian); booleans, float16, complex, strings and structured types are not read");
}

void parse_v3_dtype(const json& j, const Where& at, ZarrArray& a) {
  const std::string d = json_read::as_string(j, at);
  static const struct { const char* name; SourceType type; } kTypes[] = {
      {"uint8", SourceType::uint8},     {"int8", SourceType::int8},       {"uint16", SourceType::uint16},
      {"int16", SourceType::int16},     {"uint32", SourceType::uint32},   {"int32", SourceType::int32},
      {"uint64", SourceType::uint64},   {"int64", SourceType::int64},     {"float32", SourceType::float32},
      {"float64", SourceType::float64}};
  for (const auto& t : kTypes)
    if (d == t.name) {
      a.type = t.type;
      a.dtype = d;
      return;
    }
  at.fail("unsupported data_type '" + d + "', expected one of uint8, int8, uint16, int16, uint32, int32, uint64, "
          "int64, float32, float64");
}

// One voxel of `value` as the array's type and byte order
std::vector<std::uint8_t> encode_value(SourceType type, Endian endian, double value) {
  std::uint8_t b[8] = {};
  auto put = [&](auto v) { std::memcpy(b, &v, sizeof v); };
  switch (type) {
    case SourceType::uint8: put(std::uint8_t(value)); break;
    case SourceType::int8: put(std::int8_t(value)); break;
    case SourceType::uint16: put(std::uint16_t(value)); break;
    case SourceType::int16: put(std::int16_t(value)); break;
    case SourceType::uint32: put(std::uint32_t(value)); break;
    case SourceType::int32: put(std::int32_t(value)); break;
    case SourceType::uint64: put(std::uint64_t(value)); break;
    case SourceType::int64: put(std::int64_t(value)); break;
    case SourceType::float32: put(float(value)); break;
    case SourceType::float64: put(value); break;
  }
  const std::size_t n = source_bytes(type);
  std::vector<std::uint8_t> out(b, b + n);
  if ((endian == Endian::little) != (host_endian() == Endian::little)) std::reverse(out.begin(), out.end());
  return out;
}

// fill_value: a number, null (read as 0), or for floats "NaN", "Infinity", "-Infinity"
void parse_fill(const json& j, const Where& at, ZarrArray& a) {
  double v = 0;
  const bool is_float = a.type == SourceType::float32 || a.type == SourceType::float64;
  if (j.is_null()) v = 0;
  else if (j.is_number()) v = j.get<double>();
  else if (j.is_string() && is_float && j == "NaN") v = std::numeric_limits<double>::quiet_NaN();
  else if (j.is_string() && is_float && j == "Infinity") v = std::numeric_limits<double>::infinity();
  else if (j.is_string() && is_float && j == "-Infinity") v = -std::numeric_limits<double>::infinity();
  else at.fail("expected a number (or NaN, Infinity, -Infinity for floats), got " + json_read::type_name(j));
  if (a.type == SourceType::float32 && std::isfinite(v) && std::abs(v) > double(std::numeric_limits<float>::max()))
    at.fail("expected a value float32 holds, got " + j.dump());
  if (!is_float) {
    const int bits = int(source_bytes(a.type)) * 8;
    const bool is_signed = a.type == SourceType::int8 || a.type == SourceType::int16 || a.type == SourceType::int32 ||
                           a.type == SourceType::int64;
    const double lo = is_signed ? -std::ldexp(1.0, bits - 1) : 0, hi = std::ldexp(1.0, is_signed ? bits - 1 : bits);
    if (j.is_number_float() || v < lo || v >= hi)
      at.fail("expected an integer the dtype " + a.dtype + " holds, in [" + num(lo) + ", " + num(hi) + "), got " + j.dump());
  }
  a.fill = encode_value(a.type, a.endian, v);
}

ZarrCodec v2_codec(const json& c, const Where& at) {
  const std::string id = json_read::as_string(require(c, "id", at), at / "id");
  if (id == "zlib") return ZarrCodec::zlib;
  if (id == "gzip") return ZarrCodec::gzip;
  if (id == "zstd") return ZarrCodec::zstd;
  if (id == "blosc") return ZarrCodec::blosc;
  (at / "id").fail("the codec '" + id + "' is not read; volcast reads chunks raw (null) or compressed with zlib, "
                   "gzip, zstd or blosc");
}

void parse_v2_array(const json& z, const Where& at, ZarrArray& a) {
  if (json_read::as_integer(require(z, "zarr_format", at), at / "zarr_format", 0, 100) != 2)
    (at / "zarr_format").fail("expected 2 in a .zarray");
  a.shape = as_counts(require(z, "shape", at), at / "shape", 0, 0);
  a.chunks = as_counts(require(z, "chunks", at), at / "chunks", a.shape.size(), 1);
  parse_v2_dtype(require(z, "dtype", at), at / "dtype", a);
  const json& compressor = require(z, "compressor", at);
  if (!compressor.is_null()) a.codecs.push_back(v2_codec(compressor, at / "compressor"));
  if (z.contains("filters") && !z["filters"].is_null() && !(z["filters"].is_array() && z["filters"].empty())) {
    const json& f = z["filters"];
    const std::string id = f.is_array() && f[0].is_object() && f[0].contains("id") ? f[0]["id"].dump() : f.dump();
    (at / "filters").fail("the filter " + id + " is not read; volcast reads arrays without filters (null)");
  }
  const std::string order = json_read::as_string(require(z, "order", at), at / "order");
  if (order != "C") (at / "order").fail("'" + order + "' is not read; volcast reads chunks in C order (the last axis fastest)");
  if (z.contains("dimension_separator")) {
    const std::string s = json_read::as_string(z["dimension_separator"], at / "dimension_separator");
    if (s != "." && s != "/") (at / "dimension_separator").fail("expected \".\" or \"/\", got '" + s + "'");
    a.separator = s[0];
  }
  parse_fill(require(z, "fill_value", at), at / "fill_value", a);
}

void parse_v3_codecs(const json& codecs, const Where& at, ZarrArray& a) {
  if (!codecs.is_array() || codecs.empty()) at.fail("expected an array of codecs, got " + json_read::type_name(codecs));
  bool bytes_seen = false;
  for (std::size_t i = 0; i < codecs.size(); ++i) {
    const Where c = at[i];
    const std::string name = json_read::as_string(require(codecs[i], "name", c), c / "name");
    if (name == "bytes") {
      if (bytes_seen || i != 0) (c / "name").fail("'bytes' must be the first codec, once");
      bytes_seen = true;
      const json& conf = codecs[i].contains("configuration") ? codecs[i]["configuration"] : json::object();
      if (conf.contains("endian")) {
        const std::string e = json_read::as_string(conf["endian"], c / "configuration" / "endian");
        if (e != "little" && e != "big") (c / "configuration" / "endian").fail("expected little or big, got '" + e + "'");
        a.endian = e == "big" ? Endian::big : Endian::little;
      } else if (source_bytes(a.type) > 1) {
        (c / "configuration" / "endian").fail("is missing (required for " + a.dtype + ")");
      }
    } else if (name == "gzip" || name == "zstd" || name == "blosc") {
      if (!bytes_seen) (c / "name").fail("'" + name + "' before the 'bytes' codec");
      a.codecs.push_back(name == "gzip" ? ZarrCodec::gzip : name == "zstd" ? ZarrCodec::zstd : ZarrCodec::blosc);
    } else {
      (c / "name").fail("the codec '" + name + "' is not read; volcast reads 'bytes' followed by any of gzip, zstd, "
                        "blosc (not sharding_indexed, transpose, crc32c or others)");
    }
  }
  if (!bytes_seen) at.fail("has no 'bytes' codec");
}

void parse_v3_array(const json& z, const Where& at, ZarrArray& a) {
  if (json_read::as_integer(require(z, "zarr_format", at), at / "zarr_format", 0, 100) != 3)
    (at / "zarr_format").fail("expected 3 in an array's zarr.json");
  if (json_read::as_string(require(z, "node_type", at), at / "node_type") != "array")
    (at / "node_type").fail("expected \"array\" for a level of the image");
  a.shape = as_counts(require(z, "shape", at), at / "shape", 0, 0);
  parse_v3_dtype(require(z, "data_type", at), at / "data_type", a);
  const Where g = at / "chunk_grid";
  const json& grid = require(z, "chunk_grid", at);
  if (json_read::as_string(require(grid, "name", g), g / "name") != "regular")
    (g / "name").fail("expected \"regular\", the only chunk grid volcast reads");
  a.chunks = as_counts(require(require(grid, "configuration", g), "chunk_shape", g / "configuration"),
                       g / "configuration" / "chunk_shape", a.shape.size(), 1);
  const Where k = at / "chunk_key_encoding";
  const json& keys = require(z, "chunk_key_encoding", at);
  const std::string encoding = json_read::as_string(require(keys, "name", k), k / "name");
  if (encoding != "default" && encoding != "v2") (k / "name").fail("expected \"default\" or \"v2\", got '" + encoding + "'");
  a.separator = encoding == "default" ? '/' : '.';
  if (keys.contains("configuration") && keys["configuration"].contains("separator")) {
    const std::string s = json_read::as_string(keys["configuration"]["separator"], k / "configuration" / "separator");
    if (s != "." && s != "/") (k / "configuration" / "separator").fail("expected \".\" or \"/\", got '" + s + "'");
    a.separator = s[0];
  }
  a.key_prefix = encoding == "default" ? std::string("c") + a.separator : "";  // ("c/0/1/2" or "c.0.1.2")
  if (z.contains("storage_transformers") && !(z["storage_transformers"].is_array() && z["storage_transformers"].empty()))
    (at / "storage_transformers").fail("storage transformers are not read");
  parse_v3_codecs(require(z, "codecs", at), at / "codecs", a);
  parse_fill(require(z, "fill_value", at), at / "fill_value", a);
}

// The space axes' scale and translation of a list of transforms ("scale" first, then an
// optional "translation"), composed into spacing (x, y, z) and origin
void apply_transforms(const json& list, const Where& at, const ZarrImage& im, Vec3d& spacing, Vec3d& origin) {
  if (!list.is_array()) at.fail("expected an array of transformations, got " + json_read::type_name(list));
  const std::size_t n = im.axis_names.size();
  for (std::size_t i = 0; i < list.size(); ++i) {
    const Where t = at[i];
    const std::string type = json_read::as_string(require(list[i], "type", t), t / "type");
    if (type != "scale" && type != "translation" && type != "identity")
      (t / "type").fail("'" + type + "' is not read; expected scale, translation or identity");
    if (type == "identity") continue;
    if (list[i].contains("path")) (t / "path").fail("transformations stored in a file are not read");
    const std::vector<double> v = as_numbers(require(list[i], type.c_str(), t), t / type, n);
    for (std::size_t s = 0; s < im.space_axes.size(); ++s) {
      const int w = int(im.space_axes.size() - 1 - s);  // the last space axis is x
      const double x = v[std::size_t(im.space_axes[s])];
      if (type == "scale") {
        if (!(x > 0)) (t / type)[std::size_t(im.space_axes[s])].fail("a space axis's scale must be > 0, got " + num(x));
        spacing[w] *= x;
        origin[w] *= x;
      } else {
        origin[w] += x;
      }
    }
  }
}

}  // namespace

std::string ZarrArray::chunk_key(const std::vector<std::uint64_t>& index) const {
  std::string key = key_prefix;
  for (std::size_t i = 0; i < index.size(); ++i) key += (i ? std::string(1, separator) : "") + std::to_string(index[i]);
  if (index.empty()) key += "0";
  return dir + "/" + key;
}

std::string ZarrImage::what() const { return "OME-Zarr '" + path + "' level " + std::to_string(level); }

bool is_zarr_path(const std::string& path) {
  struct stat st {};
  if (::stat(path.c_str(), &st) != 0 || !S_ISDIR(st.st_mode)) return false;
  std::string p = path;
  while (p.size() > 1 && p.back() == '/') p.pop_back();
  std::string tail = p.size() >= 5 ? p.substr(p.size() - 5) : "";
  for (char& c : tail) c = char(std::tolower(static_cast<unsigned char>(c)));
  return tail == ".zarr" || exists(p + "/.zattrs") || exists(p + "/.zgroup") || exists(p + "/zarr.json");
}

namespace {

// The axes of multiscales[0]: names, types, units; the space axes last (2 or 3)
void parse_axes(const json& axes, const Where& at, ZarrImage& im, std::vector<std::string>* warnings) {
  if (!axes.is_array() || axes.size() < 2 || axes.size() > 5)
    at.fail("expected an array of 2 to 5 axes, got " + json_read::type_name(axes));
  std::vector<std::string> units;
  for (std::size_t i = 0; i < axes.size(); ++i) {
    const Where a = at[i];
    if (!axes[i].is_object()) a.fail("expected an axis object {\"name\", \"type\"} (OME-Zarr 0.4), got " + json_read::type_name(axes[i]));
    im.axis_names.push_back(json_read::as_string(require(axes[i], "name", a), a / "name"));
    const std::string type = axes[i].contains("type") ? json_read::as_string(axes[i]["type"], a / "type") : "";
    if (type == "space") {
      im.space_axes.push_back(int(i));
      units.push_back(axes[i].contains("unit") ? json_read::as_string(axes[i]["unit"], a / "unit") : "");
    } else if (type == "time" || type == "channel") {
      int& slot = type == "time" ? im.time_axis : im.channel_axis;
      if (slot >= 0) (a / "type").fail("a second " + type + " axis");
      if (!im.space_axes.empty()) (a / "type").fail("a " + type + " axis after a space axis (the space axes come last)");
      slot = int(i);
    } else {
      (a / "type").fail("expected space, time or channel, got '" + type + "' (volcast reads those three)");
    }
  }
  if (im.space_axes.size() < 2 || im.space_axes.size() > 3)
    at.fail("expected 2 or 3 space axes, got " + std::to_string(im.space_axes.size()));
  im.unit = units.back();
  for (const std::string& u : units)
    if (u != im.unit && warnings) {
      warnings->push_back(at.prefix() + ": the space axes have different units (" + (u.empty() ? "none" : u) + ", " +
                          (im.unit.empty() ? "none" : im.unit) +
                          "); spacing and origin are read as numbers, in each axis's own unit");
      break;
    }
}

}  // namespace

ZarrImage open_zarr(const std::string& given, int level, std::vector<std::string>* warnings) {
  ZarrImage im;
  im.path = given;
  while (im.path.size() > 1 && im.path.back() == '/') im.path.pop_back();
  struct stat st {};
  if (::stat(im.path.c_str(), &st) != 0)
    throw FileNotFound("cannot open OME-Zarr '" + im.path + "': " + std::strerror(errno), im.path);
  const bool v3 = !exists(im.path + "/.zattrs") && exists(im.path + "/zarr.json");
  const std::string group = im.path + (v3 ? "/zarr.json" : "/.zattrs");
  if (!exists(group))
    throw InputError("OME-Zarr '" + im.path + "': no .zattrs (OME-Zarr 0.4) or zarr.json (0.5) in the store; volcast reads "
                     "an image group with multiscales metadata");
  const json root = read_json(group);
  const Where top{group, ""};
  const json* attrs = &root;
  std::string prefix;
  if (v3) {
    attrs = &require(root, "attributes", top);
    prefix = "attributes";
    if (attrs->contains("ome")) {
      attrs = &(*attrs)["ome"];
      prefix = "attributes.ome";
    }
  }
  const Where base{group, prefix};
  const json& ms = require(*attrs, "multiscales", base);
  if (!ms.is_array() || ms.empty())
    (base / "multiscales").fail("expected an array of one or more multiscale images, got " + json_read::type_name(ms));
  const Where at = (base / "multiscales")[0];
  parse_axes(require(ms[0], "axes", at), at / "axes", im, warnings);
  const json& datasets = require(ms[0], "datasets", at);
  if (!datasets.is_array() || datasets.empty()) (at / "datasets").fail("expected an array of one or more levels");
  if (level < 0 || std::size_t(level) >= datasets.size())
    (at / "datasets").fail("level " + std::to_string(level) + " is past the last, " + std::to_string(datasets.size() - 1) +
                           " (the image has " + std::to_string(datasets.size()) + " levels)");
  for (std::size_t i = 0; i < datasets.size(); ++i)
    im.level_paths.push_back(json_read::as_string(require(datasets[i], "path", (at / "datasets")[i]), (at / "datasets")[i] / "path"));
  im.level = level;
  const Where ds = (at / "datasets")[std::size_t(level)];
  Vec3d spacing(1, 1, 1), origin(0, 0, 0);
  apply_transforms(require(datasets[std::size_t(level)], "coordinateTransformations", ds), ds / "coordinateTransformations",
                   im, spacing, origin);
  if (ms[0].contains("coordinateTransformations"))
    apply_transforms(ms[0]["coordinateTransformations"], at / "coordinateTransformations", im, spacing, origin);

  ZarrArray& a = im.array;
  a.dir = im.path + "/" + im.level_paths[std::size_t(level)];
  a.meta = a.dir + (v3 ? "/zarr.json" : "/.zarray");
  a.zarr_format = v3 ? 3 : 2;
  const json z = read_json(a.meta);
  if (v3) parse_v3_array(z, Where{a.meta, ""}, a);
  else parse_v2_array(z, Where{a.meta, ""}, a);
  if (a.shape.size() != im.axis_names.size())
    Where{a.meta, "shape"}.fail("has " + std::to_string(a.shape.size()) + " axes, the multiscales name " +
                                std::to_string(im.axis_names.size()) + " (" + group + ")");
  std::uint64_t chunk_bytes = source_bytes(a.type);
  for (std::uint64_t c : a.chunks)
    if (__builtin_mul_overflow(chunk_bytes, c, &chunk_bytes))
      Where{a.meta, "chunks"}.fail("a chunk's size overflows 64 bits");
  check_fits_in_memory(chunk_bytes, a.meta + ": a chunk of " + std::to_string(chunk_bytes) + " bytes");
  const std::size_t ns = im.space_axes.size();
  for (std::size_t s = 0; s < ns; ++s) {
    const std::size_t w = ns - 1 - s;
    im.grid.dims[w] = a.shape[std::size_t(im.space_axes[s])];
    if (im.grid.dims[w] == 0) Where{a.meta, "shape"}.fail("a space axis of 0 voxels");
  }
  if (ns == 2) im.grid.dims[2] = 1;
  im.grid.spacing = spacing;
  im.grid.origin = origin;
  if (im.time_axis >= 0) im.time_steps = a.shape[std::size_t(im.time_axis)];
  if (im.channel_axis >= 0) im.channels = a.shape[std::size_t(im.channel_axis)];
  if (im.time_steps == 0 || im.channels == 0) Where{a.meta, "shape"}.fail("a time or channel axis of 0 steps");
  return im;
}

}  // namespace volcast::io
