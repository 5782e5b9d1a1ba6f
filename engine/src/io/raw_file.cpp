// Raw volume files: the voxels after a header of `offset` bytes (scene.h, load_raw).
#include <algorithm>
#include <cmath>
#include <cstring>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "io/volume_io.h"
#include "volcast/error.h"
#include "volcast/scene.h"

namespace volcast {

namespace {

// The raw file's voxel bytes, after checking that it is a regular file of offset + those bytes
std::uint64_t check_raw_file(const RawFileSpec& spec, const std::string& where) {
  const std::uint64_t payload = checked_volume_bytes(spec.grid.dims, spec.type, where);
  std::uint64_t file_size = 0;
  try {
    file_size = io::check_input_file(spec.path, "volume file");
  } catch (const InputError& e) {
    throw InputError(where + ": " + e.what());
  }
  const std::uint64_t expected = spec.offset + payload;
  if (expected < payload || file_size != expected)
    throw InputError(where + ": volume file '" + spec.path + "' has " + std::to_string(file_size) +
                     " bytes, expected " + std::to_string(expected) + " (" + std::to_string(spec.offset) +
                     " header bytes + " + std::to_string(spec.grid.dims[0]) + " x " + std::to_string(spec.grid.dims[1]) +
                     " x " + std::to_string(spec.grid.dims[2]) + " voxels x " +
                     std::to_string(bytes_per_voxel(spec.type)) + " bytes)");
  return payload;
}

}  // namespace

Volume load_raw(const RawFileSpec& spec, const std::string& where, std::vector<std::string>* warnings) {
  const std::uint64_t payload = check_raw_file(spec, where);
  check_fits_in_memory(payload, where);
  Volume volume(spec.type, spec.grid);
  std::ifstream in(spec.path, std::ios::binary);
  in.seekg(std::streamoff(spec.offset));
  in.read(reinterpret_cast<char*>(volume.data()), std::streamsize(payload));
  if (!in || std::uint64_t(in.gcount()) != payload)
    throw InputError(where + ": cannot read " + std::to_string(payload) + " bytes from '" + spec.path + "'");
  // Swap bytes when the file's byte order differs from this machine's
  const std::size_t bpv = bytes_per_voxel(spec.type);
  const bool host_little = host_endian() == Endian::little;
  if (bpv > 1 && (spec.endian == Endian::little) != host_little) {
    std::byte* d = volume.data();
    for (std::uint64_t i = 0; i < payload; i += bpv) std::reverse(d + i, d + i + bpv);
  }
  // Non-finite float voxels have a defined meaning (docs/model.md section 1), with a warning
  const Volume::NonFinite bad = volume.replace_non_finite();
  if (bad.total() > 0 && warnings) {
    std::ostringstream w;
    w << where << ": volume file '" << spec.path << "' holds " << bad.total() << " non-finite values (" << bad.nan
      << " NaN, " << bad.positive_infinity << " +Inf, " << bad.negative_infinity << " -Inf; the first at byte offset "
      << spec.offset + 4 * bad.first_index << "): NaN and -Inf are read as the smallest finite value (" << bad.smallest
      << "), +Inf as the largest (" << bad.largest << ")";
    warnings->push_back(w.str());
  }
  return volume;
}

Volume load_raw_box(const RawFileSpec& spec, const Dims& first, const Dims& dims, const std::string& where) {
  // A raw file is voxels at a byte offset with the axes as they are: io::read_source_box's
  // uncompressed case
  const std::uint64_t payload = check_raw_file(spec, where);
  io::VoxelSource s;
  switch (spec.type) {
    case DataType::uint8: s.layout.type = io::SourceType::uint8; break;
    case DataType::uint16: s.layout.type = io::SourceType::uint16; break;
    case DataType::int16: s.layout.type = io::SourceType::int16; break;
    case DataType::float32: s.layout.type = io::SourceType::float32; break;
  }
  s.layout.endian = spec.endian;
  s.layout.grid = spec.grid;
  const Vec3d& d = spec.grid.spacing;
  s.layout.axes = {Vec3d(d.x, 0, 0), Vec3d(0, d.y, 0), Vec3d(0, 0, d.z)};
  s.layout.orientation_what = where;
  s.path = spec.path;
  s.what = where + ": volume file '" + spec.path + "'";
  s.offset = spec.offset;
  s.file_size = spec.offset + payload;
  s.kept = spec.type;
  return io::read_source_box(s, first, dims, nullptr);
}

}  // namespace volcast
