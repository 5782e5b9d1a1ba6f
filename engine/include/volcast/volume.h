// A 3D scalar grid in world space.
//
// Conventions (docs/model.md section 1): node-centred samples, voxel (i, j, k) sits at
// origin + (i, j, k) * spacing; the box is [origin, origin + (dims - 1) * spacing];
// memory order x fastest, then y, then z; sizes are 64-bit and overflow-checked.
#pragma once

#include <array>
#include <atomic>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>
#include <string_view>
#include <utility>

#include "volcast/vec.h"

namespace volcast {

enum class DataType { uint8, uint16, int16, float32 };

// The byte order of a file's voxels, and this machine's
enum class Endian { little, big };
Endian host_endian();

// "uint8", "uint16", "int16", "float32".
std::string_view to_string(DataType type);
// Parses one of the names above; throws InputError listing the valid choices.
DataType parse_data_type(std::string_view name);
std::size_t bytes_per_voxel(DataType type);
bool is_integer(DataType type);
// Smallest and largest representable value of the type (finite limits for float32).
std::pair<double, double> type_limits(DataType type);

using Dims = std::array<std::uint64_t, 3>;

// dims[0] * dims[1] * dims[2] * bytes; throws InputError when a dim is zero or the product
// overflows 64 bits. `what` names the source in the message (a file and key path).
std::uint64_t checked_volume_bytes(const Dims& dims, DataType type, const std::string& what);

// Throws InputError when `bytes` exceeds the memory this machine has available (or the
// budget in the environment variable VOLCAST_MAX_MEMORY_BYTES, when smaller), before
// anything is allocated.
void check_fits_in_memory(std::uint64_t bytes, const std::string& what);

// Geometry of a grid: dims, spacing and origin.
struct Grid {
  Dims dims{1, 1, 1};
  Vec3d spacing{1, 1, 1};
  Vec3d origin{0, 0, 0};

  Vec3d box_lo() const { return origin; }
  Vec3d box_hi() const;
  Vec3d box_centre() const { return 0.5 * (box_lo() + box_hi()); }
  std::uint64_t voxel_count() const { return dims[0] * dims[1] * dims[2]; }
  // World position of voxel (i, j, k).
  Vec3d position(std::uint64_t i, std::uint64_t j, std::uint64_t k) const;
};

// The voxels and their grid. Copies of a Volume share the voxels (a shallow copy).
class Volume {
 public:
  // Allocates a zero-filled volume; checks sizes and memory first.
  Volume(DataType type, const Grid& grid);

  // A volume over voxels the host owns, without copying them (docs/api.md). `data` holds
  // voxel_count x bytes_per_voxel(type) bytes, x fastest, suitably aligned for the type, and
  // must stay valid while this Volume, a copy of it, or a renderer that last rendered it
  // exists: `owner` is kept alive that long (pass the host's shared_ptr, or nothing when the
  // host guarantees the lifetime). volcast never writes through it. Float voxels must be
  // finite (checked here: InputError naming the first non-finite voxel). After changing the
  // voxels in place, call touch().
  static Volume wrap(DataType type, const Grid& grid, const void* data, std::shared_ptr<const void> owner = {});
  // A volume volcast owns, with a copy of `data` (laid out as for wrap; non-finite float
  // voxels are an InputError too).
  static Volume copy(DataType type, const Grid& grid, const void* data);

  DataType type() const { return type_; }
  const Grid& grid() const { return grid_; }
  const Dims& dims() const { return grid_.dims; }
  Vec3d spacing() const { return grid_.spacing; }
  Vec3d origin() const { return grid_.origin; }
  Vec3d box_lo() const { return grid_.box_lo(); }
  Vec3d box_hi() const { return grid_.box_hi(); }
  Vec3d box_centre() const { return grid_.box_centre(); }  // the renderers' coordinate origin
  std::uint64_t voxel_count() const { return grid_.voxel_count(); }
  std::uint64_t size_bytes() const { return voxel_count() * bytes_per_voxel(type_); }

  // Writable voxels: only for volumes volcast allocated (not wrap()ed); call touch() after
  // writing once a renderer has seen the volume.
  std::byte* data() { return data_.get(); }
  const std::byte* data() const { return data_.get(); }
  template <class V> const V* data_as() const { return reinterpret_cast<const V*>(data_.get()); }
  template <class V> V* data_as() { return reinterpret_cast<V*>(data_.get()); }

  std::uint64_t index(std::uint64_t i, std::uint64_t j, std::uint64_t k) const {
    return i + grid_.dims[0] * (j + grid_.dims[1] * k);
  }
  // The stored value at voxel (i, j, k), converted to double.
  double value(std::uint64_t i, std::uint64_t j, std::uint64_t k) const;
  // Stores v; for integer types rounded to nearest and clamped to the type's range.
  void set_value(std::uint64_t i, std::uint64_t j, std::uint64_t k, double v);

  // Identifies the voxels' content: unique in the process to these voxels (copies of a
  // Volume share it, as they share the voxels) and renewed by touch(). Renderers upload
  // again when it differs from the one they uploaded, and reuse the upload (with its derived
  // tables) otherwise. Call touch() on any copy after changing the voxels in place; it must
  // not run while a render reads the volume.
  std::uint64_t generation() const { return generation_->load(); }
  void touch() const;

  // Minimum and maximum stored value (one pass over the data).
  std::pair<double, double> range() const;

  // Float volumes only (docs/model.md section 1): replaces NaN and -Inf voxels by the
  // smallest finite value and +Inf by the largest (0 when no voxel is finite). Returns what
  // it found; integer volumes find nothing.
  struct NonFinite {
    std::uint64_t nan = 0, positive_infinity = 0, negative_infinity = 0;
    std::uint64_t first_index = 0;  // linear index of the first one
    double smallest = 0, largest = 0;  // the finite values they were replaced by
    std::uint64_t total() const { return nan + positive_infinity + negative_infinity; }
  };
  NonFinite replace_non_finite();

 private:
  DataType type_;
  Grid grid_;
  std::shared_ptr<std::byte[]> data_;
  std::shared_ptr<std::atomic<std::uint64_t>> generation_;  // shared by the copies

  Volume(DataType type, const Grid& grid, std::shared_ptr<std::byte[]> data);
};

}  // namespace volcast
