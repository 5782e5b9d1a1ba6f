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
  check_raw_file(spec, where);
  for (int a = 0; a < 3; ++a)
    if (dims[std::size_t(a)] == 0 || first[std::size_t(a)] + dims[std::size_t(a)] > spec.grid.dims[std::size_t(a)])
      throw InputError(where + ": the box of a brick lies outside the volume");
  const std::size_t bpv = bytes_per_voxel(spec.type);
  check_fits_in_memory(dims[0] * dims[1] * dims[2] * bpv, where);
  Grid grid;
  grid.dims = dims;
  grid.spacing = spec.grid.spacing;
  grid.origin = spec.grid.position(first[0], first[1], first[2]);
  Volume volume(spec.type, grid);
  std::ifstream in(spec.path, std::ios::binary);
  const Dims& n = spec.grid.dims;
  const std::uint64_t row = dims[0] * bpv;
  std::byte* d = volume.data();
  // One row of the box at a time, from its byte offset in the file
  for (std::uint64_t z = 0; z < dims[2]; ++z)
    for (std::uint64_t y = 0; y < dims[1]; ++y) {
      const std::uint64_t at = spec.offset + ((first[2] + z) * n[1] * n[0] + (first[1] + y) * n[0] + first[0]) * bpv;
      in.seekg(std::streamoff(at));
      in.read(reinterpret_cast<char*>(d + (z * dims[1] + y) * row), std::streamsize(row));
      if (!in || std::uint64_t(in.gcount()) != row)
        throw InputError(where + ": cannot read " + std::to_string(row) + " bytes at byte offset " + std::to_string(at) +
                         " of '" + spec.path + "'");
    }
  const bool host_little = host_endian() == Endian::little;
  if (bpv > 1 && (spec.endian == Endian::little) != host_little)
    for (std::uint64_t i = 0; i < volume.size_bytes(); i += bpv) std::reverse(d + i, d + i + bpv);
  // Non-finite voxels are read as the whole volume's finite ends (model 1), which one brick
  // does not know: refused here
  if (spec.type == DataType::float32) {
    const float* f = volume.data_as<float>();
    for (std::uint64_t i = 0; i < volume.voxel_count(); ++i)
      if (!std::isfinite(f[i])) {
        const std::uint64_t x = i % dims[0], y = (i / dims[0]) % dims[1], z = i / (dims[0] * dims[1]);
        throw InputError(where + ": volume file '" + spec.path + "' holds a non-finite value at byte offset " +
                         std::to_string(spec.offset + ((first[2] + z) * n[1] * n[0] + (first[1] + y) * n[0] + first[0] + x) * 4) +
                         "; a brick read alone (one a rank) cannot replace it with the volume's finite range: read the "
                         "volume whole");
      }
  }
  return volume;
}

}  // namespace volcast
