// One box of a volume file's voxels, read without the rest (volume_io.h, read_source_box):
// the bricks of a data-parallel frame, each rank reading its own (docs/scaling.md).
#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <fstream>
#include <memory>
#include <string>
#include <vector>

#include "io/volume_io.h"
#include "float_bits.h"
#include "io/zarr.h"
#include "parallel_for.h"
#include "volcast/error.h"

namespace volcast::io {

namespace {

// Refuses a non-finite float in the box's source bytes, naming its byte offset in the stream
// (`at(i)`: the offset of the box's voxel i)
template <class F, class At>
void refuse_non_finite(const std::uint8_t* data, std::uint64_t count, bool swap, const At& at, const std::string& what) {
  if (!swap && sizeof(F) == 4 && non_finite_floats(data, count) == 0) return;  // (most boxes have none)
  for (std::uint64_t i = 0; i < count; ++i) {
    std::uint8_t b[sizeof(F)];
    std::memcpy(b, data + i * sizeof(F), sizeof(F));
    if (swap) std::reverse(b, b + sizeof(F));
    F v;
    std::memcpy(&v, b, sizeof(F));
    if (!std::isfinite(v))
      throw InputError(what + ": a non-finite value at byte offset " + std::to_string(at(i)) +
                       "; a brick read alone (one a rank) cannot replace it with the volume's finite range: read the "
                       "volume whole");
  }
}

// The box's rows of `row` bytes each, row (y, z) of the box from the file's byte at(y, z), into
// `out` (z, then y): each slice of the box by one pread of its rows' span where the rows it
// skips between them are at most 7 times what it keeps (a box nearly as wide as the file, as
// bricks are), else a pread a row; the slices over the host's threads (pread is safe to share)
template <class At>
void read_box_rows(const VoxelSource& s, const FileBox& box, std::uint64_t row, std::uint8_t* out, const At& at) {
  const int fd = ::open(s.path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) throw InputError(s.what + ": cannot open '" + s.path + "': " + std::strerror(errno));
  struct Closer {
    int fd;
    ~Closer() { ::close(fd); }
  } const closer{fd};
  const std::uint64_t rows = box.dims[1];
  const std::uint64_t stride = rows > 1 ? at(1, 0) - at(0, 0) : row;
  const std::uint64_t span = (rows - 1) * stride + row;
  const bool whole_span = span <= 8 * rows * row;
  auto read_exactly = [&](std::uint8_t* to, std::uint64_t bytes, std::uint64_t offset) {
    for (std::uint64_t done = 0; done < bytes;) {
      const ssize_t got = ::pread(fd, to + done, std::size_t(bytes - done), off_t(offset + done));
      if (got < 0 && errno == EINTR) continue;
      if (got <= 0)
        throw InputError(s.what + ": cannot read " + std::to_string(bytes) + " bytes at byte offset " + std::to_string(offset) +
                         (got < 0 ? std::string(": ") + std::strerror(errno) : std::string(": the file ends first")));
      done += std::uint64_t(got);
    }
  };
  parallel_for(box.dims[2], [&](std::uint64_t z0, std::uint64_t z1) {
    std::vector<std::uint8_t> scratch(whole_span && rows > 1 ? std::size_t(span) : 0);
    for (std::uint64_t z = z0; z < z1; ++z) {
      std::uint8_t* slice = out + z * rows * row;
      if (whole_span && rows > 1) {
        read_exactly(scratch.data(), span, at(0, z));
        for (std::uint64_t y = 0; y < rows; ++y) std::memcpy(slice + y * row, scratch.data() + y * stride, std::size_t(row));
      } else {
        for (std::uint64_t y = 0; y < rows; ++y) read_exactly(slice + y * row, row, at(y, z));
      }
    }
  }, 0, 4);
}

}  // namespace

FileBox file_box(const Orientation& o, const Dims& file_dims, const Dims& first, const Dims& dims) {
  FileBox b;
  for (std::size_t a = 0; a < 3; ++a) {
    const std::size_t w = std::size_t(o.world[a]);
    b.dims[a] = dims[w];
    b.first[a] = o.flipped[a] ? file_dims[a] - first[w] - dims[w] : first[w];
  }
  return b;
}

Volume orient_box(Volume v, const std::array<Vec3d, 3>& axes, const Vec3d& file_origin, const FileBox& box,
                  const Grid& whole, const Dims& first, const std::string& what) {
  Vec3d origin = file_origin;
  for (std::size_t a = 0; a < 3; ++a) origin = origin + double(box.first[a]) * axes[a];
  // (at its origin, so that axes as they are keep the voxels where they are, uncopied)
  Grid placed = v.grid();
  placed.origin = origin;
  auto held = std::make_shared<const Volume>(std::move(v));
  // (no reordering warning a box: the whole read gives it)
  Volume oriented = orient(Volume::wrap(held->type(), placed, held->data(), held), axes, origin, what, nullptr);
  // The same voxels (Volume copies are shallow) at the whole grid's position of `first`
  Grid exact = oriented.grid();
  exact.origin = whole.position(first[0], first[1], first[2]);
  auto keep = std::make_shared<const Volume>(std::move(oriented));
  return Volume::wrap(keep->type(), exact, keep->data(), keep);
}

std::optional<BoxSource> box_source(const std::string& path, int time, std::string* why_not, const ZarrPick& pick) {
  if (format_of(path) == "zarr") return zarr_box_source(path, pick, time);
  if (pick.level != 0 || pick.channel != 0) {
    *why_not = "only an OME-Zarr store has levels and channels";
    return std::nullopt;
  }
  if (format_of(path) == "dicom") {
    if (time > 0) {
      *why_not = "a DICOM series holds one time step";
      return std::nullopt;
    }
    return dicom_box_source(path, why_not);
  }
  std::optional<VoxelSource> source = voxel_source(path, time, why_not);
  if (!source) return std::nullopt;
  BoxSource b;
  const VolumeLayout& l = source->layout;
  b.grid = orientation(l.grid.dims, l.axes, l.grid.origin, l.orientation_what).grid;
  b.kept = source->kept;
  b.files = {path};
  if (source->path != path) b.files.push_back(source->path);
  b.read = [s = std::move(*source)](const Dims& first, const Dims& dims, std::vector<std::string>* warnings) {
    return read_source_box(s, first, dims, warnings);
  };
  return b;
}

std::optional<VoxelSource> voxel_source(const std::string& path, int time, std::string* why_not) {
  const std::string format = format_of(path);
  if (format == "nrrd") {
    if (time > 0) {
      *why_not = "a NRRD holds one time step";
      return std::nullopt;
    }
    return nrrd_source(path, why_not);
  }
  if (format == "nifti") return nifti_source(path, time, why_not);
  *why_not = format.empty() ? "'" + path + "' is not a volume file"
                            : "a " + format + " volume is read whole (raw, NRRD, NIfTI and DICOM files are read by brick)";
  return std::nullopt;
}

Volume read_source_box(const VoxelSource& s, const Dims& first, const Dims& dims, std::vector<std::string>* warnings) {
  const VolumeLayout& layout = s.layout;
  const Orientation o = orientation(layout.grid.dims, layout.axes, layout.grid.origin, layout.orientation_what);
  for (std::size_t a = 0; a < 3; ++a)
    if (dims[a] == 0 || first[a] + dims[a] > o.grid.dims[a])
      throw InputError(s.what + ": the box of a brick lies outside the volume");
  const FileBox box = file_box(o, layout.grid.dims, first, dims);
  const Dims& n = layout.grid.dims;
  const std::uint64_t bpv = source_bytes(layout.type);
  const std::uint64_t row = box.dims[0] * bpv, slice = n[0] * n[1] * bpv;
  const std::uint64_t count = box.dims[0] * box.dims[1] * box.dims[2];
  check_fits_in_memory(count * bpv, s.what);
  std::vector<std::uint8_t> bytes(std::size_t(count * bpv));
  // The byte of file voxel (x, y, z) in the voxels
  auto voxel_byte = [&](std::uint64_t x, std::uint64_t y, std::uint64_t z) { return ((z * n[1] + y) * n[0] + x) * bpv; };
  std::uint8_t* out = bytes.data();
  if (!s.gzip) {
    const std::uint64_t size = check_input_file(s.path, "volume file");
    if (size != s.file_size)
      throw InputError(s.what + ": holds " + std::to_string(size) + " bytes, the header declares " +
                       std::to_string(s.file_size) + " (the voxels from byte " + std::to_string(s.offset) + ")");
    read_box_rows(s, box, row, out, [&](std::uint64_t y, std::uint64_t z) {
      return s.offset + voxel_byte(box.first[0], box.first[1] + y, box.first[2] + z);
    });
  } else {
    // No random access into a stream: decoded a slice at a time to the stream's end
    const std::vector<std::uint8_t> file = read_file_bytes(s.path);
    if (s.offset > file.size()) throw InputError(s.what + ": the compressed data start past the end of the file");
    Inflater z(file.data() + s.offset, file.size() - std::size_t(s.offset), s.what, "compressed", false);
    std::vector<std::uint8_t> chunk;
    for (std::uint64_t left = s.skip; left > 0;) {
      const std::uint64_t take = std::min<std::uint64_t>(left, std::uint64_t(1) << 24);
      chunk.clear();
      z.read_to(chunk, take);
      if (chunk.size() < take) throw InputError(s.what + ": the compressed data end before the voxels");
      left -= take;
    }
    check_fits_in_memory(slice, s.what);
    for (std::uint64_t k = 0; k < n[2]; ++k) {
      chunk.clear();
      z.read_to(chunk, slice);
      if (chunk.size() < slice)
        throw InputError(s.what + ": the compressed data decode to " + std::to_string(s.skip + k * slice + chunk.size()) +
                         " bytes, the header declares " + std::to_string(s.skip + n[2] * slice));
      if (k < box.first[2] || k >= box.first[2] + box.dims[2]) continue;
      for (std::uint64_t y = 0; y < box.dims[1]; ++y, out += row)
        std::memcpy(out, chunk.data() + voxel_byte(box.first[0], box.first[1] + y, 0), std::size_t(row));
    }
    if (s.last && z.more())
      throw InputError(s.what + ": the compressed data decode to more than the " + std::to_string(s.skip + n[2] * slice) +
                       " bytes the header declares");
  }
  // Non-finite floats: refused (the whole read replaces them by the whole volume's range)
  const bool swap = bpv > 1 && (layout.endian == Endian::little) != (host_endian() == Endian::little);
  auto at = [&](std::uint64_t i) {
    const std::uint64_t x = i % box.dims[0], y = (i / box.dims[0]) % box.dims[1], k = i / (box.dims[0] * box.dims[1]);
    return (s.gzip ? s.skip : s.offset) + voxel_byte(box.first[0] + x, box.first[1] + y, box.first[2] + k);
  };
  if (layout.type == SourceType::float32) refuse_non_finite<float>(bytes.data(), count, swap, at, s.what);
  if (layout.type == SourceType::float64) refuse_non_finite<double>(bytes.data(), count, swap, at, s.what);
  // Converted as the whole read converts, then oriented from the box's first voxel
  Grid grid;
  grid.dims = box.dims;
  grid.spacing = layout.grid.spacing;
  Volume v = make_volume(layout.type, layout.endian, bytes.data(), bytes.size(), grid, s.what, warnings);
  if (s.transform) v = s.transform(v);
  return orient_box(std::move(v), layout.axes, layout.grid.origin, box, o.grid, first, layout.orientation_what);
}

}  // namespace volcast::io
