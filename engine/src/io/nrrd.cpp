// NRRD volumes (http://teem.sourceforge.net/nrrd/format.html): attached (.nrrd) and detached
// (.nhdr + data file) headers, raw or gzip data, 2D (one slice) and 3D scalar grids.
//
// Header errors name the file, the line number, its byte offset and the field. Geometry
// comes from `spacings` or `space directions`, plus `space origin`: flipped or permuted
// directions reorder the voxels into the world frame (io::orient); rotated or sheared ones
// are refused until volumes carry a transform.
#include <algorithm>
#include <array>
#include <cctype>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <map>
#include <optional>
#include <sstream>
#include <string>
#include <string_view>
#include <vector>

#include "format.h"
#include "io/volume_io.h"
#include "volcast/error.h"

namespace volcast::io {

namespace {

std::string lower(std::string s) {
  for (char& c : s) c = char(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

std::string trim(const std::string& s) {
  const auto b = s.find_first_not_of(" \t\r");
  if (b == std::string::npos) return "";
  const auto e = s.find_last_not_of(" \t\r");
  return s.substr(b, e - b + 1);
}

// Words separated by runs of white space
std::vector<std::string> words(const std::string& s) {
  std::istringstream in(s);
  std::vector<std::string> out;
  for (std::string w; in >> w;) out.push_back(w);
  return out;
}

// "unsigned  short int" -> "unsigned short int"
std::string collapse(const std::string& s) {
  std::string out;
  for (const std::string& w : words(s)) out += (out.empty() ? "" : " ") + w;
  return out;
}

std::optional<SourceType> parse_type(const std::string& text) {
  static const std::map<std::string, SourceType> kTypes = {
      {"uchar", SourceType::uint8}, {"unsigned char", SourceType::uint8}, {"uint8", SourceType::uint8},
      {"uint8_t", SourceType::uint8},
      {"signed char", SourceType::int8}, {"int8", SourceType::int8}, {"int8_t", SourceType::int8},
      {"short", SourceType::int16}, {"short int", SourceType::int16}, {"signed short", SourceType::int16},
      {"signed short int", SourceType::int16}, {"int16", SourceType::int16}, {"int16_t", SourceType::int16},
      {"ushort", SourceType::uint16}, {"unsigned short", SourceType::uint16},
      {"unsigned short int", SourceType::uint16}, {"uint16", SourceType::uint16}, {"uint16_t", SourceType::uint16},
      {"int", SourceType::int32}, {"signed int", SourceType::int32}, {"int32", SourceType::int32},
      {"int32_t", SourceType::int32},
      {"uint", SourceType::uint32}, {"unsigned int", SourceType::uint32}, {"uint32", SourceType::uint32},
      {"uint32_t", SourceType::uint32},
      {"longlong", SourceType::int64}, {"long long", SourceType::int64}, {"long long int", SourceType::int64},
      {"signed long long", SourceType::int64}, {"signed long long int", SourceType::int64},
      {"int64", SourceType::int64}, {"int64_t", SourceType::int64},
      {"ulonglong", SourceType::uint64}, {"unsigned long long", SourceType::uint64},
      {"unsigned long long int", SourceType::uint64}, {"uint64", SourceType::uint64},
      {"uint64_t", SourceType::uint64},
      {"float", SourceType::float32}, {"double", SourceType::float64},
  };
  const auto it = kTypes.find(lower(collapse(text)));
  if (it == kTypes.end()) return std::nullopt;
  return it->second;
}

// "(1,0,0)" -> {1, 0, 0}; "none" -> empty
std::vector<double> parse_vector(const std::string& text, const std::string& what) {
  const std::string t = trim(text);
  if (t.size() < 2 || t.front() != '(' || t.back() != ')')
    throw InputError(what + ": expected a vector like (1,0,0), got '" + text + "'");
  std::vector<double> out;
  std::string inner = t.substr(1, t.size() - 2), item;
  std::istringstream in(inner);
  while (std::getline(in, item, ',')) out.push_back(parse_number(trim(item), what));
  if (out.empty() || inner.back() == ',') throw InputError(what + ": expected a vector like (1,0,0), got '" + text + "'");
  return out;
}

// The vectors of a "space directions" / "space origin" value: "(a,b,c) (d,e,f) none"
std::vector<std::string> vector_words(const std::string& text) {
  std::vector<std::string> out;
  std::size_t i = 0;
  while (i < text.size()) {
    if (std::isspace(static_cast<unsigned char>(text[i]))) { ++i; continue; }
    std::size_t j = i;
    if (text[i] == '(') {
      j = text.find(')', i);
      j = j == std::string::npos ? text.size() : j + 1;
    } else {
      while (j < text.size() && !std::isspace(static_cast<unsigned char>(text[j]))) ++j;
    }
    out.push_back(text.substr(i, j - i));
    i = j;
  }
  return out;
}

// One "field: value" line of the header, where it was
struct Field {
  std::string name;   // as written
  std::string value;
  std::string where;  // "volume file 'p': line 4 (byte 37): field 'sizes'"
};

// Fields of the format this reader does not need; read and ignored.
bool is_ignored_field(const std::string& key) {
  static const char* kIgnored[] = {"content", "min", "max", "oldmin", "oldmax", "number", "sampleunits",
                                   "thicknesses", "axismins", "axismaxs", "centers", "centerings", "labels",
                                   "units", "spaceunits", "measurementframe"};
  return std::any_of(std::begin(kIgnored), std::end(kIgnored), [&](const char* k) { return key == k; });
}

// The header: the magic, then fields (by canonical name: lower case, no spaces) until an
// empty line; the attached data start after it
struct Header {
  std::string file;  // "volume file '...'", for messages
  std::map<std::string, Field> fields;
  bool blank_line = false;
  std::size_t data_start = 0;
  const Field* get(const std::string& key) const {
    const auto it = fields.find(key);
    return it == fields.end() ? nullptr : &it->second;
  }
  const Field& require(const std::string& key, const char* name) const {
    const Field* f = get(key);
    if (!f) throw InputError(file + ": the header has no '" + name + "' field, which NRRD requires");
    return *f;
  }
};

Header read_header(const std::vector<std::uint8_t>& bytes, const std::string& file, std::vector<std::string>* warnings) {
  Header h;
  h.file = file;
  std::map<std::string, Field>& fields = h.fields;
  // Split the header into lines: the magic, then fields until an empty line or the end
  auto line_at = [&](std::size_t pos, std::size_t& next) {
    std::size_t e = pos;
    while (e < bytes.size() && bytes[e] != '\n') ++e;
    next = e < bytes.size() ? e + 1 : e;
    std::string s(bytes.begin() + std::ptrdiff_t(pos), bytes.begin() + std::ptrdiff_t(e));
    if (!s.empty() && s.back() == '\r') s.pop_back();
    return s;
  };
  std::size_t pos = 0, next = 0;
  const std::string magic = line_at(0, next);
  if (magic.size() != 8 || magic.compare(0, 7, "NRRD000") != 0 || magic[7] < '1' || magic[7] > '5')
    throw InputError(file + ": line 1: not a NRRD file (expected the magic NRRD0001 to NRRD0005, got '" +
                     (magic.size() > 40 ? magic.substr(0, 40) + "..." : magic) + "')");
  pos = next;
  for (int line = 2; pos < bytes.size(); ++line) {
    const std::size_t start = pos;
    const std::string text = line_at(pos, next);
    pos = next;
    if (text.empty()) { h.blank_line = true; break; }
    if (text[0] == '#') continue;
    const std::string at = file + ": line " + std::to_string(line) + " (byte " + std::to_string(start) + ")";
    std::size_t colon = text.find(": ");
    const std::size_t kv = text.find(":=");
    if (colon == std::string::npos && text.back() == ':') colon = text.size() - 1;  // "field:" with an empty value
    if (kv != std::string::npos && (colon == std::string::npos || kv < colon)) continue;  // key:=value, not ours
    if (colon == std::string::npos)
      throw InputError(at + ": expected 'field: value', a '# comment' or 'key:=value', got '" +
                       (text.size() > 60 ? text.substr(0, 60) + "..." : text) + "'");
    Field f{trim(text.substr(0, colon)), colon + 2 < text.size() ? trim(text.substr(colon + 2)) : "", ""};
    f.where = at + ": field '" + f.name + "'";
    std::string key;
    for (char c : lower(f.name))
      if (c != ' ') key += c;
    const auto dup = fields.find(key);
    if (dup != fields.end()) throw InputError(f.where + ": duplicated (first given at " + dup->second.where.substr(file.size() + 2) + ")");
    fields.emplace(key, f);
  }
  h.data_start = pos;  // first byte after the empty line (attached data)

  // Unknown fields: warn (a typo must not pass silently), known unused ones are ignored
  static const char* kUsed[] = {"type", "dimension", "sizes", "encoding", "endian", "spacings", "spacedirections",
                                "spaceorigin", "space", "spacedimension", "byteskip", "lineskip", "datafile",
                                "kinds", "blocksize"};
  for (const auto& entry : fields) {
    const std::string& key = entry.first;  // (a structured binding cannot be captured in C++17)
    if (!is_ignored_field(key) && std::none_of(std::begin(kUsed), std::end(kUsed), [&](const char* k) { return key == k; }) &&
        warnings)
      warnings->push_back(entry.second.where + ": unknown field, ignored");
  }

  return h;
}

// type, dimension, sizes, kinds, encoding and endian
VolumeLayout read_layout(const Header& h, bool& gzip, const Field*& sizes_out) {
  auto get = [&](const std::string& key) { return h.get(key); };
  auto require = [&](const std::string& key, const char* name) -> const Field& { return h.require(key, name); };
  const std::string& file = h.file;
  VolumeLayout layout;
  Grid& grid = layout.grid;
  // type
  const Field& type_field = require("type", "type");
  const std::optional<SourceType> type = parse_type(type_field.value);
  if (!type)
    throw InputError(type_field.where + ": unknown or unsupported type '" + type_field.value +
                     "' (expected a scalar type: uchar, signed char, short, ushort, int, uint, longlong, ulonglong, "
                     "float, double, or one of their NRRD spellings such as uint16 or unsigned short)");

  // dimension: 3, or 2 as a single slice
  const Field& dim_field = require("dimension", "dimension");
  const std::uint64_t dimension = parse_count(dim_field.value, dim_field.where);
  if (dimension != 2 && dimension != 3)
    throw InputError(dim_field.where + ": dimension " + dim_field.value +
                     " is not supported (expected 3 for a volume, or 2 for a single slice)");
  const int n = int(dimension);

  // sizes
  const Field& sizes_field = require("sizes", "sizes");
  const std::vector<std::string> size_words = words(sizes_field.value);
  if (int(size_words.size()) != n)
    throw InputError(sizes_field.where + ": expected " + std::to_string(n) + " sizes (the dimension), got " +
                     std::to_string(size_words.size()) + ": '" + sizes_field.value + "'");
  for (int a = 0; a < n; ++a) {
    grid.dims[a] = parse_count(size_words[a], sizes_field.where);
    if (grid.dims[a] == 0) throw InputError(sizes_field.where + ": sizes must be >= 1, got '" + sizes_field.value + "'");
  }

  // kinds: only spatial axes make a scalar volume
  if (const Field* f = get("kinds")) {
    const std::vector<std::string> kinds = words(f->value);
    if (int(kinds.size()) != n)
      throw InputError(f->where + ": expected " + std::to_string(n) + " kinds, got '" + f->value + "'");
    for (const std::string& k : kinds) {
      const std::string lk = lower(k);
      if (lk != "domain" && lk != "space" && lk != "time" && lk != "none" && lk != "???")
        throw InputError(f->where + ": axis kind '" + k +
                         "' is not a spatial axis; only scalar volumes are supported (expected domain or space)");
    }
  }
  if (const Field* f = get("blocksize")) throw InputError(f->where + ": the block type is not supported");

  // encoding
  const Field& enc_field = require("encoding", "encoding");
  const std::string enc = lower(enc_field.value);
  gzip = false;
  if (enc == "gzip" || enc == "gz") gzip = true;
  else if (enc != "raw") {
    const bool known = enc == "ascii" || enc == "text" || enc == "txt" || enc == "hex" || enc == "bzip2" || enc == "bz2";
    throw InputError(enc_field.where + ": " + (known ? "encoding '" : "unknown encoding '") + enc_field.value + "'" +
                     (known ? " is not supported" : "") + " (expected raw or gzip)");
  }

  // endian: needed when a voxel has more than one byte
  Endian& endian = layout.endian;
  if (const Field* f = get("endian")) {
    const std::string e = lower(f->value);
    if (e == "little") endian = Endian::little;
    else if (e == "big") endian = Endian::big;
    else throw InputError(f->where + ": unknown endian '" + f->value + "' (expected little or big)");
  } else if (source_bytes(*type) > 1) {
    throw InputError(file + ": the header has no 'endian' field, which type " + std::string(to_string(*type)) +
                     " needs (expected 'endian: little' or 'endian: big')");
  }

  layout.type = *type;
  layout.dimension = n;
  sizes_out = &sizes_field;
  return layout;
}

// space, space dimension, spacings or space directions, and the space origin: the world step
// of each index axis and the origin
void read_geometry(const Header& h, VolumeLayout& layout) {
  auto get = [&](const std::string& key) { return h.get(key); };
  const std::string& file = h.file;
  const int n = layout.dimension;
  Grid& grid = layout.grid;
  // space / space dimension: how many components the direction and origin vectors have
  std::optional<std::size_t> space_dim;
  if (const Field* f = get("space")) {
    if (get("spacedimension"))
      throw InputError(f->where + ": 'space' and 'space dimension' contradict each other; give only one");
    const std::string s = lower(f->value);
    if (s.find("time") != std::string::npos)
      throw InputError(f->where + ": space '" + f->value + "' has a time axis; only 3D or 2D spaces are supported");
    space_dim = 3;  // every named space without time is 3D
  }
  if (const Field* f = get("spacedimension")) {
    space_dim = parse_count(f->value, f->where);
    if (*space_dim != 2 && *space_dim != 3)
      throw InputError(f->where + ": space dimension " + f->value + " is not supported (expected 2 or 3)");
  }

  // spacings, or axis-aligned space directions
  const Field* spacings = get("spacings");
  const Field* directions = get("spacedirections");
  if (spacings && directions)
    throw InputError(directions->where + ": 'spacings' (" + spacings->where.substr(file.size() + 2) +
                     ") and 'space directions' both give the spacing; give only one");
  auto check_spacing = [&](double s, const Field& f) {
    if (!(s > 0) || !std::isfinite(s))
      throw InputError(f.where + ": spacings must be finite and > 0, got " + num(s) + " in '" + f.value + "'");
  };
  if (spacings) {
    const std::vector<std::string> w = words(spacings->value);
    if (int(w.size()) != n)
      throw InputError(spacings->where + ": expected " + std::to_string(n) + " spacings, got '" + spacings->value + "'");
    for (int a = 0; a < n; ++a) {
      grid.spacing[a] = parse_number(w[a], spacings->where);
      check_spacing(grid.spacing[a], *spacings);
    }
  }
  // The world vector of one step along each index axis (orient() reads them)
  std::array<Vec3d, 3>& axes = layout.axes;
  axes = {Vec3d(grid.spacing[0], 0, 0), Vec3d(0, grid.spacing[1], 0), Vec3d(0, 0, grid.spacing[2])};
  if (directions) {
    const std::vector<std::string> w = vector_words(directions->value);
    if (int(w.size()) != n)
      throw InputError(directions->where + ": expected " + std::to_string(n) + " vectors, got '" + directions->value + "'");
    for (int a = 0; a < n; ++a) {
      if (lower(w[a]) == "none")
        throw InputError(directions->where + ": axis " + std::to_string(a) + " is not spatial ('none'); only scalar volumes are supported");
      const std::vector<double> v = parse_vector(w[a], directions->where);
      if (v.size() != space_dim.value_or(v.size()) || (v.size() != 2 && v.size() != 3) ||
          (n == 3 && v.size() != 3))
        throw InputError(directions->where + ": vector " + w[a] + " has " + std::to_string(v.size()) +
                         " components, expected " + std::to_string(space_dim.value_or(std::size_t(n))));
      space_dim = v.size();
      const Vec3d d(v[0], v[1], v.size() > 2 ? v[2] : 0.0);
      if (!(length(d) > 0))
        throw InputError(directions->where + ": axis " + std::to_string(a) + " direction " + w[a] +
                         " has zero length; spacing must be > 0");
      // Flipped or permuted axes are reordered by orient() below; rotated ones are refused there
      axes[std::size_t(a)] = d;
      grid.spacing[a] = length(d);
    }
    // A single slice's third axis: the plane's normal (its sign is moot for one voxel)
    if (n == 2) {
      const Vec3d c = cross(axes[0], axes[1]);
      axes[2] = Vec3d(std::abs(c.x), std::abs(c.y), std::abs(c.z));
      if (length(c) > 0) axes[2] = (1 / length(c)) * axes[2];
    }
  }
  if (const Field* f = get("spaceorigin")) {
    const std::vector<double> o = parse_vector(f->value, f->where);
    if (o.size() != space_dim.value_or(o.size()) || o.size() < std::size_t(n) || o.size() > 3)
      throw InputError(f->where + ": expected " + std::to_string(space_dim.value_or(std::size_t(n))) +
                       " components, got '" + f->value + "'");
    for (std::size_t c = 0; c < o.size(); ++c) grid.origin[int(c)] = o[c];
  }

  layout.orientation_what = directions ? directions->where : file;

}

// line skip and byte skip
struct Skips {
  std::uint64_t lines = 0;
  std::uint64_t bytes = 0;
  bool to_end = false;  // byte skip -1: the voxels end the data
  const Field* byte_skip_field = nullptr;
};

Skips read_skips(const Header& h, bool gzip) {
  Skips s;
  if (const Field* f = h.get("lineskip")) s.lines = parse_count(f->value, f->where);
  if (const Field* f = s.byte_skip_field = h.get("byteskip")) {
    if (trim(f->value) == "-1") {
      if (gzip)
        throw InputError(f->where + ": byte skip -1 (data at the end of the file) needs raw encoding, not gzip");
      s.to_end = true;
    } else {
      s.bytes = parse_count(f->value, f->where + " (expected -1 or an integer >= 0)");
    }
  }
  return s;
}

// The file a 'data file' field names (relative to the header's directory), with a warning
// when it lies outside that directory (moving the header then breaks it)
std::string data_file_path(const Field& f, const std::string& path, std::vector<std::string>* warnings) {
  const std::vector<std::string> w = words(f.value);
  if (!w.empty() && (w[0] == "LIST" || (w.size() >= 4 && w[0].find('%') != std::string::npos)))
    throw InputError(f.where + ": data split across several files ('" + f.value + "') is not supported");
  namespace fs = std::filesystem;
  const fs::path header_dir = fs::path(path).parent_path();
  const fs::path data_path = fs::path(f.value).is_absolute() ? fs::path(f.value) : header_dir / f.value;
  std::error_code ec;
  const fs::path dir_c = fs::weakly_canonical(header_dir.empty() ? fs::path(".") : header_dir, ec);
  const fs::path data_c = fs::weakly_canonical(data_path, ec);
  const fs::path rel = data_c.lexically_relative(dir_c);
  if (warnings && !ec && (rel.empty() || *rel.begin() == ".."))
    warnings->push_back(f.where + ": data file '" + data_path.string() + "' is outside the header's directory " +
                        dir_c.string());
  return data_path.string();
}

// line skip, byte skip, data file, encoding: the voxels as read and converted
Volume read_payload(const Header& h, const VolumeLayout& layout, bool gzip, const std::string& path,
                    const std::vector<std::uint8_t>& bytes, std::vector<std::string>* warnings) {
  auto get = [&](const std::string& key) { return h.get(key); };
  const std::string& file = h.file;
  const std::uint64_t source_size = layout.source_bytes();
  const Skips skips = read_skips(h, gzip);
  const std::uint64_t line_skip = skips.lines, byte_skip = skips.bytes;
  const bool skip_to_end = skips.to_end;
  const Field* byte_skip_field = skips.byte_skip_field;

  // The data: attached after the empty line, or in the data file
  std::vector<std::uint8_t> detached;
  const std::vector<std::uint8_t>* data = &bytes;
  std::size_t offset = h.data_start;
  std::string data_what = file;
  if (const Field* f = get("datafile")) {
    const std::string data_path = data_file_path(*f, path, warnings);
    data_what = file + " (data file '" + data_path + "')";
    try {
      detached = read_file_bytes(data_path);
    } catch (const InputError& e) {
      throw InputError(f->where + ": " + e.what());
    }
    data = &detached;
    offset = 0;
  } else if (!h.blank_line) {
    throw InputError(file + ": the header ends without an empty line before attached data, and has no 'data file' field");
  }

  // Skip lines, then bytes (for gzip, teem applies the byte skip to the decompressed stream)
  for (std::uint64_t l = 0; l < line_skip; ++l) {
    while (offset < data->size() && (*data)[offset] != '\n') ++offset;
    if (offset >= data->size())
      throw InputError(get("lineskip")->where + ": line skip " + std::to_string(line_skip) + " passes the end of the data after " +
                       std::to_string(l) + " lines");
    ++offset;
  }
  const std::size_t available = data->size() - offset;
  if (gzip) {
    std::uint64_t expected = 0;
    if (__builtin_add_overflow(source_size, byte_skip, &expected))
      throw InputError(data_what + ": byte skip " + std::to_string(byte_skip) + " overflows");
    const std::vector<std::uint8_t> raw =
        inflate(data->data() + offset, available, expected, data_what + " at byte " + std::to_string(offset));
    return finish_volume(layout, raw.data() + byte_skip, raw.size() - byte_skip, data_what, warnings);
  }
  if (skip_to_end) {
    if (available < source_size)
      throw InputError(data_what + ": byte skip -1 needs the last " + std::to_string(source_size) +
                       " bytes, but only " + std::to_string(available) + " follow the header");
    offset = data->size() - std::size_t(source_size);
  } else {
    if (byte_skip > available)
      throw InputError(byte_skip_field->where + ": byte skip " + std::to_string(byte_skip) + " passes the end of " +
                       (data == &bytes ? "the attached data (" : "the data file (") +
                       std::to_string(available) + " bytes after byte " + std::to_string(offset) + ")");
    offset += std::size_t(byte_skip);
  }
  return finish_volume(layout, data->data() + offset, data->size() - offset,
                       data_what + " at byte " + std::to_string(offset), warnings);
}

}  // namespace

Volume read_nrrd(const std::string& path, std::vector<std::string>* warnings) {
  const std::string file = "volume file '" + path + "'";
  const std::vector<std::uint8_t> bytes = read_file_bytes(path);
  const Header header = read_header(bytes, file, warnings);
  bool gzip = false;
  const Field* sizes = nullptr;
  VolumeLayout layout = read_layout(header, gzip, sizes);
  read_geometry(header, layout);
  // Sizes: refuse what overflows or does not fit before anything is allocated
  check_layout_fits(layout, sizes->where);
  return read_payload(header, layout, gzip, path, bytes, warnings);
}

std::optional<VoxelSource> nrrd_source(const std::string& path, std::string* why_not) {
  const std::string file = "volume file '" + path + "'";
  // The header alone: the file's first bytes up to the empty line (at most 16 MiB of them)
  const std::uint64_t size = check_input_file(path, "volume file");
  std::vector<std::uint8_t> bytes;
  for (std::uint64_t n = std::min<std::uint64_t>(size, 1 << 16);; n = std::min<std::uint64_t>(size, n * 4)) {
    std::ifstream in(path, std::ios::binary);
    bytes.resize(std::size_t(n));
    in.read(reinterpret_cast<char*>(bytes.data()), std::streamsize(n));
    if (std::uint64_t(in.gcount()) != n) throw InputError(file + ": cannot read its first " + std::to_string(n) + " bytes");
    const std::string_view text(reinterpret_cast<const char*>(bytes.data()), bytes.size());
    if (text.find("\n\n") != std::string_view::npos || text.find("\n\r\n") != std::string_view::npos || n == size) break;
    if (n >= (std::uint64_t(16) << 20)) {
      *why_not = "its header is longer than 16 MiB";
      return std::nullopt;
    }
  }
  const Header header = read_header(bytes, file, nullptr);
  VoxelSource s;
  const Field* sizes = nullptr;
  s.layout = read_layout(header, s.gzip, sizes);
  read_geometry(header, s.layout);
  check_layout_fits(s.layout, sizes->where);
  const Skips skips = read_skips(header, s.gzip);
  if (skips.lines > 0) {
    *why_not = "its data start after a line skip";
    return std::nullopt;
  }
  s.path = path;
  s.what = file;
  s.offset = header.data_start;
  if (const Field* f = header.get("datafile")) {
    s.path = data_file_path(*f, path, nullptr);
    s.what = file + " (data file '" + s.path + "')";
    s.offset = 0;
  } else if (!header.blank_line) {
    *why_not = "its header has no empty line";
    return std::nullopt;
  }
  const std::uint64_t data_size = s.path == path ? size : check_input_file(s.path, "volume file");
  const std::uint64_t voxels = s.layout.source_bytes();
  if (s.gzip) {
    s.skip = skips.bytes;
  } else {
    s.offset = skips.to_end ? (data_size < voxels ? 0 : data_size - voxels) : s.offset + skips.bytes;
    s.file_size = skips.to_end ? std::max(data_size, voxels) : s.offset + voxels;
  }
  s.kept = kept_type(s.layout.type);
  return s;
}

}  // namespace volcast::io
