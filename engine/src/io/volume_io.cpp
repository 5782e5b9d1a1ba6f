// Shared by the volume file readers: files, inflate, voxel conversion, numbers.
#include "io/volume_io.h"

#include <sys/stat.h>
#include <zlib.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <fstream>
#include <limits>
#include <sstream>

#include "format.h"
#include "io/zarr.h"
#include "volcast/error.h"
#include "invariant.h"

namespace volcast::io {

std::size_t source_bytes(SourceType t) {
  switch (t) {
    case SourceType::uint8: case SourceType::int8: return 1;
    case SourceType::uint16: case SourceType::int16: return 2;
    case SourceType::uint32: case SourceType::int32: case SourceType::float32: return 4;
    case SourceType::uint64: case SourceType::int64: case SourceType::float64: return 8;
  }
  VOLCAST_UNREACHABLE("an enumerator outside the enumeration");
}

std::string_view to_string(SourceType t) {
  switch (t) {
    case SourceType::uint8: return "uint8";
    case SourceType::int8: return "int8";
    case SourceType::uint16: return "uint16";
    case SourceType::int16: return "int16";
    case SourceType::uint32: return "uint32";
    case SourceType::int32: return "int32";
    case SourceType::uint64: return "uint64";
    case SourceType::int64: return "int64";
    case SourceType::float32: return "float32";
    case SourceType::float64: return "float64";
  }
  VOLCAST_UNREACHABLE("an enumerator outside the enumeration");
}

namespace {
thread_local std::vector<InputRecorder*> t_recorders;

std::string kind_of(mode_t mode) {
  if (S_ISDIR(mode)) return "a directory";
  if (S_ISFIFO(mode)) return "a FIFO";
  if (S_ISSOCK(mode)) return "a socket";
  if (S_ISCHR(mode)) return "a character device";
  if (S_ISBLK(mode)) return "a block device";
  return "not a regular file";
}
}  // namespace

InputRecorder::InputRecorder() { t_recorders.push_back(this); }
InputRecorder::~InputRecorder() { t_recorders.erase(std::find(t_recorders.begin(), t_recorders.end(), this)); }

std::uint64_t check_input_file(const std::string& path, const std::string& what) {
  struct stat st {};
  if (::stat(path.c_str(), &st) != 0) {
    const int err = errno;
    const std::string message = "cannot open " + what + " '" + path + "': " + std::strerror(err);
    if (err == ENOENT) throw FileNotFound(message, path);
    throw InputError(message);
  }
  if (!S_ISREG(st.st_mode))
    throw InputError(what + " '" + path + "' is " + kind_of(st.st_mode) + ", not a regular file");
  for (InputRecorder* r : t_recorders) r->files.push_back(path);
  return std::uint64_t(st.st_size);
}

std::vector<std::uint8_t> read_file_bytes(const std::string& path, std::uint64_t limit) {
  const std::uint64_t size = check_input_file(path, "volume file");
  if (size > limit)
    throw InputError("volume file '" + path + "' has " + std::to_string(size) + " bytes, more than the " +
                     std::to_string(limit) + " expected");
  check_fits_in_memory(size, "volume file '" + path + "'");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError("cannot open volume file '" + path + "': " + std::strerror(errno));
  std::vector<std::uint8_t> bytes(static_cast<std::size_t>(size));
  in.read(reinterpret_cast<char*>(bytes.data()), std::streamsize(bytes.size()));
  if (std::uint64_t(in.gcount()) != bytes.size())
    throw InputError("cannot read " + std::to_string(bytes.size()) + " bytes from '" + path + "'");
  return bytes;
}

Inflater::Inflater(const std::uint8_t* data, std::size_t size, std::string what, std::string kind, bool trailing_is_error)
    : data_(data), size_(size), what_(std::move(what)), kind_(std::move(kind)), trailing_is_error_(trailing_is_error) {
  if (inflateInit2(&z_, 15 + 32) != Z_OK) throw InputError(what_ + ": cannot start zlib");  // +32: gzip or zlib header
}

Inflater::~Inflater() { inflateEnd(&z_); }

void Inflater::read_to(std::vector<std::uint8_t>& out, std::uint64_t total) {
  constexpr std::size_t kChunk = std::size_t(1) << 30;  // zlib counts in 32-bit units
  // The buffer grows as data decode (from 16 MiB, doubling), so a header that declares more
  // than its stream holds costs only what the stream decodes to
  std::size_t pos = out.size();
  const std::size_t goal = std::size_t(total);
  while (pos < goal && !done_) {
    if (pos == out.size()) out.resize(std::min(goal, std::max<std::size_t>(2 * out.size(), std::size_t(1) << 24)));
    if (z_.avail_in == 0 && in_pos_ < size_) {
      const std::size_t n = std::min(size_ - in_pos_, kChunk);
      z_.next_in = const_cast<Bytef*>(data_ + in_pos_);
      z_.avail_in = uInt(n);
      in_pos_ += n;
    }
    const std::size_t room = std::min(out.size() - pos, kChunk);
    z_.next_out = out.data() + pos;
    z_.avail_out = uInt(room);
    const int rc = ::inflate(&z_, Z_NO_FLUSH);
    pos += room - z_.avail_out;
    decoded_ += room - z_.avail_out;
    const std::size_t consumed = in_pos_ - z_.avail_in;
    if (rc == Z_STREAM_END) {
      // Concatenated gzip members (what `cat a.gz b.gz` and parallel gzips write) continue
      // the data; inflateReset keeps the input and output positions
      if (size_ - consumed >= 2 && data_[consumed] == 0x1f && data_[consumed + 1] == 0x8b) {
        inflateReset(&z_);
        continue;
      }
      if (consumed < size_ && trailing_is_error_)
        throw InputError(what_ + ": " + std::to_string(size_ - consumed) + " bytes that are not " + kind_ +
                         " data follow the compressed stream at byte " + std::to_string(consumed));
      done_ = true;
      continue;
    }
    if (rc == Z_NEED_DICT || rc == Z_DATA_ERROR || rc == Z_MEM_ERROR || rc == Z_STREAM_ERROR)
      throw InputError(what_ + ": corrupt " + kind_ + " data (zlib: " +
                       std::string(z_.msg ? z_.msg : "error " + std::to_string(rc)) + ") after " +
                       std::to_string(consumed) + " compressed bytes");
    if (z_.avail_in == 0 && in_pos_ >= size_ && z_.avail_out > 0)
      throw InputError(what_ + ": the " + kind_ + " data end after " + std::to_string(decoded_) + " of the " +
                       std::to_string(total) + " bytes needed, inside the compressed stream (truncated)");
  }
  out.resize(pos);
}

bool Inflater::more() {
  std::vector<std::uint8_t> probe;
  read_to(probe, 1);
  return !probe.empty();
}

std::uint64_t Inflater::skip(std::uint64_t count) {
  std::vector<std::uint8_t> piece;
  std::uint64_t done = 0;
  while (done < count) {
    const std::uint64_t n = std::min<std::uint64_t>(count - done, std::uint64_t(1) << 20);
    piece.clear();
    read_to(piece, n);
    done += piece.size();
    if (piece.size() < n) break;
  }
  return done;
}

DataType kept_type(SourceType t) {
  switch (t) {
    case SourceType::uint8: return DataType::uint8;
    case SourceType::uint16: return DataType::uint16;
    case SourceType::int8: case SourceType::int16: return DataType::int16;
    default: return DataType::float32;
  }
}

std::uint64_t VolumeLayout::source_bytes() const {
  return std::uint64_t(io::source_bytes(type)) * grid.dims[0] * grid.dims[1] * grid.dims[2];
}

void check_layout_fits(const VolumeLayout& l, const std::string& where) {
  std::uint64_t total = io::source_bytes(l.type);
  for (int a = 0; a < 3; ++a)
    if (__builtin_mul_overflow(total, l.grid.dims[a], &total))
      throw InputError(where + ": sizes " + std::to_string(l.grid.dims[0]) + " x " + std::to_string(l.grid.dims[1]) +
                       " x " + std::to_string(l.grid.dims[2]) + " x " + std::to_string(io::source_bytes(l.type)) +
                       " bytes of " + std::string(to_string(l.type)) + " overflow a 64-bit size");
  check_fits_in_memory(total, where);
  check_fits_in_memory(checked_volume_bytes(l.grid.dims, kept_type(l.type), where), where);
}

Volume finish_volume(const VolumeLayout& l, const std::uint8_t* data, std::uint64_t bytes, const std::string& what,
                     std::vector<std::string>* warnings) {
  return orient(make_volume(l.type, l.endian, data, bytes, l.grid, what, warnings), l.axes, l.grid.origin,
                l.orientation_what, warnings);
}

std::vector<std::uint8_t> inflate(const std::uint8_t* data, std::size_t size, std::uint64_t expected,
                                  const std::string& what) {
  check_fits_in_memory(expected, what);
  Inflater z(data, size, what, "compressed", false);
  std::vector<std::uint8_t> out;
  z.read_to(out, expected);
  if (out.size() < expected)
    throw InputError(what + ": the compressed data decode to " + std::to_string(out.size()) +
                     " bytes, the header declares " + std::to_string(expected));
  if (z.more())
    throw InputError(what + ": the compressed data decode to more than the " + std::to_string(expected) +
                     " bytes the header declares");
  return out;
}

namespace {

template <class S>
S load(const std::uint8_t* p, bool swap) {
  std::uint8_t b[sizeof(S)];
  std::memcpy(b, p, sizeof(S));
  if (swap) std::reverse(b, b + sizeof(S));
  S v;
  std::memcpy(&v, b, sizeof(S));
  return v;
}

template <class S, class D>
void convert(const std::uint8_t* src, D* dst, std::uint64_t n, bool swap, double& lo, double& hi) {
  lo = std::numeric_limits<double>::infinity();
  hi = -lo;
  for (std::uint64_t i = 0; i < n; ++i) {
    const S v = load<S>(src + i * sizeof(S), swap);
    const double d = double(v);
    if (d < lo) lo = d;
    if (d > hi) hi = d;
    dst[i] = D(v);
  }
}

}  // namespace

Volume make_volume(SourceType type, Endian endian, const std::uint8_t* data, std::uint64_t bytes, const Grid& grid,
                   const std::string& what, std::vector<std::string>* warnings) {
  const std::uint64_t count = grid.voxel_count();
  const std::uint64_t expected = count * source_bytes(type);
  if (expected / source_bytes(type) != count) throw InputError(what + ": the sizes overflow 64 bits");
  if (bytes != expected)
    throw InputError(what + ": the data hold " + std::to_string(bytes) + " bytes, the header declares " +
                     std::to_string(expected) + " (" + std::to_string(grid.dims[0]) + " x " +
                     std::to_string(grid.dims[1]) + " x " + std::to_string(grid.dims[2]) + " voxels x " +
                     std::to_string(source_bytes(type)) + " bytes of " + std::string(to_string(type)) + ")");
  const bool host_little = host_endian() == Endian::little;
  const bool swap = source_bytes(type) > 1 && (endian == Endian::little) != host_little;
  const DataType kept = kept_type(type);
  check_fits_in_memory(count * bytes_per_voxel(kept), what);
  Volume v(kept, grid);
  double lo = 0, hi = 0;
  const bool kept_as_is = type == SourceType::uint8 || type == SourceType::uint16 || type == SourceType::int16 ||
                          type == SourceType::float32;
  if (kept_as_is) {
    // (the voxels as they are, their bytes reversed where the order is not the host's: no
    // range is needed, the warnings below are for types converted)
    const std::size_t size = source_bytes(type);
    auto* out = v.data_as<std::uint8_t>();
    std::memcpy(out, data, std::size_t(expected));
    if (swap)
      for (std::uint64_t i = 0; i < count; ++i) std::reverse(out + i * size, out + (i + 1) * size);
  } else switch (type) {
    case SourceType::uint8: convert<std::uint8_t>(data, v.data_as<std::uint8_t>(), count, false, lo, hi); break;
    case SourceType::int8: convert<std::int8_t>(data, v.data_as<std::int16_t>(), count, false, lo, hi); break;
    case SourceType::uint16: convert<std::uint16_t>(data, v.data_as<std::uint16_t>(), count, swap, lo, hi); break;
    case SourceType::int16: convert<std::int16_t>(data, v.data_as<std::int16_t>(), count, swap, lo, hi); break;
    case SourceType::uint32: convert<std::uint32_t>(data, v.data_as<float>(), count, swap, lo, hi); break;
    case SourceType::int32: convert<std::int32_t>(data, v.data_as<float>(), count, swap, lo, hi); break;
    case SourceType::uint64: convert<std::uint64_t>(data, v.data_as<float>(), count, swap, lo, hi); break;
    case SourceType::int64: convert<std::int64_t>(data, v.data_as<float>(), count, swap, lo, hi); break;
    case SourceType::float32: convert<float>(data, v.data_as<float>(), count, swap, lo, hi); break;
    case SourceType::float64: {
      convert<double>(data, v.data_as<float>(), count, swap, lo, hi);
      if (std::isfinite(lo) && std::isfinite(hi) &&
          (std::abs(lo) > double(std::numeric_limits<float>::max()) ||
           std::abs(hi) > double(std::numeric_limits<float>::max())))
        throw InputError(what + ": float64 values in [" + num(lo) + ", " + num(hi) +
                         "] exceed float32, the type the renderers keep");
      break;
    }
  }
  if (!kept_as_is && warnings) {
    std::ostringstream w;
    w << what << ": " << to_string(type) << " voxels (values " << num(lo) << " to " << num(hi) << ") are kept as "
      << to_string(kept);
    if (kept == DataType::float32 && type != SourceType::float64 && std::max(std::abs(lo), std::abs(hi)) > 16777216.0)
      w << " (integers beyond 2^24 round to float's precision)";
    warnings->push_back(w.str());
  }
  const Volume::NonFinite bad = v.replace_non_finite();
  if (bad.total() > 0 && warnings) {
    std::ostringstream w;
    w << what << ": " << bad.total() << " non-finite values (" << bad.nan << " NaN, " << bad.positive_infinity
      << " +Inf, " << bad.negative_infinity << " -Inf; the first at voxel " << bad.first_index
      << "): NaN and -Inf are read as the smallest finite value (" << bad.smallest << "), +Inf as the largest ("
      << bad.largest << ")";
    warnings->push_back(w.str());
  }
  return v;
}

namespace {

// Copies the voxels of `src` (T each) to `dst`, index (i, j, k) going to
// base + i * step[0] + j * step[1] + k * step[2]
template <class T>
void scatter(const Volume& src, Volume& dst, std::int64_t base, const std::array<std::int64_t, 3>& step) {
  const T* in = src.data_as<T>();
  T* out = dst.data_as<T>();
  const Dims& d = src.dims();
  for (std::uint64_t k = 0; k < d[2]; ++k)
    for (std::uint64_t j = 0; j < d[1]; ++j) {
      std::int64_t o = base + std::int64_t(j) * step[1] + std::int64_t(k) * step[2];
      for (std::uint64_t i = 0; i < d[0]; ++i, o += step[0]) out[o] = *in++;
    }
}

std::string vector_text(const Vec3d& v) { return "(" + num(v.x) + ", " + num(v.y) + ", " + num(v.z) + ")"; }

}  // namespace

Orientation orientation(const Dims& dims, const std::array<Vec3d, 3>& directions, const Vec3d& origin,
                        const std::string& what) {
  // Each index axis a runs along one world axis world[a], forwards or backwards: every other
  // component within 1e-4 of the vector's length of zero (the tolerance DICOM's cosines had)
  constexpr double kAxisTolerance = 1e-4;
  const char* kUnsupported = "only axis-aligned orientations (flipped or permuted axes) are supported until volumes "
                             "carry a transform";
  Orientation o;
  std::array<int, 3>& world = o.world;
  std::array<bool, 3>& flipped = o.flipped;
  Grid& grid = o.grid;
  for (int a = 0; a < 3; ++a) {
    const Vec3d& d = directions[std::size_t(a)];
    const double len = length(d);
    if (!std::isfinite(len) || !(len > 0))
      throw InputError(what + ": index axis " + std::to_string(a) + " direction " + vector_text(d) +
                       " has zero or non-finite length; spacing must be finite and > 0");
    int w = 0;
    for (int c = 1; c < 3; ++c)
      if (std::abs(d[c]) > std::abs(d[w])) w = c;
    for (int c = 0; c < 3; ++c)
      if (c != w && std::abs(d[c]) > kAxisTolerance * len)
        throw InputError(what + ": index axis " + std::to_string(a) + " direction " + vector_text(d) +
                         " is rotated or sheared; " + kUnsupported);
    for (int b = 0; b < a; ++b)
      if (world[std::size_t(b)] == w)
        throw InputError(what + ": index axes " + std::to_string(b) + " and " + std::to_string(a) + " (directions " +
                         vector_text(directions[std::size_t(b)]) + " and " + vector_text(d) + ") both run along " +
                         char('x' + w) + " (a degenerate or sheared orientation); " + kUnsupported);
    world[std::size_t(a)] = w;
    flipped[std::size_t(a)] = d[w] < 0;
    // Voxel i along a sits at origin_w + sign * len * i: backwards, the far voxel is the lowest
    const std::uint64_t n = dims[std::size_t(a)];
    grid.dims[std::size_t(w)] = n;
    grid.spacing[w] = len;
    grid.origin[w] = origin[w] - (flipped[std::size_t(a)] ? double(n - 1) * len : 0.0);
  }
  return o;
}

Volume orient(Volume v, const std::array<Vec3d, 3>& directions, const Vec3d& origin, const std::string& what,
              std::vector<std::string>* warnings) {
  const Orientation o = orientation(v.dims(), directions, origin, what);
  const std::array<int, 3>& world = o.world;
  const std::array<bool, 3>& flipped = o.flipped;
  const Grid& grid = o.grid;

  // The identity: the voxels stay as they are
  const bool identity = world == std::array<int, 3>{0, 1, 2} && !flipped[0] && !flipped[1] && !flipped[2];
  if (identity && v.spacing() == grid.spacing && v.origin() == grid.origin) return v;

  // Reorder: index (i0, i1, i2) goes to output index i_a (or n_a - 1 - i_a) on axis world[a]
  const std::array<std::int64_t, 3> stride{1, std::int64_t(grid.dims[0]), std::int64_t(grid.dims[0] * grid.dims[1])};
  std::array<std::int64_t, 3> step{};
  std::int64_t base = 0;
  for (std::size_t a = 0; a < 3; ++a) {
    const std::int64_t s = stride[std::size_t(world[a])];
    step[a] = flipped[a] ? -s : s;
    if (flipped[a]) base += std::int64_t(v.dims()[a] - 1) * s;
  }
  Volume out(v.type(), grid);
  switch (bytes_per_voxel(v.type())) {
    case 1: scatter<std::uint8_t>(v, out, base, step); break;
    case 2: scatter<std::uint16_t>(v, out, base, step); break;
    default: scatter<std::uint32_t>(v, out, base, step); break;
  }
  if (!identity && warnings) {
    std::ostringstream w;
    w << what << ": axes reordered to the world frame:";
    for (std::size_t a = 0; a < 3; ++a)
      w << (a ? "," : "") << " index axis " << a << " runs along " << (flipped[a] ? "-" : "+") << char('x' + world[a])
        << (flipped[a] ? " (flipped)" : "");
    w << "; the grid is " << grid.dims[0] << " x " << grid.dims[1] << " x " << grid.dims[2] << " voxels from "
      << vector_text(grid.origin) << " (each voxel keeps its world position)";
    warnings->push_back(w.str());
  }
  return out;
}

double parse_number(const std::string& text, const std::string& what) {
  std::istringstream in(text);
  in.imbue(std::locale::classic());
  double d;
  if (!(in >> d)) throw InputError(what + ": expected a number, got '" + text + "'");
  std::string rest;
  if (in >> rest) throw InputError(what + ": expected one number, got '" + text + "'");
  if (!std::isfinite(d)) throw InputError(what + ": expected a finite number, got '" + text + "'");
  return d;
}

std::uint64_t parse_count(const std::string& text, const std::string& what) {
  if (text.empty() || !std::all_of(text.begin(), text.end(), [](unsigned char c) { return std::isdigit(c); }))
    throw InputError(what + ": expected a non-negative integer, got '" + text + "'");
  if (text.size() > 19) throw InputError(what + ": " + text + " is too large");
  return std::stoull(text);
}

std::string format_of(const std::string& path) {
  auto ends = [&](const char* suffix) {
    const std::size_t n = std::strlen(suffix);
    if (path.size() < n) return false;
    for (std::size_t i = 0; i < n; ++i)
      if (std::tolower(static_cast<unsigned char>(path[path.size() - n + i])) != suffix[i]) return false;
    return true;
  };
  if (ends(".nrrd") || ends(".nhdr")) return "nrrd";
  if (ends(".mha") || ends(".mhd")) return "metaimage";
  if (ends(".nii") || ends(".nii.gz")) return "nifti";
  if (ends(".zarr") || ends(".zarr/") || is_zarr_path(path)) return "zarr";
  // DICOM slices seldom carry an extension: a directory, or a file with the preamble, is one
  struct stat st {};
  if (ends(".dcm") || (::stat(path.c_str(), &st) == 0 && (S_ISDIR(st.st_mode) || is_dicom_file(path)))) return "dicom";
  return "";
}

std::uint64_t volume_time_steps(const std::string& path) {
  const std::string f = format_of(path);
  return f == "nifti" ? nifti_time_steps(path) : f == "zarr" ? zarr_time_steps(path) : 1;
}

Volume read_volume_file(const std::string& path, std::vector<std::string>* warnings, int time, const ZarrPick& pick) {
  const std::string f = format_of(path);
  if (f == "zarr") return read_zarr(path, pick, time, warnings);
  if (pick.level != 0 || pick.channel != 0)
    throw InputError("volume file '" + path + "': only an OME-Zarr store has levels and channels (volume.level, volume.channel)");
  if (f == "nifti") return read_nifti(path, warnings, time);
  if (time > 0)
    throw InputError("volume file '" + path + "' holds one volume, not time step " + std::to_string(time) +
                     " (only a 4D NIfTI or an OME-Zarr with a time axis holds several; a series of files is a scene's volume.files)");
  if (f == "nrrd") return read_nrrd(path, warnings);
  if (f == "metaimage") return read_metaimage(path, warnings);
  if (f == "dicom") return read_dicom_series(path, warnings);
  throw InputError("volume file '" + path +
                   "': unknown format (expected .nrrd, .nhdr, .mha, .mhd, .nii, .nii.gz, an OME-Zarr store (.zarr), a DICOM file or a directory of "
                   "DICOM slices)");
}

}  // namespace volcast::io
