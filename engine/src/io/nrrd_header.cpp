// An NRRD header (http://teem.sourceforge.net/nrrd/format.html; io/nrrd_header.h): the
// magic and fields, each error naming the file, line, byte offset and field; the layout
// and the geometry from `spacings` or `space directions` and `space origin`.
#include "io/nrrd_header.h"

#include <algorithm>
#include <array>
#include <cctype>
#include <cmath>
#include <cstdint>
#include <map>
#include <optional>
#include <sstream>
#include <string>
#include <string_view>
#include <vector>

#include "format.h"

namespace volcast::io::nrrd_header {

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

namespace {

std::string lower(std::string s) {
  for (char& c : s) c = char(std::tolower(static_cast<unsigned char>(c)));
  return s;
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

// Fields of the format this reader does not need; read and ignored.
bool is_ignored_field(const std::string& key) {
  static const char* kIgnored[] = {"content", "min", "max", "oldmin", "oldmax", "number", "sampleunits",
                                   "thicknesses", "axismins", "axismaxs", "centers", "centerings", "labels",
                                   "units", "spaceunits", "measurementframe"};
  return std::any_of(std::begin(kIgnored), std::end(kIgnored), [&](const char* k) { return key == k; });
}

}  // namespace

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

}  // namespace volcast::io::nrrd_header
