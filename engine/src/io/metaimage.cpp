// MetaImage (.mha with inline data, .mhd with a separate data file): ITK/VTK's "Key = Value"
// header. Every error names the file, the key and its header line.
#include <algorithm>
#include <array>
#include <cctype>
#include <cmath>
#include <filesystem>
#include <map>
#include <optional>
#include <sstream>

#include "io/volume_io.h"
#include "volcast/error.h"

namespace volcast::io {

namespace {

struct Field {
  std::string value;
  int line = 0;
};

std::string trim(const std::string& s) {
  std::size_t b = 0, e = s.size();
  while (b < e && std::isspace(static_cast<unsigned char>(s[b]))) ++b;
  while (e > b && std::isspace(static_cast<unsigned char>(s[e - 1]))) --e;
  return s.substr(b, e - b);
}

std::string lower(std::string s) {
  for (char& c : s) c = char(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

std::vector<std::string> words(const std::string& s) {
  std::istringstream in(s);
  std::vector<std::string> out;
  for (std::string w; in >> w;) out.push_back(w);
  return out;
}

// The keys this reader understands; anything else is ignored with a warning.
const char* const kKnownKeys[] = {
    "ObjectType", "NDims", "DimSize", "ElementType", "ElementSpacing", "ElementSize", "Offset", "Origin",
    "Position", "BinaryData", "BinaryDataByteOrderMSB", "ElementByteOrderMSB", "CompressedData",
    "CompressedDataSize", "TransformMatrix", "Rotation", "Orientation", "HeaderSize", "ElementNumberOfChannels",
    "ElementDataFile"};
// Keys that do not change the voxels or the grid, ignored silently.
const char* const kIgnoredKeys[] = {"AnatomicalOrientation", "CenterOfRotation", "Comment", "ObjectSubType",
                                    "Name", "ID", "ParentID", "Color", "ElementMin", "ElementMax", "Modality",
                                    "AcquisitionDate", "DistanceUnits", "SequenceID", "ElementToIntensityFunctionSlope",
                                    "ElementToIntensityFunctionOffset"};

class Header {
 public:
  explicit Header(std::string path) : path_(std::move(path)) {}

  // "volume file 'P', line N (Key)": where a field's error points.
  std::string where(const std::string& key) const {
    auto it = fields_.find(key);
    if (it == fields_.end()) return "volume file '" + path_ + "' (" + key + ")";
    return "volume file '" + path_ + "', line " + std::to_string(it->second.line) + " (" + key + ")";
  }
  [[noreturn]] void fail(const std::string& key, const std::string& why) const {
    throw InputError(where(key) + ": " + why);
  }

  void add(const std::string& key, const std::string& value, int line) {
    auto it = fields_.find(key);
    if (it != fields_.end())
      throw InputError("volume file '" + path_ + "', line " + std::to_string(line) + ": key " + key +
                       " is given twice (first on line " + std::to_string(it->second.line) + ")");
    fields_[key] = {value, line};
  }

  bool has(const std::string& key) const { return fields_.count(key) != 0; }
  const std::string& value(const std::string& key) const { return fields_.at(key).value; }
  int line(const std::string& key) const { return has(key) ? fields_.at(key).line : 0; }

  const std::string& required(const std::string& key) const {
    if (!has(key)) throw InputError("volume file '" + path_ + "': the header has no " + key + " key");
    return value(key);
  }

  std::optional<bool> boolean(const std::string& key) const {
    if (!has(key)) return std::nullopt;
    const std::string v = lower(value(key));
    if (v == "true" || v == "1") return true;
    if (v == "false" || v == "0") return false;
    fail(key, "expected True or False, got '" + value(key) + "'");
  }

  // `n` numbers (key absent: nullopt)
  std::optional<std::vector<double>> numbers(const std::string& key, std::size_t n) const {
    if (!has(key)) return std::nullopt;
    const std::vector<std::string> w = words(value(key));
    if (w.size() != n)
      fail(key, "expected " + std::to_string(n) + " numbers, got " + std::to_string(w.size()) + " ('" + value(key) +
                    "')");
    std::vector<double> out;
    for (const std::string& s : w) out.push_back(parse_number(s, where(key)));
    return out;
  }

  // The one value of a set of alias keys (Offset, Origin, Position), which must agree
  std::optional<std::vector<double>> aliased(std::initializer_list<const char*> keys, std::size_t n) const {
    std::optional<std::vector<double>> found;
    std::string found_key;
    for (const char* k : keys) {
      auto v = numbers(k, n);
      if (!v) continue;
      if (found && *found != *v)
        fail(k, "contradicts " + found_key + " on line " + std::to_string(line(found_key)) + " ('" +
                    value(k) + "' vs '" + value(found_key) + "')");
      found = v;
      found_key = k;
    }
    return found;
  }

  const std::string& path() const { return path_; }

 private:
  std::string path_;
  std::map<std::string, Field> fields_;
};

SourceType element_type(const Header& h) {
  static const std::pair<const char*, SourceType> kTypes[] = {
      {"MET_UCHAR", SourceType::uint8},   {"MET_CHAR", SourceType::int8},     {"MET_USHORT", SourceType::uint16},
      {"MET_SHORT", SourceType::int16},   {"MET_UINT", SourceType::uint32},   {"MET_INT", SourceType::int32},
      {"MET_ULONG_LONG", SourceType::uint64}, {"MET_LONG_LONG", SourceType::int64},
      {"MET_FLOAT", SourceType::float32}, {"MET_DOUBLE", SourceType::float64}};
  const std::string& v = h.required("ElementType");
  std::string valid;
  for (const auto& [name, type] : kTypes) {
    if (v == name) return type;
    valid += std::string(valid.empty() ? "" : ", ") + name;
  }
  // MET_ULONG/MET_LONG are 4 or 8 bytes depending on the writer's platform, so they are refused
  h.fail("ElementType", "unsupported element type '" + v + "', expected one of " + valid);
}


// The "Key = Value" lines up to ElementDataFile, which ends the header; returns the first
// byte after that line
std::size_t read_lines(const std::vector<std::uint8_t>& file, const std::string& path, Header& h,
                       std::vector<std::string>* warnings) {
  // Read "Key = Value" lines up to ElementDataFile, which ends the header
  std::size_t pos = 0;
  int line_no = 0;
  bool ended = false;
  while (pos < file.size() && !ended) {
    std::size_t end = pos;
    while (end < file.size() && file[end] != '\n') ++end;
    ++line_no;
    const std::string raw(file.begin() + std::ptrdiff_t(pos), file.begin() + std::ptrdiff_t(end));
    pos = std::min(end + 1, file.size());
    const std::string line = trim(raw);
    if (line.empty()) continue;
    const std::size_t eq = line.find('=');
    const std::string where_line = "volume file '" + path + "', line " + std::to_string(line_no);
    if (eq == std::string::npos)
      throw InputError(where_line + ": expected 'Key = Value', got '" + line.substr(0, 80) + "'");
    const std::string key = trim(line.substr(0, eq)), value = trim(line.substr(eq + 1));
    if (key.empty()) throw InputError(where_line + ": a line with no key before '='");
    h.add(key, value, line_no);
    if (key == "ElementDataFile") ended = true;
    const bool known = std::find_if(std::begin(kKnownKeys), std::end(kKnownKeys),
                                    [&](const char* k) { return key == k; }) != std::end(kKnownKeys);
    const bool ignored = std::find_if(std::begin(kIgnoredKeys), std::end(kIgnoredKeys),
                                      [&](const char* k) { return key == k; }) != std::end(kIgnoredKeys);
    if (!known && !ignored && warnings) warnings->push_back(where_line + ": unknown key " + key + " is ignored");
  }
  if (!ended) throw InputError("volume file '" + path + "': the header has no ElementDataFile key (it must be the last)");
  return pos;

}

// Object, dimensions, type, and the geometry: spacing, origin, orientation
VolumeLayout read_layout(const Header& h, const std::string& path) {
  VolumeLayout layout;
  Grid& grid = layout.grid;
  // Object and dimensions
  if (h.has("ObjectType") && h.value("ObjectType") != "Image")
    h.fail("ObjectType", "expected Image, got '" + h.value("ObjectType") + "'");
  const std::string& ndims_text = h.required("NDims");
  const std::uint64_t ndims = parse_count(ndims_text, h.where("NDims"));
  if (ndims != 2 && ndims != 3) h.fail("NDims", "expected 3 (or 2, read as one slice), got " + ndims_text);
  const std::size_t n = std::size_t(ndims);
  h.required("DimSize");
  const std::vector<std::string> dim_words = words(h.value("DimSize"));
  if (dim_words.size() != n)
    h.fail("DimSize", "expected " + std::to_string(n) + " sizes (NDims), got " + std::to_string(dim_words.size()));
  for (std::size_t i = 0; i < n; ++i) {
    grid.dims[i] = parse_count(dim_words[i], h.where("DimSize"));
    if (grid.dims[i] == 0) h.fail("DimSize", "sizes must be >= 1, got '" + h.value("DimSize") + "'");
  }
  if (h.has("ElementNumberOfChannels") && parse_count(h.value("ElementNumberOfChannels"),
                                                      h.where("ElementNumberOfChannels")) != 1)
    h.fail("ElementNumberOfChannels", "only 1 channel is supported, got " + h.value("ElementNumberOfChannels"));
  layout.type = element_type(h);
  layout.dimension = int(n);

  // Geometry: spacing (ElementSize stands in when there is no ElementSpacing), origin, orientation
  auto spacing = h.numbers("ElementSpacing", n);
  const char* spacing_key = "ElementSpacing";
  if (!spacing) {
    spacing = h.numbers("ElementSize", n);
    spacing_key = "ElementSize";
  }
  if (spacing)
    for (std::size_t i = 0; i < n; ++i) {
      if (!((*spacing)[i] > 0)) h.fail(spacing_key, "spacings must be > 0, got '" + h.value(spacing_key) + "'");
      grid.spacing[int(i)] = (*spacing)[i];
    }
  if (auto origin = h.aliased({"Offset", "Origin", "Position"}, n))
    for (std::size_t i = 0; i < n; ++i) grid.origin[int(i)] = (*origin)[i];
  // TransformMatrix (alias Rotation, Orientation): row a holds the direction cosines of index
  // axis a (ITK's convention), scaled here by its spacing; orient() below reorders flipped or
  // permuted axes and refuses rotated ones
  std::array<Vec3d, 3>& axes = layout.axes;
  axes = {Vec3d(grid.spacing[0], 0, 0), Vec3d(0, grid.spacing[1], 0), Vec3d(0, 0, grid.spacing[2])};
  std::string& orientation_what = layout.orientation_what;
  orientation_what = "volume file '" + path + "'";
  if (auto m = h.aliased({"TransformMatrix", "Rotation", "Orientation"}, n * n)) {
    for (const char* key : {"Orientation", "Rotation", "TransformMatrix"})
      if (h.has(key)) orientation_what = h.where(key);
    for (std::size_t r = 0; r < n; ++r) {
      Vec3d row((*m)[r * n], (*m)[r * n + 1], n > 2 ? (*m)[r * n + 2] : 0.0);
      if (length(row) > 0) row = normalize(row);  // cosines: the length is ElementSpacing's
      axes[r] = grid.spacing[int(r)] * row;
    }
  }

  return layout;
}

// The encoding, then the data: inline after the header (LOCAL) or in a file beside it
Volume read_payload(const Header& h, VolumeLayout& layout, const std::string& path, const std::vector<std::uint8_t>& file,
                    std::size_t header_end, std::vector<std::string>* warnings) {
  const Grid& grid = layout.grid;
  const SourceType type = layout.type;
  // Encoding
  if (auto binary = h.boolean("BinaryData"); binary && !*binary)
    h.fail("BinaryData", "ASCII voxel data are not supported, only BinaryData = True");
  auto msb = h.boolean("BinaryDataByteOrderMSB");
  if (auto element_msb = h.boolean("ElementByteOrderMSB")) {
    if (msb && *msb != *element_msb)
      h.fail("ElementByteOrderMSB", "contradicts BinaryDataByteOrderMSB on line " +
                                        std::to_string(h.line("BinaryDataByteOrderMSB")));
    msb = element_msb;
  }
  layout.endian = msb.value_or(false) ? Endian::big : Endian::little;
  const bool compressed = h.boolean("CompressedData").value_or(false);
  std::optional<std::uint64_t> compressed_size;
  if (h.has("CompressedDataSize")) {
    if (!compressed) h.fail("CompressedDataSize", "given, but CompressedData is not True");
    compressed_size = parse_count(h.value("CompressedDataSize"), h.where("CompressedDataSize"));
  }
  bool header_size_last = false;  // HeaderSize = -1: the data are the last bytes of the file
  std::uint64_t header_size = 0;
  if (h.has("HeaderSize")) {
    if (h.value("HeaderSize") == "-1") {
      if (compressed) h.fail("HeaderSize", "-1 (data at the end) cannot be used with CompressedData = True");
      header_size_last = true;
    } else {
      header_size = parse_count(h.value("HeaderSize"), h.where("HeaderSize"));
    }
  }

  // The data: inline after the header (LOCAL) or in a file beside the header
  const std::string& data_file = h.value("ElementDataFile");
  std::vector<std::uint8_t> external;
  const std::uint8_t* data = nullptr;
  std::uint64_t available = 0;
  std::string data_what;
  if (data_file == "LOCAL") {
    data = file.data() + header_end;
    available = file.size() - header_end;
    data_what = h.where("ElementDataFile") + ": the inline data after byte " + std::to_string(header_end);
  } else {
    if (data_file.empty()) h.fail("ElementDataFile", "no file name (expected LOCAL or a file name)");
    if (data_file == "LIST" || data_file.rfind("LIST ", 0) == 0)
      h.fail("ElementDataFile", "lists of slice files (LIST) are not supported; use one data file or LOCAL");
    if (data_file.find('%') != std::string::npos && words(data_file).size() > 1)
      h.fail("ElementDataFile", "numbered slice file patterns are not supported; use one data file or LOCAL");
    namespace fs = std::filesystem;
    const fs::path base = fs::path(path).parent_path();
    const fs::path target = fs::path(data_file).is_absolute() ? fs::path(data_file) : base / data_file;
    // Both sides normalised ("./sub/x.raw" and "./sub" compare as beside each other)
    const fs::path rel =
        target.lexically_normal().lexically_relative((base.empty() ? fs::path(".") : base).lexically_normal());
    if ((fs::path(data_file).is_absolute() || rel.empty() || *rel.begin() == "..") && warnings)
      warnings->push_back(h.where("ElementDataFile") + ": the data file '" + data_file +
                          "' lies outside the header's directory");
    try {
      external = read_file_bytes(target.string());
    } catch (const InputError& e) {
      h.fail("ElementDataFile", e.what());
    }
    data = external.data();
    available = external.size();
    data_what = h.where("ElementDataFile") + ": data file '" + target.string() + "'";
  }

  // Skip HeaderSize bytes, or keep the last bytes of the file
  const std::uint64_t voxel_bytes = grid.voxel_count() * source_bytes(type);
  if (voxel_bytes / source_bytes(type) != grid.voxel_count()) h.fail("DimSize", "the sizes overflow 64 bits");
  if (header_size_last) {
    if (available < voxel_bytes)
      throw InputError(data_what + ": holds " + std::to_string(available) + " bytes, fewer than the " +
                       std::to_string(voxel_bytes) + " of voxels the header declares");
    data += available - voxel_bytes;
    available = voxel_bytes;
  } else if (header_size > 0) {
    if (header_size > available)
      h.fail("HeaderSize", "skips " + std::to_string(header_size) + " bytes, but the data hold only " +
                               std::to_string(available));
    data += header_size;
    available -= header_size;
  }

  if (!compressed) return finish_volume(layout, data, available, data_what, warnings);
  if (compressed_size && *compressed_size != available)
    h.fail("CompressedDataSize", "declares " + std::to_string(*compressed_size) + " compressed bytes, the data hold " +
                                     std::to_string(available));
  const std::vector<std::uint8_t> raw = inflate(data, std::size_t(available), voxel_bytes, data_what);
  return finish_volume(layout, raw.data(), raw.size(), data_what, warnings);
}

}  // namespace

Volume read_metaimage(const std::string& path, std::vector<std::string>* warnings) {
  const std::vector<std::uint8_t> file = read_file_bytes(path);
  Header h(path);
  const std::size_t header_end = read_lines(file, path, h, warnings);
  VolumeLayout layout = read_layout(h, path);
  return read_payload(h, layout, path, file, header_end, warnings);
}

}  // namespace volcast::io
