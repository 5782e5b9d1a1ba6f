// NIfTI-1 single files (.nii, gzipped .nii.gz): the 348-byte header, then the voxels at
// vox_offset. Every error names the file and the byte offset of the header field.
#include <zlib.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <limits>
#include <optional>
#include <sstream>

#include "format.h"
#include "io/volume_io.h"
#include "volcast/error.h"

namespace volcast::io {

namespace {

constexpr std::size_t kHeaderBytes = 348;
// The most bytes the header and its extensions may take before the voxels (vox_offset): a
// .nii.gz has no random access, so whatever lies before the voxels is inflated (and dropped)
// to reach them; extensions in practice hold kilobytes to a few megabytes
constexpr std::uint64_t kMaxVoxOffset = std::uint64_t(1) << 28;
// Deflate's largest expansion: a 258-byte match in 2 bits, so gzip data of n bytes decode to
// at most 1032 n (zlib's technical notes); a header declaring more cannot be true
constexpr std::uint64_t kMaxDeflateRatio = 1032;

bool ends_with_gz(const std::string& path) {
  if (path.size() < 3) return false;
  std::string tail = path.substr(path.size() - 3);
  for (char& c : tail) c = char(std::tolower(static_cast<unsigned char>(c)));
  return tail == ".gz";
}

// Header fields at their byte offsets, in the file's byte order
class Fields {
 public:
  Fields(const std::vector<std::uint8_t>& bytes, bool swap, std::string what)
      : bytes_(bytes), swap_(swap), what_(std::move(what)) {}

  template <class T>
  T get(std::size_t offset) const {
    std::uint8_t b[sizeof(T)];
    std::memcpy(b, bytes_.data() + offset, sizeof(T));
    if (swap_) std::reverse(b, b + sizeof(T));
    T v;
    std::memcpy(&v, b, sizeof(T));
    return v;
  }
  std::int16_t i16(std::size_t offset) const { return get<std::int16_t>(offset); }
  float f32(std::size_t offset) const { return get<float>(offset); }

  [[noreturn]] void fail(std::size_t offset, const std::string& field, const std::string& why) const {
    throw InputError(what_ + ", byte " + std::to_string(offset) + " (" + field + "): " + why);
  }
  const std::string& what() const { return what_; }

 private:
  const std::vector<std::uint8_t>& bytes_;
  bool swap_;
  std::string what_;
};

struct TypeCode {
  int code;
  SourceType type;
  const char* name;
};
constexpr TypeCode kTypes[] = {
    {2, SourceType::uint8, "uint8"},      {4, SourceType::int16, "int16"},     {8, SourceType::int32, "int32"},
    {16, SourceType::float32, "float32"}, {64, SourceType::float64, "float64"}, {256, SourceType::int8, "int8"},
    {512, SourceType::uint16, "uint16"},  {768, SourceType::uint32, "uint32"}, {1024, SourceType::int64, "int64"},
    {1280, SourceType::uint64, "uint64"}};

// sizeof_hdr = 348 in either byte order gives the endianness: whether the fields swap
bool swapped_header(const std::vector<std::uint8_t>& bytes, const std::string& where) {
  // sizeof_hdr = 348 in either byte order gives the endianness
  if (bytes.size() < kHeaderBytes)
    throw InputError(where + ": holds " + std::to_string(bytes.size()) +
                     " bytes, fewer than the 348 of a NIfTI-1 header");
  std::int32_t sizeof_hdr = 0;
  std::memcpy(&sizeof_hdr, bytes.data(), 4);
  bool swap = false;
  if (sizeof_hdr != 348) {
    std::int32_t swapped = 0;
    std::uint8_t b[4] = {bytes[3], bytes[2], bytes[1], bytes[0]};
    std::memcpy(&swapped, b, 4);
    if (swapped != 348) {
      const bool nifti2 = sizeof_hdr == 540 || swapped == 540;
      throw InputError(where + ", byte 0 (sizeof_hdr): not a NIfTI-1 file (sizeof_hdr is " +
                       std::to_string(sizeof_hdr) + ", expected 348" +
                       (nifti2 ? "; 540 is NIfTI-2, which is not supported" : "") + ")");
    }
    swap = true;
  }
  return swap;
}

// The magic, dims, datatype, bitpix and pixdim: the layout (orientation read later)
VolumeLayout read_layout(const std::vector<std::uint8_t>& bytes, const Fields& f) {
  // magic: "n+1\0" is a single file; "ni1\0" is a .hdr/.img pair
  const std::string magic(reinterpret_cast<const char*>(bytes.data() + 344), 3);
  if (magic == "ni1" && bytes[347] == 0)
    f.fail(344, "magic", "'ni1' is a NIfTI-1 .hdr/.img pair, which is not supported; convert it to a single .nii file");
  if (magic != "n+1" || bytes[347] != 0) {
    std::ostringstream hex;
    for (int i = 344; i < 348; ++i) hex << (i > 344 ? " " : "") << std::hex << int(bytes[std::size_t(i)]);
    f.fail(344, "magic", "not a NIfTI-1 single file: expected 'n+1\\0', got bytes " + hex.str());
  }

  VolumeLayout layout;
  Grid& grid = layout.grid;
  // dim: 3 spatial axes, a 4th for time (a series of volumes, docs/model.md section 13),
  // any higher only of size 1
  const int ndim = f.i16(40);
  if (ndim < 3 || ndim > 7)
    f.fail(40, "dim[0]", "expected 3 dimensions, or 4 for a time series, got " + std::to_string(ndim));
  if (ndim >= 4) {
    const int steps = f.i16(48);
    if (steps < 1) f.fail(48, "dim[4]", "the number of time steps must be >= 1, got " + std::to_string(steps));
    layout.time_steps = std::uint64_t(steps);
  }
  for (int i = 5; i <= ndim; ++i)
    if (f.i16(40 + 2 * std::size_t(i)) != 1)
      f.fail(40 + 2 * std::size_t(i), "dim[" + std::to_string(i) + "]",
             "only volumes over time are supported (dim[" + std::to_string(i) + "] must be 1), got " +
                 std::to_string(f.i16(40 + 2 * std::size_t(i))));
  for (int i = 1; i <= 3; ++i) {
    const int d = f.i16(40 + 2 * std::size_t(i));
    if (d < 1) f.fail(40 + 2 * std::size_t(i), "dim[" + std::to_string(i) + "]", "sizes must be >= 1, got " + std::to_string(d));
    grid.dims[std::size_t(i - 1)] = std::uint64_t(d);
  }

  // datatype and bitpix
  const int code = f.i16(70);
  const TypeCode* tc = nullptr;
  std::string valid;
  for (const TypeCode& t : kTypes) {
    if (t.code == code) tc = &t;
    valid += std::string(valid.empty() ? "" : ", ") + std::to_string(t.code) + " (" + t.name + ")";
  }
  if (!tc) f.fail(70, "datatype", "unsupported datatype " + std::to_string(code) + ", expected one of " + valid);
  const int bitpix = f.i16(72);
  if (bitpix != int(8 * source_bytes(tc->type)))
    f.fail(72, "bitpix", std::to_string(bitpix) + " bits contradict datatype " + std::to_string(code) + " (" + tc->name +
                             ", " + std::to_string(8 * source_bytes(tc->type)) + " bits)");

  // pixdim[1..3]: the spacing
  for (int i = 1; i <= 3; ++i) {
    const float p = f.f32(76 + 4 * std::size_t(i));
    if (!(std::isfinite(p) && p > 0))
      f.fail(76 + 4 * std::size_t(i), "pixdim[" + std::to_string(i) + "]", "spacings must be finite and > 0, got " + num(p));
    grid.spacing[i - 1] = p;
  }

  layout.type = tc->type;
  return layout;
}

// The sform if set, else the qform, else none (origin 0): layout.axes[a] is the world step
// along index axis a in the file's frame (RAS, taken verbatim); orient() reorders flipped
// or permuted axes and refuses rotated ones
void read_orientation(const Fields& f, VolumeLayout& layout, const std::string& where, std::vector<std::string>* warnings) {
  Grid& grid = layout.grid;
  const int qform_code = f.i16(252), sform_code = f.i16(254);
  std::array<Vec3d, 3>& axes = layout.axes;
  axes = {Vec3d(grid.spacing[0], 0, 0), Vec3d(0, grid.spacing[1], 0), Vec3d(0, 0, grid.spacing[2])};
  std::string& orientation_what = layout.orientation_what;
  orientation_what = where;
  if (sform_code > 0) {
    double m[3][4];
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 4; ++c) m[r][c] = f.f32(280 + 16 * std::size_t(r) + 4 * std::size_t(c));
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 4; ++c)
        if (!std::isfinite(m[r][c]))
          f.fail(280 + 16 * std::size_t(r) + 4 * std::size_t(c), std::string("srow_") + char('x' + r),
                 "non-finite value " + num(m[r][c]));
    // world = srow * (i, j, k, 1): column a of the sform is index axis a's step
    for (int a = 0; a < 3; ++a) {
      axes[std::size_t(a)] = Vec3d(m[0][a], m[1][a], m[2][a]);
      const double s = length(axes[std::size_t(a)]);
      if (warnings && s > 0 && std::abs(s - grid.spacing[a]) > 1e-5 * std::max(s, grid.spacing[a]))
        warnings->push_back(where + ": the sform's spacing " + num(s) + " on axis " + std::to_string(a) +
                            " differs from pixdim[" + std::to_string(a + 1) + "] " + num(grid.spacing[a]) +
                            "; the sform's is used");
      grid.spacing[a] = s;
      grid.origin[a] = m[a][3];
    }
    orientation_what = where + ", byte 280 (srow_x, srow_y, srow_z)";
  } else if (qform_code > 0) {
    const double b = f.f32(256), c = f.f32(260), d = f.f32(264);
    if (!(std::isfinite(b) && std::isfinite(c) && std::isfinite(d)))
      f.fail(256, "quatern_b/c/d", "non-finite value in " + num(b) + ", " + num(c) + ", " + num(d));
    for (int i = 0; i < 3; ++i) {
      const float o = f.f32(268 + 4 * std::size_t(i));
      if (!std::isfinite(o)) f.fail(268 + 4 * std::size_t(i), "qoffset", "non-finite value " + num(o));
      grid.origin[i] = o;
    }
    // The rotation of the quaternion (a, b, c, d), a = sqrt(1 - b^2 - c^2 - d^2), as
    // nifti1_io's nifti_quatern_to_mat44 (b, c, d renormalised when a rounds to 0)
    double a = 1 - (b * b + c * c + d * d), qb = b, qc = c, qd = d;
    if (a < 1e-7) {
      const double inv = 1 / std::sqrt(b * b + c * c + d * d);
      qb *= inv, qc *= inv, qd *= inv, a = 0;
    } else {
      a = std::sqrt(a);
    }
    const double R[3][3] = {{a * a + qb * qb - qc * qc - qd * qd, 2 * (qb * qc - a * qd), 2 * (qb * qd + a * qc)},
                            {2 * (qb * qc + a * qd), a * a + qc * qc - qb * qb - qd * qd, 2 * (qc * qd - a * qb)},
                            {2 * (qb * qd - a * qc), 2 * (qc * qd + a * qb), a * a + qd * qd - qc * qc - qb * qb}};
    // qfac = pixdim[0] = -1 flips index axis k (0 or anything else counts as 1)
    const double qfac = f.f32(76) < 0 ? -1 : 1;
    for (int j = 0; j < 3; ++j)
      axes[std::size_t(j)] = (grid.spacing[j] * (j == 2 ? qfac : 1.0)) * Vec3d(R[0][j], R[1][j], R[2][j]);
    orientation_what = where + ", byte 256 (quatern_b/c/d, pixdim[0] = qfac)";
  }

}

// value = scl_slope * stored + scl_inter, kept as float32, with a warning stating the range
Volume scaled(const Volume& v, const Fields& f, float slope, float inter, const std::string& where,
              std::vector<std::string>* warnings) {
  const Grid& grid = v.grid();
  if (!std::isfinite(inter)) f.fail(116, "scl_inter", "non-finite value " + num(inter));
  Volume out(DataType::float32, grid);
  float* dst = out.data_as<float>();
  const std::uint64_t n = grid.voxel_count();
  double lo = std::numeric_limits<double>::infinity(), hi = -lo;
  auto scale = [&](auto* src) {
    for (std::uint64_t i = 0; i < n; ++i) {
      const double s = double(slope) * double(src[i]) + double(inter);
      if (!(std::abs(s) <= double(std::numeric_limits<float>::max())))
        f.fail(112, "scl_slope", "scaled value " + num(s) + " at voxel " + std::to_string(i) + " exceeds float32");
      lo = std::min(lo, s);
      hi = std::max(hi, s);
      dst[i] = float(s);
    }
  };
  switch (v.type()) {
    case DataType::uint8: scale(v.data_as<std::uint8_t>()); break;
    case DataType::uint16: scale(v.data_as<std::uint16_t>()); break;
    case DataType::int16: scale(v.data_as<std::int16_t>()); break;
    case DataType::float32: scale(v.data_as<float>()); break;
  }
  if (warnings)
    warnings->push_back(where + ": scl_slope " + num(slope) + " and scl_inter " + num(inter) +
                        " scale the voxels to float32 (values " + num(lo) + " to " + num(hi) + ")");
  return out;
}

}  // namespace

namespace {

// `count` bytes of `path` from byte `offset` (the file already checked by check_input_file)
std::vector<std::uint8_t> read_range(const std::string& path, std::uint64_t offset, std::uint64_t count) {
  check_fits_in_memory(count, "volume file '" + path + "'");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError("cannot open volume file '" + path + "': " + std::strerror(errno));
  std::vector<std::uint8_t> bytes(static_cast<std::size_t>(count));
  in.seekg(std::streamoff(offset));
  in.read(reinterpret_cast<char*>(bytes.data()), std::streamsize(bytes.size()));
  if (std::uint64_t(in.gcount()) != bytes.size())
    throw InputError("cannot read " + std::to_string(bytes.size()) + " bytes at byte " + std::to_string(offset) +
                     " of '" + path + "'");
  return bytes;
}

// The header's layout and where the voxels start; `bytes` holds at least the header
struct Header {
  VolumeLayout layout;
  bool swap = false;
  float vox_offset = 0;
};

Header read_header(const std::vector<std::uint8_t>& bytes, const std::string& where) {
  Header h;
  h.swap = swapped_header(bytes, where);
  const Fields f(bytes, h.swap, where);
  h.layout = read_layout(bytes, f);
  h.layout.endian = ((host_endian() == Endian::little) != h.swap) ? Endian::little : Endian::big;
  // vox_offset: where the voxels start (after the header and any extensions)
  h.vox_offset = f.f32(108);
  if (!(std::isfinite(h.vox_offset) && h.vox_offset >= 352 && h.vox_offset == std::floor(h.vox_offset)))
    f.fail(108, "vox_offset", "expected a whole number >= 352, got " + num(h.vox_offset));
  if (double(h.vox_offset) > double(kMaxVoxOffset)) {
    // (printed whole as a double: a float vox_offset can exceed any integer type, 7e22 say)
    char whole[64];
    std::snprintf(whole, sizeof whole, "%.0f", double(h.vox_offset));
    f.fail(108, "vox_offset", "the voxels start at byte " + std::string(whole) + ", beyond the " +
                                  std::to_string(kMaxVoxOffset) + " (256 MiB) volcast allows for the header and its extensions");
  }
  return h;
}

// A .nii.gz's voxels of step `time`: exactly the declared bytes, the header and extensions
// up to vox_offset and the steps before `time` inflated and dropped, never held (a header
// claiming more than the compressed bytes could decode to is refused uninflated). `decoded`
// bytes (the header) are already read; `compressed` is the file's size
std::vector<std::uint8_t> inflate_step(Inflater& gz, const Fields& f, std::uint64_t decoded, std::uint64_t compressed,
                                       const Header& h, int time) {
  const std::uint64_t steps = h.layout.time_steps, step_bytes = h.layout.source_bytes();
  const std::uint64_t start_byte = std::uint64_t(h.vox_offset), end = start_byte + (std::uint64_t(time) + 1) * step_bytes;
  if (end > kMaxDeflateRatio * compressed)
    f.fail(108, "vox_offset", "the header declares " + std::to_string(end) + " decoded bytes to the end of time step " +
                                  std::to_string(time) + " (vox_offset " + num(h.vox_offset) + " + the voxels), more than the " +
                                  std::to_string(kMaxDeflateRatio * compressed) + " that " + std::to_string(compressed) +
                                  " bytes of gzip data can decode to (1032:1 at most)");
  check_fits_in_memory(step_bytes, f.what());
  const std::uint64_t before = start_byte - std::min(start_byte, decoded);
  if (gz.skip(before) < before)
    f.fail(108, "vox_offset", "the voxels start at byte " + num(h.vox_offset) +
                                  ", past the end of the decompressed data (the gzip data end first)");
  const std::uint64_t skip = std::uint64_t(time) * step_bytes;
  if (gz.skip(skip) < skip)
    throw InputError(f.what() + ": the gzip data end before time step " + std::to_string(time) + " (dim[4] = " +
                     std::to_string(steps) + " steps of " + std::to_string(step_bytes) + " bytes)");
  std::vector<std::uint8_t> voxels;
  gz.read_to(voxels, step_bytes);
  if (voxels.size() == step_bytes && std::uint64_t(time) + 1 == steps && gz.more())
    throw InputError(f.what() + ": the gzip data decode to more than the " +
                     std::to_string(start_byte + steps * step_bytes) + " bytes the header declares (vox_offset " +
                     num(h.vox_offset) + " + the voxels)");
  return voxels;
}

// A .nii's voxels of step `time`, read from their offset alone (the extensions before them
// are never read): for one step, to the end of the file (a longer or shorter block is then
// an error with both sizes); for a series, whose size must be exactly what it declares, one step
std::vector<std::uint8_t> read_step(const std::string& path, const Fields& f, std::uint64_t file_size, const Header& h,
                                    int time) {
  const std::uint64_t steps = h.layout.time_steps, step_bytes = h.layout.source_bytes();
  const std::uint64_t start_byte = std::uint64_t(h.vox_offset);
  if (start_byte > file_size)
    f.fail(108, "vox_offset", "the voxels start at byte " + num(h.vox_offset) + ", past the end of the " +
                                  std::to_string(file_size) + " bytes");
  if (steps == 1) {
    check_fits_in_memory(file_size - start_byte, f.what());
    return read_range(path, start_byte, file_size - start_byte);
  }
  const std::uint64_t declared = start_byte + steps * step_bytes;
  if (file_size != declared)
    throw InputError(f.what() + ": holds " + std::to_string(file_size) + " bytes, the header declares " +
                     std::to_string(declared) + " (vox_offset " + num(h.vox_offset) + " + " + std::to_string(steps) +
                     " time steps of " + std::to_string(step_bytes) + " bytes)");
  return read_range(path, start_byte + std::uint64_t(time) * step_bytes, step_bytes);
}

}  // namespace

std::uint64_t nifti_time_steps(const std::string& path) {
  const std::string what = "volume file '" + path + "'";
  if (!ends_with_gz(path)) {
    const std::uint64_t size = check_input_file(path, "volume file");
    return read_header(read_range(path, 0, std::min<std::uint64_t>(size, kHeaderBytes + 4)), what).layout.time_steps;
  }
  std::vector<std::uint8_t> file = read_file_bytes(path);
  if (file.size() < 2 || file[0] != 0x1f || file[1] != 0x8b)
    throw InputError(what + ": not gzip-compressed data (a .nii.gz must start with bytes 1f 8b)");
  Inflater gz(file.data(), file.size(), what, "gzip", true);
  std::vector<std::uint8_t> bytes;
  gz.read_to(bytes, kHeaderBytes + 4);
  return read_header(bytes, what + " (decompressed)").layout.time_steps;
}

Volume read_nifti(const std::string& path, std::vector<std::string>* warnings, int time) {
  const std::string what = "volume file '" + path + "'";
  const bool gzipped = ends_with_gz(path);
  // A .nii.gz: the header (and the 4 extension bytes) inflated first, the rest once the
  // header has declared its size. A .nii: the header read first, then only the voxels of
  // the time step asked for
  std::vector<std::uint8_t> file;
  std::optional<Inflater> gz;
  std::vector<std::uint8_t> bytes;
  std::uint64_t file_size = 0;
  if (gzipped) {
    file = read_file_bytes(path);
    if (file.size() < 2 || file[0] != 0x1f || file[1] != 0x8b)
      throw InputError(what + ": not gzip-compressed data (a .nii.gz must start with bytes 1f 8b)");
    gz.emplace(file.data(), file.size(), what, "gzip", true);
    gz->read_to(bytes, kHeaderBytes + 4);
  } else {
    file_size = check_input_file(path, "volume file");
    bytes = read_range(path, 0, std::min<std::uint64_t>(file_size, kHeaderBytes + 4));
  }
  const std::string where = gzipped ? what + " (decompressed)" : what;
  Header h = read_header(bytes, where);
  VolumeLayout& layout = h.layout;
  const float vox_offset = h.vox_offset;
  const std::uint64_t steps = layout.time_steps;
  if (time < 0) {
    if (steps > 1 && warnings)
      warnings->push_back(where + ": holds " + std::to_string(steps) +
                          " time steps (dim[4]); step 0 is read (a scene's volume.time picks another)");
    time = 0;
  } else if (std::uint64_t(time) >= steps) {
    throw InputError(where + ", byte 48 (dim[4]): time step " + std::to_string(time) + " is past the last, " +
                     std::to_string(steps - 1) + " (dim[4] = " + std::to_string(steps) + ")");
  }
  // The voxels of one step: dims x the type's size (each dim < 2^15, the size < 2^49)
  const std::uint64_t step_bytes = layout.source_bytes();
  const std::uint64_t start_byte = std::uint64_t(vox_offset), skip = std::uint64_t(time) * step_bytes;
  const Fields f(bytes, h.swap, where);
  std::vector<std::uint8_t> voxels;
  if (gz) voxels = inflate_step(*gz, f, bytes.size(), file.size(), h, time);
  else voxels = read_step(path, f, file_size, h, time);

  read_orientation(f, layout, where, warnings);

  // The voxels, then scl_slope/scl_inter
  const std::string what_voxels = steps > 1 ? where + ": time step " + std::to_string(time) + "'s voxels from byte " +
                                                  std::to_string(start_byte + skip)
                                            : where + ": the voxels from byte " + std::to_string(start_byte);
  const float slope = f.f32(112), inter = f.f32(116);
  if (!(std::isfinite(slope) && slope != 0 && !(slope == 1 && inter == 0)))
    return finish_volume(layout, voxels.data(), voxels.size(), what_voxels, warnings);
  const Volume v =
      make_volume(layout.type, layout.endian, voxels.data(), voxels.size(), layout.grid, what_voxels, warnings);
  return orient(scaled(v, f, slope, inter, where, warnings), layout.axes, layout.grid.origin, layout.orientation_what,
                warnings);
}

std::optional<VoxelSource> nifti_source(const std::string& path, int time, std::string* why_not) {
  (void)why_not;  // every NIfTI-1 file this reader reads can be read by box
  const std::string what = "volume file '" + path + "'";
  const bool gzipped = ends_with_gz(path);
  std::vector<std::uint8_t> bytes;
  std::uint64_t file_size = 0;
  if (gzipped) {
    const std::vector<std::uint8_t> file = read_file_bytes(path);
    if (file.size() < 2 || file[0] != 0x1f || file[1] != 0x8b)
      throw InputError(what + ": not gzip-compressed data (a .nii.gz must start with bytes 1f 8b)");
    Inflater gz(file.data(), file.size(), what, "gzip", true);
    gz.read_to(bytes, kHeaderBytes + 4);
  } else {
    file_size = check_input_file(path, "volume file");
    bytes = read_range(path, 0, std::min<std::uint64_t>(file_size, kHeaderBytes + 4));
  }
  const std::string where = gzipped ? what + " (decompressed)" : what;
  Header h = read_header(bytes, where);
  const std::uint64_t steps = h.layout.time_steps;
  if (time < 0) time = 0;
  if (std::uint64_t(time) >= steps)
    throw InputError(where + ", byte 48 (dim[4]): time step " + std::to_string(time) + " is past the last, " +
                     std::to_string(steps - 1) + " (dim[4] = " + std::to_string(steps) + ")");
  const Fields f(bytes, h.swap, where);
  VoxelSource s;
  s.layout = h.layout;
  read_orientation(f, s.layout, where, nullptr);
  check_layout_fits(s.layout, where);
  const std::uint64_t step_bytes = s.layout.source_bytes(), start = std::uint64_t(h.vox_offset);
  s.path = path;
  s.what = steps > 1 ? where + ": time step " + std::to_string(time) : where;
  s.gzip = gzipped;
  if (gzipped) {
    s.skip = start + std::uint64_t(time) * step_bytes;
    s.last = std::uint64_t(time) + 1 == steps;
  } else {
    s.offset = start + std::uint64_t(time) * step_bytes;
    s.file_size = start + steps * step_bytes;
  }
  s.kept = kept_type(s.layout.type);
  // scl_slope and scl_inter, as the whole read applies them
  const float slope = f.f32(112), inter = f.f32(116);
  if (std::isfinite(slope) && slope != 0 && !(slope == 1 && inter == 0)) {
    s.kept = DataType::float32;
    s.transform = [header = bytes, swap = h.swap, where, slope, inter](const Volume& v) {
      return scaled(v, Fields(header, swap, where), slope, inter, where, nullptr);
    };
  }
  return s;
}

}  // namespace volcast::io
