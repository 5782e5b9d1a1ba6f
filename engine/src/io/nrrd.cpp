// NRRD volumes (http://teem.sourceforge.net/nrrd/format.html): attached (.nrrd) and detached
// (.nhdr + data file) headers, raw or gzip data, 2D (one slice) and 3D scalar grids. The
// header is read in io/nrrd_header.cpp; this file reads the data it describes.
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
#include "io/nrrd_header.h"
#include "io/volume_io.h"
#include "volcast/error.h"

namespace volcast::io {

namespace {

using namespace nrrd_header;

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
