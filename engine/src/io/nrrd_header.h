// An NRRD header (io/nrrd_header.cpp), for the reader of its data (io/nrrd.cpp): its fields
// with where each was written, the layout (type, sizes, encoding, endianness) and geometry
// they give, and the text helpers both use.
#pragma once

#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "io/volume_io.h"
#include "volcast/error.h"

namespace volcast::io::nrrd_header {

// One "field: value" line of the header, where it was
struct Field {
  std::string name;   // as written
  std::string value;
  std::string where;  // "volume file 'p': line 4 (byte 37): field 'sizes'"
};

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

// `s` without leading and trailing whitespace
std::string trim(const std::string& s);
// `s` split at whitespace
std::vector<std::string> words(const std::string& s);

// The header of an attached or detached NRRD file's bytes (`file` names it in messages)
Header read_header(const std::vector<std::uint8_t>& bytes, const std::string& file, std::vector<std::string>* warnings);
// The voxels' layout from the header; `gzip` its encoding, `sizes_out` its sizes field
VolumeLayout read_layout(const Header& h, bool& gzip, const Field*& sizes_out);
// The grid's spacing and origin from the header, the voxels reordered into the world frame
void read_geometry(const Header& h, VolumeLayout& layout);

}  // namespace volcast::io::nrrd_header
