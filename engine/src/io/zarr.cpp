// OME-Zarr reads (zarr.h): a box of a level's voxels from the chunks it overlaps, and the
// volume-file entry points (the whole volume, its time steps, a box source for MPI ranks).
#include <sys/stat.h>

#include <atomic>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <fstream>
#include <memory>

#include "io/zarr.h"
#include "parallel_for.h"
#include "volcast/error.h"

namespace volcast::io {

namespace {

// A chunk file's bytes; false when it does not exist (the chunk holds the fill value)
bool read_chunk_file(const std::string& path, std::vector<std::uint8_t>& out) {
  struct stat st {};
  if (::stat(path.c_str(), &st) != 0) {
    if (errno == ENOENT) return false;
    throw InputError("cannot read the chunk '" + path + "': " + std::strerror(errno));
  }
  if (!S_ISREG(st.st_mode)) throw InputError("the chunk '" + path + "' is not a regular file");
  check_fits_in_memory(std::uint64_t(st.st_size), "the chunk '" + path + "'");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError("cannot open the chunk '" + path + "': " + std::strerror(errno));
  out.resize(std::size_t(st.st_size));
  in.read(reinterpret_cast<char*>(out.data()), std::streamsize(out.size()));
  if (std::uint64_t(in.gcount()) != out.size()) throw InputError("cannot read the chunk '" + path + "'");
  return true;
}

// Refuses a non-finite float in a box read alone (volume_box.cpp's rule)
template <class F>
void refuse_non_finite(const std::vector<std::uint8_t>& bytes, bool swap, const std::string& what) {
  for (std::size_t i = 0; i + sizeof(F) <= bytes.size(); i += sizeof(F)) {
    std::uint8_t b[sizeof(F)];
    std::memcpy(b, bytes.data() + i, sizeof(F));
    if (swap) std::reverse(b, b + sizeof(F));
    F v;
    std::memcpy(&v, b, sizeof(F));
    if (!std::isfinite(v))
      throw InputError(what + ": a non-finite value at voxel " + std::to_string(i / sizeof(F)) +
                       " of the box; a brick read alone (one a rank) cannot replace it with the volume's finite range: "
                       "read the volume whole");
  }
}

// The box in array coordinates: [lo, hi) on every axis
struct ArrayBox {
  std::vector<std::uint64_t> lo, hi;
};

ArrayBox array_box(const ZarrImage& im, std::uint64_t time, std::uint64_t channel, const Dims& first, const Dims& dims) {
  const std::size_t nd = im.array.shape.size();
  ArrayBox b{std::vector<std::uint64_t>(nd, 0), std::vector<std::uint64_t>(nd, 1)};
  if (im.time_axis >= 0) b.lo[std::size_t(im.time_axis)] = time, b.hi[std::size_t(im.time_axis)] = time + 1;
  if (im.channel_axis >= 0) b.lo[std::size_t(im.channel_axis)] = channel, b.hi[std::size_t(im.channel_axis)] = channel + 1;
  const std::size_t ns = im.space_axes.size();
  for (std::size_t s = 0; s < ns; ++s) {
    const std::size_t w = ns - 1 - s, a = std::size_t(im.space_axes[s]);
    b.lo[a] = first[w];
    b.hi[a] = first[w] + dims[w];
  }
  return b;
}

// Copies the part of chunk `ci` (its decoded bytes, or the fill value when `data` is null)
// inside box `b` into `out` (the box's voxels, the last axis fastest)
void copy_chunk(const ZarrArray& a, const ArrayBox& b, const std::vector<std::uint64_t>& ci, const std::uint8_t* data,
                std::uint8_t* out) {
  const std::size_t nd = a.shape.size(), bpv = source_bytes(a.type);
  std::vector<std::uint64_t> lo(nd), hi(nd);
  for (std::size_t d = 0; d < nd; ++d) {
    lo[d] = std::max(b.lo[d], ci[d] * a.chunks[d]);
    hi[d] = std::min(b.hi[d], (ci[d] + 1) * a.chunks[d]);
  }
  // Strides (in voxels) of the chunk and of the box
  std::vector<std::uint64_t> cs(nd, 1), bs(nd, 1);
  for (std::size_t d = nd - 1; d-- > 0;) {
    cs[d] = cs[d + 1] * a.chunks[d + 1];
    bs[d] = bs[d + 1] * (b.hi[d + 1] - b.lo[d + 1]);
  }
  const std::uint64_t run = hi[nd - 1] - lo[nd - 1];
  std::vector<std::uint64_t> p = lo;  // the first voxel of each run (odometer over all but the last axis)
  for (;;) {
    std::uint64_t src = 0, dst = 0;
    for (std::size_t d = 0; d < nd; ++d) {
      src += (p[d] - ci[d] * a.chunks[d]) * cs[d];
      dst += (p[d] - b.lo[d]) * bs[d];
    }
    std::uint8_t* to = out + dst * bpv;
    if (data) {
      std::memcpy(to, data + src * bpv, std::size_t(run * bpv));
    } else {
      for (std::uint64_t i = 0; i < run; ++i) std::memcpy(to + i * bpv, a.fill.data(), bpv);
    }
    std::size_t d = nd - 1;
    while (d-- > 0) {
      if (++p[d] < hi[d]) break;
      p[d] = lo[d];
    }
    if (d == std::size_t(-1)) break;
  }
}

}  // namespace

Volume read_zarr_box(const ZarrImage& im, std::uint64_t time, std::uint64_t channel, const Dims& first, const Dims& dims,
                     bool whole, std::vector<std::string>* warnings) {
  const ZarrArray& a = im.array;
  for (std::size_t w = 0; w < 3; ++w)
    if (dims[w] == 0 || first[w] + dims[w] > im.grid.dims[w])
      throw InputError(im.what() + ": the box of a brick lies outside the volume");
  const std::size_t nd = a.shape.size(), bpv = source_bytes(a.type);
  Grid grid;
  grid.dims = dims;
  grid.spacing = im.grid.spacing;
  grid.origin = im.grid.position(first[0], first[1], first[2]);
  check_fits_in_memory(checked_volume_bytes(dims, kept_type(a.type), im.what()), im.what());
  const std::uint64_t count = grid.voxel_count();
  check_fits_in_memory(count * bpv, im.what());  // (at most 8 bytes a voxel: the kept type's check bounds it)
  std::vector<std::uint8_t> bytes(std::size_t(count * bpv));
  const ArrayBox b = array_box(im, time, channel, first, dims);
  std::uint64_t chunk_voxels = 1;
  for (std::uint64_t c : a.chunks) chunk_voxels *= c;
  std::vector<std::uint64_t> c0(nd), c1(nd);
  for (std::size_t d = 0; d < nd; ++d) {
    c0[d] = b.lo[d] / a.chunks[d];
    c1[d] = (b.hi[d] - 1) / a.chunks[d];
  }
  // The chunks the box overlaps, read and decoded on the host's threads (each writes only its
  // own part of the box)
  std::uint64_t chunks = 1;
  for (std::size_t d = 0; d < nd; ++d) chunks *= c1[d] - c0[d] + 1;
  std::atomic<std::uint64_t> missing{0};
  parallel_for(chunks, [&](std::uint64_t begin, std::uint64_t end) {
    std::vector<std::uint64_t> ci(nd);
    std::vector<std::uint8_t> stored;
    for (std::uint64_t i = begin; i < end; ++i) {
      for (std::uint64_t rest = i, d = nd; d-- > 0;) {
        const std::uint64_t n = c1[d] - c0[d] + 1;
        ci[d] = c0[d] + rest % n;
        rest /= n;
      }
      const std::string key = a.chunk_key(ci);
      if (read_chunk_file(key, stored)) {
        const std::vector<std::uint8_t> chunk = decode_chunk(std::move(stored), a.codecs, chunk_voxels * bpv,
                                                             "the chunk '" + key + "' of " + im.what());
        copy_chunk(a, b, ci, chunk.data(), bytes.data());
      } else {
        copy_chunk(a, b, ci, nullptr, bytes.data());
        ++missing;
      }
    }
  });
  // (every chunk missing: the right store with the wrong keys, such as nested chunks of a v2
  // array that does not say dimension_separator "/", reads as nothing but the fill value)
  if (whole && warnings && missing == chunks)
    warnings->push_back(im.what() + ": none of its " + std::to_string(chunks) + " chunk files exists (the first is '" +
                        a.chunk_key(c0) + "'): every voxel is the fill value");
  if (!whole) {
    const bool swap = bpv > 1 && (a.endian == Endian::little) != (host_endian() == Endian::little);
    if (a.type == SourceType::float32) refuse_non_finite<float>(bytes, swap, im.what());
    if (a.type == SourceType::float64) refuse_non_finite<double>(bytes, swap, im.what());
  }
  return make_volume(a.type, a.endian, bytes.data(), bytes.size(), grid, im.what(), whole ? warnings : nullptr);
}

namespace {

// The time step and channel a read picks, checked against the image
void check_pick(const ZarrImage& im, const ZarrPick& pick, int time, std::vector<std::string>* warnings) {
  if (pick.channel < 0 || std::uint64_t(pick.channel) >= im.channels)
    throw InputError(im.what() + ": channel " + std::to_string(pick.channel) + " is past the last, " +
                     std::to_string(im.channels - 1) +
                     (im.channel_axis < 0 ? " (the image has no channel axis)" : " (volume.channel picks one)"));
  if (time > 0 && std::uint64_t(time) >= im.time_steps)
    throw InputError(im.what() + ": time step " + std::to_string(time) + " is past the last, " +
                     std::to_string(im.time_steps - 1));
  if (warnings && im.channels > 1 && pick.channel == 0)
    warnings->push_back(im.what() + ": channel 0 of " + std::to_string(im.channels) +
                        " is read (volume.channel picks another)");
  if (warnings && time < 0 && im.time_steps > 1)
    warnings->push_back(im.what() + ": time step 0 of " + std::to_string(im.time_steps) +
                        " is read (volume.time picks another)");
}

}  // namespace

Volume read_zarr(const std::string& path, const ZarrPick& pick, int time, std::vector<std::string>* warnings) {
  const ZarrImage im = open_zarr(path, pick.level, warnings);
  check_pick(im, pick, time, warnings);
  return read_zarr_box(im, std::uint64_t(std::max(time, 0)), std::uint64_t(pick.channel), Dims{0, 0, 0}, im.grid.dims,
                       true, warnings);
}

std::uint64_t zarr_time_steps(const std::string& path) { return open_zarr(path, 0, nullptr).time_steps; }

std::optional<BoxSource> zarr_box_source(const std::string& path, const ZarrPick& pick, int time) {
  auto im = std::make_shared<const ZarrImage>(open_zarr(path, pick.level, nullptr));
  check_pick(*im, pick, time, nullptr);
  BoxSource b;
  b.grid = im->grid;
  b.kept = kept_type(im->array.type);
  b.files = {path};
  const std::uint64_t t = std::uint64_t(std::max(time, 0)), c = std::uint64_t(pick.channel);
  b.read = [im, t, c](const Dims& first, const Dims& dims, std::vector<std::string>* warnings) {
    return read_zarr_box(*im, t, c, first, dims, false, warnings);
  };
  return b;
}

}  // namespace volcast::io
