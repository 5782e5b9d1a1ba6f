// A volume file larger than the memory budget, kept as its file (scene_stream.h, docs/model.md
// section 15.1).
#include "scene_stream.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>
#include <string>
#include <vector>

#include "io/volume_io.h"
#include "io/zarr.h"
#include "memory_budget.h"
#include "scene_volume.h"
#include "volcast/error.h"

namespace volcast {

using nlohmann::json;
using namespace json_read;

std::pair<double, double> StreamedVolume::range_of(const Dims& first, const Dims& dims) const {
  std::uint64_t b0[3], b1[3];
  for (std::size_t a = 0; a < 3; ++a) {
    b0[a] = first[a] / block;
    b1[a] = std::min(blocks[a] - 1, (first[a] + dims[a] - 1) / block);
  }
  double least = std::numeric_limits<double>::infinity(), most = -least;
  for (std::uint64_t k = b0[2]; k <= b1[2]; ++k)
    for (std::uint64_t j = b0[1]; j <= b1[1]; ++j)
      for (std::uint64_t i = b0[0]; i <= b1[0]; ++i) {
        const std::size_t b = std::size_t(i + blocks[0] * (j + blocks[1] * k));
        least = std::min(least, double(lo[b]));
        most = std::max(most, double(hi[b]));
      }
  return {least, most};
}

namespace {

// The float nearest v at or below it (at or above it): a block's range holds its values
float float_below(double v) {
  const float f = float(v);
  return double(f) > v ? std::nextafter(f, -std::numeric_limits<float>::infinity()) : f;
}
float float_above(double v) {
  const float f = float(v);
  return double(f) < v ? std::nextafter(f, std::numeric_limits<float>::infinity()) : f;
}

// The one pass (model 15.1): boxes of whole blocks, each read, its blocks' ranges taken and
// the box dropped: slabs along z, or where a slab one block thick exceeds an eighth of the
// budget, rows of whole blocks along y of such a slab (one block of rows at the least)
void scan_ranges(StreamedVolume& s) {
  const Dims n = s.grid.dims;
  for (std::size_t a = 0; a < 3; ++a) s.blocks[a] = (n[a] + s.block - 1) / s.block;
  const std::size_t count = std::size_t(s.blocks[0] * s.blocks[1] * s.blocks[2]);
  s.lo.assign(count, std::numeric_limits<float>::infinity());
  s.hi.assign(count, -std::numeric_limits<float>::infinity());
  const std::uint64_t voxel = s.source_bytes_per_voxel + bytes_per_voxel(s.type), room = std::max<std::uint64_t>(s.budget / 8, 1);
  const std::uint64_t slice = n[0] * n[1] * voxel;
  std::uint64_t thick = std::max<std::uint64_t>(1, room / slice / s.block) * s.block, rows = n[1];
  if (slice * s.block > room) {
    thick = s.block;
    rows = std::max<std::uint64_t>(1, room / (n[0] * s.block * voxel) / s.block) * s.block;
  }
  double lo = std::numeric_limits<double>::infinity(), hi = -lo;
  for (std::uint64_t z0 = 0; z0 < n[2]; z0 += thick)
    for (std::uint64_t y0 = 0; y0 < n[1]; y0 += rows) {
      const Volume box = s.read(Dims{0, y0, z0}, Dims{n[0], std::min(rows, n[1] - y0), std::min(thick, n[2] - z0)});
      const Dims m = box.dims();
      for (std::uint64_t z = 0; z < m[2]; ++z)
        for (std::uint64_t y = 0; y < m[1]; ++y) {
          const std::size_t row = std::size_t(s.blocks[0] * ((y0 + y) / s.block + s.blocks[1] * ((z0 + z) / s.block)));
          for (std::uint64_t x = 0; x < m[0]; ++x) {
            const double v = box.value(x, y, z);
            const std::size_t b = row + std::size_t(x / s.block);
            s.lo[b] = std::min(s.lo[b], float_below(v));
            s.hi[b] = std::max(s.hi[b], float_above(v));
            lo = std::min(lo, v);
            hi = std::max(hi, v);
          }
        }
    }
  s.value_range = {lo, hi};
}

}  // namespace

namespace {

// The file's grid, kept type and box reader where the section is one such file, else false
// (the probe opens only the header or metadata; a bad one is left to parse_volume's errors)
bool probe(const json& v, const Where& at, const std::string& base_dir, StreamedVolume& out) {
  StreamedVolume* s = &out;
  if (const std::optional<RawFileSpec> spec = raw_volume_spec(v, at, base_dir)) {
    if (!io::format_of(spec->path).empty()) return false;  // (a DICOM file: read whole)
    s->path = spec->path;
    s->grid = spec->grid;
    s->type = spec->type;
    s->source_bytes_per_voxel = bytes_per_voxel(spec->type);
    const std::string where = (at / "file").prefix();
    s->read = [raw = *spec, where](const Dims& first, const Dims& dims) { return load_raw_box(raw, first, dims, where); };
  } else if (const std::optional<VolumeFileSpec> file = volume_file_spec(v, base_dir)) {
    const std::string format = io::format_of(file->path);
    const int time = std::max(file->time, 0);
    std::optional<io::BoxSource> source;
    std::string why;
    if (format == "zarr") {
      source = io::zarr_box_source(file->path, file->pick, time);
    } else if (format == "nrrd" || format == "nifti") {
      // (a compressed stream has no random access: each box would decode the file to its end)
      std::optional<io::VoxelSource> voxels = io::voxel_source(file->path, file->time, &why);
      if (!voxels || voxels->gzip || file->pick.level != 0 || file->pick.channel != 0) return false;
      source = io::box_source(file->path, file->time, &why, file->pick);
    }
    if (!source) return false;
    s->path = file->path;
    s->grid = source->grid;
    s->type = source->kept;
    // (a read's buffer: the file's bytes before conversion, at most a float64 a voxel)
    s->source_bytes_per_voxel = 8;
    s->read = [read = source->read](const Dims& first, const Dims& dims) { return read(first, dims, nullptr); };
  } else {
    return false;
  }
  return true;
}

}  // namespace

std::shared_ptr<const StreamedVolume> stream_volume_file(const json& v, const Where& at, const std::string& base_dir) {
  auto s = std::make_shared<StreamedVolume>();
  try {
    if (!probe(v, at, base_dir, *s)) return nullptr;
    s->bytes = checked_volume_bytes(s->grid.dims, s->type, (at / "file").prefix());
  } catch (const InputError&) {
    return nullptr;  // (parse_volume reads the section and says what is wrong, as without streaming)
  }
  s->budget = memory_budget();
  if (s->budget == 0 || s->bytes <= s->budget) return nullptr;
  scan_ranges(*s);
  return s;
}

std::string refuse_streaming(const json& v, const Where& at, const std::string& base_dir, const std::string& what) {
  StreamedVolume s;
  try {
    if (!probe(v, at, base_dir, s)) return "";
    s.bytes = checked_volume_bytes(s.grid.dims, s.type, (at / "file").prefix());
  } catch (const InputError&) {
    return "";
  }
  const std::uint64_t budget = memory_budget();
  if (budget == 0 || s.bytes <= budget) return "";
  return "the volume file '" + s.path + "' needs " + std::to_string(s.bytes) + " bytes, more than the memory budget of " +
         std::to_string(budget) + " bytes: a volume that large streams from its file only as a scene's one volume "
         "(docs/model.md section 15.1), not among " + what + " yet; give it alone in \"volume\", or raise the memory "
         "budget (more memory, or VOLCAST_MAX_MEMORY_BYTES)";
}

std::shared_ptr<const Volume> streamed_stand_in(const StreamedVolume& s) {
  Grid g;
  g.dims = {2, 2, 2};
  g.origin = s.grid.origin;
  const double sp[3] = {s.grid.spacing.x, s.grid.spacing.y, s.grid.spacing.z};
  double span[3];
  for (std::size_t a = 0; a < 3; ++a) span[a] = s.grid.dims[a] > 1 ? double(s.grid.dims[a] - 1) * sp[a] : sp[a];
  g.spacing = {span[0], span[1], span[2]};
  const std::uint8_t zeros[64] = {};
  Volume v = Volume::copy(s.type, g, zeros);
  for (std::uint64_t k = 0; k < 2; ++k)
    for (std::uint64_t j = 0; j < 2; ++j)
      for (std::uint64_t i = 0; i < 2; ++i) v.set_value(i, j, k, s.value_range.first);
  v.set_value(1, 1, 1, s.value_range.second);
  return std::make_shared<const Volume>(std::move(v));
}

void check_streamed_scene(const json& root, const Where& top, const StreamedVolume& s) {
  const std::string why = "the volume file '" + s.path + "' (" + std::to_string(s.bytes) +
                          " bytes) is larger than the memory budget (" + std::to_string(s.budget) +
                          " bytes) and streams from the file brick by brick (docs/model.md section 15.1): ";
  if (root.contains("label_volume"))
    (top / "label_volume").fail(why + "a label volume is read whole; not supported yet with a streamed volume");
  const json* t = root.contains("transfer") ? &root["transfer"] : nullptr;
  if (!t || !t->is_object() || !(t->contains("points") || t->contains("labels") || t->contains("boxes")))
    (top / "transfer").fail(why + "give the transfer function as points, labels or boxes (a default or a preset reads "
                                  "every voxel)");
  if (!root.contains("camera"))
    (top / "camera").fail(why + "give the camera (the default frames the visible content, which reads every voxel)");
}

}  // namespace volcast
