// Volume storage, data types, size checks and the memory guard.
#include "volcast/volume.h"

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <limits>
#include <mutex>
#include <sstream>
#include <string>

#include "volcast/error.h"
#include "float_bits.h"
#include "invariant.h"
#include "parallel_for.h"
#include "volume_range.h"

namespace volcast {

Endian host_endian() {
  const std::uint16_t one = 1;
  std::uint8_t first = 0;
  std::memcpy(&first, &one, 1);
  return first == 1 ? Endian::little : Endian::big;
}

std::string_view to_string(DataType type) {
  switch (type) {
    case DataType::uint8: return "uint8";
    case DataType::uint16: return "uint16";
    case DataType::int16: return "int16";
    case DataType::float32: return "float32";
  }
  VOLCAST_UNREACHABLE("an enumerator outside the enumeration");
}

DataType parse_data_type(std::string_view name) {
  for (DataType t : {DataType::uint8, DataType::uint16, DataType::int16, DataType::float32})
    if (name == to_string(t)) return t;
  throw InputError("unknown data type '" + std::string(name) +
                   "', expected one of: uint8, uint16, int16, float32");
}

std::size_t bytes_per_voxel(DataType type) {
  switch (type) {
    case DataType::uint8: return 1;
    case DataType::uint16: return 2;
    case DataType::int16: return 2;
    case DataType::float32: return 4;
  }
  return 0;
}

bool is_integer(DataType type) { return type != DataType::float32; }

std::pair<double, double> type_limits(DataType type) {
  switch (type) {
    case DataType::uint8: return {0.0, 255.0};
    case DataType::uint16: return {0.0, 65535.0};
    case DataType::int16: return {-32768.0, 32767.0};
    case DataType::float32:
      return {-double(std::numeric_limits<float>::max()), double(std::numeric_limits<float>::max())};
  }
  return {0, 0};
}

std::uint64_t checked_volume_bytes(const Dims& dims, DataType type, const std::string& what) {
  std::uint64_t total = bytes_per_voxel(type);
  for (int a = 0; a < 3; ++a) {
    if (dims[a] == 0)
      throw InputError(what + ": dims must be >= 1 on every axis, got " + std::to_string(dims[0]) +
                       " x " + std::to_string(dims[1]) + " x " + std::to_string(dims[2]));
    if (__builtin_mul_overflow(total, dims[a], &total))
      throw InputError(what + ": dims " + std::to_string(dims[0]) + " x " + std::to_string(dims[1]) +
                       " x " + std::to_string(dims[2]) + " x " + std::to_string(bytes_per_voxel(type)) +
                       " bytes overflow a 64-bit size");
  }
  return total;
}

Vec3d Grid::box_hi() const {
  return origin + Vec3d(double(dims[0] - 1), double(dims[1] - 1), double(dims[2] - 1)) * spacing;
}

Vec3d Grid::position(std::uint64_t i, std::uint64_t j, std::uint64_t k) const {
  return origin + Vec3d(double(i), double(j), double(k)) * spacing;
}

namespace {
// Checks the grid; returns the bytes of its voxels.
std::uint64_t checked_grid_bytes(const Grid& grid, DataType type) {
  const std::uint64_t bytes = checked_volume_bytes(grid.dims, type, "volume");
  for (int a = 0; a < 3; ++a) {
    if (!(std::isfinite(grid.spacing[a]) && grid.spacing[a] > 0))
      throw InputError("volume: spacing must be finite and > 0 on every axis");
    if (!std::isfinite(grid.origin[a])) throw InputError("volume: origin must be finite");
  }
  return bytes;
}

// Host voxels: present, aligned, and finite when float
void check_host_voxels(DataType type, const Grid& grid, const void* data) {
  if (data == nullptr) throw InputError("volume: the voxel pointer is null");
  if (reinterpret_cast<std::uintptr_t>(data) % bytes_per_voxel(type) != 0)
    throw InputError("volume: the " + std::string(to_string(type)) + " voxels at " +
                     std::to_string(reinterpret_cast<std::uintptr_t>(data)) + " are not aligned to " +
                     std::to_string(bytes_per_voxel(type)) + " bytes");
  if (type != DataType::float32) return;
  const float* f = static_cast<const float*>(data);
  const std::uint64_t n = grid.voxel_count();
  for (std::uint64_t i = 0; i < n; ++i)
    if (!std::isfinite(f[i])) {
      const std::uint64_t x = i % grid.dims[0], y = i / grid.dims[0] % grid.dims[1], z = i / grid.dims[0] / grid.dims[1];
      std::ostringstream o;
      o << "volume: voxel (" << x << ", " << y << ", " << z << ") is " << f[i]
        << ": float voxels must be finite (replace NaN and infinities before handing them to volcast)";
      throw InputError(o.str());
    }
}
}  // namespace

namespace {
// Generations are unique in the process: a volume assigned over another (same address)
// never matches what a renderer uploaded for the old one
std::uint64_t next_generation() {
  static std::atomic<std::uint64_t> counter{0};
  return ++counter;
}
}  // namespace

Volume::Volume(DataType type, const Grid& grid)
    : type_(type), grid_(grid), generation_(std::make_shared<std::atomic<std::uint64_t>>(next_generation())) {
  const std::uint64_t bytes = checked_grid_bytes(grid, type);
  check_fits_in_memory(bytes, "volume");
  data_ = std::shared_ptr<std::byte[]>(new std::byte[bytes]());
}

Volume::Volume(DataType type, const Grid& grid, std::shared_ptr<std::byte[]> data)
    : type_(type),
      grid_(grid),
      data_(std::move(data)),
      generation_(std::make_shared<std::atomic<std::uint64_t>>(next_generation())) {}

void Volume::touch() const { *generation_ = next_generation(); }

Volume Volume::wrap(DataType type, const Grid& grid, const void* data, std::shared_ptr<const void> owner) {
  checked_grid_bytes(grid, type);
  check_host_voxels(type, grid, data);
  // Shares ownership with `owner` (none when it is empty) and points at the host's voxels
  return Volume(type, grid,
                std::shared_ptr<std::byte[]>(std::move(owner), const_cast<std::byte*>(static_cast<const std::byte*>(data))));
}

Volume Volume::copy(DataType type, const Grid& grid, const void* data) {
  checked_grid_bytes(grid, type);
  check_host_voxels(type, grid, data);
  Volume v(type, grid);
  std::memcpy(v.data(), data, std::size_t(v.size_bytes()));
  return v;
}

double Volume::value(std::uint64_t i, std::uint64_t j, std::uint64_t k) const {
  const std::uint64_t n = index(i, j, k);
  switch (type_) {
    case DataType::uint8: return data_as<std::uint8_t>()[n];
    case DataType::uint16: return data_as<std::uint16_t>()[n];
    case DataType::int16: return data_as<std::int16_t>()[n];
    case DataType::float32: return data_as<float>()[n];
  }
  return 0;
}

void Volume::set_value(std::uint64_t i, std::uint64_t j, std::uint64_t k, double v) {
  const std::uint64_t n = index(i, j, k);
  const auto [lo, hi] = type_limits(type_);
  const double q = is_integer(type_) ? std::floor(std::clamp(v, lo, hi) + 0.5) : v;
  switch (type_) {
    case DataType::uint8: data_as<std::uint8_t>()[n] = static_cast<std::uint8_t>(std::min(q, hi)); break;
    case DataType::uint16: data_as<std::uint16_t>()[n] = static_cast<std::uint16_t>(std::min(q, hi)); break;
    case DataType::int16: data_as<std::int16_t>()[n] = static_cast<std::int16_t>(std::min(q, hi)); break;
    case DataType::float32: data_as<float>()[n] = static_cast<float>(q); break;
  }
}

namespace {

// The least and largest of data[0, n) into lo and hi (which start at a value of the data),
// kept as std::min and std::max keep them (x < lo ? x : lo: a NaN never enters) in 16 lanes
// that the compiler vectorises, then over the lanes: the same values as one pass in order
template <class V>
void minmax_run(const V* __restrict data, std::uint64_t n, V& lo, V& hi) {
  constexpr std::uint64_t kLanes = 16;
  V l[kLanes], h[kLanes];
  for (std::uint64_t k = 0; k < kLanes; ++k) l[k] = lo, h[k] = hi;
  std::uint64_t i = 0;
  for (; i + kLanes <= n; i += kLanes)
    for (std::uint64_t k = 0; k < kLanes; ++k) {
      const V x = data[i + k];
      l[k] = x < l[k] ? x : l[k];
      h[k] = h[k] < x ? x : h[k];
    }
  for (; i < n; ++i) l[0] = std::min(l[0], data[i]), h[0] = std::max(h[0], data[i]);
  for (std::uint64_t k = 0; k < kLanes; ++k) lo = std::min(lo, l[k]), hi = std::max(hi, h[k]);
}

// In chunks on the host's threads (a new time step's first frame scans it, docs/model.md 17)
template <class V>
std::pair<double, double> minmax_of(const V* data, std::uint64_t n) {
  V lo = data[0], hi = data[0];
  std::mutex mutex;
  parallel_for(n, [&](std::uint64_t i0, std::uint64_t i1) {
    V l = data[i0], h = data[i0];
    minmax_run(data + i0, i1 - i0, l, h);
    const std::lock_guard<std::mutex> lock(mutex);
    lo = std::min(lo, l), hi = std::max(hi, h);
  }, 0, std::uint64_t(1) << 20);
  return {double(lo), double(hi)};
}

}  // namespace

Volume::NonFinite Volume::replace_non_finite() {
  NonFinite r;
  if (type_ != DataType::float32) return r;
  float* f = data_as<float>();
  const std::uint64_t n = voxel_count();
  // (most volumes have none: looked for by their bits first)
  if (non_finite_floats(f, n) == 0) {
    r.smallest = r.largest = 0;
    return r;
  }
  // The finite range first, then the replacement
  float lo = std::numeric_limits<float>::infinity(), hi = -lo;
  for (std::uint64_t i = 0; i < n; ++i)
    if (std::isfinite(f[i])) {
      lo = std::min(lo, f[i]);
      hi = std::max(hi, f[i]);
    }
  if (!(lo <= hi)) lo = hi = 0.0f;
  r.smallest = lo;
  r.largest = hi;
  for (std::uint64_t i = 0; i < n; ++i) {
    if (std::isfinite(f[i])) continue;
    if (r.total() == 0) r.first_index = i;
    if (std::isnan(f[i])) {
      ++r.nan;
      f[i] = lo;
    } else if (f[i] > 0) {
      ++r.positive_infinity;
      f[i] = hi;
    } else {
      ++r.negative_infinity;
      f[i] = lo;
    }
  }
  return r;
}

std::pair<double, double> Volume::range() const {
  const std::uint64_t n = voxel_count();
  switch (type_) {
    case DataType::uint8: return minmax_of(data_as<std::uint8_t>(), n);
    case DataType::uint16: return minmax_of(data_as<std::uint16_t>(), n);
    case DataType::int16: return minmax_of(data_as<std::int16_t>(), n);
    case DataType::float32: return minmax_of(data_as<float>(), n);
  }
  return {0, 0};
}

std::pair<double, double> remembered_range(const Volume& volume) {
  static std::mutex mutex;
  static const std::byte* data = nullptr;
  static std::uint64_t generation = 0, count = 0;
  static std::pair<double, double> range;
  const std::lock_guard<std::mutex> lock(mutex);
  if (data != volume.data() || generation != volume.generation() || count != volume.voxel_count()) {
    range = volume.range();
    data = volume.data(), generation = volume.generation(), count = volume.voxel_count();
  }
  return range;
}

}  // namespace volcast
